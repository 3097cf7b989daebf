"""The people-calibrated users: their behaviours, overrides, and the calibration."""

from __future__ import annotations

import json
import re
from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.cli import main
from lfdassist.errors import InvalidInputError
from lfdassist.joystick import JoystickMode, KinovaJoystick
from lfdassist.spatial import Pose
from lfdassist.study import (
    CALIBRATION_TARGETS,
    StudyConfig,
    calibrate_users,
    format_calibration,
    run_study,
)
from lfdassist.sweep import grid_from_dict
from lfdassist.users import (
    PEOPLE,
    PEOPLE_SOURCES,
    SimulatedUser,
    UserParams,
    UserTask,
    population,
    with_overrides,
)

DT = 0.01
QUIET = {"pause_rate": 0.0, "direction_noise": 0.0, "magnitude_noise": 0.0}


def _drive(params: UserParams, task: UserTask, start: Pose, steps: int, rot: float = 0.6):
    """An ideal robot: translation 0.2 m/s and rotation about z ``rot`` rad/s per unit."""
    user = SimulatedUser(params, seed=3)
    joystick = KinovaJoystick()
    position = start.position.copy()
    angle = 2.0 * float(np.arctan2(start.quaternion[2], start.quaternion[3]))
    user.start(task, start, 0.0)
    states, axes, modes = [], [], []
    for k in range(steps):
        pose = Pose(position, [0.0, 0.0, np.sin(angle / 2), np.cos(angle / 2)])
        action = user.act(k * DT, pose, 0.0, joystick.mode, DT)
        reading = joystick.read(action.axes, action.button)
        if joystick.mode is JoystickMode.TRANSLATION:
            position = position + 0.2 * DT * reading.command[:3]
        elif joystick.mode is JoystickMode.ROTATION:
            angle += rot * DT * reading.command[5]
        states.append(action.state)
        axes.append(action.axes)
        modes.append(joystick.mode)
        if action.state == "done":
            break
    return np.array(states), np.array(axes), modes, position


def _runs(states: np.ndarray, name: str) -> list[tuple[int, int]]:
    """(first, length) of each run of ``name`` in ``states``."""
    on = np.concatenate([[0], (states == name).astype(int), [0]])
    starts = np.flatnonzero(np.diff(on) == 1)
    ends = np.flatnonzero(np.diff(on) == -1)
    return [(int(a), int(b - a)) for a, b in zip(starts, ends, strict=True)]


def test_a_planning_pause_comes_before_each_new_subgoal() -> None:
    start = Pose([0.3, 0.0, 0.3], [0.0, 0.0, 0.0, 1.0])
    plan = [
        UserTask(Pose([0.4, 0.0, 0.3]), position_tolerance=0.01),
        UserTask(Pose([0.4, 0.1, 0.3]), position_tolerance=0.01),
    ]
    params = UserParams(style="straight", plan_pause=1.5, **QUIET)  # type: ignore[arg-type]
    states = _drive(params, plan, start, 3000)[0]  # type: ignore[arg-type]
    pauses = _runs(states, "planning")
    assert states[-1] == "done"
    assert len(pauses) == 2  # one per subgoal, none elsewhere (no spontaneous pauses)
    assert pauses[0][0] == 0  # before the first move
    assert all(0.3 < n * DT < 8.0 for _, n in pauses)  # log-normal around 1.5 s
    moving = np.flatnonzero(states == "moving")
    assert moving[0] > pauses[0][1] - 1 and pauses[1][0] > moving[0]
    without = _drive(replace(params, plan_pause=0.0), plan, start, 3000)[0]  # type: ignore[arg-type]
    assert _runs(without, "planning") == []
    assert "pausing" not in set(states) | set(without)


def test_move_and_check_releases_the_handle_after_each_stretch_of_moving() -> None:
    start = Pose([0.2, 0.0, 0.3], [0.0, 0.0, 0.0, 1.0])
    task = UserTask(Pose([0.6, 0.0, 0.3]), position_tolerance=0.01)
    params = UserParams(style="straight", check_every=1.0, check_time=0.3, **QUIET)  # type: ignore[arg-type]
    states, axes, _, _ = _drive(params, task, start, 6000)
    checks = _runs(states, "checking")
    moves = _runs(states, "moving")
    assert len(checks) >= 3
    assert all(n == 30 for _, n in checks)  # 0.3 s each
    assert all(n <= 100 for _, n in moves)  # never more than 1 s of moving without a look
    assert np.all(axes[states == "checking"] == 0.0)


def test_rotation_is_slower_by_its_factor() -> None:
    start = Pose([0.4, 0.0, 0.3], [0.0, 0.0, 0.0, 1.0])
    turned = Pose([0.4, 0.0, 0.3], [0.0, 0.0, np.sin(0.6), np.cos(0.6)])
    task = UserTask(turned, angle_tolerance=0.05)
    peaks = {}
    for factor in (1.0, 0.5):
        params = UserParams(rotation_speed=factor, speed=0.8, **QUIET)
        states, axes, modes, _ = _drive(params, task, start, 3000)
        rotating = np.array([m is JoystickMode.ROTATION for m in modes]) & (states == "moving")
        peaks[factor] = float(np.abs(axes[rotating]).max())
    assert peaks[1.0] == pytest.approx(0.8, abs=1e-9)
    assert peaks[0.5] == pytest.approx(0.4, abs=1e-9)


def test_within_its_acceptance_a_user_lets_an_offset_stand() -> None:
    """A robot pushed 2 cm off the path: corrected at once, or left within acceptance."""
    start = Pose([0.2, 0.0, 0.3], [0.0, 0.0, 0.0, 1.0])
    task = UserTask(Pose([0.6, 0.0, 0.3]), position_tolerance=0.01)
    offset = Pose([0.3, 0.02, 0.3], [0.0, 0.0, 0.0, 1.0])
    sideways = {}
    for acceptance in (0.0, 0.03):
        params = UserParams(
            style="straight", acceptance=acceptance, fine_radius=0.05, reaction_delay=0.0, **QUIET
        )  # type: ignore[arg-type]
        user = SimulatedUser(params, seed=0)
        user.start(task, start, 0.0)
        action = user.act(0.0, offset, 0.0, JoystickMode.TRANSLATION, DT)
        sideways[acceptance] = float(action.axes[1])
    assert sideways[0.0] < -0.1  # steers back towards y = 0
    assert sideways[0.03] == pytest.approx(0.0, abs=1e-12)  # straight on, along the path


def test_overrides_set_or_scale_every_user_and_refuse_bad_ones() -> None:
    users = population("people", 4, seed=2)
    scaled = [with_overrides(u, {"speed": "x0.5", "plan_pause": 2.0}) for u in users]
    for u, s in zip(users, scaled, strict=True):
        assert s.speed == pytest.approx(0.5 * u.speed)
        assert s.plan_pause == 2.0
        assert s.switch_dwell == u.switch_dwell
    with pytest.raises(InvalidInputError, match=r"user parameter 'sped': unknown"):
        with_overrides(users[0], {"sped": 0.5})
    with pytest.raises(InvalidInputError, match=r"user parameter speed: expected a number"):
        with_overrides(users[0], {"speed": "fast"})
    with pytest.raises(InvalidInputError, match=r"speed=x3.*min_speed <= speed <= 1"):
        with_overrides(users[0], {"speed": "x3"})


def test_the_people_population_draws_within_its_ranges_and_names_its_sources() -> None:
    users = population("people", 30, seed=0)
    assert users == population("people", 30, seed=0)
    for name, (lo, hi) in PEOPLE.items():
        values = np.array([getattr(u, name) for u in users])
        assert values.min() >= lo and values.max() <= hi
        assert values.std() > 0  # drawn, not fixed
    assert {u.style for u in users} == {"lift", "straight"}
    assert set(PEOPLE_SOURCES) == {f.name for f in fields(UserParams)}
    fitted = {k for k, v in PEOPLE_SOURCES.items() if v.startswith("FITTED")}
    assert fitted == {"plan_pause", "switch_dwell"}


def test_study_applies_user_overrides_and_records_them(tmp_path: Path) -> None:
    config = StudyConfig(
        users=1,
        trials=1,
        methods=("direct",),
        populations=("direct",),
        max_time=4.0,
        user={"speed": 0.3, "min_speed": 0.1, "direction_noise": 0.0, "magnitude_noise": 0.0},
    )
    outcome = run_study(config, tmp_path / "s", progress=False)
    settings = json.loads((tmp_path / "s" / "study.json").read_text())
    assert settings["user"]["speed"] == 0.3
    log = pd.read_parquet(next((tmp_path / "s" / "logs").glob("*.parquet")))
    moving = log["deflection"] > 0
    assert moving.any()
    assert log.loc[moving, "deflection"].max() == pytest.approx(0.3, abs=1e-6)
    assert len(outcome.trials) == 1


def test_study_cli_refuses_an_unknown_user_parameter_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["study", "--users", "1", "--trials", "1", "--out", str(tmp_path / "s")]
    assert main([*args, "--user", "spede=0.5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--user: user parameter 'spede': unknown" in err[0]
    assert main([*args, "--user", "speed"]) == 2
    assert "expected NAME=VALUE" in capsys.readouterr().err
    assert main([*args, "--user", "speed=x2"]) == 2  # some drawn users would exceed 1
    assert "--user: " in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_sweep_grids_take_user_parameters() -> None:
    grid = grid_from_dict(
        {
            "study": {"users": 1, "trials": 1, "methods": ["direct"], "population": "people"},
            "grid": {"user.speed": ["x0.8", "x1.0"], "user.plan_pause": [1.0]},
        },
        "g.yaml",
    )
    assert [c.config.user for c in grid.cells] == [
        {"speed": "x0.8", "plan_pause": 1.0},
        {"speed": "x1.0", "plan_pause": 1.0},
    ]
    with pytest.raises(InvalidInputError, match=r"user.sped=1: .*'sped': unknown"):
        grid_from_dict({"grid": {"user.sped": [1]}}, "g.yaml")


def test_calibrate_prints_the_measured_numbers() -> None:
    result = calibrate_users(users=3)
    text = format_calibration(result)
    assert [r.target for r in result.rows] == list(CALIBRATION_TARGETS)
    time = result.values["time"]
    assert time.shape == (3,)
    row = result.rows[0]
    assert row.mean == pytest.approx(time.mean())
    assert row.sd == pytest.approx(time.std(ddof=1))
    assert row.low < row.mean < row.high
    assert f"{row.mean:.1f}" in text or f"{row.mean:.0f}" in text
    share = result.rows[2]
    assert f"{100 * share.mean:.1f} %" in text
    assert "17.4 %" in text and "103" in text and "2612" in text
    for name in ("plan_pause", "switch_dwell"):
        assert re.search(rf"^  {name} +FITTED", text, re.MULTILINE)
    assert ("fit holds" in text) == result.holds


def test_cli_users_calibrate(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["users", "calibrate", "--users", "2", "--user", "plan_pause=x0.5"]) == 0
    captured = capsys.readouterr()
    out = captured.out
    assert "population people: 2 users x 1 direct-control trials" in out
    assert "plan_pause" in out and "'plan_pause': 'x0.5'" in out
    # Its stages on stderr (24 trials, the default, ran 9 s with nothing printed).
    stages = captured.err.splitlines()
    assert stages[0] == "running 2 direct-control trial(s) of the population people"
    assert re.fullmatch(r"  2 of 2 trials \(\d+\.\d s\)", stages[-1])


@pytest.mark.slow
def test_the_people_population_fits_its_targets_at_the_default_size() -> None:
    """Time and switching share within tolerance; inputs short by the documented amount."""
    result = calibrate_users()
    assert result.users == 24
    rows = {r.target.measure: r for r in result.rows}
    for measure in ("time", "switching_share"):
        row = rows[measure]
        assert abs(row.mean - row.target.value) <= row.target.tolerance, row
        assert row.holds
    # docs/users.md: the inputs stay about 30 % under the paper's 2612.
    assert 0.6 * 2612 < rows["inputs"].mean < 0.8 * 2612
    assert not rows["inputs"].holds and not result.holds
    assert result.success >= 0.95


def test_a_moving_user_looks_before_leaving_the_mode() -> None:
    """Move-and-check: the handle released for a reaction time before a mode switch."""
    start = Pose([0.3, 0.0, 0.3], [0.0, 0.0, 0.0, 1.0])
    turned = Pose([0.4, 0.0, 0.3], [0.0, 0.0, np.sin(0.3), np.cos(0.3)])
    task = UserTask(turned, angle_tolerance=0.05, position_tolerance=0.01)
    for check_every, look in ((5.0, True), (0.0, False)):
        params = UserParams(style="straight", check_every=check_every, reaction_delay=0.25, **QUIET)  # type: ignore[arg-type]
        states = _drive(params, task, start, 4000)[0]
        first_switch = int(np.flatnonzero(states == "switching")[0])
        before = states[:first_switch]
        assert before[-1] == ("looking" if look else "moving")
        if look:
            assert _runs(before, "looking")[-1][1] == 27  # the deciding step, then 0.25 s + one


def test_the_sweep_table_has_a_column_per_user_parameter() -> None:
    from lfdassist.sweep import sweep_table

    summary = pd.DataFrame({"population": ["people"], "method": ["direct"], "time_s": [100.0]})
    cells = [
        ("000", StudyConfig(user={"speed": "x0.8", "plan_pause": 2.0}), summary),
        ("001", StudyConfig(user={"speed": "x1.2"}), summary),
    ]
    table = sweep_table(cells)
    assert list(table["user.speed"]) == ["x0.8", "x1.2"]
    assert table["user.plan_pause"].iloc[0] == 2.0 and np.isnan(table["user.plan_pause"].iloc[1])
