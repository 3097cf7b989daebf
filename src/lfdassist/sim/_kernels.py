"""The kinematic world's step as compiled kernels: the gripper, the hand, a carried bottle.

The whole step of :class:`lfdassist.sim.KinematicWorld` is one kernel, for every loop
that runs the kinematic world (the world's own :meth:`~lfdassist.sim.KinematicWorld.step`
and the compiled study loop)::

    kinematic_step(world, world_params, gripper, gripper_params, task, task_params,
                   twist, command) -> int

- ``world``: shape (1,), dtype :data:`KINEMATIC_STATE` (time, end effector, bottle, the
  bottle in the hand frame while held); ``world_params``: :data:`KINEMATIC_PARAMS`
  (:func:`kinematic_params`);
- ``gripper``: :data:`GRIPPER_STATE` (the opening); ``gripper_params``:
  :data:`GRIPPER_PARAMS`;
- ``task``, ``task_params``: the task's records (:mod:`lfdassist.tasks.kernels`);
- ``twist``: shape (6,), ``(vx, vy, vz, wx, wy, wz)``, m/s and rad/s, base frame;
  ``command``: the finger command in ``[-1, 1]``, positive closes;
- returns :data:`STEP_OK`, or an error code (and then nothing changed): :data:`BAD_TWIST`
  or :data:`BAD_GRIPPER`.

It does what :meth:`lfdassist.sim.TaskWorld.step` does for the MuJoCo world, in the same
order: check the command; where closing fingers would meet the bottle
(:func:`lfdassist.tasks.kernels.grasp_stop`); the fingers (:func:`gripper_step`); grasp
or release (:func:`lfdassist.tasks.kernels.update_grasp`, then :func:`attach` or
:func:`release`); the motion (:func:`move`); the time; the task
(:func:`lfdassist.tasks.kernels.advance_task`).

Poses are arrays, shape (7,): position, m, base frame, then the unit quaternion
``(qx, qy, qz, qw)``. The kernels allocate nothing (``lfdassist._compile.kernel``); with
``NUMBA_DISABLE_JIT=1`` they run as plain Python. The module is imported on first use.
"""

from __future__ import annotations

import math

import numpy as np

from lfdassist._compile import kernel
from lfdassist.spatial.kernels import qconj, qexp, qmul, qrotate
from lfdassist.tasks.kernels import (
    EVENT_GRASP,
    EVENT_RELEASE,
    advance_task,
    grasp_stop,
    tilt,
    update_grasp,
)

__all__ = [
    "BAD_GRIPPER",
    "BAD_TWIST",
    "GRIPPER_PARAMS",
    "GRIPPER_STATE",
    "KINEMATIC_PARAMS",
    "KINEMATIC_STATE",
    "STEP_OK",
    "attach",
    "fingers",
    "gripper_step",
    "kinematic_step",
    "move",
    "release",
    "settle",
    "store_pose",
]

STEP_OK = 0
BAD_TWIST = 1
"""The twist was not six finite numbers whose squares have a finite sum: nothing happened."""
BAD_GRIPPER = 2
"""The finger command was not a finite number in ``[-1, 1]``: nothing happened."""

KINEMATIC_STATE = np.dtype(
    [
        ("t", np.float64),
        ("ee", np.float64, (7,)),
        ("bottle", np.float64, (7,)),
        ("held", np.float64, (7,)),
        ("holding", np.bool_),
    ]
)
"""The kinematic world's state: the time since reset, s; the end-effector and the bottle
poses, (7,); while ``holding``, the bottle's pose in the end-effector frame, (7,)."""

KINEMATIC_PARAMS = np.dtype(
    [
        ("dt", np.float64),
        ("reach", np.float64),
        ("shoulder", np.float64),
        ("pad_clearance", np.float64),
        ("topple", np.float64),
        ("radius", np.float64),
    ]
)
"""The kinematic world's constants: the control period, s; the largest distance of the
end-effector origin from the shoulder (at height ``shoulder`` above the base), m; its
lowest height above the table, m; the tilt beyond which a released bottle falls on its
side, rad; the bottle's radius, m."""

GRIPPER_STATE = np.dtype([("opening", np.float64)])
"""The gripper's state: the distance between the finger pads, m."""

GRIPPER_PARAMS = np.dtype(
    [("closing_time", np.float64), ("min_opening", np.float64), ("max_opening", np.float64)]
)
"""The gripper's constants: the time from open to closed at full command, s, and the
openings when fully closed and fully open, m."""


@kernel
def _store_pose(
    pose: np.ndarray, x: float, y: float, z: float, q: tuple[float, float, float, float]
) -> None:
    """Write a position and the normalised quaternion ``q`` into ``pose`` (7,)."""
    qx, qy, qz, qw = q
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    pose[0], pose[1], pose[2] = x, y, z
    pose[3], pose[4], pose[5], pose[6] = qx / norm, qy / norm, qz / norm, qw / norm


@kernel
def gripper_step(
    gripper: np.ndarray, params: np.ndarray, command: float, dt: float, stop_at: float
) -> bool:
    """Move the fingers for ``dt`` s at a speed proportional to ``command``.

    Parameters
    ----------
    gripper : numpy.ndarray, shape (1,), dtype GRIPPER_STATE
    params : numpy.ndarray, shape (1,), dtype GRIPPER_PARAMS
    command : float
        In ``[-1, 1]``, positive closes; 0 holds. Full command moves from open to closed
        in ``closing_time``.
    dt : float
        s.
    stop_at : float
        Opening, m, at which closing is blocked (an object between the fingers); NaN for
        none.

    Returns
    -------
    bool
        Whether closing was stopped at ``stop_at`` during this step.
    """
    g = gripper[0]
    p = params[0]
    lowest, highest = p["min_opening"], p["max_opening"]
    speed = (highest - lowest) / p["closing_time"]
    opening = g["opening"]
    target = opening - command * speed * dt
    floor = lowest
    blocked = False
    if not math.isnan(stop_at) and command > 0 and opening >= stop_at - 1e-9:
        floor = max(floor, stop_at)
        blocked = target <= stop_at
    g["opening"] = min(max(target, floor), highest)
    return blocked


@kernel
def move(world: np.ndarray, params: np.ndarray, twist: np.ndarray) -> None:
    """Move the end effector (and a held bottle) for one period under ``twist`` (6,).

    ``p += v dt``, ``q <- exp(w dt / 2) q``; then the position is pulled back onto the
    sphere of radius ``reach`` about the shoulder if it left it, and up to
    ``pad_clearance`` above the table. A held bottle keeps its pose in the hand frame; if
    that puts its base below the table, hand and bottle are lifted until it stands on it.
    """
    s = world[0]
    p = params[0]
    dt = p["dt"]
    ee = s["ee"]
    half = 0.5 * dt
    turn = qexp((half * twist[3], half * twist[4], half * twist[5]))
    q = qmul(turn, (ee[3], ee[4], ee[5], ee[6]))
    x, y, z = ee[0] + dt * twist[0], ee[1] + dt * twist[1], ee[2] + dt * twist[2]
    _store_pose(ee, x, y, z, q)
    shoulder, reach = p["shoulder"], p["reach"]
    dz = z - shoulder
    dist = math.sqrt(x * x + y * y + dz * dz)
    if dist > reach:
        scale = reach / dist
        x, y, z = x * scale, y * scale, shoulder + dz * scale
    z = max(z, p["pad_clearance"])
    # Stored as a new pose: the quaternion normalised once more. Only its last bit can
    # change, but the DMP trials amplify it, and the study's results come from these bits.
    _store_pose(ee, x, y, z, (ee[3], ee[4], ee[5], ee[6]))
    if s["holding"]:
        q = (ee[3], ee[4], ee[5], ee[6])
        held = s["held"]
        rx, ry, rz = qrotate(q, (held[0], held[1], held[2]))
        bx, by, bz = x + rx, y + ry, z + rz
        if bz < 0.0:
            ee[2] = z - bz
            bz = 0.0
        bq = qmul(q, (held[3], held[4], held[5], held[6]))
        _store_pose(s["bottle"], bx, by, bz, bq)


@kernel
def attach(world: np.ndarray) -> None:
    """The fingers closed on the bottle: from now on it keeps its pose in the hand frame."""
    s = world[0]
    ee, bottle = s["ee"], s["bottle"]
    inverse = qconj((ee[3], ee[4], ee[5], ee[6]))
    x, y, z = qrotate(inverse, (bottle[0] - ee[0], bottle[1] - ee[1], bottle[2] - ee[2]))
    _store_pose(s["held"], x, y, z, qmul(inverse, (bottle[3], bottle[4], bottle[5], bottle[6])))
    s["holding"] = True


@kernel
def release(world: np.ndarray, params: np.ndarray) -> None:
    """The fingers opened: the bottle drops straight onto the table.

    It stands upright there, keeping its heading, if it was tilted at most ``topple``;
    else it lies on its side (its axis horizontal, at height ``radius``).
    """
    s = world[0]
    s["holding"] = False
    bottle = s["bottle"]
    q = (bottle[3], bottle[4], bottle[5], bottle[6])
    heading = qrotate(q, (1.0, 0.0, 0.0))
    upright = qexp((0.0, 0.0, 0.5 * math.atan2(heading[1], heading[0])))
    if tilt(q) <= params[0]["topple"]:
        _store_pose(bottle, bottle[0], bottle[1], 0.0, upright)
    else:
        side = qmul(upright, qexp((0.0, 0.25 * math.pi, 0.0)))
        _store_pose(bottle, bottle[0], bottle[1], params[0]["radius"], side)


@kernel
def fingers(
    world: np.ndarray,
    gripper: np.ndarray,
    gripper_params: np.ndarray,
    task: np.ndarray,
    task_params: np.ndarray,
    command: float,
    dt: float,
) -> int:
    """The fingers' part of a step, before the motion; the task's grasp event code.

    Where closing fingers would meet the bottle (:func:`lfdassist.tasks.kernels.grasp_stop`
    at the poses in ``world``), the fingers (:func:`gripper_step`), then grasp or release
    (:func:`lfdassist.tasks.kernels.update_grasp`). Both worlds' steps begin with it.
    """
    s = world[0]
    stop = grasp_stop(task, task_params, s["ee"], s["bottle"])
    blocked = gripper_step(gripper, gripper_params, command, dt, stop)
    return update_grasp(task, task_params, blocked, gripper[0]["opening"])


@kernel
def store_pose(field: np.ndarray, position: np.ndarray, wxyz: np.ndarray) -> None:
    """Write a position and a ``(w, x, y, z)`` quaternion (MuJoCo's order) into a pose field.

    ``field`` shape (7,) gets the position and ``(x, y, z, w)``, normalised as
    :func:`lfdassist.spatial.pose_from_floats` normalises.
    """
    w, x, y, z = wxyz[0], wxyz[1], wxyz[2], wxyz[3]
    norm = math.sqrt(((x * x + y * y) + z * z) + w * w)
    for j in range(3):
        field[j] = position[j]
    field[3] = x / norm
    field[4] = y / norm
    field[5] = z / norm
    field[6] = w / norm


@kernel
def settle(
    world: np.ndarray,
    task: np.ndarray,
    task_params: np.ndarray,
    ee_position: np.ndarray,
    ee_wxyz: np.ndarray,
    bottle_position: np.ndarray,
    bottle_wxyz: np.ndarray,
    t: float,
    dt: float,
) -> None:
    """The end of a step of a world that moved the arm itself (MuJoCo): poses, time, task.

    Stores the end effector's and the bottle's poses (MuJoCo's ``(w, x, y, z)``
    quaternions) and the time ``t`` (s) in ``world``, then advances the task by ``dt``
    (:func:`lfdassist.tasks.kernels.advance_task`), as :func:`kinematic_step` ends.
    """
    s = world[0]
    store_pose(s["ee"], ee_position, ee_wxyz)
    store_pose(s["bottle"], bottle_position, bottle_wxyz)
    s["t"] = t
    advance_task(task, task_params, s["bottle"], dt)


@kernel
def kinematic_step(
    world: np.ndarray,
    world_params: np.ndarray,
    gripper: np.ndarray,
    gripper_params: np.ndarray,
    task: np.ndarray,
    task_params: np.ndarray,
    twist: np.ndarray,
    command: float,
) -> int:
    """One control period of the kinematic world and its task (see the module docstring).

    Returns
    -------
    int
        :data:`STEP_OK`, :data:`BAD_TWIST` or :data:`BAD_GRIPPER`.
    """
    # Finite squares keep every pose the motion makes finite.
    square = 0.0
    for j in range(6):
        square += twist[j] * twist[j]
    if not math.isfinite(square):
        return BAD_TWIST
    if not (math.isfinite(command) and abs(command) <= 1.0 + 1e-9):
        return BAD_GRIPPER
    command = min(max(command, -1.0), 1.0)
    s = world[0]
    dt = world_params[0]["dt"]
    event = fingers(world, gripper, gripper_params, task, task_params, command, dt)
    if event == EVENT_GRASP:
        attach(world)
    elif event == EVENT_RELEASE:
        release(world, world_params)
    move(world, world_params, twist)
    s["t"] += dt
    advance_task(task, task_params, s["bottle"], dt)
    return STEP_OK
