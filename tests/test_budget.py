"""The time budget of a trial, on step logs with known seconds per activity."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.command import AXES
from lfdassist.study import (
    BUDGET,
    TrialMetrics,
    budget_data,
    summary_table,
    time_budget,
    trial_metrics,
    write_report,
)

DT = 0.01

# (first row, end row, state, mode): 750 steps, 7.5 s.
SEGMENTS = [
    (0, 50, "planning", 0),
    (50, 250, "moving", 0),
    (250, 270, "looking", 0),
    (270, 300, "switching", 0),
    (300, 400, "moving", 1),
    (400, 430, "checking", 1),
    (430, 500, "moving", 1),
    (500, 520, "switching", 1),
    (520, 600, "gripping", 2),
    (600, 620, "moving", 2),
    (620, 700, "pausing", 2),
    (700, 750, "done", 2),
]
N = 750
SECONDS = {
    "plan_s": 0.5,
    "check_s": 0.3,
    "look_s": 0.2,
    "pause_s": 0.8,
    "switch_s": 0.5,
    "move_translation_s": 2.0,
    "move_rotation_s": 1.7,
    "gripper_s": 1.0,
    "done_s": 0.5,
}


def _log() -> pd.DataFrame:
    """A study log of two subtasks with every activity, restarts and a known path.

    Subtask 0 (rows 0-399) translates along +x from 0 to 0.4 m (3 mm a step from row 50,
    then held); subtask 1 (rows 400-749) rises 0.1 m in z over rows 400-499.
    """
    state = np.empty(N, dtype=object)
    mode = np.zeros(N, dtype=int)
    for start, end, s, m in SEGMENTS:
        state[start:end], mode[start:end] = s, m
    cmd, assist = np.zeros((N, 6)), np.zeros((N, 6))
    cmd[50:250, 0] = 0.5
    assist[50:150, 0] = -1.0  # against the user and away from the end
    assist[160:250, 0] = 1.0  # along (rows 150-159: no assistive translation)
    cmd[300:400, 4] = 0.3
    assist[300:400, 0] = -1.0  # translation: outside the user's rotation mode
    assist[300:400, 4] = 0.2
    cmd[430:500, 4] = 0.3
    assist[430:500, 4] = -0.2  # against
    alpha = np.full(N, 0.5)
    alpha[50:100] = 0.02  # too little assistance to count as against
    k = np.arange(N) - 49.0
    x = np.where(np.arange(N) >= 50, np.minimum(0.003 * k, 0.4), 0.0)
    z = np.clip((np.arange(N) - 399) * 0.001, 0.0, 0.1)
    restart = np.zeros(N, dtype=bool)
    restart[[0, 50, 300, 430]] = True  # no row before; after planning, switching, checking
    data: dict[str, object] = {
        "t": np.arange(N) * DT,
        "x": x,
        "y": np.zeros(N),
        "z": z,
        "deflection": np.linalg.norm(cmd, axis=1),
        "switched": np.isin(np.arange(N), [270, 500]),
        "state": state,
        "mode": mode,
        "subtask": np.where(np.arange(N) < 400, 0, 1),
        "intended": np.where(np.arange(N) < 400, "bottle", "bowl"),
        "goal": np.where(np.arange(N) < 400, "bottle", "bowl"),
        "alpha": alpha,
        "restart": restart,
    }
    for i, a in enumerate(AXES):
        data[f"cmd_{a}"] = cmd[:, i]
        data[f"assist_{a}"] = assist[:, i]
    return pd.DataFrame(data)


def _old(log: pd.DataFrame) -> pd.DataFrame:
    """The log as older study logs have it: every pause ``pausing``, no ``restart``."""
    old = log.drop(columns="restart")
    old["state"] = old["state"].replace({"planning": "pausing", "checking": "pausing"})
    old["state"] = old["state"].replace({"looking": "pausing"})
    return old


def _session(log: pd.DataFrame) -> pd.DataFrame:
    """The log as the study with people records it: moving, switching or idle; mode names."""
    s = log.drop(columns=["restart", "x", "y", "z"])
    s["state"] = np.where(
        s["state"] == "switching",
        "switching",
        np.where(s["state"].isin(["moving", "gripping"]), "moving", "idle"),
    )
    s["mode"] = s["mode"].map({0: "translation", 1: "rotation", 2: "gripper"})
    return s


def test_the_seconds_of_each_activity_and_their_sum() -> None:
    b = time_budget(_log(), DT)
    for name, seconds in SECONDS.items():
        assert getattr(b, name) == pytest.approx(seconds), name
    assert sum(getattr(b, name) for name in BUDGET) == pytest.approx(N * DT)
    # Rows 100-149 (alpha 0.5, the assistance reversed) and 430-499: 1.2 s; the rotation
    # rows 300-399 agree within the rotation mode, their translation assistance aside.
    assert b.against_s == pytest.approx(1.2)


def test_restarts_by_the_activity_before_them() -> None:
    b = time_budget(_log(), DT)
    assert (b.restarts, b.restarts_switch, b.restarts_plan, b.restarts_pause) == (4, 1, 1, 1)
    log = _log()
    log["restart"] = False  # a method other than the DMP's
    b = time_budget(log, DT, assisted=False)
    assert (b.restarts, b.restarts_switch, b.restarts_plan, b.restarts_pause) == (0, 0, 0, 0)


def test_away_share_and_path_length() -> None:
    b = time_budget(_log(), DT)
    # Translating and farther than 5 cm from x = 0.4: rows 50-165 (116). Away: rows 50-149;
    # rows 150-159 without assistive translation and 160-165 towards the end are not.
    assert b.away_share == pytest.approx(100 / 116)
    assert b.path_length == pytest.approx(0.5)
    direct = time_budget(_log(), DT, assisted=False)
    assert math.isnan(direct.away_share) and math.isnan(direct.against_s)
    assert direct.path_length == pytest.approx(0.5)
    still = _log()
    still.loc[:, [f"cmd_{a}" for a in AXES[:3]]] = 0.0  # no translating step
    assert math.isnan(time_budget(still, DT).away_share)


def test_an_older_log_puts_every_pause_in_pause_s() -> None:
    b = time_budget(_old(_log()), DT)
    assert math.isnan(b.plan_s) and math.isnan(b.check_s) and math.isnan(b.look_s)
    assert b.pause_s == pytest.approx(0.5 + 0.3 + 0.2 + 0.8)
    assert b.switch_s == pytest.approx(0.5) and b.move_rotation_s == pytest.approx(1.7)
    assert np.nansum([getattr(b, name) for name in BUDGET]) == pytest.approx(N * DT)
    assert all(math.isnan(v) for v in (b.restarts, b.restarts_switch, b.restarts_plan))
    assert math.isnan(b.restarts_pause)
    assert b.away_share == pytest.approx(100 / 116)


def test_a_session_log_gives_what_its_columns_allow() -> None:
    b = time_budget(_session(_log()), DT)
    assert b.pause_s == pytest.approx(0.5 + 0.3 + 0.2 + 0.8 + 0.5)  # done is idle there
    assert (b.switch_s, b.move_translation_s) == (pytest.approx(0.5), pytest.approx(2.0))
    assert (b.move_rotation_s, b.gripper_s) == (pytest.approx(1.7), pytest.approx(1.0))
    assert b.done_s == 0.0 and b.against_s == pytest.approx(1.2)
    assert np.nansum([getattr(b, name) for name in BUDGET]) == pytest.approx(N * DT)
    for name in ("plan_s", "check_s", "look_s", "restarts", "away_share", "path_length"):
        assert math.isnan(getattr(b, name)), name


def test_a_log_without_state_or_mode_has_no_seconds() -> None:
    b = time_budget(_log().drop(columns="mode"), DT)
    assert all(math.isnan(getattr(b, name)) for name in (*BUDGET, "against_s"))
    assert b.restarts == 4 and b.path_length == pytest.approx(0.5)


def test_the_trial_measures_carry_the_budget() -> None:
    m = trial_metrics(_log(), DT, success=True)
    assert isinstance(m, TrialMetrics)
    assert m.duration == pytest.approx(sum(getattr(m, name) for name in BUDGET))
    assert (m.plan_s, m.gripper_s, m.against_s) == (0.5, 1.0, pytest.approx(1.2))
    assert (m.restarts, m.away_share) == (4, pytest.approx(100 / 116))
    assert m.path_length == pytest.approx(0.5)
    # The measures that were there before keep their values.
    assert m.switching_share == pytest.approx(0.5 / 7.5) and m.mode_switches == 2
    old = trial_metrics(_old(_log()), DT, success=True, assisted=False)
    assert math.isnan(old.restarts) and math.isnan(old.away_share)
    assert old.pause_s == pytest.approx(1.8)


def _trials() -> pd.DataFrame:
    """Trial rows of two users per method: dmp's from the log above, then known budgets.

    Each method's trials spend ``moving, translation`` 10 / 20 / 30 s (dmp / hindsight /
    direct), ``switching`` 4 s, ``pausing`` 2 s; the second user of each doubles them.
    """
    rows = []
    for method, move in (("dmp", 10.0), ("hindsight", 20.0), ("direct", 30.0)):
        for user in (0, 1):
            m = trial_metrics(_old(_log()), DT, success=True, assisted=method != "direct")
            row: dict[str, object] = {
                "key": f"{method}{user}",
                "population": "people",
                "user": user,
                "method": method,
                "label": 1,
                "trial": 0,
                "order": 0,
                "seed": 0,
                **m.as_dict(),
            }
            scale = 1.0 + user
            row |= dict.fromkeys(("move_rotation_s", "gripper_s", "done_s"), 0.0)
            row |= {"move_translation_s": move * scale, "switch_s": 4.0 * scale}
            row |= {"pause_s": 2.0 * scale, "duration": (move + 6.0) * scale}
            row |= {"time": (move + 6.0) * scale, "path_length": 0.5 * scale}
            if method == "dmp":
                row |= {"restarts": 3.0 * scale, "restarts_switch": 2.0 * scale}
                row |= {"restarts_plan": 0.0, "restarts_pause": 1.0 * scale}
            rows.append(row)
    return pd.DataFrame(rows)


def test_the_summary_and_the_report_give_the_budget(tmp_path: Path) -> None:
    methods = ["dmp", "hindsight", "direct"]
    trials = _trials()
    summary = summary_table(trials, methods).set_index("method")
    assert summary.loc["dmp", "move_translation_s"] == pytest.approx(15.0)
    assert summary.loc["direct", "switch_s"] == pytest.approx(6.0)
    assert summary.loc["hindsight", "duration_s"] == pytest.approx(39.0)
    assert summary.loc["dmp", "path_length_m"] == pytest.approx(0.75)
    assert summary.loc["dmp", "restarts_switch"] == pytest.approx(3.0)
    assert np.isnan(summary.loc["hindsight", "restarts"])  # the older logs have none
    assert summary.loc["dmp", "away_share"] == pytest.approx(100 / 116)
    assert np.isnan(summary.loc["direct", "away_share"])
    bars, shown, seconds = budget_data(summary.reset_index(), BUDGET, methods)
    assert bars == [("people", m) for m in methods]
    # plan, check and look are NaN in the older logs: left out of the bars.
    assert "plan_s" not in shown and "pause_s" in shown
    assert seconds.sum(axis=1) == pytest.approx([24.0, 39.0, 54.0])
    write_report(trials, methods, tmp_path, {"users": 2}, code={"lfdassist": "0"})
    report = (tmp_path / "report.md").read_text()
    section = report[report.index("## Where the time goes") :]
    assert "![time budget](figures/time_budget.png)" in section
    assert (tmp_path / "figures" / "time_budget.png").stat().st_size > 0
    assert "| people | dmp | 24.0 |" in section and "4.5 (3.0 / 0.0 / 1.5)" in section
    assert "dmp 24.0 s, most in moving, translation 15.0 s (62 %)" in section
    assert "The methods differ most in moving, translation: dmp 15.0 s" in section
    saved = pd.read_csv(tmp_path / "summary.csv")
    assert {"plan_s", "against_s", "restarts_pause", "away_share", "path_length_m"} <= set(
        saved.columns
    )
