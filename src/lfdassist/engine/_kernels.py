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
from lfdassist.assist import _blend as _blend_module
from lfdassist.assist import _hindsight as _hindsight_module
from lfdassist.dmp.kernels import step_goals_into
from lfdassist.predict.kernels import cosine_update, hindsight_update_into
from lfdassist.spatial.kernels import qexp as _qexp
from lfdassist.spatial.kernels import qmul as _mul
from lfdassist.spatial.kernels import quat_angle as _quat_angle

__all__ = ["advance", "probe_dot", "user_start", "world_step"]


# The very dispatchers the Python controllers call: numba's cache keeps one compiled
# form per function and signature, whatever the options of the dispatcher that wrote it.
_blend = _blend_module._compiled()
_hindsight_act = _hindsight_module._compiled()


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
SWITCH_UNTIL = 41
PRESS_AT = 42
PAUSE_UNTIL = 43
WAIT_SINCE = 44
LAST_T = 45
LAST_ANGLE = 46
PROGRESS_ERROR = 47
PROGRESS_T = 48
AVOID_UNTIL = 49
NOISE_DIR = 50  # 3
NOISE_MAG = 53
IDLE_SINCE = 54
ELAPSED = 55
PAUSED = 56
PREVIOUS = 57  # 7: the controller's previous pose (velocity_state="robot")
AXES = 64  # 3: this step's deflection
CLOSURE = 67
COMMAND = 68  # 6: this step's joystick command
GRIPPER_CMD = 74
OFF_DISTANCE = 75  # the user's offsets from the step's target, computed once a step
OFF_ANGLE = 76
N_FLOAT = 77

# --- integer state I -------------------------------------------------------------------------
GRASPED = 0
HELD_FLAG = 1
SUBTASK = 2
DONE = 3  # 3
STREAM = 6  # -1 none, else a target code
HAS_TASK = 7
TASK = 8
N_STEPS = 9
PRESS_PENDING = 10
HAS_WAIT = 11
HAS_LAST_ANGLE = 12
HAS_PROGRESS = 13
PROGRESS_MODE = 14
PROGRESS_TASK = 15
AVOIDED = 16
AXIS = 17
SEEN_HEAD = 18
SEEN_COUNT = 19
LOOP_SUBTASK = 20
HAS_IDLE = 21
STAGE = 22
ROWS = 23
MODE = 24
BUTTON_DOWN = 25
SWITCHES = 26
TOP = 27
HAS_PREVIOUS = 28
BUTTON = 29
ACTION = 30
SWITCHED = 31
ERROR = 32
HAS_LAST_EE = 33
NEAREST = 34  # the user's last nearest path point (where the search starts)
OFF_TASK = 35  # the plan step of OFF_DISTANCE and OFF_ANGLE, -1 none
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

# --- user constants U ------------------------------------------------------------------------
U_SPEED = 0
U_MIN_SPEED = 1
U_FINE_RADIUS = 2
U_FINE_ANGLE = 3
U_DELAY = 4
U_DWELL = 5
U_PAUSE_RATE = 6
U_PAUSE_LOG_MEAN = 7
U_PATIENCE = 8
U_LIFT = 9
U_DIR_DECAY = 10
U_DIR_SPREAD = 11
U_MAG_DECAY = 12
U_MAG_SPREAD = 13
U_LOOKAHEAD = 14
U_FINISH_MARGIN = 15
U_STUCK_TIME = 16
U_LIFT_START = 17
U_LIFT_FULL = 18
N_U = 19
STYLE_LIFT = 0
STYLE_STRAIGHT = 1
STYLE_AXIS = 2

# plan rows: target position (3), quaternion (4), position and angle tolerance, upright
# axis (3); plan_i rows: has orientation, gripper action, has upright axis
P_TOL = 7
P_ANGLE_TOL = 8
P_UPRIGHT = 9
N_PLAN = 12
CLOSE = 1
OPEN = 2

# --- controller constants C and CI -----------------------------------------------------------
C_DURATION = 0
C_ALPHA_X = 1
C_RHO = 2
C_PAUSE_LIMIT = 3
C_GOAL_TOLERANCE = 4
C_P_MIN = 5
C_P_MAX = 6
C_ZERO_COST = 7
C_FLOOR = 8
C_LOGIT_FLOOR = 9
C_BLEND_MARGIN = 10
N_C = 11
CI_KIND = 0
CI_RESTART = 1
CI_HANDOVER = 2
CI_MEASURE = 3
CI_ACTIVE_AXES = 4
CI_BY_MODE = 5
CI_DIRECTION = 6
CI_SHARED_BASIS = 7
CI_BLEND_POLICY = 8
CI_FIX_MAGNITUDE = 9
N_CI = 10
KIND_DIRECT = 0
KIND_DMP = 1
KIND_HINDSIGHT = 2

# --- codes -----------------------------------------------------------------------------------
TRANSLATION = 0
ROTATION = 1
GRIPPER = 2
NO_MODE = -1
MOVING = 0
SWITCHING = 1
PAUSING = 2
GRIPPING = 3
IDLE = 4  # the user's "done"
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


# --- the simulated user ----------------------------------------------------------------------


@kernel
def _begin(
    F: np.ndarray, I: np.ndarray, U: np.ndarray, style: int, plan_f: np.ndarray,
    task: int, pose: np.ndarray, path: np.ndarray, segments: np.ndarray, blocks: np.ndarray,
    s_col: np.ndarray, sin_s: np.ndarray,
) -> None:  # fmt: skip
    """``SimulatedUser._begin``: take up plan step ``task`` and plan its path from ``pose``.

    ``path`` holds the points as columns, shape (3, n); ``blocks`` the bounding spheres
    of runs of ``_BLOCK`` points (centre, radius), for :func:`_aim`.
    """
    I[TASK] = task
    sx, sy, sz = pose[0], pose[1], pose[2]
    gx, gy, gz = plan_f[task, 0], plan_f[task, 1], plan_f[task, 2]
    dx, dy, dz = gx - sx, gy - sy, gz - sz
    n = path.shape[1]
    for i in range(n):
        path[0, i] = sx + s_col[i] * dx
        path[1, i] = sy + s_col[i] * dy
        path[2, i] = sz + s_col[i] * dz
    if style == STYLE_LIFT:
        # users._lift.transit_lift
        horizontal = np.hypot(gx - sx, gy - sy)
        start, full = U[U_LIFT_START], U[U_LIFT_FULL]
        lift = U[U_LIFT] * _clip((horizontal - start) / (full - start), 0.0, 1.0)
        for i in range(n):
            path[2, i] = path[2, i] + lift * sin_s[i]
    for i in range(n - 1):
        a = path[0, i + 1] - path[0, i]
        b = path[1, i + 1] - path[1, i]
        c = path[2, i + 1] - path[2, i]
        segments[i] = math.sqrt(a * a + b * b + c * c)
    for b in range(blocks.shape[0]):
        lo, hi = b * _BLOCK, min(n, (b + 1) * _BLOCK)
        for j in range(3):
            total = 0.0
            for i in range(lo, hi):
                total += path[j, i]
            blocks[b, j] = total / (hi - lo)
        radius = 0.0
        for i in range(lo, hi):
            a = path[0, i] - blocks[b, 0]
            c = path[1, i] - blocks[b, 1]
            e = path[2, i] - blocks[b, 2]
            radius = max(radius, math.sqrt(a * a + c * c + e * e))
        blocks[b, 3] = radius * (1.0 + 1e-9) + 1e-12
    I[NEAREST] = 0
    I[OFF_TASK] = -1
    I[HAS_WAIT] = 0


_BLOCK = 16
"""Path points per bounding sphere of the nearest-point search."""


@kernel
def _aim(
    path: np.ndarray, pos: np.ndarray, segments: np.ndarray, blocks: np.ndarray,
    lookahead: float, I: np.ndarray,
) -> int:  # fmt: skip
    """``users._user._aim_index``, with the same numbers: the aim point's index.

    The point ``lookahead`` along the path ahead of the point nearest ``pos`` (the first
    of equal nearest ones).
    Only runs of points whose bounding sphere can hold a point as near as the best so
    far are searched (a margin of 1e-9 of the squared distance keeps rounding out of it);
    the search's first bound is the nearest point of the last step (``I[NEAREST]``).
    """
    n = path.shape[1]
    px, py, pz = pos[0], pos[1], pos[2]
    nearest = 0
    if not math.isfinite(px + py + pz):
        for i in range(n):
            a = path[0, i] - px
            total = a * a
            a = path[1, i] - py
            total += a * a
            a = path[2, i] - pz
            total += a * a
            if total != total:
                nearest = i
                break
    else:
        hint = I[NEAREST]
        a, b, c = path[0, hint] - px, path[1, hint] - py, path[2, hint] - pz
        bound = a * a + b * b + c * c
        best = math.inf
        for blk in range(blocks.shape[0]):
            a, b, c = blocks[blk, 0] - px, blocks[blk, 1] - py, blocks[blk, 2] - pz
            gap = math.sqrt(a * a + b * b + c * c) - blocks[blk, 3]
            if gap > 0.0 and gap * gap > bound * (1.0 + 1e-9):
                continue
            for i in range(blk * _BLOCK, min(n, (blk + 1) * _BLOCK)):
                a = path[0, i] - px
                total = a * a
                a = path[1, i] - py
                total += a * a
                a = path[2, i] - pz
                total += a * a
                if total < best:
                    best = total
                    nearest = i
            bound = min(bound, best)
        I[NEAREST] = nearest
    ahead = 0.0
    for j in range(nearest, n - 1):
        ahead += segments[j]
        if not ahead < lookahead:
            return j
    return n - 1


@kernel
def _offsets(plan_f: np.ndarray, plan_i: np.ndarray, task: int, pose: np.ndarray, S: np.ndarray):  # type: ignore[no-untyped-def]
    """``SimulatedUser._offsets``: distance, m, and angle, rad, to the step's target."""
    distance = _norm3(
        S,
        (plan_f[task, 0] - pose[0], plan_f[task, 1] - pose[1], plan_f[task, 2] - pose[2]),
    )
    angle = 0.0
    if plan_i[task, 0]:
        angle = _quat_angle(
            _get_q(pose, 3), (plan_f[task, 3], plan_f[task, 4], plan_f[task, 5], plan_f[task, 6])
        )
    return distance, angle


@kernel
def _offsets_now(
    F: np.ndarray, I: np.ndarray, plan_f: np.ndarray, plan_i: np.ndarray,
    pose: np.ndarray, S: np.ndarray,
) -> tuple[float, float]:  # fmt: skip
    """:func:`_offsets` of the current step and this ``act``'s pose, computed once.

    As ``SimulatedUser._offsets`` remembers them.
    """
    task = I[TASK]
    if I[OFF_TASK] != task:
        F[OFF_DISTANCE], F[OFF_ANGLE] = _offsets(plan_f, plan_i, task, pose, S)
        I[OFF_TASK] = task
    return F[OFF_DISTANCE], F[OFF_ANGLE]


@kernel
def _wanted_mode(
    F: np.ndarray, I: np.ndarray, U: np.ndarray, plan_f: np.ndarray,
    plan_i: np.ndarray, pose: np.ndarray, gripper: float, current: int, S: np.ndarray,
) -> int:  # fmt: skip
    """``SimulatedUser._wanted_mode``; ``NO_MODE`` for None."""
    task = I[TASK]
    distance, angle = _offsets_now(F, I, plan_f, plan_i, pose, S)
    position_tolerance, angle_tolerance = plan_f[task, P_TOL], plan_f[task, P_ANGLE_TOL]
    angle_off = angle > angle_tolerance
    if plan_i[task, 2]:
        u = (plan_f[task, P_UPRIGHT], plan_f[task, P_UPRIGHT + 1], plan_f[task, P_UPRIGHT + 2])
        axis = _rotate(_get_q(pose, 3), u)
        if math.acos(_clip(axis[2], -1.0, 1.0)) > angle_tolerance:
            return ROTATION
    if current == ROTATION and angle_off and distance <= U[U_FINISH_MARGIN] * position_tolerance:
        return ROTATION
    if distance > position_tolerance:
        return TRANSLATION
    if angle_off:
        return ROTATION
    action = plan_i[task, 1]
    if (action == CLOSE and gripper < 0.95) or (action == OPEN and gripper > 0.05):
        return GRIPPER
    return NO_MODE


@kernel
def _deflect(direction, magnitude: float, nd, nm: float, S: np.ndarray):  # type: ignore[no-untyped-def]
    """``users._user._deflect`` (the float path)."""
    along = _dot3(S, nd, direction)
    d0, d1, d2 = direction
    e0, e1, e2 = nd
    n0, n1, n2 = (d0 + e0) - along * d0, (d1 + e1) - along * d1, (d2 + e2) - along * d2
    size = _pymax(_norm3(S, (n0, n1, n2)), 1e-9)
    gain = _pymax(0.0, 1.0 + nm)
    a0 = (n0 / size) * magnitude * gain
    a1 = (n1 / size) * magnitude * gain
    a2 = (n2 / size) * magnitude * gain
    # NaN propagates, as in NumPy's max
    peak = math.nan if math.isnan(a0 + a1 + a2) else _pymax(_pymax(abs(a0), abs(a1)), abs(a2))
    if peak > 1.0:
        return (a0 / peak, a1 / peak, a2 / peak)
    return (a0, a1, a2)


@kernel
def _translate(
    F: np.ndarray, I: np.ndarray, U: np.ndarray, style: int, plan_f: np.ndarray,
    plan_i: np.ndarray,
    pose: np.ndarray, nd: tuple[float, float, float], nm: float, fine: bool,
    path: np.ndarray, segments: np.ndarray, blocks: np.ndarray, S: np.ndarray,
) -> tuple[float, float, float]:  # fmt: skip
    """``SimulatedUser._translate``."""
    task = I[TASK]
    gx, gy, gz = plan_f[task, 0], plan_f[task, 1], plan_f[task, 2]
    distance = _offsets_now(F, I, plan_f, plan_i, pose, S)[0]
    fine_radius = U[U_FINE_RADIUS]
    if style == STYLE_AXIS:
        error = (gx - pose[0], gy - pose[1], gz - pose[2])
        tolerance = plan_f[task, P_TOL]
        size = (abs(error[0]), abs(error[1]), abs(error[2]))
        current = I[AXIS]
        largest = max(size[0], size[1], size[2])
        if 0 <= current < 3 and size[current] > 0.5 * tolerance and 2.0 * size[current] >= largest:
            axis = current
        else:
            axis = 0
            for k in range(1, 3):
                if size[k] > size[axis]:
                    axis = k
        I[AXIS] = axis
        delta = (
            error[0] if axis == 0 else 0.0,
            error[1] if axis == 1 else 0.0,
            error[2] if axis == 2 else 0.0,
        )
    elif distance < fine_radius:
        delta = (gx - pose[0], gy - pose[1], gz - pose[2])
    else:
        index = _aim(path, pose, segments, blocks, U[U_LOOKAHEAD], I)
        row = min(index, path.shape[1] - 1)
        delta = (path[0, row] - pose[0], path[1, row] - pose[1], path[2, row] - pose[2])
    scale = _pymax(_norm3(S, delta), 1e-9)
    direction = (delta[0] / scale, delta[1] / scale, delta[2] / scale)
    speed = U[U_SPEED]
    magnitude = speed * _clip(distance / fine_radius, U[U_MIN_SPEED] / speed, 1.0)
    if fine:
        magnitude = U[U_MIN_SPEED]
    return _deflect(direction, magnitude, nd, nm, S)


@kernel
def _rotate_axes(
    I: np.ndarray, U: np.ndarray, plan_f: np.ndarray, pose: np.ndarray,
    nd: tuple[float, float, float], nm: float, S: np.ndarray,
) -> tuple[float, float, float]:  # fmt: skip
    """``SimulatedUser._rotate``."""
    task = I[TASK]
    target = (plan_f[task, 3], plan_f[task, 4], plan_f[task, 5], plan_f[task, 6])
    lx, ly, lz = _log(_mul(target, _conj(_get_q(pose, 3))))
    error = (2.0 * lx, 2.0 * ly, 2.0 * lz)
    angle = _norm3(S, error)
    scale = _pymax(angle, 1e-9)
    direction = (error[0] / scale, error[1] / scale, error[2] / scale)
    speed = U[U_SPEED]
    magnitude = speed * _clip(angle / U[U_FINE_ANGLE], U[U_MIN_SPEED] / speed, 1.0)
    return _deflect(direction, magnitude, nd, nm, S)


@kernel
def _observed(
    F: np.ndarray, I: np.ndarray, U: np.ndarray, seen_t: np.ndarray, seen_p: np.ndarray
) -> int:
    """``SimulatedUser._observed``: remember the pose now; the row of the one it acts on."""
    cap = seen_t.shape[0]
    if I[SEEN_COUNT] >= cap:
        I[ERROR] = ERR_SEEN
        return I[SEEN_HEAD]
    t = F[T]
    tail = (I[SEEN_HEAD] + I[SEEN_COUNT]) % cap
    seen_t[tail] = t
    for j in range(7):
        seen_p[tail, j] = F[EE + j]
    I[SEEN_COUNT] += 1
    while I[SEEN_COUNT] > 1 and seen_t[(I[SEEN_HEAD] + 1) % cap] <= t - U[U_DELAY]:
        I[SEEN_HEAD] = (I[SEEN_HEAD] + 1) % cap
        I[SEEN_COUNT] -= 1
    return I[SEEN_HEAD]


@kernel
def _unstick(
    F: np.ndarray, I: np.ndarray, U: np.ndarray, plan_f: np.ndarray, plan_i: np.ndarray,
    pose: np.ndarray, wanted: int, S: np.ndarray,
) -> int:  # fmt: skip
    """``SimulatedUser._unstick``."""
    if wanted != TRANSLATION and wanted != ROTATION:
        I[HAS_PROGRESS] = 0
        return wanted
    t = F[T]
    task = I[TASK]
    distance, angle = _offsets_now(F, I, plan_f, plan_i, pose, S)
    e0, e1 = distance / plan_f[task, P_TOL], angle / plan_f[task, P_ANGLE_TOL]
    other = ROTATION if wanted == TRANSLATION else TRANSLATION
    other_error = e0 if other == TRANSLATION else e1
    if t < F[AVOID_UNTIL] and wanted == I[AVOIDED]:
        return other if other_error > 1.0 else wanted
    error = e0 if wanted == TRANSLATION else e1
    if (
        not I[HAS_PROGRESS]
        or I[PROGRESS_MODE] != wanted
        or I[PROGRESS_TASK] != task
        or error < 0.9 * F[PROGRESS_ERROR]
    ):
        I[HAS_PROGRESS] = 1
        I[PROGRESS_MODE] = wanted
        I[PROGRESS_TASK] = task
        F[PROGRESS_ERROR] = error
        F[PROGRESS_T] = t
    elif t - F[PROGRESS_T] > U[U_STUCK_TIME] and other_error > 1.0:
        I[AVOIDED] = wanted
        F[AVOID_UNTIL] = t + U[U_STUCK_TIME]
        I[HAS_PROGRESS] = 0
        return other
    return wanted


@kernel
def _act(
    F: np.ndarray, I: np.ndarray, U: np.ndarray, style: int,
    plan_f: np.ndarray, plan_i: np.ndarray, path: np.ndarray, segments: np.ndarray,
    blocks: np.ndarray, s_col: np.ndarray, sin_s: np.ndarray, seen_t: np.ndarray,
    seen_p: np.ndarray, pose: np.ndarray, rng: np.random.Generator, gripper: float,
    mode: int, dt: float, S: np.ndarray,
) -> None:  # fmt: skip
    """``SimulatedUser.act``: this step's deflection into ``F[AXES]``, button, state."""
    F[AXES], F[AXES + 1], F[AXES + 2] = 0.0, 0.0, 0.0
    I[BUTTON] = 0
    I[OFF_TASK] = -1
    if not I[HAS_TASK]:
        I[ACTION] = IDLE
        return
    t = F[T]
    row = _observed(F, I, U, seen_t, seen_p)
    for j in range(7):  # the pose the user acts on (into the scratch ``pose``)
        pose[j] = seen_p[row, j]
    # OrnsteinUhlenbeck.step: decay * value + spread * normal(size), direction then magnitude
    decay, spread = U[U_DIR_DECAY], U[U_DIR_SPREAD]
    for k in range(3):
        F[NOISE_DIR + k] = decay * F[NOISE_DIR + k] + spread * (0.0 + 1.0 * rng.standard_normal())
    F[NOISE_MAG] = U[U_MAG_DECAY] * F[NOISE_MAG] + U[U_MAG_SPREAD] * (
        0.0 + 1.0 * rng.standard_normal()
    )
    nd = (F[NOISE_DIR], F[NOISE_DIR + 1], F[NOISE_DIR + 2])
    nm = F[NOISE_MAG]
    if t < F[SWITCH_UNTIL]:
        press = I[PRESS_PENDING] and t >= F[PRESS_AT]
        if press:
            I[PRESS_PENDING] = 0
        I[BUTTON] = 1 if press else 0
        I[ACTION] = SWITCHING
        return
    if t < F[PAUSE_UNTIL]:
        I[ACTION] = PAUSING
        return
    # _skip_passed_vias
    while I[TASK] + 1 < I[N_STEPS]:
        nxt = I[TASK] + 1
        via = I[TASK]
        to_pose = _norm3(
            S, (plan_f[nxt, 0] - pose[0], plan_f[nxt, 1] - pose[1], plan_f[nxt, 2] - pose[2])
        )
        to_via = _norm3(
            S,
            (
                plan_f[nxt, 0] - plan_f[via, 0],
                plan_f[nxt, 1] - plan_f[via, 1],
                plan_f[nxt, 2] - plan_f[via, 2],
            ),
        )
        if to_pose < to_via:
            _begin(F, I, U, style, plan_f, nxt, pose, path, segments, blocks, s_col, sin_s)
        else:
            break
    wanted = _wanted_mode(F, I, U, plan_f, plan_i, pose, gripper, mode, S)
    while wanted == NO_MODE and I[TASK] + 1 < I[N_STEPS]:
        _begin(F, I, U, style, plan_f, I[TASK] + 1, pose, path, segments, blocks, s_col, sin_s)
        wanted = _wanted_mode(F, I, U, plan_f, plan_i, pose, gripper, mode, S)
    if wanted == NO_MODE:
        I[ACTION] = IDLE
        return
    wanted = _unstick(F, I, U, plan_f, plan_i, pose, wanted, S)
    task = I[TASK]
    if wanted == ROTATION and mode == TRANSLATION:
        # _assisted_rotation
        assisted = False
        if plan_i[task, 0]:
            angle = _offsets_now(F, I, plan_f, plan_i, pose, S)[1]
            had, prev_t, prev_angle = I[HAS_LAST_ANGLE], F[LAST_T], F[LAST_ANGLE]
            I[HAS_LAST_ANGLE] = 1
            F[LAST_T] = t
            F[LAST_ANGLE] = angle
            if had and not t <= prev_t:
                assisted = (prev_angle - angle) / (t - prev_t) > 0.02
        if assisted:
            if not I[HAS_WAIT]:
                I[HAS_WAIT] = 1
                F[WAIT_SINCE] = t
            if t - F[WAIT_SINCE] < U[U_PATIENCE]:
                axes = _translate(
                    F, I, U, style, plan_f, plan_i, pose, nd, nm, True, path, segments, blocks, S
                )
                F[AXES], F[AXES + 1], F[AXES + 2] = axes
                I[ACTION] = MOVING
                return
        I[HAS_WAIT] = 0
    if wanted != mode:
        F[SWITCH_UNTIL] = t + _pymax(U[U_DWELL], 2.0 * dt)
        F[PRESS_AT] = t + 0.5 * U[U_DWELL]
        I[PRESS_PENDING] = 1
        I[ACTION] = SWITCHING
        return
    if wanted != GRIPPER and rng.random() < U[U_PAUSE_RATE] * dt / 60.0:
        F[PAUSE_UNTIL] = t + rng.lognormal(U[U_PAUSE_LOG_MEAN], 0.5)
        I[ACTION] = PAUSING
        return
    if wanted == TRANSLATION:
        axes = _translate(
            F, I, U, style, plan_f, plan_i, pose, nd, nm, False, path, segments, blocks, S
        )
    elif wanted == ROTATION:
        axes = _rotate_axes(I, U, plan_f, pose, nd, nm, S)
    else:
        sign = 1.0 if plan_i[task, 1] == CLOSE else -1.0
        axes = (0.0, 0.0, sign)
        F[AXES], F[AXES + 1], F[AXES + 2] = axes
        I[ACTION] = GRIPPING
        return
    F[AXES], F[AXES + 1], F[AXES + 2] = axes
    I[ACTION] = MOVING


@kernel
def user_start(
    F: np.ndarray, I: np.ndarray, U: np.ndarray, style: int,
    plan_f: np.ndarray, n_steps: int, path: np.ndarray, segments: np.ndarray,
    blocks: np.ndarray, s_col: np.ndarray, sin_s: np.ndarray, seen_t: np.ndarray,
    seen_p: np.ndarray,
) -> None:  # fmt: skip
    """``SimulatedUser.start``: take up the plan from the end effector's pose now.

    The plan is the first ``n_steps`` rows of ``plan_f`` (and ``plan_i``).
    """
    I[N_STEPS] = n_steps
    I[HAS_TASK] = 1
    _begin(F, I, U, style, plan_f, 0, F[EE : EE + 7], path, segments, blocks, s_col, sin_s)
    I[SEEN_HEAD] = 0
    I[SEEN_COUNT] = 1
    seen_t[0] = F[T]
    for j in range(7):
        seen_p[0, j] = F[EE + j]
    I[HAS_LAST_ANGLE] = 0
    I[HAS_PROGRESS] = 0


# --- the joystick and the controller ---------------------------------------------------------


@kernel
def _read_joystick(F: np.ndarray, I: np.ndarray) -> None:
    """``KinovaJoystick.read`` of this step's deflection and button into ``F[COMMAND]``."""
    button = I[BUTTON] != 0
    pressed = button and not I[BUTTON_DOWN]
    I[BUTTON_DOWN] = 1 if button else 0
    for j in range(6):
        F[COMMAND + j] = 0.0
    F[GRIPPER_CMD] = 0.0
    I[SWITCHED] = 0
    if pressed:
        I[MODE] = (I[MODE] + 1) % 3
        I[SWITCHES] += 1
        I[SWITCHED] = 1
        return
    mode = I[MODE]
    if mode == TRANSLATION:
        for j in range(3):
            F[COMMAND + j] = F[AXES + j]
    elif mode == ROTATION:
        for j in range(3):
            F[COMMAND + 3 + j] = F[AXES + j]
    else:
        F[GRIPPER_CMD] = F[AXES + 2]


@kernel
def _phase_advance(F: np.ndarray, C: np.ndarray, active: bool, dt: float) -> bool:
    """``PhaseEstimator.advance``: True when a pause just ended the movement."""
    if active:
        F[ELAPSED] += dt
        F[PAUSED] = 0.0
        return False
    F[PAUSED] += dt
    if F[PAUSED] > C[C_PAUSE_LIMIT] + 1e-9:
        F[ELAPSED] = 0.0
        F[PAUSED] = 0.0
        return True
    return False


@kernel
def _peak(u: np.ndarray) -> float:
    peak = 0.0
    for i in range(u.size):
        peak = _pymax(peak, abs(u[i]))
    return peak


@kernel
def _control(
    F: np.ndarray, I: np.ndarray, C: np.ndarray, CI: np.ndarray, dt: float,
    velocity: np.ndarray, assistive: np.ndarray, phases: np.ndarray, distances: np.ndarray,
    log_belief: np.ndarray, belief: np.ndarray, costs: np.ndarray,
    start_distance: np.ndarray, goal_p: np.ndarray, goal_q: np.ndarray,
    a_p: np.ndarray, b_p: np.ndarray, a_q: np.ndarray, b_q: np.ndarray,
    c_p: np.ndarray, w_p: np.ndarray, weights_p: np.ndarray, gains_p: np.ndarray,
    c_q: np.ndarray, w_q: np.ndarray, weights_q: np.ndarray, gains_q: np.ndarray,
    scale_vec: np.ndarray, all_axes: np.ndarray,
    u: np.ndarray, top_a: np.ndarray, within: np.ndarray, executed: np.ndarray,
    position: np.ndarray, orientation: np.ndarray,
    phi: np.ndarray, phi_q: np.ndarray, raw: np.ndarray, f: np.ndarray,
    H: tuple[np.ndarray, ...],
) -> float:  # fmt: skip
    """The controller's step after its phase advanced (``DMPController.step`` or direct).

    Fills ``u`` (the user's command), ``top_a`` (the top goal's assistive command),
    ``executed``, ``belief`` and ``I[TOP]``; returns alpha. ``within``, ``position``,
    ``orientation``, ``phi`` ... ``f`` are scratch. Arrays are passed whole and indexed,
    never sliced: a view costs a reference count taken and given back.
    """
    for j in range(6):
        u[j] = F[COMMAND + j]
    n = belief.size
    if CI[CI_KIND] == KIND_DIRECT:
        for j in range(6):
            top_a[j] = 0.0
            executed[j] = u[j]
        for g in range(n):
            belief[g] = 1.0 / n
        I[TOP] = 0
        return 0.0
    if CI[CI_KIND] == KIND_HINDSIGHT:
        return _hindsight(
            F, I, C, CI, assistive, log_belief, belief, scale_vec, u, top_a, executed,
            position, orientation, H,
        )  # fmt: skip
    active = _peak(u) > 0.0
    if CI[CI_MEASURE]:
        if I[HAS_PREVIOUS]:
            # spatial.pose_velocity(previous, pose, dt)
            wx, wy, wz = _log(_mul(_get_q(F, EE + 3), _conj(_get_q(F, PREVIOUS + 3))))
            twist = (
                (F[EE] - F[PREVIOUS]) / dt,
                (F[EE + 1] - F[PREVIOUS + 1]) / dt,
                (F[EE + 2] - F[PREVIOUS + 2]) / dt,
                2.0 * wx / dt,
                2.0 * wy / dt,
                2.0 * wz / dt,
            )
            finite = True
            for j in range(6):
                finite = finite and math.isfinite(twist[j])
            if finite:
                for g in range(velocity.shape[0]):
                    for j in range(6):
                        velocity[g, j] = twist[j]
        for j in range(7):
            F[PREVIOUS + j] = F[EE + j]
        I[HAS_PREVIOUS] = 1
    handover = False
    top = I[TOP]
    if active:
        for j in range(3):
            position[j] = F[EE + j]
        for j in range(4):
            orientation[j] = F[EE + 3 + j]
        step_goals_into(
            position, orientation, velocity, F[ELAPSED], C[C_DURATION], C[C_ALPHA_X],
            C[C_RHO], dt, start_distance, goal_p, goal_q, a_p, b_p, a_q, b_q,
            c_p, w_p, weights_p, gains_p, c_q, w_q, weights_q, gains_q,
            CI[CI_SHARED_BASIS] != 0, C[C_LOGIT_FLOOR], scale_vec, phases, assistive, distances,
            phi, phi_q, raw, f,
        )  # fmt: skip
        handover = CI[CI_HANDOVER] != 0 and distances[top] < C[C_GOAL_TOLERANCE]
    if active and not handover:
        top = cosine_update(
            u, assistive, all_axes, CI[CI_BY_MODE] != 0, C[C_ZERO_COST], log_belief,
            C[C_FLOOR], costs, belief,
        )  # fmt: skip
        I[TOP] = top
    for j in range(6):
        top_a[j] = assistive[top, j]
    if handover:
        for j in range(6):
            executed[j] = u[j]
        return 0.0
    alpha = _clip((belief[top] - C[C_P_MIN]) / (C[C_P_MAX] - C[C_P_MIN]), 0.0, 1.0)
    if CI[CI_ACTIVE_AXES]:
        # DMPController._within_mode
        translating = not (u[0] == 0.0 and u[1] == 0.0 and u[2] == 0.0)
        rotating = not (u[3] == 0.0 and u[4] == 0.0 and u[5] == 0.0)
        for j in range(6):
            keep = translating if j < 3 else rotating
            within[j] = top_a[j] if keep else 0.0
        _blend(u, within, alpha, CI[CI_DIRECTION] != 0, executed)
    else:
        _blend(u, top_a, alpha, CI[CI_DIRECTION] != 0, executed)
    return alpha


@kernel
def _hindsight(
    F: np.ndarray, I: np.ndarray, C: np.ndarray, CI: np.ndarray, assistance: np.ndarray,
    log_belief: np.ndarray, belief: np.ndarray, scale_vec: np.ndarray, u: np.ndarray,
    top_a: np.ndarray, executed: np.ndarray, position: np.ndarray, orientation: np.ndarray,
    H: tuple[np.ndarray, ...],
) -> float:  # fmt: skip
    """``HindsightController.step`` (its predictor's compiled update, then its ``_act``).

    ``H``: the model's target positions, quaternions, valid and oriented flags, the
    constants, and scratch for the values, Q-values, chosen targets, the user's twist,
    the next position and the updated log-belief.
    """
    target_p, target_q, valid, oriented, params, value, qvalue, target, twist, x_next, upd = H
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
    return _hindsight_act(
        belief, top, assistance, scale_vec, u, CI[CI_BLEND_POLICY] != 0,
        C[C_BLEND_MARGIN], CI[CI_FIX_MAGNITUDE] != 0, top_a, executed,
    )  # fmt: skip


@kernel
def advance(
    F: np.ndarray, I: np.ndarray, W: np.ndarray, boxes: np.ndarray,
    U: np.ndarray, style: int, plan_f: np.ndarray, plan_i: np.ndarray,
    path: np.ndarray, segments: np.ndarray, blocks: np.ndarray, s_col: np.ndarray,
    sin_s: np.ndarray, seen_t: np.ndarray, seen_p: np.ndarray, rng: np.random.Generator,
    C: np.ndarray, CI: np.ndarray,
    velocity: np.ndarray, assistive: np.ndarray, phases: np.ndarray, distances: np.ndarray,
    log_belief: np.ndarray, belief: np.ndarray, costs: np.ndarray,
    start_distance: np.ndarray, goal_p: np.ndarray, goal_q: np.ndarray,
    a_p: np.ndarray, b_p: np.ndarray, a_q: np.ndarray, b_q: np.ndarray,
    c_p: np.ndarray, w_p: np.ndarray, weights_p: np.ndarray, gains_p: np.ndarray,
    c_q: np.ndarray, w_q: np.ndarray, weights_q: np.ndarray, gains_q: np.ndarray,
    scale_vec: np.ndarray, all_axes: np.ndarray,
    u: np.ndarray, top_a: np.ndarray, within: np.ndarray, executed: np.ndarray,
    twist: np.ndarray, position: np.ndarray, orientation: np.ndarray, seen: np.ndarray,
    phi: np.ndarray, phi_q: np.ndarray, raw: np.ndarray, f: np.ndarray,
    H: tuple[np.ndarray, ...],
    S: np.ndarray, LF: np.ndarray, LI: np.ndarray,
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
            _act(
                F, I, U, style, plan_f, plan_i, path, segments, blocks, s_col, sin_s, seen_t,
                seen_p, seen, rng, closure, I[MODE], dt, S,
            )  # fmt: skip
            if I[ERROR]:
                return EV_ERROR
            t = F[T]
            if I[ACTION] == IDLE:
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
            _read_joystick(F, I)
            stage = 3
            if CI[CI_KIND] == KIND_DMP:
                if I[SWITCHED]:
                    F[PAUSED] = 0.0  # DMPController.notice_input
                active = False
                for j in range(6):
                    active = active or F[COMMAND + j] != 0.0
                if _phase_advance(F, C, active, dt) and CI[CI_RESTART]:
                    I[STAGE] = 3
                    return EV_RESTART
        # stage 3: the rest of the controller's step, the log row, the world's step
        alpha = _control(
            F, I, C, CI, dt, velocity, assistive, phases, distances, log_belief, belief,
            costs, start_distance, goal_p, goal_q, a_p, b_p, a_q, b_q, c_p, w_p, weights_p,
            gains_p, c_q, w_q, weights_q, gains_q, scale_vec, all_axes, u, top_a,
            within, executed, position, orientation, phi, phi_q, raw, f, H,
        )  # fmt: skip
        row = I[ROWS]
        if row >= LF.shape[0]:
            I[ERROR] = ERR_ROWS
            return EV_ERROR
        linear, angular = W[W_LINEAR], W[W_ANGULAR]
        LF[row, L_T] = F[T]
        for j in range(7):
            LF[row, L_POSE + j] = F[EE + j]
        for k in range(6):
            LF[row, L_TWIST + k] = F[COMMAND + k] * (linear if k < 3 else angular)
        LF[row, L_CLOSURE] = F[CLOSURE]
        LF[row, L_GRIPPER_CMD] = F[GRIPPER_CMD]
        LF[row, L_DEFLECTION] = _pymin(1.0, _norm3(S, _get_p(F, AXES)))
        for j in range(6):
            LF[row, L_CMD + j] = F[COMMAND + j]
            LF[row, L_ASSIST + j] = top_a[j]
            LF[row, L_EXEC + j] = executed[j]
            LF[row, L_BELIEF + j] = belief[j] if j < belief.size else np.nan
        LF[row, L_ALPHA] = alpha
        LF[row, L_IN_BOWL] = F[LIQUID + 2]
        LF[row, L_SPILLED] = F[LIQUID + 4]
        LI[row, LI_GOAL] = I[TOP]
        LI[row, LI_SUBTASK] = I[SUBTASK]
        LI[row, LI_MODE] = I[MODE]
        LI[row, LI_SWITCHED] = I[SWITCHED]
        LI[row, LI_STATE] = I[ACTION]
        I[ROWS] = row + 1
        for j in range(6):  # CommandScale.to_twist of the executed command
            twist[j] = executed[j] * (linear if j < 3 else angular)
        if I[ERROR]:
            return EV_ERROR
        _world_step(F, I, W, boxes, twist, F[GRIPPER_CMD], S)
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
