"""Per-trial measures of the study, computed from a trial's step log.

A step log has one row per 100 Hz control step with the columns of a trajectory table
(:mod:`lfdassist.io`) and more:

- ``t`` (s), ``x, y, z`` (m), ``qx, qy, qz, qw``: the end-effector pose;
- ``vx, vy, vz, wx, wy, wz``: the user's twist (m/s, rad/s) = command scale x command;
- ``gripper``: finger closure in ``[0, 1]``;
- ``deflection``: the joystick's deflection magnitude in ``[0, 1]`` (the norm of the three
  handle axes, at most 1);
- ``cmd_*``, ``assist_*``, ``exec_*`` (``*`` = ``vx .. wz``): the user's, the assistive
  and the executed command, command space;
- ``alpha``; ``goal`` (the top goal); ``p_<name>`` per object (NaN when not a candidate of
  the current subtask);
- ``subtask`` (index), ``intended`` (the user's goal in this subtask), ``mode``,
  ``switched`` (a mode switch happened in this step), ``state`` (the user's activity:
  ``moving``, ``switching``, ``gripping``, ``done``, or a pause: ``planning``,
  ``checking``, ``looking``, ``pausing``; older logs call every pause ``pausing``);
- ``restart`` (where present): the DMP controller restarted its movements on this step.

The time budget (the seconds per activity, the restarts, the assistance's direction) is
:mod:`lfdassist.study._budget`'s, folded into :class:`TrialMetrics`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import pandas as pd

from lfdassist.command import AXES
from lfdassist.errors import InvalidInputError
from lfdassist.study import _kernels
from lfdassist.study._budget import (
    _arrow_codes,
    budget_of,
    column,
    command_terms,
    float_column,
    state_labels,
)
from lfdassist.study._budget import command_matrix as _commands

__all__ = ["AXES", "TrialMetrics", "angle_between", "trial_metrics"]


def angle_between(u: np.ndarray, a: np.ndarray, active_only: bool = True) -> np.ndarray:
    """Angle between command-space vectors row by row, rad; NaN where either is zero.

    Parameters
    ----------
    u, a : numpy.ndarray, shape (N, 6)
        User and assistive commands.
    active_only : bool, optional
        Compare within the joystick mode of ``u`` (the translational and/or rotational
        half that is non-zero), as the DMP predictor does by default; otherwise all six.

    Returns
    -------
    numpy.ndarray, shape (N,)
        ``arccos`` of the commands' cosine; NaN where a norm is at most 1e-9.
    """
    u = np.asarray(u, dtype=float)
    a = np.asarray(a, dtype=float)
    if u.ndim != 2 or u.shape[1:] != (6,) or a.shape != u.shape:
        raise InvalidInputError(
            f"angle_between: expected two command arrays of shape (N, 6), got {u.shape} "
            f"and {a.shape}"
        )
    terms = command_terms(u, a)
    angle = terms.angle if active_only else terms.angle_full
    assert angle is not None
    return angle


@dataclass(frozen=True)
class TrialMetrics:
    """The measures of one trial.

    Attributes
    ----------
    time : float
        Completion time, s. A failed trial counts with the time limit when one is given
        (the time a participant would have spent before the trial was stopped), else
        with its duration.
    duration : float
        How long the trial ran, s.
    outcome : str
        ``success``, ``timeout`` or ``liquid lost`` (see :class:`lfdassist.episode.Episode`).
    success : bool
        Whether every subtask was completed.
    inputs : float
        Total joystick input: per-step deflection magnitude summed over steps.
    input_seconds : float
        ``inputs`` times the control period, s.
    angle : float
        Mean angle between user input and assistive motion on steps where both are
        non-zero, within the active joystick mode, rad (NaN for direct control).
    angle_full : float
        The same over all six components, rad.
    mode_switches : int
    switching_share : float
        Share of the trial time the user spent switching modes.
    spill : float
        Liquid spilled outside the bowl, in the world's volume unit.
    poured : float
        Liquid that landed in the bowl.
    accuracy : float
        Share of steps with input on which the top goal was the intended one.
    time_to_stable : float
        Mean over subtasks of the time from the subtask's start until the prediction
        stays on the intended goal to the subtask's end, s (NaN if it never does).
    prediction_switches : float
        Changes of the predicted (top) goal within subtasks, a measure of how stable the
        prediction is (NaN for direct control).
    mean_alpha : float
        Mean blending factor over the steps with input (NaN without an ``alpha`` column
        or for direct control).
    plan_s, check_s, look_s, pause_s, switch_s : float
        The time budget (:class:`lfdassist.study._budget.TimeBudget`): planning pauses,
        move-and-check pauses, looks before leaving a mode, spontaneous pauses (every
        pause where the log does not tell them apart; the other three are NaN then) and
        mode switching, s.
    move_translation_s, move_rotation_s, gripper_s, done_s : float
        Moving in the translation mode, in the rotation mode, the gripper (gripping or
        moving in the gripper mode), done, s. With the five above: every step once, so
        their sum is ``duration``.
    against_s : float
        Moving with ``alpha`` > 0.05 against the assistance (negative cosine within the
        user's mode), s (NaN for direct control).
    restarts, restarts_switch, restarts_plan, restarts_pause : float
        The DMP controller's restarts of its movements, and those after a mode switch,
        a planning pause and the other pauses (NaN without a ``restart`` column).
    away_share : float
        Share of the translating steps farther than 5 cm from the subtask's end on which
        the assistive translation points away from it (NaN for direct control).
    path_length : float
        The end effector's path length, m (NaN without ``x, y, z``).
    """

    time: float
    duration: float
    outcome: str
    success: bool
    inputs: float
    input_seconds: float
    angle: float
    angle_full: float
    mode_switches: int
    switching_share: float
    spill: float
    poured: float
    accuracy: float
    time_to_stable: float
    prediction_switches: float = float("nan")
    mean_alpha: float = float("nan")
    plan_s: float = float("nan")
    check_s: float = float("nan")
    look_s: float = float("nan")
    pause_s: float = float("nan")
    switch_s: float = float("nan")
    move_translation_s: float = float("nan")
    move_rotation_s: float = float("nan")
    gripper_s: float = float("nan")
    done_s: float = float("nan")
    against_s: float = float("nan")
    restarts: float = float("nan")
    restarts_switch: float = float("nan")
    restarts_plan: float = float("nan")
    restarts_pause: float = float("nan")
    away_share: float = float("nan")
    path_length: float = float("nan")

    def as_dict(self) -> dict[str, object]:
        """Flat mapping for a results table."""
        # Not ``dataclasses.asdict``: its deep copy of every value is most of its time.
        return {f.name: getattr(self, f.name) for f in fields(self)}


def trial_metrics(
    log: pd.DataFrame,
    dt: float,
    success: bool,
    spill: float = 0.0,
    poured: float = 0.0,
    assisted: bool = True,
    time_limit: float | None = None,
    outcome: str | None = None,
) -> TrialMetrics:
    """Measures of one trial from its step log.

    Parameters
    ----------
    log : pandas.DataFrame
        Step log (columns above).
    dt : float
        Control period, s.
    success : bool
        Whether the trial completed every subtask.
    spill, poured : float, optional
        Liquid amounts from the world.
    assisted : bool, optional
        False for direct control: no angular difference, and no goal prediction to
        score (``accuracy`` and ``time_to_stable`` are NaN).
    time_limit : float, optional
        The trial's time limit, s: a failed trial's ``time``.
    outcome : str, optional
        How the trial ended; default ``success`` or ``timeout`` from ``success``.

    Returns
    -------
    TrialMetrics
    """
    needed = {"t", "deflection", "switched", "state", "subtask", "intended", "goal"}
    missing = {name for name in needed if name not in log.columns}
    if missing:
        raise InvalidInputError(f"trial log lacks columns {sorted(missing)}")
    if log.empty:
        raise InvalidInputError("trial log is empty")
    user = _commands(log, "cmd_")
    states = state_labels(log)
    angle = angle_full = float("nan")
    assist = _commands(log, "assist_") if assisted else None
    terms = command_terms(user, assist)
    active = terms.active
    if terms.angle is not None and terms.angle_full is not None:
        angle, angle_full = _mean_angle(terms.angle), _mean_angle(terms.angle_full)
    goal, correct = _goal_codes(log)
    accuracy = float(np.mean(correct[active])) if active.any() and assisted else float("nan")
    # Per subtask, in order, its rows in log order (as ``groupby("subtask", sort=True)``).
    values, part = np.unique(np.asarray(column(log, "subtask")), return_inverse=True)
    t = float_column(log, "t")
    switches = np.empty(values.size, dtype=np.int64)
    stable = np.empty(values.size)
    _kernels.subtask_runs(part.reshape(-1), values.size, goal, correct, t, switches, stable)
    inputs = float(np.sum(float_column(log, "deflection")))
    duration = float(t[-1] - t[0] + dt)
    failed_time = duration if time_limit is None else max(duration, float(time_limit))
    return TrialMetrics(
        time=duration if success else failed_time,
        duration=duration,
        outcome=outcome or ("success" if success else "timeout"),
        success=bool(success),
        inputs=inputs,
        input_seconds=inputs * dt,
        angle=angle,
        angle_full=angle_full,
        mode_switches=_count(log, "switched"),
        switching_share=float(np.mean(states.rows("switching"))),
        spill=float(spill),
        poured=float(poured),
        accuracy=accuracy,
        time_to_stable=(
            float(np.nanmean(stable)) if assisted and np.any(np.isfinite(stable)) else float("nan")
        ),
        prediction_switches=float(np.sum(switches)) if assisted else float("nan"),
        mean_alpha=(
            float(np.mean(float_column(log, "alpha")[active]))
            if assisted and "alpha" in log and active.any()
            else float("nan")
        ),
        **budget_of(log, dt, assisted, user, assist, states, terms).as_dict(),
    )


def _mean_angle(angles: np.ndarray) -> float:
    """``nanmean`` of the rows' angles (N,), rad; NaN where none is finite."""
    return float(np.nanmean(angles)) if np.any(np.isfinite(angles)) else float("nan")


def _goal_codes(log: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """The predicted goal of each row as a code (-1: missing), and whether it is the intended.

    Equal names have equal codes. The two columns of strings of a step log are numbered
    together by pyarrow (the intended goal is then the one of the same code); others by
    ``pandas.factorize``, and compared as ``log["goal"] == log["intended"]``.
    """
    n = len(log)
    both = _arrow_codes(column(log, "goal"), column(log, "intended"))
    if both is not None:
        codes = both[0].astype(np.int64, copy=False)
        return np.ascontiguousarray(codes[:n]), codes[:n] == codes[n:]
    correct = (log["goal"] == log["intended"]).to_numpy(dtype=bool)
    goal = np.asarray(pd.factorize(log["goal"])[0], dtype=np.int64)
    return goal, correct


def _count(log: pd.DataFrame, name: str) -> int:
    """``int(log[name].sum())``: the rows of a column of flags that are set."""
    values = column(log, name)
    if isinstance(values, np.ndarray) and values.dtype == bool:
        return int(np.count_nonzero(values))
    return int(log[name].sum())
