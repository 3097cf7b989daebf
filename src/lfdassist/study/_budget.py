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
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

from lfdassist.command import AXES
from lfdassist.study import _kernels

__all__ = [
    "AGAINST_ALPHA",
    "AWAY_RADIUS",
    "BUDGET",
    "BUDGET_LABELS",
    "CommandTerms",
    "TimeBudget",
    "command_terms",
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
    if pd.api.types.is_numeric_dtype(mode.dtype):
        return mode.to_numpy(dtype=float)
    names = mode.astype(str).str.lower().map(_MODES)
    numbers = pd.to_numeric(mode, errors="coerce")
    return names.fillna(numbers).to_numpy(dtype=float)


def column(log: pd.DataFrame, name: str) -> Any:
    """The values of ``log``'s column ``name`` (a NumPy or an extension array), as stored.

    ``log[name].array`` without building the Series (a twentieth of its time): a trial's
    measures read some thirty columns. A missing column raises ``KeyError``.
    """
    loc = log.columns.get_loc(name)
    take = getattr(log, "_get_column_array", None)
    if isinstance(loc, int) and take is not None:
        return take(loc)
    return log[name].array


def float_column(log: pd.DataFrame, name: str) -> np.ndarray:
    """``log[name].to_numpy(dtype=float)`` (:func:`column`); no copy of a float column."""
    values = column(log, name)
    if isinstance(values, np.ndarray) and values.dtype.kind in "fiub":
        return values.astype(float, copy=False)
    return log[name].to_numpy(dtype=float)


def has_columns(log: pd.DataFrame, *names: str) -> bool:
    """Whether ``log`` has every column of ``names`` (without a set of all its columns)."""
    columns = log.columns
    return all(name in columns for name in names)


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
        out[:, i] = float_column(log, name)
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
        encoded = _arrow_codes(column.array)
        if encoded is not None:
            return cls(*encoded)
        codes, names = pd.factorize(column.astype(str))
        return cls(np.asarray(codes), tuple(str(n) for n in names))

    def rows(self, *names: str) -> np.ndarray:
        """Whether each row's name is one of ``names``, shape (N,) of bool."""
        wanted = [i for i, name in enumerate(self.names) if name in names]
        if len(wanted) == 1:
            return self.codes == wanted[0]
        return np.isin(self.codes, wanted)


def _arrow_codes(*columns: Any) -> tuple[np.ndarray, tuple[str, ...]] | None:
    """``pd.factorize(column.astype(str))`` of columns of strings in pyarrow, by pyarrow.

    A step log's string columns (pandas' ``str`` in pyarrow, their arrays given here):
    their dictionary encoding numbers the distinct strings in the order of their first
    row, as ``factorize`` does, in a small fraction of its time. Several columns are
    numbered as one, one after the other. None where a column is not of strings in
    pyarrow or misses a value (``astype(str)`` would name it).
    """
    import pyarrow as pa

    chunks: list[Any] = []
    for values in columns:
        if getattr(values.dtype, "storage", None) != "pyarrow":
            return None
        array = values.__arrow_array__()  # the pyarrow protocol: the column's chunked array
        if not (pa.types.is_string(array.type) or pa.types.is_large_string(array.type)):
            return None
        if array.null_count:
            return None
        chunks += array.chunks
    if len({c.type for c in chunks}) > 1:
        return None
    encoded = pa.chunked_array(chunks).combine_chunks().dictionary_encode()
    codes = encoded.indices.to_numpy(zero_copy_only=False).astype(np.intp, copy=False)
    return codes, tuple(encoded.dictionary.to_pylist())


class CommandTerms(NamedTuple):
    """Per row of a step log, the comparison of the user's and the assistive command.

    Attributes
    ----------
    active : numpy.ndarray of bool, shape (N,)
        The user's command is not zero.
    angle, angle_full : numpy.ndarray, shape (N,) or None
        The angle between the two within the user's joystick mode, and over all six
        components (:func:`lfdassist.study.angle_between`), rad; None without assistance.
    apart : numpy.ndarray of bool, shape (N,) or None
        Both non-zero within the mode and pointing apart (negative product); None
        without assistance.
    """

    active: np.ndarray
    angle: np.ndarray | None
    angle_full: np.ndarray | None
    apart: np.ndarray | None


def command_terms(user: np.ndarray, assist: np.ndarray | None) -> CommandTerms:
    """The :class:`CommandTerms` of the commands ``user`` and ``assist`` (N, 6), one pass.

    ``assist`` None: only ``active``. The kernel is ``study._kernels.command_terms``.
    """
    n = user.shape[0]
    has = assist is not None
    active = np.empty(n, dtype=bool)
    angle, full = (np.empty(n), np.empty(n)) if has else (None, None)
    apart = np.empty(n, dtype=bool) if has else None
    none = np.empty(0)  # stand-ins of the outputs not filled without assistance
    _kernels.command_terms(
        user, assist if assist is not None else np.empty((0, 6), order="F"), has, active,
        none if angle is None else angle, none if full is None else full,
        active if apart is None else apart,
    )  # fmt: skip
    return CommandTerms(active, angle, full, apart)


def _commands(log: pd.DataFrame, prefix: str) -> np.ndarray | None:
    """:func:`command_matrix`, or None where the log lacks one of its columns."""
    if not has_columns(log, *(f"{prefix}{a}" for a in AXES)):
        return None
    return command_matrix(log, prefix)


def _against(
    terms: CommandTerms | None, alpha: np.ndarray | None, moving: np.ndarray, dt: float
) -> float:
    """Seconds of moving steps against the assistance (see :class:`TimeBudget`).

    ``terms`` are the commands' :class:`CommandTerms` (None where the log lacks them),
    ``alpha`` (N,) the blending factor (None likewise), ``moving`` (N,) the moving steps.
    """
    if terms is None or terms.apart is None or alpha is None:
        return float("nan")
    # Within the user's mode, as ``angle_between(..., active_only=True)``.
    return float(np.count_nonzero(moving & terms.apart & (alpha > AGAINST_ALPHA)) * dt)


def _restarts(log: pd.DataFrame, states: Labels) -> tuple[float, float, float, float]:
    """The restarts, and those after switching, planning and the other pauses."""
    if "restart" not in log.columns:
        return (float("nan"),) * 4
    flags = column(log, "restart")
    if not (isinstance(flags, np.ndarray) and flags.dtype == bool):
        # An older log's column may hold missing values.
        flags = log["restart"].astype("boolean").fillna(False).to_numpy(dtype=bool)
    rows = np.flatnonzero(flags)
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
    The kernel is ``study._kernels.away_counts``.
    """
    if user is None or assist is None or subtask is None:
        return float("nan")
    values, part = np.unique(subtask, return_inverse=True)
    counted, away = _kernels.away_counts(
        user, assist, part.reshape(-1), values.size, position, AWAY_RADIUS
    )
    if counted == 0:
        return float("nan")
    return away / counted


def path_length(position: np.ndarray) -> float:
    """The summed step lengths of a path ``position`` (N, 3), m (NumPy's pairwise sum)."""
    segments = np.empty(max(position.shape[0] - 1, 0))
    _kernels.path_segments(position, segments)
    return float(np.sum(segments))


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
    user, assist = _commands(log, "cmd_"), _commands(log, "assist_")
    terms = None if user is None else command_terms(user, assist)
    return budget_of(log, dt, assisted, user, assist, states=state_labels(log), terms=terms)


def state_labels(log: pd.DataFrame) -> Labels:
    """The ``state`` column's :class:`Labels` (none where the log lacks the column)."""
    if "state" not in log.columns:
        return Labels(np.zeros(0, dtype=np.intp), ())
    encoded = _arrow_codes(column(log, "state"))
    return Labels(*encoded) if encoded is not None else Labels.of(log["state"])


def budget_of(
    log: pd.DataFrame, dt: float, assisted: bool, user: np.ndarray | None,
    assist: np.ndarray | None, states: Labels, terms: CommandTerms | None = None,
) -> TimeBudget:  # fmt: skip
    """:func:`time_budget` with the log's commands and states read already.

    ``user`` and ``assist`` are ``command_matrix(log, "cmd_")`` and
    ``command_matrix(log, "assist_")`` (None where the log lacks their columns),
    ``states`` is ``state_labels(log)`` and ``terms`` ``command_terms(user, assist)``
    (computed here where None), so that a caller that has them (``trial_metrics``)
    does not read or compute them again.
    """
    if terms is None and user is not None:
        terms = command_terms(user, assist)
    if assist is None and terms is not None:
        terms = terms._replace(apart=None)
    nan = float("nan")
    columns = log.columns
    seconds = dict.fromkeys(BUDGET, nan)
    moving = states.rows("moving")
    against = nan
    if "state" in columns and "mode" in columns:
        codes = column(log, "mode")
        numeric = isinstance(codes, np.ndarray) and codes.dtype.kind in "iuf"
        mode = codes.astype(float, copy=False) if numeric else _mode_numbers(log["mode"])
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
            alpha = float_column(log, "alpha") if "alpha" in columns else None
            against = _against(terms, alpha, moving, dt)
    restarts = _restarts(log, states)
    away = path = nan
    if has_columns(log, "x", "y", "z"):
        position = columns_matrix(log, ["x", "y", "z"])
        path = path_length(position)
        if assisted:
            subtask = np.asarray(column(log, "subtask")) if "subtask" in columns else None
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
