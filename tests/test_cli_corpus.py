"""A corpus of malformed command lines: each one line ``lfdassist: error: ...``, exit 2.

Every case runs in-process through :func:`lfdassist.cli.main` in one folder of inputs
(good and broken tables, goals and skill files). For each the test asserts exactly one
line on stderr, starting ``lfdassist: error:``, exit code 2, no NumPy (or any) warning,
no file added to or removed from the folder, and every input unchanged (SHA-256 before
and after). Where the message must name something (the file, key, row or option), the
case gives a fragment that the line must contain.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import shlex
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from lfdassist.cli import main
from lfdassist.demo import demo_scene, synthetic_reach
from lfdassist.io import Trajectory, write_goals, write_trajectory

DMP = "predict --method dmp --skill skill.json --goals goals.json --log log.csv --out p.csv"

# (case id, command line, fragment the error line must contain)
CASES: list[tuple[str, str, str]] = [
    # -- learn: demonstration files -------------------------------------------------------
    ("learn-missing-file", "learn missing.csv --out s.json", "missing.csv"),
    ("learn-junk-file", "learn junk.csv --out s.json", "junk.csv"),
    ("learn-empty-file", "learn empty.csv --out s.json", "empty.csv"),
    ("learn-missing-columns", "learn nocols.csv --out s.json", "nocols.csv"),
    ("learn-nan-row", "learn nan.csv --out s.json", "nan.csv"),
    ("learn-time-not-increasing", "learn nonmono.csv --out s.json", "nonmono.csv"),
    ("learn-one-row", "learn onerow.csv --out s.json", "onerow.csv"),
    ("learn-times-1e300", "learn t300.csv --out s.json", "t300.csv: the fit overflows"),
    ("learn-times-1e-300", "learn tm300.csv --out s.json", "tm300.csv: the fit overflows"),
    ("learn-positions-1e300", "learn p300.csv --out s.json", "p300.csv: the fit overflows"),
    ("learn-mixed-targets", "learn demo.csv tdemo.csv --out s.json", "tdemo.csv has one"),
    # -- learn: options ---------------------------------------------------------------------
    ("learn-n-basis-huge", "learn demo.csv --out s.json --n-basis 100000", "--n-basis"),
    ("learn-n-basis-one", "learn demo.csv --out s.json --n-basis 1", "--n-basis"),
    ("learn-n-basis-negative", "learn demo.csv --out s.json --n-basis -5", "--n-basis"),
    ("learn-n-basis-word", "learn demo.csv --out s.json --n-basis abc", "--n-basis"),
    ("learn-mode-unknown", "learn demo.csv --out s.json --mode nope", "--mode"),
    ("learn-goals-without-target", "learn demo.csv --out s.json --goals goals.json", "--target"),
    ("learn-target-unknown", "learn demo.csv --out s.json --goals goals.json --target x", "x"),
    ("learn-goals-junk", "learn demo.csv --out s.json --goals junk.json --target a", "junk.json"),
    ("learn-no-out", "learn demo.csv", "--out"),
    ("learn-unknown-option", "learn demo.csv --out s.json --bogus", "--bogus"),
    ("learn-no-arguments", "learn", "demos"),
    # -- learn: the output ------------------------------------------------------------------
    ("learn-out-is-input", "learn demo.csv --out demo.csv", "is the input"),
    ("learn-out-csv", "learn demo.csv --out s.csv", ".json"),
    ("learn-out-folder", "learn demo.csv --out folder.json", "it is a folder"),
    ("learn-out-under-file", "learn demo.csv --out afile/s.json", "afile is a file"),
    ("learn-out-unwritable", "learn demo.csv --out /proc/lfdassist-no/s.json", "/proc/"),
    # -- rollout: the skill file ------------------------------------------------------------
    ("rollout-missing-skill", "rollout missing.json --out r.csv", "missing.json"),
    ("rollout-junk-skill", "rollout junk.json --out r.csv", "junk.json"),
    ("rollout-skill-not-object", "rollout list.json --out r.csv", "list.json"),
    ("skill-ref-start-2", "rollout bad_refstart2.json --out r.csv", "'position.ref_start'"),
    ("skill-ref-goal-4", "rollout bad_refgoal4.json --out r.csv", "'position.ref_goal'"),
    ("skill-duration-0", "rollout bad_dur0.json --out r.csv", "'duration'"),
    ("skill-duration-negative", "rollout bad_durneg.json --out r.csv", "'duration'"),
    ("skill-duration-string", "rollout bad_durstr.json --out r.csv", "'duration'"),
    ("skill-width-0", "rollout bad_width0.json --out r.csv", "'basis.widths'"),
    ("skill-widths-short", "rollout bad_widths_short.json --out r.csv", "'basis.widths'"),
    ("skill-centers-range", "rollout bad_centers.json --out r.csv", "'basis.centers'"),
    ("skill-weights-rows", "rollout bad_wrows.json --out r.csv", "'position.weights'"),
    ("skill-weights-nan", "rollout bad_wnan.json --out r.csv", "'position.weights'"),
    ("skill-gain-negative", "rollout bad_alphaz.json --out r.csv", "'gains.alpha_z'"),
    ("skill-gain-missing", "rollout bad_nogain.json --out r.csv", "'gains.beta_z'"),
    ("skill-quaternion-zero", "rollout bad_qref.json --out r.csv", "'orientation.ref_goal'"),
    ("skill-orientation-weights", "rollout bad_qw.json --out r.csv", "'orientation.weights'"),
    ("skill-demo-goal-2d", "rollout bad_demogoal2.json --out r.csv", "'demo_goal.position'"),
    ("skill-demo-start-no-q", "rollout bad_startnoq.json --out r.csv", "'demo_start.orientation'"),
    ("skill-goal-in-object", "rollout bad_gio.json --out r.csv", "'goal_in_object.position'"),
    ("skill-name-number", "rollout bad_name.json --out r.csv", "'name'"),
    ("skill-format", "rollout bad_format.json --out r.csv", "'format'"),
    ("skill-version", "rollout bad_version.json --out r.csv", "'version'"),
    ("skill-mode", "rollout bad_mode.json --out r.csv", "'mode'"),
    # -- rollout: options -------------------------------------------------------------------
    ("rollout-duration-1e9", "rollout skill.json --out r.csv --duration 1e9", "--dt"),
    ("rollout-dt-1e-12", "rollout skill.json --out r.csv --dt 1e-12", "--dt"),
    ("rollout-dt-100", "rollout skill.json --out r.csv --dt 100", "--dt"),
    ("rollout-dt-0", "rollout skill.json --out r.csv --dt 0", "--dt"),
    ("rollout-dt-negative", "rollout skill.json --out r.csv --dt -1", "--dt"),
    ("rollout-dt-nan", "rollout skill.json --out r.csv --dt nan", "--dt"),
    ("rollout-duration-inf", "rollout skill.json --out r.csv --duration inf", "--duration"),
    ("rollout-target-1e300", "rollout skill.json --out r.csv --target 1e300,0,0", "--target"),
    ("rollout-goal-1e300", "rollout skill.json --out r.csv --goal 1e300,0,0.1", "--goal"),
    ("rollout-start-1e300", "rollout skill.json --out r.csv --start 0,1e300,0", "--start"),
    ("rollout-start-word", "rollout skill.json --out r.csv --start abc", "--start"),
    ("rollout-goal-2d", "rollout skill.json --out r.csv --goal 1,2", "goal"),
    ("rollout-target-nan", "rollout skill.json --out r.csv --target nan,0,0", "--target"),
    (
        "rollout-goal-and-target",
        "rollout skill.json --out r.csv --goal 1,2,3 --target 1,2,3",
        "--goal",
    ),
    ("rollout-out-is-skill", "rollout skill.json --out skill.json", "is the input"),
    ("rollout-out-txt", "rollout skill.json --out r.txt", ".csv"),
    # -- predict ----------------------------------------------------------------------------
    (
        "predict-method-unknown",
        "predict --method nope --goals goals.json --log log.csv --out p.csv",
        "nope",
    ),
    (
        "predict-dmp-no-skill",
        "predict --method dmp --goals goals.json --log log.csv --out p.csv",
        "--skill",
    ),
    (
        "predict-param-word",
        f"{DMP} --param p_max=abc",
        "'p_max'",
    ),
    (
        "predict-param-no-equals",
        f"{DMP} --param p_max",
        "--param",
    ),
    (
        "predict-param-unknown",
        f"{DMP} --param bogus=1",
        "'bogus'",
    ),
    (
        "predict-distance-param-word",
        "predict --method distance --goals goals.json --log log.csv --out p.csv --param rho=abc",
        "'rho'",
    ),
    (
        "predict-preset-not-hindsight",
        "predict --method direct --goals goals.json --log log.csv --out p.csv --preset additive",
        "--preset",
    ),
    (
        "predict-goals-2d",
        "predict --method hindsight --goals goals2d.json --log log.csv --out p.csv",
        "goals2d.json",
    ),
    (
        "predict-speed-over-scale",
        "predict --method direct --goals goals.json --log fastlog.csv --out p.csv",
        "--linear-scale",
    ),
    (
        "predict-out-is-log",
        "predict --method direct --goals goals.json --log log.csv --out log.csv",
        "is the input",
    ),
    (
        "predict-out-json",
        "predict --method direct --goals goals.json --log log.csv --out p.json",
        ".csv",
    ),
    (
        "predict-log-missing",
        "predict --method direct --goals goals.json --log missing.csv --out p.csv",
        "missing.csv",
    ),
    (
        "predict-log-no-twist",
        "predict --method direct --goals goals.json --log demo.csv --out p.csv",
        "demo.csv",
    ),
    (
        "predict-goals-junk",
        "predict --method direct --goals junk.json --log log.csv --out p.csv",
        "junk.json",
    ),
    (
        "predict-goals-nan",
        "predict --method direct --goals goalsnan.json --log log.csv --out p.csv",
        "goalsnan.json",
    ),
    (
        "predict-linear-scale-0",
        "predict --method direct --goals goals.json --log log.csv --out p.csv --linear-scale 0",
        "linear",
    ),
    (
        "predict-angular-scale-nan",
        "predict --method direct --goals goals.json --log log.csv --out p.csv --angular-scale nan",
        "angular",
    ),
    # -- render, bench, study, demos, teleop -------------------------------------------------
    ("render-width-0", "render scene --out w.png --width 0", "--width"),
    ("render-width-negative", "render scene --out w.png --width -5", "--width"),
    ("render-height-huge", "render scene --out w.png --height 100000", "--height"),
    ("render-out-txt", "render scene --out x.txt", ".png"),
    ("render-trial-out-png", "render trial --out x.png", ".gif"),
    ("render-trial-backend", "render trial --out x.gif --backend nope", "--backend"),
    ("bench-json-unwritable", "bench --json /proc/lfdassist-no/b.json", "/proc/"),
    ("render-out-unwritable", "render scene --out /proc/lfdassist-no/x.png", "/proc/"),
    ("render-trial-out-unwritable", "render trial --out /proc/lfdassist-no/x.gif", "/proc/"),
    ("bench-json-folder", "bench --json folder.json", "it is a folder"),
    ("study-out-file", "study --out afile", "afile"),
    ("study-out-unwritable", "study --out /proc/lfdassist-no/st", "/proc/"),
    ("study-methods-unknown", "study --out st --methods nope", "nope"),
    ("study-population-unknown", "study --out st --population nope", "nope"),
    ("study-resume-and-overwrite", "study --out st --resume --overwrite", "--resume"),
    ("study-param-malformed", "study --out st --param p_max=1", "--param"),
    ("study-backend-unknown", "study --out st --backend nope", "nope"),
    ("demos-record-n-0", "demos record --out d --n 0", "--n"),
    ("demos-record-backend", "demos record --out d --backend nope", "--backend"),
    ("teleop-method-unknown", "teleop --method nope", "--method"),
    ("teleop-input-unknown", "teleop --input mouse", "--input"),
    ("teleop-duration-negative", "teleop --duration -1", "--duration"),
    ("command-unknown", "nope", "nope"),
]


def _write_inputs(base: Path) -> None:
    start, goals = demo_scene()
    write_goals(goals, base / "goals.json")
    rec = synthetic_reach(start, goals[0].pose)
    demo = Trajectory(rec.t, rec.position, rec.orientation)
    write_trajectory(demo, base / "demo.csv")
    write_trajectory(
        Trajectory(rec.t, rec.position, rec.orientation, target=goals[0].pose),
        base / "tdemo.csv",
    )
    write_trajectory(Trajectory(rec.t * 1e300, rec.position, rec.orientation), base / "t300.csv")
    write_trajectory(Trajectory(rec.t * 1e-300, rec.position, rec.orientation), base / "tm300.csv")
    write_trajectory(Trajectory(rec.t, rec.position * 1e300, rec.orientation), base / "p300.csv")
    # A user's log (pushing at the bottle at 0.12 m/s) and one too fast for the scale.
    t = np.arange(100) * 0.01
    direction = goals[0].pose.position - start.position
    velocity = 0.12 * direction / np.linalg.norm(direction)
    position = start.position + t[:, None] * velocity
    twist = np.tile(np.concatenate([velocity, np.zeros(3)]), (t.size, 1))
    quat = np.tile(start.quaternion, (t.size, 1))
    write_trajectory(Trajectory(t, position, quat, twist=twist), base / "log.csv")
    write_trajectory(Trajectory(t, position, quat, twist=10 * twist), base / "fastlog.csv")
    # Broken tables.
    text = (base / "demo.csv").read_text()
    lines = text.splitlines()
    (base / "junk.csv").write_bytes(bytes(range(256)) * 4)
    (base / "empty.csv").write_text("")
    (base / "nocols.csv").write_text("t,a,b\n0,1,2\n1,2,3\n")
    nan_line = lines[3].split(",")
    nan_line[1] = "nan"
    (base / "nan.csv").write_text("\n".join([*lines[:3], ",".join(nan_line), *lines[4:]]) + "\n")
    (base / "nonmono.csv").write_text("\n".join([lines[0], lines[2], lines[1], *lines[3:]]) + "\n")
    (base / "onerow.csv").write_text("\n".join(lines[:2]) + "\n")
    (base / "junk.json").write_text("{not json")
    (base / "list.json").write_text("[1, 2, 3]\n")
    goals_data = json.loads((base / "goals.json").read_text())
    flat = copy.deepcopy(goals_data)
    for g in flat["goals"]:
        g["position"] = g["position"][:2]
        g.pop("orientation", None)
    (base / "goals2d.json").write_text(json.dumps(flat))
    bad = copy.deepcopy(goals_data)
    bad["goals"][1]["position"][0] = float("nan")
    (base / "goalsnan.json").write_text(json.dumps(bad))
    (base / "afile").write_text("a file, not a folder\n")
    (base / "folder.json").mkdir()
    assert (
        main(
            ["learn", "demo.csv", "--out", "skill.json", "--goals", "goals.json"]
            + ["--target", "bottle", "--n-basis", "30"]
        )
        == 0
    )
    _write_bad_skills(base, json.loads((base / "skill.json").read_text()))


def _write_bad_skills(base: Path, skill: dict) -> None:  # type: ignore[type-arg]
    def put(name: str, edit: object) -> None:
        data = copy.deepcopy(skill)
        edit(data)  # type: ignore[operator]
        (base / f"bad_{name}.json").write_text(json.dumps(data))

    n = len(skill["basis"]["centers"])
    put("refstart2", lambda d: d["position"].update(ref_start=d["position"]["ref_start"][:2]))
    put("refgoal4", lambda d: d["position"].update(ref_goal=[*d["position"]["ref_goal"], 0.0]))
    put("dur0", lambda d: d.update(duration=0))
    put("durneg", lambda d: d.update(duration=-1.5))
    put("durstr", lambda d: d.update(duration="long"))
    put("width0", lambda d: d["basis"]["widths"].__setitem__(3, 0.0))
    put("widths_short", lambda d: d["basis"].update(widths=d["basis"]["widths"][:-1]))
    put("centers", lambda d: d["basis"]["centers"].__setitem__(0, 2.0))
    put("wrows", lambda d: d["position"].update(weights=d["position"]["weights"][:-1]))
    put("wnan", lambda d: d["position"]["weights"][0].__setitem__(0, None))
    put("alphaz", lambda d: d["gains"].update(alpha_z=-1))
    put("nogain", lambda d: d["gains"].pop("beta_z"))
    put("qref", lambda d: d["orientation"].update(ref_goal=[0, 0, 0, 0]))
    put("qw", lambda d: d["orientation"].update(weights=[[0.0, 0.0]] * n))
    put("demogoal2", lambda d: d["demo_goal"].update(position=[1, 2]))
    put("startnoq", lambda d: d["demo_start"].update(orientation=None))
    put("gio", lambda d: d["goal_in_object"].update(position=[0, 0, 0, 0]))
    put("name", lambda d: d.update(name=5))
    put("format", lambda d: d.update(format="other"))
    put("version", lambda d: d.update(version=99))
    put("mode", lambda d: d.update(mode="wavy"))


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    base = tmp_path_factory.mktemp("corpus")
    here = Path.cwd()
    os.chdir(base)
    try:
        _write_inputs(base)
    finally:
        os.chdir(here)
    yield base


def _snapshot(base: Path) -> dict[str, str]:
    """Every path under ``base`` with the SHA-256 of its content (folders: ``dir``)."""
    out = {}
    for path in sorted(base.rglob("*")):
        key = str(path.relative_to(base))
        out[key] = "dir" if path.is_dir() else hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def test_the_corpus_is_large_and_distinct() -> None:
    assert len(CASES) >= 60
    assert len({c[0] for c in CASES}) == len(CASES)
    assert len({c[1] for c in CASES}) == len(CASES)


@pytest.mark.parametrize(("command", "fragment"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_malformed_input_gives_one_error_line(
    inputs: Path,
    command: str,
    fragment: str,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(inputs)
    before = _snapshot(inputs)
    capsys.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main(shlex.split(command))
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert code == 2, captured.err
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("lfdassist: error: ")
    assert fragment in lines[0]
    assert "Traceback" not in captured.out
    assert [str(w.message) for w in caught] == []
    assert _snapshot(inputs) == before
