"""The task's per-step logic as compiled kernels: grasp, liquid and subtask progress.

One trial's task state is a one-row structured array of dtype :data:`TASK_STATE`; its
constants (the bottle, the tolerances, the pour model, the containers) are a one-row
:data:`TASK_PARAMS` record, filled by ``task_params`` of ``tasks._state`` (both are in
:mod:`lfdassist.tasks.kernels`). Every kernel takes the records whole (``state``,
``params``, shape (1,)) and reads and writes their fields by name.
Poses are arrays, shape (7,): position, m, base frame, then the unit quaternion
``(qx, qy, qz, qw)``.

:class:`lfdassist.tasks.TaskState` holds the two records and calls these kernels, for
either simulation backend; the kinematic world's compiled step
(:func:`lfdassist.sim.kernels.kinematic_step`) calls them directly. The model they
compute is described in ``docs/sim.md``:

- :func:`grasp_fits`, :func:`grasp_stop` and :func:`update_grasp`: where closing
  fingers meet the bottle, and when it counts as grasped or released;
- :func:`pour_flow`, :func:`ballistic`, :func:`landing`: the flow out of a tilted
  bottle and where its stream lands;
- :func:`advance_task`: one step of pouring, then the subtasks' conditions
  (:func:`placed_on` for the return); :func:`lost`.

The kernels allocate nothing (``lfdassist._compile.kernel``); with ``NUMBA_DISABLE_JIT=1``
they run as plain Python. The module is imported on first use, not with the package,
so that ``import lfdassist`` does not import numba.
"""

from __future__ import annotations

import math

import numpy as np

from lfdassist._compile import kernel
from lfdassist.tasks._codes import (
    COND_GRASPED,
    COND_PLACED_ON,
    COND_POURED_INTO,
    FAIL_LOST,
    FAIL_SPILL,
    MAX_SUBTASKS,
)

__all__ = [
    "COND_GRASPED",
    "COND_PLACED_ON",
    "COND_POURED_INTO",
    "EVENT_GRASP",
    "EVENT_NONE",
    "EVENT_RELEASE",
    "FAIL_LOST",
    "FAIL_SPILL",
    "MAX_SUBTASKS",
    "NO_STREAM",
    "TARGETS",
    "TARGET_BOWL",
    "TARGET_CUP",
    "TARGET_TABLE",
    "TASK_PARAMS",
    "TASK_STATE",
    "advance_task",
    "axis_x",
    "axis_z",
    "ballistic",
    "grasp_fits",
    "grasp_stop",
    "landing",
    "lost",
    "placed_on",
    "pour",
    "pour_flow",
    "pour_needed",
    "tilt",
    "update_grasp",
]

TARGET_TABLE = 0
TARGET_CUP = 1
TARGET_BOWL = 2
NO_STREAM = -1
"""``TASK_STATE["stream"]`` when no liquid left the bottle this step."""
TARGETS = ("table", "cup", "bowl")
"""Name of each target code (:data:`TARGET_TABLE`, :data:`TARGET_CUP`, :data:`TARGET_BOWL`)."""

EVENT_NONE = 0
EVENT_GRASP = 1
EVENT_RELEASE = 2

TASK_STATE = np.dtype(
    [
        ("grasped", np.bool_),
        ("subtask", np.int64),
        # 1 once a subtask succeeded (numba has no arrays of booleans in records)
        ("done", np.int8, (MAX_SUBTASKS,)),
        # in_bottle, poured, in_bowl, in_cup, spilled, ml
        ("liquid", np.float64, (5,)),
        ("stream", np.int64),
        ("mouth", np.float64, (3,)),
        ("landing", np.float64, (3,)),
    ]
)
"""The task's state: whether the bottle is held, the current subtask (0, 1, 2), each
subtask's success, the liquid (in the bottle, poured, in the bowl, in the cup, spilled,
ml), and this step's stream: its target code (:data:`NO_STREAM` when nothing pours), the
mouth and the landing point, m, base frame."""

N_CONTAINERS = 2
"""Containers of the task: the cup and the bowl."""

TASK_PARAMS = np.dtype(
    [
        ("radius", np.float64),
        ("height", np.float64),
        ("liquid", np.float64),
        ("home", np.float64, (7,)),
        ("grasp_radial", np.float64),
        ("grasp_low", np.float64),
        ("grasp_high", np.float64),
        ("grasp_angle", np.float64),
        ("release_margin", np.float64),
        ("place_distance", np.float64),
        ("upright", np.float64),
        ("resting_height", np.float64),
        ("threshold_full", np.float64),
        ("threshold_empty", np.float64),
        ("saturation", np.float64),
        ("max_flow", np.float64),
        ("exit_speed", np.float64),
        ("gravity", np.float64),
        ("pour_target", np.float64),
        # rim height, x, y, rim radius (m), highest rim first
        ("containers", np.float64, (N_CONTAINERS, 4)),
        ("targets", np.int64, (N_CONTAINERS,)),
        # the task definition's subtasks: their count, success codes, failure bits
        ("n_subtasks", np.int64),
        ("conditions", np.int64, (MAX_SUBTASKS,)),
        ("failures", np.int64, (MAX_SUBTASKS,)),
        ("spill_limit", np.float64),
    ]
)
"""The task's constants: the bottle (radius, height, m; liquid, ml; its home pose, (7,)),
the tolerances of :class:`~lfdassist.tasks.TaskTolerances` (m, rad, fractions), the pour
model of :class:`~lfdassist.tasks.PourModel` (rad, ml/s, m/s) with gravity (m/s^2), the
pour target (a fraction of the liquid), the containers in the order the stream meets
them (highest rim first) with their target codes, and the task definition's subtasks:
their number, each one's success condition (``COND_*``) and failure bits (``FAIL_*``),
and the spill limit, ml."""


# --- geometry --------------------------------------------------------------------------------


@kernel
def axis_z(q: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """The z axis of the frame with orientation ``q``: the third column of its rotation."""
    x, y, z, w = q
    return (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))


@kernel
def axis_x(q: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """The x axis of the frame with orientation ``q``: the first column of its rotation."""
    x, y, z, w = q
    return (1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y))


@kernel
def tilt(q: tuple[float, float, float, float]) -> float:
    """Angle between the z axis of the frame ``q`` and the vertical, rad in ``[0, pi]``."""
    x, y = q[0], q[1]
    # the clip keeps rounding of a near-vertical axis inside acos's domain
    return math.acos(min(max(1 - 2 * (x * x + y * y), -1.0), 1.0))


@kernel
def _quat(pose: np.ndarray) -> tuple[float, float, float, float]:
    """The quaternion of a pose, shape (7,), as a tuple."""
    return (pose[3], pose[4], pose[5], pose[6])


# --- grasp -----------------------------------------------------------------------------------


@kernel
def grasp_fits(params: np.ndarray, ee: np.ndarray, bottle: np.ndarray) -> bool:
    """Whether closing the fingers now would close them on the bottle.

    The end-effector origin (between the finger pads) must be within ``grasp_radial`` of
    the bottle's axis, between ``grasp_low`` and ``grasp_high`` of its height along it,
    and the closing direction (the end effector's x) within ``grasp_angle`` of the plane
    perpendicular to the axis.

    Parameters
    ----------
    params : numpy.ndarray, shape (1,), dtype TASK_PARAMS
    ee, bottle : numpy.ndarray, shape (7,)
        End-effector and bottle poses.
    """
    p = params[0]
    axis = axis_z(_quat(bottle))
    rx, ry, rz = ee[0] - bottle[0], ee[1] - bottle[1], ee[2] - bottle[2]
    along = rx * axis[0] + ry * axis[1] + rz * axis[2]
    ox, oy, oz = rx - along * axis[0], ry - along * axis[1], rz - along * axis[2]
    radial = math.sqrt(ox * ox + oy * oy + oz * oz)
    closing = axis_x(_quat(ee))
    dot = closing[0] * axis[0] + closing[1] * axis[1] + closing[2] * axis[2]
    off_plane = math.asin(min(abs(dot), 1.0))
    height = p["height"]
    return (
        radial <= p["grasp_radial"]
        and p["grasp_low"] * height <= along <= p["grasp_high"] * height
        and off_plane <= p["grasp_angle"]
    )


@kernel
def grasp_stop(state: np.ndarray, params: np.ndarray, ee: np.ndarray, bottle: np.ndarray) -> float:
    """Opening, m, at which closing fingers meet the bottle (its diameter), NaN if they miss.

    Held, the bottle stays between the fingers whatever the poses.
    """
    if state[0]["grasped"] or grasp_fits(params, ee, bottle):
        return 2.0 * params[0]["radius"]
    return math.nan


@kernel
def update_grasp(state: np.ndarray, params: np.ndarray, blocked: bool, opening: float) -> int:
    """Decide grasp and release after the gripper moved.

    Parameters
    ----------
    state : numpy.ndarray, shape (1,), dtype TASK_STATE
    params : numpy.ndarray, shape (1,), dtype TASK_PARAMS
    blocked : bool
        Whether closing fingers were stopped by the bottle this step.
    opening : float
        The gripper's opening now, m.

    Returns
    -------
    int
        :data:`EVENT_GRASP` when the fingers closed on the bottle, :data:`EVENT_RELEASE`
        when they opened beyond its diameter by ``release_margin``, else
        :data:`EVENT_NONE`.
    """
    s = state[0]
    p = params[0]
    if not s["grasped"] and blocked:
        s["grasped"] = True
        return EVENT_GRASP
    if s["grasped"] and opening > 2.0 * p["radius"] + p["release_margin"]:
        s["grasped"] = False
        return EVENT_RELEASE
    return EVENT_NONE


# --- liquid ----------------------------------------------------------------------------------


@kernel
def pour_flow(
    angle: float,
    fill: float,
    threshold_full: float,
    threshold_empty: float,
    saturation: float,
    max_flow: float,
) -> float:
    """Flow out of the mouth, ml/s: ``max_flow * clip((angle - threshold) / saturation, 0, 1)``.

    Parameters
    ----------
    angle : float
        Bottle tilt, rad.
    fill : float
        Fraction of the initial liquid still in the bottle; none flows at 0 or below.
    threshold_full, threshold_empty : float
        Tilt at which a full and a nearly empty bottle start to pour, rad; the threshold
        moves linearly between them as the bottle empties.
    saturation : float
        Tilt beyond the threshold at which the flow saturates, rad.
    max_flow : float
        ml/s.
    """
    if fill <= 0.0:
        return 0.0
    threshold = threshold_full + (threshold_empty - threshold_full) * (1.0 - min(fill, 1.0))
    return max_flow * min(max((angle - threshold) / saturation, 0.0), 1.0)


@kernel
def ballistic(
    start: np.ndarray, velocity: tuple[float, float, float], z: float, gravity: float
) -> tuple[float, float, float]:
    """Point where a free fall from ``start`` (m) at ``velocity`` (m/s) crosses height ``z``.

    The later root of ``start_z + v_z t - g t^2 / 2 = z``; a start below ``z`` counts as
    at ``z`` (the point is then straight below or at the start).
    """
    drop = max(start[2] - z, 0.0)
    vz = velocity[2]
    t = (vz + math.sqrt(vz * vz + 2.0 * gravity * drop)) / gravity
    return (start[0] + velocity[0] * t, start[1] + velocity[1] * t, z)


@kernel
def landing(
    bottle: np.ndarray,
    height: float,
    exit_speed: float,
    gravity: float,
    containers: np.ndarray,
    mouth: np.ndarray,
    point: np.ndarray,
) -> int:
    """Where liquid leaving the bottle now would land.

    The stream leaves the mouth along the bottle's axis at ``exit_speed`` and falls
    freely; it lands in the first container whose rim plane it crosses inside the rim; a
    mouth at or below a rim and inside it pours into that container; else it falls on
    the table (``z = 0``).

    Parameters
    ----------
    bottle : numpy.ndarray, shape (7,)
        Pose of the bottle frame (base centre, z along the axis).
    height : float
        Height of the mouth above the bottle's base, m.
    exit_speed : float
        m/s.
    gravity : float
        m/s^2.
    containers : numpy.ndarray, shape (n, 4)
        Rim height, x, y and rim radius, m, of each container, highest rim first
        (``container_rows`` of ``tasks._liquid``).
    mouth, point : numpy.ndarray, shape (3,)
        Written: the mouth and the landing point, m, base frame.

    Returns
    -------
    int
        The row of the container the stream lands in, -1 for the table.
    """
    axis = axis_z(_quat(bottle))
    for j in range(3):
        mouth[j] = bottle[j] + height * axis[j]
    velocity = (exit_speed * axis[0], exit_speed * axis[1], exit_speed * axis[2])
    for row in range(containers.shape[0]):
        rim, cx, cy = containers[row, 0], containers[row, 1], containers[row, 2]
        radius = containers[row, 3]
        if mouth[2] <= rim:
            dx, dy = mouth[0] - cx, mouth[1] - cy
            if math.sqrt(dx * dx + dy * dy) < radius:
                for j in range(3):
                    point[j] = mouth[j]
                return row
            continue
        x, y, z = ballistic(mouth, velocity, rim, gravity)
        dx, dy = x - cx, y - cy
        if math.sqrt(dx * dx + dy * dy) < radius:
            point[0], point[1], point[2] = x, y, z
            return row
    point[0], point[1], point[2] = ballistic(mouth, velocity, 0.0, gravity)
    return -1


@kernel
def pour(state: np.ndarray, params: np.ndarray, bottle: np.ndarray, dt: float) -> None:
    """Pour for ``dt`` s from the bottle at ``bottle`` (7,): the liquid and the stream.

    The volume is the flow at the bottle's tilt and fill times ``dt``, at most what is
    left; it goes to where :func:`landing` says.
    """
    s = state[0]
    p = params[0]
    liquid = s["liquid"]
    in_bottle = liquid[0]
    flow = pour_flow(
        tilt(_quat(bottle)),
        in_bottle / p["liquid"],
        p["threshold_full"],
        p["threshold_empty"],
        p["saturation"],
        p["max_flow"],
    )
    volume = min(flow * dt, in_bottle)
    if volume <= 0.0:
        s["stream"] = NO_STREAM
        return
    row = landing(
        bottle,
        p["height"],
        p["exit_speed"],
        p["gravity"],
        p["containers"],
        s["mouth"],
        s["landing"],
    )
    target = TARGET_TABLE if row < 0 else p["targets"][row]
    s["stream"] = target
    liquid[0] = max(in_bottle - volume, 0.0)
    liquid[1] += volume
    if target == TARGET_BOWL:
        liquid[2] += volume
    elif target == TARGET_CUP:
        liquid[3] += volume
    else:
        liquid[4] += volume


# --- subtasks --------------------------------------------------------------------------------


@kernel
def pour_needed(params: np.ndarray) -> float:
    """Liquid the bowl must hold to finish the pour, ml (less a rounding margin)."""
    p = params[0]
    return p["pour_target"] * p["liquid"] - 1e-9


@kernel
def placed_on(params: np.ndarray, bottle: np.ndarray) -> bool:
    """Whether the bottle at ``bottle`` (7,) stands upright on the table on its home spot.

    Within ``place_distance`` of the spot horizontally, its base within
    ``resting_height`` of the table, tilted at most ``upright``.
    """
    p = params[0]
    home = p["home"]
    dx, dy = bottle[0] - home[0], bottle[1] - home[1]
    return (
        math.sqrt(dx * dx + dy * dy) <= p["place_distance"]
        and abs(bottle[2]) <= p["resting_height"]
        and tilt(_quat(bottle)) <= p["upright"]
    )


@kernel
def advance_task(state: np.ndarray, params: np.ndarray, bottle: np.ndarray, dt: float) -> None:
    """Pour for ``dt`` s from the bottle at ``bottle`` (7,), then update the subtasks.

    The current subtask is done once its condition (``params["conditions"]``) holds:
    :data:`COND_GRASPED` once the bottle is grasped, :data:`COND_POURED_INTO` once the
    bowl holds :func:`pour_needed`, :data:`COND_PLACED_ON` once the released bottle is
    :func:`placed_on` its spot; every subtask but the last then moves on to the next.
    """
    pour(state, params, bottle, dt)
    s = state[0]
    p = params[0]
    done = s["done"]
    subtask = s["subtask"]
    if done[subtask]:
        return
    code = p["conditions"][subtask]
    if code == COND_GRASPED:
        met = s["grasped"]
    elif code == COND_POURED_INTO:
        met = s["liquid"][2] >= pour_needed(params)
    else:
        met = not s["grasped"] and placed_on(params, bottle)
    if met:
        done[subtask] = 1
        if subtask < p["n_subtasks"] - 1:
            s["subtask"] = subtask + 1


@kernel
def lost(state: np.ndarray, params: np.ndarray) -> bool:
    """Whether the task can no longer succeed: a failure of the current subtask holds.

    :data:`FAIL_LOST`: the bowl and the bottle together hold less than
    :func:`pour_needed` (the rest went into the cup or on the table);
    :data:`FAIL_SPILL`: more than ``spill_limit`` ml is on the table.
    """
    s = state[0]
    p = params[0]
    failures = p["failures"][s["subtask"]]
    liquid = s["liquid"]
    if failures & FAIL_LOST and liquid[2] + liquid[0] < pour_needed(params):
        return True
    return bool(failures & FAIL_SPILL) and liquid[4] > p["spill_limit"]
