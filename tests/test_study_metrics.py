"""Per-trial measures from step logs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from lfdassist.errors import InvalidInputError
from lfdassist.study._metrics import AXES, angle_between, trial_metrics

DT = 0.01


def _log(n: int = 200) -> pd.DataFrame:
    t = np.arange(n) * DT
    cmd = np.zeros((n, 6))
    cmd[:100, 0] = 0.5  # translating along x
    cmd[150:, 4] = 0.3  # rotating about y
    assist = np.zeros((n, 6))
    assist[:, 0] = 1.0
    assist[:, 1] = 1.0  # 45 degrees off the translation command
    assist[:, 4] = 0.2  # the rotation part agrees with the rotation command
    data = {"t": t, "deflection": np.linalg.norm(cmd, axis=1), "switched": np.zeros(n, bool)}
    data["switched"][120] = True
    data["state"] = np.where((t >= 1.0) & (t < 1.5), "switching", "moving")
    data["subtask"] = np.where(t < 1.0, 0, 1)
    data["intended"] = np.where(t < 1.0, "bottle", "bowl")
    goal = np.where(t < 0.3, "cup", "bottle").astype(object)
    goal[t >= 1.0] = "bowl"
    goal[(t >= 1.0) & (t < 1.2)] = "cup"
    data["goal"] = goal
    data["alpha"] = np.where(t < 0.5, 0.2, 1.0)
    for i, a in enumerate(AXES):
        data[f"cmd_{a}"] = cmd[:, i]
        data[f"assist_{a}"] = assist[:, i]
    return pd.DataFrame(data)


def test_trial_metrics_on_a_known_log() -> None:
    m = trial_metrics(_log(), DT, success=True, spill=1.5, poured=98.0)
    assert m.time == pytest.approx(2.0)
    assert m.inputs == pytest.approx(100 * 0.5 + 50 * 0.3)
    assert m.input_seconds == pytest.approx(m.inputs * DT)
    # 100 steps at 45 degrees (translation mode), 50 steps at 0 (rotation mode).
    assert m.angle == pytest.approx((100 * np.pi / 4) / 150)
    assert m.angle_full > m.angle
    assert m.mode_switches == 1
    assert m.switching_share == pytest.approx(0.25)
    # Top goal correct on 70 of the 100 translating steps and on all 50 rotating steps.
    assert m.accuracy == pytest.approx(120 / 150)
    # Stable after 0.3 s in subtask 0 and after 0.2 s in subtask 1.
    assert m.time_to_stable == pytest.approx(0.25)
    assert (m.spill, m.poured, m.success) == (1.5, 98.0, True)
    # cup -> bottle in subtask 0, cup -> bowl in subtask 1 (the subtask change is not one).
    assert m.prediction_switches == 2
    # alpha 0.2 on the 50 input steps before 0.5 s, 1.0 on the 100 after.
    assert m.mean_alpha == pytest.approx((50 * 0.2 + 100 * 1.0) / 150)


def test_direct_control_has_no_angle_and_bad_logs_are_refused() -> None:
    m = trial_metrics(_log(), DT, success=False, assisted=False)
    assert np.isnan(m.angle) and np.isnan(m.angle_full)
    with pytest.raises(InvalidInputError, match="lacks columns"):
        trial_metrics(_log().drop(columns=["goal"]), DT, True)
    with pytest.raises(InvalidInputError, match="empty"):
        trial_metrics(_log().iloc[:0], DT, True)


def test_angle_between_is_nan_for_zero_vectors_and_symmetric() -> None:
    rng = np.random.default_rng(0)
    u, a = rng.normal(size=(50, 6)), rng.normal(size=(50, 6))
    assert np.allclose(angle_between(u, a, False), angle_between(a, u, False))
    assert np.all((angle_between(u, a, False) >= 0) & (angle_between(u, a, False) <= np.pi))
    u[0] = 0.0
    assert np.isnan(angle_between(u, a)[0])


def test_a_failed_trial_counts_with_the_time_limit() -> None:
    ok = trial_metrics(_log(), DT, success=True, time_limit=240.0)
    assert (ok.time, ok.duration, ok.outcome) == (pytest.approx(2.0), pytest.approx(2.0), "success")
    lost = trial_metrics(_log(), DT, success=False, time_limit=240.0, outcome="liquid lost")
    assert (lost.time, lost.duration, lost.outcome) == (240.0, pytest.approx(2.0), "liquid lost")
    timeout = trial_metrics(_log(), DT, success=False)
    assert (timeout.time, timeout.outcome) == (pytest.approx(2.0), "timeout")
