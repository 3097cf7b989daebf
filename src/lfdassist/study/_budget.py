"""A trial's time budget: where its seconds go, its restarts, and the assistance's direction.

From a step log (the columns of :mod:`lfdassist.study._metrics`), per trial:

- the seconds of each activity of the user (:data:`BUDGET`), from the ``state`` and
  ``mode`` columns: every step counts in exactly one of them, so they sum to the trial's
  duration (for the states below);
- ``against_s``: the seconds moving against the assistance;
- the DMP controller's restarts of its movements, by the activity before each;
- ``away_share``: how often the assistive translation points away from the subtask's end;
- ``path_length``: how far the end effector travelled.

The user's states: ``moving``, ``switching``, ``gripping``, ``done``, and four kinds of
pause, ``planning`` (before a new sub-goal), ``checking`` (a move-and-check pause),
``looking`` (before leaving a mode) and ``pausing`` (a spontaneous pause). Older study
logs call every pause ``pausing``, and the step logs of the study with people
(:mod:`lfdassist.session`) call a step without input ``idle``: in such a log the kinds
of pause cannot be told apart, every pause counts in ``pause_s`` and ``plan_s``,
``check_s`` and ``look_s`` are NaN. The log tells the kinds apart when it has a
``restart`` column or a row of ``planning``, ``checking`` or ``looking``. A part whose
columns the log lacks (``restart``; ``x, y, z``) is NaN too.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import pandas as pd

from lfdassist.command import AXES

__all__ = [
    "AGAINST_ALPHA",
    "AWAY_RADIUS",
    "BUDGET",
    "BUDGET_LABELS",
    "TimeBudget",
    "time_budget",
]

BUDGET = (
    "plan_s",
    "check_s",
    "look_s",
    "pause_s",
    "switch_s",
    "move_translation_s",
    "move_rotation_s",
    "gripper_s",
    "done_s",
)
"""The budget's categories, s: together they cover every step of a trial once."""

BUDGET_LABELS = {
    "plan_s": "planning",
    "check_s": "checking",
    "look_s": "looking",
    "pause_s": "pausing",
    "switch_s": "switching",
    "move_translation_s": "moving, translation",
    "move_rotation_s": "moving, rotation",
    "gripper_s": "gripper",
    "done_s": "done",
}
"""Each category's name in words (tables and the figure)."""

AGAINST_ALPHA = 0.05
"""A step counts as moving against the assistance only where ``alpha`` exceeds this."""

AWAY_RADIUS = 0.05
"""``away_share`` leaves out the steps within this distance of the subtask's end, m."""

_PAUSE_KINDS = {"planning": "plan_s", "checking": "check_s", "looking": "look_s"}
_PAUSES = ("pausing", "idle", *_PAUSE_KINDS)
_MODES = {"translation": 0, "rotation": 1, "gripper": 2}
_EPS = 1e-9


@dataclass(frozen=True)
class TimeBudget:
    """Where the time of one trial goes.

    Attributes
    ----------
    plan_s, check_s, look_s : float
        Planning pauses (before a new sub-goal), move-and-check pauses, looks before
        leaving a mode, s (NaN where the log does not tell the pauses apart).
    pause_s : float
        Spontaneous pauses, s; where the log does not tell the pauses apart, every pause
        (``pausing`` or ``idle``).
    switch_s : float
        Switching modes (the handle released, the button pressed), s.
    move_translation_s, move_rotation_s : float
        Moving in the translation and in the rotation mode, s.
    gripper_s : float
        Gripping, or moving in the gripper mode, s.
    done_s : float
        Done with the task (the steps until the trial ends), s.
    against_s : float
        Moving steps with ``alpha`` above :data:`AGAINST_ALPHA` on which the user's and
        the assistive command point apart (negative cosine, within the user's joystick
        mode as :func:`lfdassist.study.angle_between` compares them), s. NaN without
        assistance or without the ``alpha`` and ``assist_*`` columns.
    restarts : float
        Rows on which the DMP controller restarted its movements (NaN without a
        ``restart`` column; 0 for the other methods).
    restarts_switch, restarts_plan, restarts_pause : float
        The restarts whose row before was ``switching``; ``planning``; ``pausing``,
        ``checking`` or ``looking`` (NaN without a ``restart`` column).
    away_share : float
        Among the steps with a translational user command farther than
        :data:`AWAY_RADIUS` from the subtask's end position (its last row's), the share on
        which the assistive translation points away from that end (negative dot product;
        no assistive translation is not away). NaN without assistance, without such steps
        or without ``x, y, z``.
    path_length : float
        The end effector's path, the summed step lengths of ``x, y, z``, m (NaN without
        them).
    """

    plan_s: float
    check_s: float
    look_s: float
    pause_s: float
    switch_s: float
    move_translation_s: float
    move_rotation_s: float
    gripper_s: float
    done_s: float
    against_s: float
    restarts: float
    restarts_switch: float
    restarts_plan: float
    restarts_pause: float
    away_share: float
    path_length: float

    def as_dict(self) -> dict[str, float]:
        """Flat mapping, field by field."""
        # Not ``dataclasses.asdict``: its deep copy of every value is most of its time.
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _mode_numbers(mode: pd.Series) -> np.ndarray:
    """The joystick mode of each step as 0, 1, 2 (from numbers or the modes' names)."""
    if pd.api.types.is_numeric_dtype(mode):
        return mode.to_numpy(dtype=float)
    names = mode.astype(str).str.lower().map(_MODES)
    numbers = pd.to_numeric(mode, errors="coerce")
    return names.fillna(numbers).to_numpy(dtype=float)


def command_matrix(log: pd.DataFrame, prefix: str) -> np.ndarray:
    """The commands ``prefix + vx .. wz`` of every step, shape (N, 6), command space.

    Column by column, without building the sub-frame (:func:`columns_matrix`). A missing
    column raises ``KeyError``.
    """
    return columns_matrix(log, [f"{prefix}{a}" for a in AXES])


def columns_matrix(log: pd.DataFrame, names: list[str]) -> np.ndarray:
    """``log[names].to_numpy(dtype=float)``, shape (N, len(names)), without the sub-frame.

    Column-major, the layout of that array, which reductions along its rows (``einsum``)
    depend on in the last bit; a fifth of the time of selecting the sub-frame.
    """
    out = np.empty((len(log), len(names)), order="F")
    for i, name in enumerate(names):
        out[:, i] = log[name].to_numpy(dtype=float)
    return out


@dataclass(frozen=True)
class Labels:
    """A column of names (the ``state`` column, say) as integer codes.

    Comparing integer codes with a name's code is a small fraction of the time of comparing
    every row's string with the name; a trial's measures make a dozen such comparisons.

    Attributes
    ----------
    codes : numpy.ndarray of int, shape (N,)
        Each row's position in ``names``; -1 where the row holds no name (missing).
    names : tuple of str
        The distinct names, in the order of their first row.
    """

    codes: np.ndarray
    names: tuple[str, ...]

    @classmethod
    def of(cls, column: pd.Series) -> Labels:
        """The labels of ``column``, its values as strings (missing values: no name)."""
        codes, names = pd.factorize(column.astype(str))
        return cls(np.asarray(codes), tuple(str(n) for n in names))

    def rows(self, *names: str) -> np.ndarray:
        """Whether each row's name is one of ``names``, shape (N,) of bool."""
        wanted = [i for i, name in enumerate(self.names) if name in names]
        if len(wanted) == 1:
            return self.codes == wanted[0]
        return np.isin(self.codes, wanted)


def _commands(log: pd.DataFrame, prefix: str) -> np.ndarray | None:
    """:func:`command_matrix`, or None where the log lacks one of its columns."""
    if not {f"{prefix}{a}" for a in AXES} <= set(log.columns):
        return None
    return command_matrix(log, prefix)


def _against(
    user: np.ndarray | None, assist: np.ndarray | None, alpha: np.ndarray | None,
    moving: np.ndarray, dt: float,
) -> float:  # fmt: skip
    """Seconds of moving steps against the assistance (see :class:`TimeBudget`).

    ``user`` and ``assist`` (N, 6) are the commands (None where the log lacks them),
    ``alpha`` (N,) the blending factor (None likewise), ``moving`` (N,) the moving steps.
    """
    if user is None or assist is None or alpha is None:
        return float("nan")
    # Within the user's mode, as ``angle_between(..., active_only=True)``.
    halves = np.stack([np.any(user[:, :3] != 0, axis=1), np.any(user[:, 3:] != 0, axis=1)], 1)
    assist = np.where(np.repeat(halves, 3, axis=1), assist, 0.0)
    both = (np.linalg.norm(user, axis=1) > _EPS) & (np.linalg.norm(assist, axis=1) > _EPS)
    apart = both & (np.einsum("ij,ij->i", user, assist) < 0.0)
    return float(np.count_nonzero(moving & apart & (alpha > AGAINST_ALPHA)) * dt)


def _restarts(log: pd.DataFrame, states: Labels) -> tuple[float, float, float, float]:
    """The restarts, and those after switching, planning and the other pauses."""
    if "restart" not in log:
        return (float("nan"),) * 4
    restart = log["restart"]
    if restart.dtype != bool:  # an older log's column may hold missing values
        restart = restart.astype("boolean").fillna(False)
    rows = np.flatnonzero(restart.to_numpy(dtype=bool))
    before = Labels(states.codes[rows[rows > 0] - 1], states.names)
    return (
        float(rows.size),
        float(np.count_nonzero(before.rows("switching"))),
        float(np.count_nonzero(before.rows("planning"))),
        float(np.count_nonzero(before.rows("pausing", "checking", "looking"))),
    )


def _away_share(
    user: np.ndarray | None, assist: np.ndarray | None, subtask: np.ndarray | None,
    position: np.ndarray,
) -> float:  # fmt: skip
    """Share of the translating steps far from the end whose assistance points away.

    ``user`` and ``assist`` (N, 6) are the commands and ``subtask`` (N,) the subtask
    indices (None where the log lacks them), ``position`` (N, 3) the end effector's, m.
    """
    if user is None or assist is None or subtask is None:
        return float("nan")
    end = np.empty_like(position)
    for index in np.unique(subtask):
        rows = subtask == index
        end[rows] = position[np.flatnonzero(rows)[-1]]
    to_end = end - position
    far = np.linalg.norm(to_end, axis=1) > AWAY_RADIUS
    counted = np.any(user[:, :3] != 0.0, axis=1) & far
    if not counted.any():
        return float("nan")
    away = np.einsum("ij,ij->i", assist[:, :3], to_end) < 0.0
    return float(np.mean(away[counted]))


def time_budget(log: pd.DataFrame, dt: float, assisted: bool = True) -> TimeBudget:
    """The time budget of one trial from its step log.

    Parameters
    ----------
    log : pandas.DataFrame
        Step log, one row per control step, with ``state`` and ``mode`` (else the
        seconds are NaN) and, where available, ``cmd_*``, ``assist_*``, ``alpha``,
        ``restart``, ``subtask`` and ``x, y, z``.
    dt : float
        Control period, s.
    assisted : bool, optional
        False for direct control: ``against_s`` and ``away_share`` are NaN.

    Returns
    -------
    TimeBudget
    """
    return budget_of(
        log, dt, assisted, _commands(log, "cmd_"), _commands(log, "assist_"), state_labels(log)
    )


def state_labels(log: pd.DataFrame) -> Labels:
    """The ``state`` column's :class:`Labels` (none where the log lacks the column)."""
    if "state" not in log:
        return Labels(np.zeros(0, dtype=np.intp), ())
    return Labels.of(log["state"])


def budget_of(
    log: pd.DataFrame, dt: float, assisted: bool, user: np.ndarray | None,
    assist: np.ndarray | None, states: Labels,
) -> TimeBudget:  # fmt: skip
    """:func:`time_budget` with the log's commands and states read already.

    ``user`` and ``assist`` are ``command_matrix(log, "cmd_")`` and
    ``command_matrix(log, "assist_")`` (None where the log lacks their columns),
    ``states`` is ``state_labels(log)``, so that a caller that has them
    (``trial_metrics``) does not read them again.
    """
    nan = float("nan")
    columns = set(log.columns)
    seconds = dict.fromkeys(BUDGET, nan)
    moving = states.rows("moving")
    against = nan
    if "state" in columns and "mode" in columns:
        mode = _mode_numbers(log["mode"])
        kinds = "restart" in columns or bool(states.rows(*_PAUSE_KINDS).any())
        counts = {
            "switch_s": states.rows("switching"),
            "move_translation_s": moving & (mode == 0),
            "move_rotation_s": moving & (mode == 1),
            "gripper_s": states.rows("gripping") | (moving & (mode == 2)),
            "done_s": states.rows("done"),
        }
        if kinds:
            counts |= {name: states.rows(state) for state, name in _PAUSE_KINDS.items()}
            counts["pause_s"] = states.rows("pausing", "idle")
        else:
            counts["pause_s"] = states.rows(*_PAUSES)
        seconds |= {name: float(np.count_nonzero(rows) * dt) for name, rows in counts.items()}
        if assisted:
            alpha = log["alpha"].to_numpy(dtype=float) if "alpha" in columns else None
            against = _against(user, assist, alpha, moving, dt)
    restarts = _restarts(log, states)
    away = path = nan
    if {"x", "y", "z"} <= columns:
        position = columns_matrix(log, ["x", "y", "z"])
        path = float(np.sum(np.linalg.norm(np.diff(position, axis=0), axis=1)))
        if assisted:
            subtask = log["subtask"].to_numpy() if "subtask" in columns else None
            away = _away_share(user, assist, subtask, position)
    return TimeBudget(
        **seconds,
        against_s=against,
        restarts=restarts[0],
        restarts_switch=restarts[1],
        restarts_plan=restarts[2],
        restarts_pause=restarts[3],
        away_share=away,
        path_length=path,
    )
