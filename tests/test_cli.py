"""The command-line tool end to end: learn, rollout, predict, errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.cli import main
from lfdassist.command import CommandScale
from lfdassist.demo import demo_scene, synthetic_reach
from lfdassist.dmp import Skill
from lfdassist.io import Trajectory, read_trajectory, write_goals, write_trajectory
from lfdassist.spatial import Pose


@pytest.fixture()
def files(tmp_path: Path) -> dict[str, Path]:
    start, goals = demo_scene()
    goals_path = tmp_path / "goals.json"
    write_goals(goals, goals_path)
    paths = {"goals": goals_path}
    for k, shift in enumerate((-0.03, 0.0, 0.03)):
        rec = synthetic_reach(
            Pose(start.position + [shift, 0, 0], start.orientation), goals[0].pose
        )
        demo = Trajectory(rec.t, rec.position, rec.orientation)
        paths[f"demo{k}"] = tmp_path / f"demo{k}.csv"
        write_trajectory(demo, paths[f"demo{k}"])
    # A demonstration carrying its own target columns, towards the cup, as Parquet.
    rec = synthetic_reach(start, goals[1].pose)
    paths["cupdemo"] = tmp_path / "cupdemo.parquet"
    write_trajectory(
        Trajectory(rec.t, rec.position, rec.orientation, target=goals[1].pose), paths["cupdemo"]
    )
    return paths


def _log(path: Path, skill: Skill, intended: int, tmp: Path) -> Path:
    """A log of a user pushing straight at one goal (pose moved by the user's twist)."""
    start, goals = demo_scene()
    target = skill.goal_for(goals[intended].pose)
    dt, scale = 0.01, CommandScale()
    t, pos, twist = [], [], []
    p = start.position.copy()
    for k in range(300):
        d = target.position - p
        v = np.zeros(6)
        v[:3] = scale.linear * 0.6 * d / max(np.linalg.norm(d), 1e-9)
        t.append(k * dt)
        pos.append(p.copy())
        twist.append(v)
        p = p + dt * v[:3]
    quat = np.tile(start.quaternion, (len(t), 1))
    write_trajectory(Trajectory(np.array(t), np.array(pos), quat, twist=np.array(twist)), path)
    return path


def test_learn_rollout_predict_end_to_end(files: dict[str, Path], tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    skill_path = tmp_path / "reach.json"
    demos = [str(files[f"demo{k}"]) for k in range(3)]
    code = main(
        [
            "learn",
            *demos,
            "--out",
            str(skill_path),
            "--goals",
            str(files["goals"]),
            "--target",
            "bottle",
            "--n-basis",
            "30",
        ]
    )
    assert code == 0, capsys.readouterr().err
    assert "3 demonstration(s)" in capsys.readouterr().out
    skill = Skill.load(skill_path)
    _, goals = demo_scene()
    assert np.allclose(
        skill.goal_for(goals[0].pose).position,
        read_trajectory(files["demo1"]).position[-1],
        atol=1e-9,
    )

    out = tmp_path / "rollout.csv"
    assert main(["rollout", str(skill_path), "--out", str(out), "--dt", "0.02"]) == 0
    traj = read_trajectory(out)
    assert traj.has_orientation and traj.twist is not None
    assert np.allclose(traj.position[0], skill.demo_start.position)
    assert np.linalg.norm(traj.position[-1] - skill.demo_goal.position) < 5e-3
    assert traj.duration == pytest.approx(skill.duration, abs=0.02)

    out2 = tmp_path / "to_cup.parquet"
    cup = ",".join(str(v) for v in goals[1].pose.position)
    assert (
        main(["rollout", str(skill_path), "--out", str(out2), "--target", cup, "--duration", "3"])
        == 0
    )
    to_cup = read_trajectory(out2)
    assert np.linalg.norm(to_cup.position[-1] - skill.goal_for(goals[1].pose).position) < 5e-3
    assert to_cup.duration == pytest.approx(3.0)

    for method, extra in (
        ("dmp", []),
        ("hindsight", ["--preset", "additive"]),
        ("distance", []),
        ("direct", []),
    ):
        log = _log(tmp_path / "log.csv", skill, 2, tmp_path)
        pred = tmp_path / f"pred_{method}.csv"
        args = [
            "predict",
            "--method",
            method,
            "--skill",
            str(skill_path),
            "--goals",
            str(files["goals"]),
            "--log",
            str(log),
            "--out",
            str(pred),
            *extra,
        ]
        assert main(args) == 0, capsys.readouterr().err
        table = pd.read_csv(pred)
        assert list(table.columns) == ["t", "p_bottle", "p_cup", "p_bowl", "alpha", "goal"]
        assert len(table) == 300
        probs = table[["p_bottle", "p_cup", "p_bowl"]].to_numpy()
        assert np.allclose(probs.sum(axis=1), 1.0)
        if method in ("dmp", "hindsight"):
            assert table["goal"].iloc[-1] == "bowl"
            assert probs[-1, 2] > 0.9


def test_learn_from_target_columns(files: dict[str, Path], tmp_path: Path) -> None:
    skill_path = tmp_path / "mixed.json"
    assert (
        main(["learn", str(files["cupdemo"]), "--out", str(skill_path), "--mode", "hoffmann"]) == 0
    )
    skill = Skill.load(skill_path)
    assert skill.goal_in_object is not None
    _, goals = demo_scene()
    demo = read_trajectory(files["cupdemo"])
    assert np.allclose(skill.goal_for(goals[1].pose).position, demo.position[-1], atol=1e-9)


def test_position_only_2d_log_and_goals(tmp_path: Path) -> None:
    t = np.linspace(0.0, 2.0, 201)
    demo = Trajectory(t, np.stack([0.3 * t / 2, 0.05 * np.sin(np.pi * t / 2)], axis=1))
    write_trajectory(demo, tmp_path / "d.csv")
    (tmp_path / "g.json").write_text(
        json.dumps(
            {
                "goals": [
                    {"name": "east", "position": [0.3, 0.0]},
                    {"name": "north", "position": [0.0, 0.3]},
                ]
            }
        )
    )
    assert main(["learn", str(tmp_path / "d.csv"), "--out", str(tmp_path / "s.json")]) == 0
    vel = np.tile([0.0, 0.1], (100, 1))
    pos = np.cumsum(vel * 0.01, axis=0)
    write_trajectory(Trajectory(np.arange(100) * 0.01, pos, twist=vel), tmp_path / "log.csv")
    for method in ("dmp", "hindsight", "distance"):
        out = tmp_path / f"p_{method}.csv"
        assert (
            main(
                [
                    "predict",
                    "--method",
                    method,
                    "--skill",
                    str(tmp_path / "s.json"),
                    "--goals",
                    str(tmp_path / "g.json"),
                    "--log",
                    str(tmp_path / "log.csv"),
                    "--out",
                    str(out),
                ]
            )
            == 0
        )
        table = pd.read_csv(out)
        assert list(table.columns) == ["t", "p_east", "p_north", "alpha", "goal"]
        if method != "distance":
            assert table["goal"].iloc[-1] == "north"


def _error(args: list[str], capsys) -> str:  # type: ignore[no-untyped-def]
    code = main(args)
    err = capsys.readouterr().err.strip()
    assert code != 0
    assert len(err.splitlines()) == 1, err
    return err


def test_errors_are_one_line_and_write_nothing(
    files: dict[str, Path], tmp_path: Path, capsys
) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "never.json"
    err = _error(["learn", str(tmp_path / "missing.csv"), "--out", str(out)], capsys)
    assert "missing.csv" in err
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y,z\n0,0,0,0\n0.1,abc,0,0\n0.2,0,0,0\n")
    err = _error(["learn", str(bad), "--out", str(out)], capsys)
    assert "bad.csv: row 2: column 'x'" in err
    err = _error(
        [
            "learn",
            str(files["demo0"]),
            "--out",
            str(out),
            "--goals",
            str(files["goals"]),
            "--target",
            "vase",
        ],
        capsys,
    )
    assert "goals.json" in err and "'vase'" in err
    err = _error(["learn", str(files["demo0"]), "--out", str(out), "--mode", "euler"], capsys)
    assert "mode" in err
    assert not out.exists()

    skill = tmp_path / "s.json"
    assert main(["learn", str(files["demo0"]), "--out", str(skill)]) == 0
    pred = tmp_path / "pred.csv"
    err = _error(
        [
            "predict",
            "--method",
            "dmp",
            "--skill",
            str(skill),
            "--goals",
            str(files["goals"]),
            "--log",
            str(files["demo0"]),
            "--out",
            str(pred),
        ],
        capsys,
    )
    assert "demo0.csv" in err and "twist" in err
    err = _error(
        [
            "predict",
            "--method",
            "telepathy",
            "--goals",
            str(files["goals"]),
            "--log",
            str(files["demo0"]),
            "--out",
            str(pred),
        ],
        capsys,
    )
    assert "method" in err
    log = tmp_path / "fast.csv"
    demo = read_trajectory(files["demo0"])
    twist = np.zeros((len(demo), 6))
    twist[5, 0] = 1.0  # 1 m/s: beyond full deflection (0.2 m/s)
    write_trajectory(Trajectory(demo.t, demo.position, demo.orientation, twist=twist), log)
    err = _error(
        [
            "predict",
            "--method",
            "dmp",
            "--skill",
            str(skill),
            "--goals",
            str(files["goals"]),
            "--log",
            str(log),
            "--out",
            str(pred),
        ],
        capsys,
    )
    assert "fast.csv: row 6" in err
    err = _error(
        [
            "predict",
            "--method",
            "hindsight",
            "--goals",
            str(files["goals"]),
            "--log",
            str(log),
            "--out",
            str(pred),
            "--param",
            "bogus=1",
        ],
        capsys,
    )
    assert "bogus" in err
    err = _error(["rollout", str(skill), "--out", str(pred), "--start", "1,2,x"], capsys)
    assert "--start" in err
    assert not pred.exists()
