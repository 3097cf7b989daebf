"""The step log, defined once: its columns, their types, and the buffer slots they fill.

Every driver of the closed loop (the study's compiled loop, :func:`run_episode`, the
teleoperation loop) writes one row per control step into the same two buffers, a float
one and an integer one, through :func:`write_row`, and turns them into a
:class:`pandas.DataFrame` with :func:`log_frame`. :data:`COLUMNS` is the one table: each
column's name, the buffer it lives in, how its values are decoded into the frame, which
records hold it (``episode``: the study's step log; ``teleop``: the teleoperation
loop's, which adds the trial, the stop flag, the subtask's name and its target frame),
and its meaning. The compiled code's slot numbers (``L_*``, ``LI_*``) are generated from
it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pandas as pd

from lfdassist._compile import kernel
from lfdassist.command import AXES
from lfdassist.sim import Observation

__all__ = [
    "COLUMNS",
    "GOAL_NAMES",
    "LOG_COLUMNS",
    "STEP",
    "TELEOP_COLUMNS",
    "Column",
    "log_frame",
    "write_row",
]

GOAL_NAMES = ("bottle", "cup", "bowl", "bottle_spot", "free_spot_1", "free_spot_2")
"""Every candidate goal of the task, in the order of the belief columns."""

Decode = Literal["float", "int", "bool", "goal", "intended", "state", "name", "belief"]


@dataclass(frozen=True)
class Column:
    """One column of the step log.

    Attributes
    ----------
    name : str
    buffer : {"f", "i"}
        The float (``float64``) or integer (``int64``) buffer that holds it.
    decode : str
        How the frame shows it: ``float``, ``int`` and ``bool`` as they are; ``goal`` the
        predicted goal's name (the slot holds its index among the subtask's candidates;
        -1: none); ``belief`` a goal's probability (the slot holds the candidate's, and
        the frame column is the named goal's); ``intended`` and ``name`` the subtask's
        intended goal and name (from the subtask column); ``state`` the operator's
        action name (``users.kernels.ACTION_NAMES``).
    records : tuple of str
        The records that hold it: ``episode`` and/or ``teleop``.
    meaning : str
    """

    name: str
    buffer: Literal["f", "i"]
    decode: Decode
    records: tuple[str, ...]
    meaning: str


_BOTH = ("episode", "teleop")
_POSE = ("x", "y", "z", "qx", "qy", "qz", "qw")


def _columns() -> tuple[Column, ...]:
    def f(name: str, meaning: str, records: tuple[str, ...] = _BOTH) -> Column:
        return Column(name, "f", "float", records, meaning)

    out: list[Column] = [Column("trial", "i", "int", ("teleop",), "trial number, from 0")]
    out.append(f("t", "time at the start of the step, s"))
    out += [f(c, "end-effector pose before the step (m; unit quaternion xyzw)") for c in _POSE]
    out += [f(a, "the user's command as a twist (m/s, rad/s)") for a in AXES]
    out.append(f("gripper", "finger closure the operator sees (0 open, 1 holding)"))
    out.append(f("gripper_cmd", "finger command in [-1, 1] (positive closes)"))
    out.append(f("deflection", "the handle's deflection in [0, 1] (norm of its three axes)"))
    out += [f(f"cmd_{a}", "the user's command, command space") for a in AXES]
    out += [f(f"assist_{a}", "the predicted goal's assistive command u_a") for a in AXES]
    out += [f(f"exec_{a}", "the executed command, command space") for a in AXES]
    out.append(f("alpha", "blending factor in [0, 1]"))
    out.append(Column("goal", "i", "goal", _BOTH, "the predicted goal (top belief)"))
    out += [
        Column(f"p_{n}", "f", "belief", ("episode",), f"belief in {n!r} (NaN: not a candidate)")
        for n in GOAL_NAMES
    ]
    out.append(Column("subtask", "i", "int", _BOTH, "subtask index (0 reach, 1 pour, 2 return)"))
    out.append(Column("name", "i", "name", ("teleop",), "the subtask's name"))
    out.append(Column("intended", "i", "intended", _BOTH, "the subtask's intended goal"))
    out += [
        Column(f"target_{c}", "f", "float", ("teleop",), "the intended goal's frame") for c in _POSE
    ]
    out.append(Column("mode", "i", "int", _BOTH, "joystick mode after the reading (0 T, 1 R, 2 G)"))
    out.append(Column("switched", "i", "bool", _BOTH, "whether this reading switched the mode"))
    out.append(Column("state", "i", "state", ("episode",), "the operator's action"))
    out.append(Column("restart", "i", "bool", ("episode",), "the DMP movement restarted"))
    out.append(Column("stopped", "i", "bool", ("teleop",), "the safety rule stopped the arm"))
    out.append(f("in_bowl", "liquid poured into the bowl so far", ("episode",)))
    out.append(f("spilled", "liquid spilled so far", ("episode",)))
    return tuple(out)


COLUMNS = _columns()
"""The step log's columns, in the order of the frames."""

LOG_COLUMNS = [c.name for c in COLUMNS if "episode" in c.records]
"""Columns of the study's step log (:func:`lfdassist.loop.run_episode`, the compiled loop)."""
TELEOP_COLUMNS = [c.name for c in COLUMNS if "teleop" in c.records]
"""Columns of the teleoperation loop's log (:attr:`lfdassist.teleop.TeleopLoop.log`)."""

# The float slots hold one belief slot per candidate; the intended goal and the subtask's
# name come from the subtask column; every other column has its own slot.
_FLOAT_NAMES = [c.name for c in COLUMNS if c.buffer == "f"]
_INT_NAMES = [c.name for c in COLUMNS if c.buffer == "i" and c.decode not in ("intended", "name")]
FLOAT_SLOT = {name: i for i, name in enumerate(_FLOAT_NAMES)}
INT_SLOT = {name: i for i, name in enumerate(_INT_NAMES)}


def _run(first: str, size: int) -> int:
    """The slot of ``first``, checking that the ``size`` columns from it are contiguous."""
    start, names = FLOAT_SLOT[first], [c.name for c in COLUMNS]
    where = names.index(first)
    if _FLOAT_NAMES[start : start + size] != names[where : where + size]:
        raise AssertionError(f"step log: the {size} columns from {first!r} are not contiguous")
    return start


# --- the compiled code's slots (generated from the table) -----------------------------------
L_T = FLOAT_SLOT["t"]
L_POSE = _run("x", 7)
L_TWIST = _run("vx", 6)
L_CLOSURE = FLOAT_SLOT["gripper"]
L_GRIPPER_CMD = FLOAT_SLOT["gripper_cmd"]
L_DEFLECTION = FLOAT_SLOT["deflection"]
L_CMD = _run("cmd_vx", 6)
L_ASSIST = _run("assist_vx", 6)
L_EXEC = _run("exec_vx", 6)
L_ALPHA = FLOAT_SLOT["alpha"]
L_BELIEF = _run(f"p_{GOAL_NAMES[0]}", len(GOAL_NAMES))
N_BELIEF = len(GOAL_NAMES)
L_TARGET = _run("target_x", 7)
L_IN_BOWL = FLOAT_SLOT["in_bowl"]
L_SPILLED = FLOAT_SLOT["spilled"]
N_LOG = len(_FLOAT_NAMES)
LI_TRIAL = INT_SLOT["trial"]
LI_GOAL = INT_SLOT["goal"]
LI_SUBTASK = INT_SLOT["subtask"]
LI_MODE = INT_SLOT["mode"]
LI_SWITCHED = INT_SLOT["switched"]
LI_STATE = INT_SLOT["state"]
LI_RESTART = INT_SLOT["restart"]
LI_STOPPED = INT_SLOT["stopped"]
N_LOG_INT = len(_INT_NAMES)

STEP = np.dtype(
    [
        ("t", np.float64),
        ("ee", np.float64, (7,)),
        ("closure", np.float64),
        ("in_bowl", np.float64),
        ("spilled", np.float64),
        ("target", np.float64, (7,)),
        ("subtask", np.int64),
        ("action", np.int64),
        ("trial", np.int64),
        ("axes", np.float64, (3,)),
        ("button", np.bool_),
        ("stopped", np.bool_),
    ]
)
"""What a driver gives the step body about the step: the world's time (s) and end-effector
pose (position m, quaternion xyzw) before it, the finger closure the operator sees, the
liquid in the bowl and spilled so far, the intended goal's frame (NaN where unknown), the
subtask, the operator's action code, the trial number, the handle's axes and mode button,
and whether the safety rule stops the arm this step."""


@kernel
def write_row(
    LF: np.ndarray, LI: np.ndarray, row: int, step: np.ndarray, joystick: np.ndarray,
    axes: np.ndarray, u: np.ndarray, top_a: np.ndarray, executed: np.ndarray,
    shown: np.ndarray, alpha: float, top: int, restarted: bool, linear: float,
    angular: float,
) -> None:  # fmt: skip
    """Write row ``row`` of the log buffers ``LF`` (N, N_LOG) and ``LI`` (N, N_LOG_INT).

    ``step`` is the step's :data:`STEP` record, ``joystick`` a ``JOYSTICK_STATE`` record
    after the reading, ``axes`` (3,) the handle's reading, ``u``, ``top_a`` and
    ``executed`` (6,) the user's, the predicted goal's assistive and the executed
    commands (command space), ``shown`` (n,) the belief over the candidates, ``top``
    the predicted goal (-1: none), ``linear`` and ``angular`` the command scale (m/s,
    rad/s at full deflection).
    """
    s = step[0]
    LF[row, L_T] = s["t"]
    ee = s["ee"]
    for j in range(7):
        LF[row, L_POSE + j] = ee[j]
        LF[row, L_TARGET + j] = s["target"][j]
    for j in range(6):
        LF[row, L_TWIST + j] = u[j] * (linear if j < 3 else angular)
    LF[row, L_CLOSURE] = s["closure"]
    LF[row, L_GRIPPER_CMD] = joystick[0]["gripper"]
    deflection = math.sqrt(axes[0] * axes[0] + axes[1] * axes[1] + axes[2] * axes[2])
    LF[row, L_DEFLECTION] = min(1.0, deflection)
    for j in range(6):
        LF[row, L_CMD + j] = u[j]
        LF[row, L_ASSIST + j] = top_a[j]
        LF[row, L_EXEC + j] = executed[j]
    for j in range(N_BELIEF):
        LF[row, L_BELIEF + j] = shown[j] if j < shown.size else np.nan
    LF[row, L_ALPHA] = alpha
    LF[row, L_IN_BOWL] = s["in_bowl"]
    LF[row, L_SPILLED] = s["spilled"]
    LI[row, LI_TRIAL] = s["trial"]
    LI[row, LI_GOAL] = top
    LI[row, LI_SUBTASK] = s["subtask"]
    LI[row, LI_MODE] = joystick[0]["mode"]
    LI[row, LI_SWITCHED] = joystick[0]["switched"]
    LI[row, LI_STATE] = s["action"]
    LI[row, LI_RESTART] = restarted
    LI[row, LI_STOPPED] = s["stopped"]


@functools.cache
def _str_dtype() -> Any:
    """The dtype pandas gives a column of Python strings (``str`` in pandas 3)."""
    return pd.DataFrame({"s": ["a"]})["s"].dtype


def _strings(codes: np.ndarray, names: Sequence[str]) -> Any:
    """The column ``[names[c] for c in codes]``, of the dtype pandas infers for strings.

    Taken from the names by pyarrow where pandas stores strings in pyarrow (a small
    fraction of the time of converting Python strings), else from an object array.
    """
    dtype = _str_dtype()
    if getattr(dtype, "storage", None) == "pyarrow":
        import pyarrow as pa
        import pyarrow.compute as pc

        taken = pc.take(pa.array(list(names), type=pa.large_string()), pa.array(codes))
        return pd.array(taken, dtype=dtype)
    return np.array(list(names), dtype=object)[codes]


@dataclass(frozen=True)
class Subtask:
    """What the frame needs of one subtask: its name, intended goal and candidates."""

    name: str
    intended: str
    candidates: tuple[str, ...]

    @classmethod
    def of(cls, obs: Observation) -> Subtask:
        """The subtask of the world ``obs`` shows."""
        return cls(obs.subtask.name, obs.intended, tuple(g.name for g in obs.candidates))


def log_frame(
    LF: np.ndarray,
    LI: np.ndarray,
    subtasks: Mapping[int, Subtask],
    record: Literal["episode", "teleop"] = "episode",
    action_names: Sequence[str] = (),
    extra: Sequence[str] = (),
) -> pd.DataFrame:
    """The frame of a filled log: the columns of ``record``, one row per buffer row.

    Parameters
    ----------
    LF, LI : numpy.ndarray, shapes (rows, N_LOG) and (rows, N_LOG_INT)
        The rows written.
    subtasks : mapping
        Per subtask index met in the rows, its :class:`Subtask` (the candidates in the
        belief slots' order).
    record : {"episode", "teleop"}
    action_names : sequence of str
        The operator's action names by code (the ``state`` column).
    extra : sequence of str, optional
        Columns of the table outside ``record`` to add after its own.

    Returns
    -------
    pandas.DataFrame
        Every column a contiguous array of its own memory, none of ``LF``'s or ``LI``'s
        (the buffers may be reused).
    """
    rows = LF.shape[0]
    # One transposed copy of each buffer: every slot's column a contiguous row of it.
    LFT, LIT = np.ascontiguousarray(LF.T), np.ascontiguousarray(LI.T)
    subtask = LIT[LI_SUBTASK]
    # The predicted goal's name: the candidates differ by subtask; one code per
    # (subtask, candidate) pair, and a last code for no goal.
    names: list[str] = []
    goal = np.zeros(rows, dtype=np.int64)
    beliefs = {name: np.full(rows, np.nan) for name in GOAL_NAMES}
    none = np.zeros(rows, dtype=bool)
    for index, part in sorted(subtasks.items()):
        mask = subtask == index
        codes = LIT[LI_GOAL][mask]
        goal[mask] = codes + len(names)
        none[mask] = codes < 0
        names += part.candidates
        for slot, name in enumerate(part.candidates[:N_BELIEF]):
            if name in beliefs:
                beliefs[name][mask] = LFT[L_BELIEF + slot][mask]
    if none.any():
        goal[none] = len(names)
        names.append("")
    order = sorted(subtasks)
    position = np.searchsorted(np.asarray(order, dtype=np.int64), subtask) if order else subtask
    columns: dict[str, Any] = {}
    chosen = [c for c in COLUMNS if record in c.records]
    chosen += [c for c in COLUMNS if c.name in extra and record not in c.records]
    for c in chosen:
        if c.decode == "belief":
            values: Any = beliefs[c.name[2:]]
        elif c.decode == "float":
            values = LFT[FLOAT_SLOT[c.name]]
        elif c.decode == "int":
            values = LIT[INT_SLOT[c.name]]
        elif c.decode == "bool":
            values = LIT[INT_SLOT[c.name]].astype(bool)
        elif c.decode == "goal":
            values = _strings(goal, names or [""])
        elif c.decode == "state":
            values = _strings(LIT[LI_STATE], action_names or [""])
        else:
            labels = [getattr(subtasks[i], c.decode) for i in order]
            values = _strings(position, labels or [""])
        columns[c.name] = np.ascontiguousarray(values) if isinstance(values, np.ndarray) else values
    return pd.DataFrame(columns, copy=False)
