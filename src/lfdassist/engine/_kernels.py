"""The compiled closed loop of a trial: simulated user, joystick, controller, kinematic world.

Every function here is compiled by numba (``cache=True``) and mirrors, operation for
operation and in the same order, the Python code it stands for, so that a compiled trial
gives the same log bit for bit (``tests/test_engine.py``):

- the user: :class:`lfdassist.users.SimulatedUser` (``act`` and what it calls; its noise
  from the same ``numpy.random.Generator``, drawn in the same order);
- the joystick: :class:`lfdassist.joystick.KinovaJoystick`;
- the controller: :class:`lfdassist.assist.DMPController` (its batched DMP step, belief
  update and blend are the kernels of ``lfdassist.dmp``, ``lfdassist.predict`` and
  ``lfdassist.assist``, called here), :class:`lfdassist.assist.HindsightController` (its
  predictor's update and its action, the same way) or direct control;
- the world: :class:`lfdassist.sim.KinematicWorld` with its
  :class:`lfdassist.tasks.TaskEpisode` (gripper, grasp, liquid, subtasks);
- the loop: :func:`lfdassist.episode.run_episode`, one log row per step.

What happens a few times per trial stays in Python (``lfdassist.engine._episode``): the
plan of a subtask, a controller's reset and the restart of its movements after a pause.
:func:`advance` returns to Python with an event code when one is due, and is called again
to go on from where it stopped (``I[STAGE]``).

State lives in arrays: ``F`` (floats) and ``I`` (integers), indexed by the constants below.
Dot products of vectors are what NumPy's ``dot`` and ``@`` give in the Python code (the
fused chain of OpenBLAS's ``ddot``, or BLAS itself: :func:`_dot3`); the C library's
``atan2``, ``acos``, ``asin`` and ``exp`` are the ones the Python code calls through
:mod:`math`. Arrays are passed whole and indexed, not sliced, and every function is
compiled without numba's reference counting (``lfdassist._compile.kernel``): none
allocates.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from lfdassist._compile import kernel
from lfdassist.assist.kernels import dmp_advance_phase, dmp_step, hindsight_act
from lfdassist.joystick.kernels import read_joystick
from lfdassist.predict.kernels import hindsight_update_into
from lfdassist.spatial.kernels import qexp as _qexp
from lfdassist.spatial.kernels import qmul as _mul
from lfdassist.users.kernels import DONE as USER_DONE
from lfdassist.users.kernels import ERROR_SEEN, user_act

__all__ = ["advance", "probe_dot", "world_step"]


@intrinsic
def _fma_intrinsic(typingctx, a, b, c):  # type: ignore[no-untyped-def]
    """``a * b + c`` rounded once (LLVM's ``llvm.fma.f64``)."""
    del typingctx, a, b, c
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()] * 3)
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.fma.f64")
        return builder.call(fn, args)

    return sig, codegen


_fma: Callable[[float, float, float], float] = _fma_intrinsic  # type: ignore[assignment]


# --- float state F ---------------------------------------------------------------------------
T = 0
EE = 1  # 7: end-effector position, quaternion
BOTTLE = 8  # 7
HELD = 15  # 7: the bottle in the hand frame while held
LAST_EE = 22  # 7: the end effector before the last step
OPENING = 29
LIQUID = 30  # 5: in_bottle, poured, in_bowl, in_cup, spilled
MOUTH = 35  # 3: the last stream's mouth
POINT = 38  # 3: and landing point
IDLE_SINCE = 54
AXES = 64  # 3: this step's deflection
CLOSURE = 67
N_FLOAT = 77

# --- integer state I -------------------------------------------------------------------------
GRASPED = 0
HELD_FLAG = 1
SUBTASK = 2
DONE = 3  # 3
STREAM = 6  # -1 none, else a target code
LOOP_SUBTASK = 20
HAS_IDLE = 21
STAGE = 22
ROWS = 23
TOP = 27
BUTTON = 29
ACTION = 30
ERROR = 32
HAS_LAST_EE = 33
N_INT = 36

# --- world and loop constants W --------------------------------------------------------------
W_DT = 0
W_MAX_TIME = 1
W_REPLAN = 2
W_RADIUS = 3
W_HEIGHT = 4
W_LIQUID = 5
W_HOME = 6  # 7: the bottle's place
W_GRASP_RADIAL = 13
W_GRASP_LOW = 14
W_GRASP_HIGH = 15
W_GRASP_ANGLE = 16
W_RELEASE = 17
W_PLACE = 18
W_UPRIGHT = 19
W_RESTING = 20
W_THRESHOLD_FULL = 21
W_THRESHOLD_EMPTY = 22
W_SATURATION = 23
W_MAX_FLOW = 24
W_EXIT_SPEED = 25
W_POUR_TARGET = 26
W_CLOSING_TIME = 27
W_MAX_OPENING = 28
W_MIN_OPENING = 29
W_REACH = 30
W_D1 = 31
W_PAD = 32
W_TOPPLE = 33
W_OPEN = 34
W_LINEAR = 35
W_ANGULAR = 36
W_GRAVITY = 37
N_W = 38

# --- controller constants C and CI -----------------------------------------------------------
C_BLEND_MARGIN = 0
N_C = 1
CI_KIND = 0
CI_BLEND_POLICY = 1
CI_FIX_MAGNITUDE = 2
N_CI = 3
KIND_DIRECT = 0
KIND_DMP = 1
KIND_HINDSIGHT = 2

# --- codes -----------------------------------------------------------------------------------
EV_END = 0
EV_SUBTASK = 1
EV_REPLAN = 2
EV_RESTART = 3
EV_ERROR = 4
ERR_TWIST = 1
ERR_SEEN = 2
ERR_POSE = 3
ERR_ROWS = 4
ERR_BELIEF = 5
TARGET_TABLE = 0

# --- log columns -----------------------------------------------------------------------------
L_T = 0
L_POSE = 1  # 7
L_TWIST = 8  # 6
L_CLOSURE = 14
L_GRIPPER_CMD = 15
L_DEFLECTION = 16
L_CMD = 17  # 6
L_ASSIST = 23  # 6
L_EXEC = 29  # 6
L_ALPHA = 35
L_BELIEF = 36  # 6 slots, candidate order
L_IN_BOWL = 42
L_SPILLED = 43
N_LOG = 44
LI_GOAL = 0
LI_SUBTASK = 1
LI_MODE = 2
LI_SWITCHED = 3
LI_STATE = 4
N_LOG_INT = 5

_SMALL = 1e-12
_EPS = float(np.finfo(float).eps)


# --- scalars and quaternions, as lfdassist.spatial's float paths -----------------------------


@kernel
def _pymax(a: float, b: float) -> float:
    """Python's ``max(a, b)``: ``a`` unless ``b > a``."""
    return b if b > a else a


@kernel
def _pymin(a: float, b: float) -> float:
    """Python's ``min(a, b)``: ``a`` unless ``b < a``."""
    return b if b < a else a


@kernel
def _clip(x: float, lo: float, hi: float) -> float:
    """``lfdassist._validation.clip_float`` (``lo <= hi``)."""
    y = lo if x < lo else x
    return hi if y > hi else y


@kernel
def _conj(q):  # type: ignore[no-untyped-def]
    return (-q[0], -q[1], -q[2], q[3])


@kernel
def _rotate(q, v):  # type: ignore[no-untyped-def]
    ux, uy, uz, w = q
    vx, vy, vz = v
    tx = 2.0 * (uy * vz - uz * vy)
    ty = 2.0 * (uz * vx - ux * vz)
    tz = 2.0 * (ux * vy - uy * vx)
    return (
        vx + w * tx + (uy * tz - uz * ty),
        vy + w * ty + (uz * tx - ux * tz),
        vz + w * tz + (ux * ty - uy * tx),
    )


@kernel
def _log(q):  # type: ignore[no-untyped-def]
    sign = -1.0 if q[3] < 0.0 else 1.0
    x, y, z, w = q[0] * sign, q[1] * sign, q[2] * sign, q[3] * sign
    vn = math.sqrt(x * x + y * y + z * z)
    if vn > _SMALL:
        factor = math.atan2(vn, w) / vn
        return (x * factor, y * factor, z * factor)
    return (x, y, z)


@kernel
def _get_q(a: np.ndarray, i: int):  # type: ignore[no-untyped-def]
    return (a[i], a[i + 1], a[i + 2], a[i + 3])


@kernel
def _get_p(a: np.ndarray, i: int):  # type: ignore[no-untyped-def]
    return (a[i], a[i + 1], a[i + 2])


@kernel
def _set_pose(F: np.ndarray, I: np.ndarray, i: int, x: float, y: float, z: float, q) -> None:  # type: ignore[no-untyped-def]
    """``spatial._pose._pose``: store a position and the normalised quaternion at ``F[i:]``."""
    qx, qy, qz, qw = q
    norm = math.sqrt(((qx * qx + qy * qy) + qz * qz) + qw * qw)
    if not (1e-9 <= norm < math.inf and math.isfinite(x + y + z)):
        I[ERROR] = ERR_POSE
    F[i] = x
    F[i + 1] = y
    F[i + 2] = z
    F[i + 3] = qx / norm
    F[i + 4] = qy / norm
    F[i + 5] = qz / norm
    F[i + 6] = qw / norm


@kernel
def _dot3(S: np.ndarray, a, b) -> float:  # type: ignore[no-untyped-def]
    """``numpy.dot`` of two 3-vectors, as NumPy's BLAS computes it on this machine.

    ``S[2, 0] == 1``: the chain of fused multiply-adds that BLAS's ``ddot`` is on CPUs
    with FMA (checked against ``numpy.dot`` when a trial starts, ``_episode._dot_mode``);
    otherwise the BLAS call itself, through the scratch rows ``S[0]`` and ``S[1]``.
    """
    if S[2, 0] == 1.0:
        return _fma(a[2], b[2], _fma(a[1], b[1], a[0] * b[0]))
    S[0, 0], S[0, 1], S[0, 2] = a
    S[1, 0], S[1, 1], S[1, 2] = b
    return float(np.dot(S[0], S[1]))


@kernel
def _norm3(S: np.ndarray, a) -> float:  # type: ignore[no-untyped-def]
    """``numpy.linalg.norm`` of a 3-vector: the root of its dot product."""
    return math.sqrt(_dot3(S, a, a))


@kernel
def _norm2(S: np.ndarray, x: float, y: float) -> float:
    """``numpy.linalg.norm`` of a 2-vector (see :func:`_dot3`)."""
    if S[2, 0] == 1.0:
        return math.sqrt(_fma(y, y, x * x))
    S[0, 0] = x
    S[0, 1] = y
    return math.sqrt(np.dot(S[0, :2], S[0, :2]))


@kernel
def probe_dot(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """The fused chain of :func:`_dot3` for each row pair of ``a`` and ``b`` (n, 2 or 3)."""
    for i in range(a.shape[0]):
        if a.shape[1] == 2:
            out[i] = _fma(a[i, 1], b[i, 1], a[i, 0] * b[i, 0])
        else:
            out[i] = _fma(a[i, 2], b[i, 2], _fma(a[i, 1], b[i, 1], a[i, 0] * b[i, 0]))


@kernel
def _axis_z(q):  # type: ignore[no-untyped-def]
    """``tasks._axes.frame_axis(q, 2)``."""
    x, y, z, w = q
    return (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))


@kernel
def _axis_x(q):  # type: ignore[no-untyped-def]
    """``tasks._axes.frame_axis(q, 0)``."""
    x, y, z, w = q
    return (1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y))


@kernel
def _tilt(q) -> float:  # type: ignore[no-untyped-def]
    """``tasks.bottle_tilt``."""
    x, y = q[0], q[1]
    return math.acos(_clip(1 - 2 * (x * x + y * y), -1.0, 1.0))


# --- the kinematic world and the task --------------------------------------------------------


@kernel
def _grasp_fits(F: np.ndarray, W: np.ndarray, S: np.ndarray) -> bool:
    """``tasks.grasp_fits`` of the end effector and the bottle now."""
    axis = _axis_z(_get_q(F, BOTTLE + 3))
    rel = (F[EE] - F[BOTTLE], F[EE + 1] - F[BOTTLE + 1], F[EE + 2] - F[BOTTLE + 2])
    along = _dot3(S, rel, axis)
    off = (rel[0] - along * axis[0], rel[1] - along * axis[1], rel[2] - along * axis[2])
    radial = _norm3(S, off)
    closing = _axis_x(_get_q(F, EE + 3))
    off_plane = math.asin(_clip(abs(_dot3(S, closing, axis)), 0.0, 1.0))
    height = W[W_HEIGHT]
    return (
        radial <= W[W_GRASP_RADIAL]
        and W[W_GRASP_LOW] * height <= along <= W[W_GRASP_HIGH] * height
        and off_plane <= W[W_GRASP_ANGLE]
    )


@kernel
def _move(F: np.ndarray, I: np.ndarray, W: np.ndarray, v: np.ndarray, S: np.ndarray) -> None:
    """``KinematicWorld._move``: integrate the twist, keep in reach, carry the bottle."""
    dt = W[W_DT]
    half = 0.5 * dt
    turn = _qexp((half * v[3], half * v[4], half * v[5]))
    quat = _mul(turn, _get_q(F, EE + 3))
    # integrate_twist's Pose, normalised
    _set_pose(F, I, EE, F[EE] + dt * v[0], F[EE + 1] + dt * v[1], F[EE + 2] + dt * v[2], quat)
    x, y, z = F[EE], F[EE + 1], F[EE + 2]
    quat = _get_q(F, EE + 3)
    d1 = W[W_D1]
    reach = (x - 0.0, y - 0.0, z - d1)
    dist = _norm3(S, reach)
    if dist > W[W_REACH]:
        s = W[W_REACH] / dist
        x, y, z = 0.0 + reach[0] * s, 0.0 + reach[1] * s, d1 + reach[2] * s
    z = _pymax(z, W[W_PAD])
    _set_pose(F, I, EE, x, y, z, quat)
    if I[HELD_FLAG]:
        q = _get_q(F, EE + 3)
        rx, ry, rz = _rotate(q, _get_p(F, HELD))
        px, py, pz = F[EE], F[EE + 1], F[EE + 2]
        _set_pose(F, I, BOTTLE, px + rx, py + ry, pz + rz, _mul(q, _get_q(F, HELD + 3)))
        below = _pymin(F[BOTTLE + 2], 0.0)
        if below < 0.0:
            _set_pose(F, I, EE, x + 0.0, y + 0.0, z + -below, quat)
            bq = _get_q(F, BOTTLE + 3)
            bx, by, bz = F[BOTTLE], F[BOTTLE + 1], F[BOTTLE + 2]
            _set_pose(F, I, BOTTLE, bx + 0.0, by + 0.0, bz + -below, bq)


@kernel
def _attach(F: np.ndarray, I: np.ndarray) -> None:
    """``KinematicWorld._attach``: the bottle relative to the hand."""
    inv = _conj(_get_q(F, EE + 3))
    x, y, z = _rotate(
        inv, (F[BOTTLE] - F[EE], F[BOTTLE + 1] - F[EE + 1], F[BOTTLE + 2] - F[EE + 2])
    )
    _set_pose(F, I, HELD, x, y, z, _mul(inv, _get_q(F, BOTTLE + 3)))
    I[HELD_FLAG] = 1


@kernel
def _release(F: np.ndarray, I: np.ndarray, W: np.ndarray) -> None:
    """``KinematicWorld._release``: the bottle drops onto the table, upright or on its side."""
    I[HELD_FLAG] = 0
    q = _get_q(F, BOTTLE + 3)
    heading = _rotate(q, (1.0, 0.0, 0.0))
    yaw = math.atan2(heading[1], heading[0])
    upright = _qexp((0.0, 0.0, 0.5 * yaw))
    px, py = F[BOTTLE], F[BOTTLE + 1]
    if _tilt(q) <= W[W_TOPPLE]:
        _set_pose(F, I, BOTTLE, px, py, 0.0, upright)
    else:
        side = _mul(upright, _qexp((0.0, np.pi / 4.0, 0.0)))
        _set_pose(F, I, BOTTLE, px, py, W[W_RADIUS], side)


@kernel
def _ballistic(mouth, velocity, z: float, gravity: float):  # type: ignore[no-untyped-def]
    """``tasks._liquid._ballistic``."""
    drop = _pymax(mouth[2] - z, 0.0)
    vz = velocity[2]
    t = (vz + np.sqrt(vz * vz + 2.0 * gravity * drop)) / gravity
    return (mouth[0] + velocity[0] * t, mouth[1] + velocity[1] * t, z)


@kernel
def _pour(F: np.ndarray, I: np.ndarray, W: np.ndarray, boxes: np.ndarray, S: np.ndarray) -> None:
    """``TaskEpisode._pour`` with ``PourModel.flow`` and ``PourModel.landing``.

    ``boxes`` rows: height, x, y, radius, target code, highest rim first.
    """
    liquid = W[W_LIQUID]
    in_bottle = F[LIQUID]
    fill = in_bottle / liquid
    q = _get_q(F, BOTTLE + 3)
    tilt = _tilt(q)
    flow = 0.0
    if fill > 0.0:
        full, empty = W[W_THRESHOLD_FULL], W[W_THRESHOLD_EMPTY]
        threshold = full + (empty - full) * (1.0 - _pymin(fill, 1.0))
        flow = W[W_MAX_FLOW] * _clip((tilt - threshold) / W[W_SATURATION], 0.0, 1.0)
    volume = _pymin(flow * W[W_DT], in_bottle)
    if volume <= 0.0:
        I[STREAM] = -1
        return
    axis = _axis_z(q)
    height = W[W_HEIGHT]
    mouth = (
        F[BOTTLE] + height * axis[0],
        F[BOTTLE + 1] + height * axis[1],
        F[BOTTLE + 2] + height * axis[2],
    )
    speed = W[W_EXIT_SPEED]
    velocity = (speed * axis[0], speed * axis[1], speed * axis[2])
    target = TARGET_TABLE
    point = mouth
    found = False
    for b in range(boxes.shape[0]):
        rim, bx, by, radius = boxes[b, 0], boxes[b, 1], boxes[b, 2], boxes[b, 3]
        if mouth[2] <= rim:
            if _norm2(S, mouth[0] - bx, mouth[1] - by) < radius:
                target, point, found = int(boxes[b, 4]), mouth, True
                break
            continue
        landing = _ballistic(mouth, velocity, rim, W[W_GRAVITY])
        if _norm2(S, landing[0] - bx, landing[1] - by) < radius:
            target, point, found = int(boxes[b, 4]), landing, True
            break
    if not found:
        point = _ballistic(mouth, velocity, 0.0, W[W_GRAVITY])
    I[STREAM] = target
    F[MOUTH], F[MOUTH + 1], F[MOUTH + 2] = mouth
    F[POINT], F[POINT + 1], F[POINT + 2] = point
    # LiquidState: in_bottle, poured, in_bowl, in_cup, spilled (target codes 0, 1, 2)
    F[LIQUID] = _pymax(in_bottle - volume, 0.0)
    F[LIQUID + 1] = F[LIQUID + 1] + volume
    F[LIQUID + 2] = F[LIQUID + 2] + (volume if target == 2 else 0.0)
    F[LIQUID + 3] = F[LIQUID + 3] + (volume if target == 1 else 0.0)
    F[LIQUID + 4] = F[LIQUID + 4] + (volume if target == TARGET_TABLE else 0.0)


@kernel
def _pour_needed(W: np.ndarray) -> float:
    return W[W_POUR_TARGET] * W[W_LIQUID] - 1e-9


@kernel
def _advance_task(
    F: np.ndarray, I: np.ndarray, W: np.ndarray, boxes: np.ndarray, S: np.ndarray
) -> None:
    """``TaskEpisode.advance``: pour, then the subtasks' conditions."""
    _pour(F, I, W, boxes, S)
    sub = I[SUBTASK]
    if sub == 0 and I[GRASPED]:
        I[DONE] = 1
        I[SUBTASK] = 1
    elif sub == 1:
        if F[LIQUID + 2] >= _pour_needed(W):
            I[DONE + 1] = 1
            I[SUBTASK] = 2
    elif sub == 2 and not I[DONE + 2] and not I[GRASPED]:
        # placed_on the bottle's place
        horizontal = _norm2(S, F[BOTTLE] - W[W_HOME], F[BOTTLE + 1] - W[W_HOME + 1])
        if (
            horizontal <= W[W_PLACE]
            and abs(F[BOTTLE + 2]) <= W[W_RESTING]
            and _tilt(_get_q(F, BOTTLE + 3)) <= W[W_UPRIGHT]
        ):
            I[DONE + 2] = 1


@kernel
def lost(F: np.ndarray, I: np.ndarray, W: np.ndarray) -> bool:
    """``TaskEpisode.lost``."""
    return I[SUBTASK] == 1 and F[LIQUID + 2] + F[LIQUID] < _pour_needed(W)


@kernel
def _world_step(
    F: np.ndarray, I: np.ndarray, W: np.ndarray, boxes: np.ndarray,
    twist: np.ndarray, g: float, S: np.ndarray,
) -> None:  # fmt: skip
    """``TaskWorld.step`` of the kinematic world."""
    if not math.isfinite(twist[0] + twist[1] + twist[2] + twist[3] + twist[4] + twist[5]):
        I[ERROR] = ERR_TWIST
        return
    has_stop = bool(I[GRASPED]) or _grasp_fits(F, W, S)
    stop = 2.0 * W[W_RADIUS]
    # Gripper.step
    max_open, min_open = W[W_MAX_OPENING], W[W_MIN_OPENING]
    speed = (max_open - min_open) / W[W_CLOSING_TIME]
    opening = F[OPENING]
    target = opening - g * speed * W[W_DT]
    floor = min_open
    blocked = False
    if has_stop and g > 0 and opening >= stop - 1e-9:
        floor = _pymax(floor, stop)
        blocked = target <= stop
    opening = _pymin(_pymax(target, floor), max_open)
    F[OPENING] = opening
    # TaskEpisode.update_grasp
    if not I[GRASPED] and blocked:
        I[GRASPED] = 1
        _attach(F, I)
    elif I[GRASPED] and opening > 2.0 * W[W_RADIUS] + W[W_RELEASE]:
        I[GRASPED] = 0
        _release(F, I, W)
    for j in range(7):
        F[LAST_EE + j] = F[EE + j]
    I[HAS_LAST_EE] = 1
    _move(F, I, W, twist, S)
    F[T] += W[W_DT]
    _advance_task(F, I, W, boxes, S)


# --- the joystick and the controller ---------------------------------------------------------


@kernel
def _control(
    F: np.ndarray, I: np.ndarray, CI: np.ndarray, dt: float, D: tuple, P: tuple,
    SC: tuple, u: np.ndarray, top_a: np.ndarray, executed: np.ndarray, shown: np.ndarray,
    C: np.ndarray, H: tuple[np.ndarray, ...], HB: tuple[np.ndarray, ...],
) -> float:  # fmt: skip
    """The controller's step after its phase advanced: the controller's own kernels.

    ``D`` is the DMP controller's ``kernel_arrays()`` (stand-ins for the other kinds),
    ``P`` the pose arrays of its step (filled here), ``SC`` its scratch; ``HB`` the
    hindsight controller's belief arrays (log-belief, belief, assistance, scale).
    Fills ``top_a`` (the top goal's assistive command), ``executed``, ``shown`` (the
    belief logged) and ``I[TOP]``; returns alpha.
    """
    n = shown.size
    if CI[CI_KIND] == KIND_DIRECT:
        for j in range(6):
            top_a[j] = 0.0
            executed[j] = u[j]
        for g in range(n):
            shown[g] = 1.0 / n
        I[TOP] = 0
        return 0.0
    if CI[CI_KIND] == KIND_HINDSIGHT:
        alpha = _hindsight(F, I, C, CI, u, top_a, executed, P[0], P[1], H, HB)
        for g in range(n):
            shown[g] = HB[1][g]
        return alpha
    position, orientation = P[0], P[1]
    for j in range(3):
        position[j] = F[EE + j]
    for j in range(4):
        orientation[j] = F[EE + 3 + j]
    state, constants, skill, movement, goals, scale, all_axes = D
    alpha = dmp_step(
        state, constants, skill, movement, goals, P, scale, all_axes, u, dt, SC, executed
    )
    top = state[0]["top"]
    I[TOP] = top
    assistive, belief = goals[1], goals[5]
    for j in range(6):
        top_a[j] = assistive[top, j]
    for g in range(n):
        shown[g] = belief[g]
    return alpha


@kernel
def _hindsight(
    F: np.ndarray, I: np.ndarray, C: np.ndarray, CI: np.ndarray, u: np.ndarray,
    top_a: np.ndarray, executed: np.ndarray, position: np.ndarray, orientation: np.ndarray,
    H: tuple[np.ndarray, ...], HB: tuple[np.ndarray, ...],
) -> float:  # fmt: skip
    """``HindsightController.step`` (its predictor's compiled update, then its action).

    ``H``: the model's target positions, quaternions, valid and oriented flags, the
    constants, and scratch for the values, Q-values, chosen targets, the user's twist,
    the next position and the updated log-belief; ``HB``: log-belief, belief,
    assistance per goal and the command scale.
    """
    target_p, target_q, valid, oriented, params, value, qvalue, target, twist, x_next, upd = H
    log_belief, belief, assistance, scale_vec = HB
    for j in range(6):
        twist[j] = u[j] * scale_vec[j]
    for j in range(3):
        position[j] = F[EE + j]
    for j in range(4):
        orientation[j] = F[EE + 3 + j]
    if not hindsight_update_into(
        position, orientation, twist, target_p, target_q, valid, oriented, params,
        log_belief, value, qvalue, target, assistance, belief, x_next, upd,
    ):  # fmt: skip
        I[ERROR] = ERR_BELIEF
        return 0.0
    top = 0
    for g in range(1, belief.size):  # numpy.argmax: the first of equal tops
        if belief[g] > belief[top]:
            top = g
    I[TOP] = top
    return hindsight_act(
        belief, top, assistance, scale_vec, u, CI[CI_BLEND_POLICY] != 0,
        C[C_BLEND_MARGIN], CI[CI_FIX_MAGNITUDE] != 0, top_a, executed,
    )  # fmt: skip


@kernel
def advance(
    F: np.ndarray, I: np.ndarray, W: np.ndarray, boxes: np.ndarray,
    UA: tuple[np.ndarray, ...], rng: np.random.Generator,
    CI: np.ndarray, D: tuple, P: tuple, SC: tuple, C: np.ndarray,
    H: tuple[np.ndarray, ...], HB: tuple[np.ndarray, ...],
    J: np.ndarray, axes: np.ndarray,
    u: np.ndarray, top_a: np.ndarray, executed: np.ndarray, shown: np.ndarray,
    twist: np.ndarray, seen: np.ndarray, S: np.ndarray, LF: np.ndarray, LI: np.ndarray,
) -> int:  # fmt: skip
    """Run the loop of ``run_episode`` until the trial ends or Python has to act.

    Returns
    -------
    int
        ``EV_END`` (the trial is over), ``EV_SUBTASK`` (a subtask starts: plan it, give
        the user its plan with :func:`user_start` and reset the controller),
        ``EV_REPLAN`` (the user has been done for ``replan_after``: plan again),
        ``EV_RESTART`` (a pause ended the controller's movements: restart them from the
        pose now) or ``EV_ERROR`` (``I[ERROR]`` says what). Call again to go on.
    """
    dt = W[W_DT]
    while True:
        stage = I[STAGE]
        if stage == 0:
            success = I[DONE] != 0 and I[DONE + 1] != 0 and I[DONE + 2] != 0
            if success or not F[T] < W[W_MAX_TIME] or lost(F, I, W):
                return EV_END
            if I[SUBTASK] != I[LOOP_SUBTASK]:
                I[LOOP_SUBTASK] = I[SUBTASK]
                I[HAS_IDLE] = 0
                I[STAGE] = 1
                return EV_SUBTASK
            stage = 1
        if stage == 1:
            # episode.closure: 1 holding the bottle, else from the opening
            opened = _pymin(_pymax(1.0 - F[OPENING] / W[W_OPEN], 0.0), 1.0)
            closure = 1.0 if I[GRASPED] else opened
            F[CLOSURE] = closure
            for j in range(7):
                seen[j] = F[EE + j]
            us, up, plan_f, plan_i, path, segments, blocks, seen_t, seen_p = UA
            I[ACTION] = user_act(
                us, up, plan_f, plan_i, path, segments, blocks, seen_t, seen_p, rng, F[T],
                seen, closure, J[0]["mode"], dt,
            )  # fmt: skip
            if us[0]["error"] == ERROR_SEEN:
                I[ERROR] = ERR_SEEN
                return EV_ERROR
            for j in range(3):
                F[AXES + j] = us[0]["axes"][j]
            I[BUTTON] = us[0]["button"]
            t = F[T]
            if I[ACTION] == USER_DONE:
                if not I[HAS_IDLE]:
                    I[HAS_IDLE] = 1
                    F[IDLE_SINCE] = t
                if t - F[IDLE_SINCE] > W[W_REPLAN] and I[SUBTASK] != 1:
                    I[HAS_IDLE] = 0
                    I[STAGE] = 2
                    return EV_REPLAN
            else:
                I[HAS_IDLE] = 0
            stage = 2
        if stage == 2:
            for j in range(3):
                axes[j] = F[AXES + j]
            read_joystick(J, axes, I[BUTTON] != 0, u)
            stage = 3
            if CI[CI_KIND] == KIND_DMP:
                if J[0]["switched"]:
                    D[0][0]["paused"] = 0.0  # DMPController.notice_input
                if dmp_advance_phase(D[0], D[1], u, dt):
                    I[STAGE] = 3
                    return EV_RESTART
        # stage 3: the rest of the controller's step, the log row, the world's step
        alpha = _control(F, I, CI, dt, D, P, SC, u, top_a, executed, shown, C, H, HB)
        row = I[ROWS]
        if row >= LF.shape[0]:
            I[ERROR] = ERR_ROWS
            return EV_ERROR
        linear, angular = W[W_LINEAR], W[W_ANGULAR]
        LF[row, L_T] = F[T]
        for j in range(7):
            LF[row, L_POSE + j] = F[EE + j]
        for k in range(6):
            LF[row, L_TWIST + k] = u[k] * (linear if k < 3 else angular)
        LF[row, L_CLOSURE] = F[CLOSURE]
        LF[row, L_GRIPPER_CMD] = J[0]["gripper"]
        LF[row, L_DEFLECTION] = _pymin(1.0, _norm3(S, _get_p(F, AXES)))
        for j in range(6):
            LF[row, L_CMD + j] = u[j]
            LF[row, L_ASSIST + j] = top_a[j]
            LF[row, L_EXEC + j] = executed[j]
            LF[row, L_BELIEF + j] = shown[j] if j < shown.size else np.nan
        LF[row, L_ALPHA] = alpha
        LF[row, L_IN_BOWL] = F[LIQUID + 2]
        LF[row, L_SPILLED] = F[LIQUID + 4]
        LI[row, LI_GOAL] = I[TOP]
        LI[row, LI_SUBTASK] = I[SUBTASK]
        LI[row, LI_MODE] = J[0]["mode"]
        LI[row, LI_SWITCHED] = J[0]["switched"]
        LI[row, LI_STATE] = I[ACTION]
        I[ROWS] = row + 1
        for j in range(6):  # CommandScale.to_twist of the executed command
            twist[j] = executed[j] * (linear if j < 3 else angular)
        if I[ERROR]:
            return EV_ERROR
        _world_step(F, I, W, boxes, twist, J[0]["gripper"], S)
        I[STAGE] = 0
        if I[ERROR]:
            return EV_ERROR


@kernel
def world_step(
    F: np.ndarray, I: np.ndarray, W: np.ndarray, boxes: np.ndarray,
    twist: np.ndarray, g: float, S: np.ndarray,
) -> None:  # fmt: skip
    """One step of the kinematic world alone (the first, zero command of a trial)."""
    _world_step(F, I, W, boxes, twist, g, S)
