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
from lfdassist.study._budget import budget_of, state_labels
from lfdassist.study._budget import command_matrix as _commands

__all__ = ["AXES", "TrialMetrics", "angle_between", "trial_metrics"]


_EPS = 1e-9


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
    """
    if active_only:
        groups = np.repeat(
            np.stack([np.any(u[:, :3] != 0, axis=1), np.any(u[:, 3:] != 0, axis=1)], axis=1),
            3,
            axis=1,
        )
        a = np.where(groups, a, 0.0)
    nu = np.linalg.norm(u, axis=1)
    na = np.linalg.norm(a, axis=1)
    ok = (nu > _EPS) & (na > _EPS)
    cos = np.einsum("ij,ij->i", u, a) / np.where(ok, nu * na, 1.0)
    return np.where(ok, np.arccos(np.clip(cos, -1.0, 1.0)), np.nan)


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
    missing = needed - set(log.columns)
    if missing:
        raise InvalidInputError(f"trial log lacks columns {sorted(missing)}")
    if log.empty:
        raise InvalidInputError("trial log is empty")
    user = _commands(log, "cmd_")
    states = state_labels(log)
    active = np.any(user != 0.0, axis=1)
    angle = angle_full = float("nan")
    assist = None
    if assisted:
        assist = _commands(log, "assist_")
        a = angle_between(user, assist, active_only=True)
        f = angle_between(user, assist, active_only=False)
        angle = float(np.nanmean(a)) if np.any(np.isfinite(a)) else float("nan")
        angle_full = float(np.nanmean(f)) if np.any(np.isfinite(f)) else float("nan")
    correct = (log["goal"] == log["intended"]).to_numpy(dtype=bool)
    accuracy = float(np.mean(correct[active])) if active.any() and assisted else float("nan")
    stable = []
    switches = 0
    subtask = log["subtask"].to_numpy()
    all_goals = log["goal"].to_numpy()
    all_t = log["t"].to_numpy()
    # Per subtask, in order, the rows in log order (as ``groupby("subtask", sort=True)``).
    for index in np.unique(subtask):
        rows = subtask == index
        goals = all_goals[rows]
        switches += int(np.count_nonzero(goals[1:] != goals[:-1]))
        ok = correct[rows]
        wrong = np.flatnonzero(~ok)
        if wrong.size == 0:
            stable.append(0.0)
        elif wrong[-1] == ok.size - 1:
            stable.append(float("nan"))
        else:
            t = all_t[rows]
            stable.append(float(t[wrong[-1] + 1] - t[0]))
    deflection = log["deflection"].to_numpy(dtype=float)
    inputs = float(np.sum(deflection))
    duration = float(log["t"].iloc[-1] - log["t"].iloc[0] + dt)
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
        mode_switches=int(log["switched"].sum()),
        switching_share=float(np.mean(states.rows("switching"))),
        spill=float(spill),
        poured=float(poured),
        accuracy=accuracy,
        time_to_stable=(
            float(np.nanmean(stable)) if assisted and np.any(np.isfinite(stable)) else float("nan")
        ),
        prediction_switches=float(switches) if assisted else float("nan"),
        mean_alpha=(
            float(np.mean(log["alpha"].to_numpy(dtype=float)[active]))
            if assisted and "alpha" in log and active.any()
            else float("nan")
        ),
        **budget_of(log, dt, assisted, user, assist, states).as_dict(),
    )
