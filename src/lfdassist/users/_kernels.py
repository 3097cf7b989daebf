"""The simulated user's per-step logic, compiled: the one implementation of the user.

:class:`lfdassist.users.SimulatedUser` holds the user's state and calls these kernels;
a compiled loop of another package calls the same kernels through
:mod:`lfdassist.users.kernels` (never this module). Every kernel also runs as Python with
``NUMBA_DISABLE_JIT=1``.

The interface (records, arrays, arguments, the order of the random draws) is
documented in :mod:`lfdassist.users.kernels`, which exports it.

Norms and dot products are plain sums of products in index order.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from lfdassist._compile import kernel
from lfdassist.errors import InvalidInputError
from lfdassist.spatial.kernels import qrotate, quat_angle, rotation_error
from lfdassist.users._lift import compiled_lift_height
from lfdassist.users._params import FINISH_MARGIN, LOOKAHEAD, STUCK_TIME, UserParams
from lfdassist.users._task import UserTask

__all__ = [
    "ACTION_NAMES",
    "CHECKING",
    "CLOSE",
    "DONE",
    "ERROR_SEEN",
    "GRIPPER",
    "GRIPPING",
    "LOOKING",
    "MOVING",
    "NO_ACTION",
    "NO_MODE",
    "OPEN",
    "PATH_BLOCKS",
    "PATH_POINTS",
    "PAUSING",
    "PLANNING",
    "PLAN_COLUMNS",
    "ROTATION",
    "SWITCHING",
    "TRANSLATION",
    "USER_PARAMS",
    "USER_STATE",
    "fill_plan",
    "new_user_state",
    "user_act",
    "user_params",
    "user_start",
]

# --- codes -----------------------------------------------------------------------------------
TRANSLATION = 0
ROTATION = 1
GRIPPER = 2
"""Joystick modes, as the values of :class:`lfdassist.joystick.JoystickMode`."""
NO_MODE = -1
"""No mode wanted: the plan is done for the user."""
MOVING = 0
SWITCHING = 1
PAUSING = 2
GRIPPING = 3
DONE = 4
PLANNING = 5
CHECKING = 6
LOOKING = 7
ACTION_NAMES = (
    "moving", "switching", "pausing", "gripping", "done", "planning", "checking", "looking"
)  # fmt: skip
"""The ``UserAction.state`` of each action code. The handle is released in every pause:
``PLANNING`` (before a new step's first move), ``CHECKING`` (move-and-check), ``LOOKING``
(the look before leaving a mode) and ``PAUSING`` (a spontaneous pause)."""
NO_ACTION = 0
CLOSE = 1
OPEN = 2
"""Gripper actions of a plan step (``plan_i[:, 1]``)."""
STYLE_LIFT = 0
STYLE_STRAIGHT = 1
STYLE_AXIS = 2
_STYLES = {"lift": STYLE_LIFT, "straight": STYLE_STRAIGHT, "axis": STYLE_AXIS}
ERROR_SEEN = 1
"""``state["error"]``: the seen-pose ring buffer was full."""

# --- plan columns ----------------------------------------------------------------------------
P_TOLERANCE = 7
P_ANGLE_TOLERANCE = 8
P_UPRIGHT = 9
PLAN_COLUMNS = 12

# --- the path --------------------------------------------------------------------------------
PATH_POINTS = 201
_S = np.linspace(0.0, 1.0, PATH_POINTS)
"""The path parameter of each point."""
_SIN_S = np.sin(np.pi * _S)
"""``sin(pi s)``: the shape of the lift."""
_BLOCK = 16
"""Path points per bounding sphere of the nearest-point search."""
PATH_BLOCKS = -(-PATH_POINTS // _BLOCK)

USER_STATE = np.dtype(
    [
        ("task", np.int64),  # the current plan step, -1 before the first start
        ("n_steps", np.int64),
        ("switch_until", np.float64),  # s: the end of the current mode switch
        ("press_at", np.float64),  # s: when its next button press is due
        ("presses", np.int64),  # button presses of the switch still to make
        ("pause_until", np.float64),  # s
        ("has_wait", np.bool_),  # waiting for assisted rotation since wait_since (s)
        ("wait_since", np.float64),
        ("has_last_angle", np.bool_),  # the angle to the target (rad) at last_t (s)
        ("last_t", np.float64),
        ("last_angle", np.float64),
        ("has_progress", np.bool_),  # the error of progress_mode in progress_task ...
        ("progress_mode", np.int64),
        ("progress_task", np.int64),
        ("progress_error", np.float64),  # ... (over its tolerance) at progress_t (s)
        ("progress_t", np.float64),
        ("avoided", np.int64),  # the mode avoided until avoid_until (s)
        ("avoid_until", np.float64),
        ("axis", np.int64),  # the axis of an axis-at-a-time user, -1 none
        ("nearest", np.int64),  # the last nearest path point, where the search starts
        ("off_task", np.int64),  # the step of off_distance (m), off_angle (rad); -1 none
        ("off_distance", np.float64),
        ("off_angle", np.float64),
        ("noise_direction", np.float64, (3,)),  # the direction noise, rad
        ("noise_magnitude", np.float64),  # the relative magnitude noise
        ("seen_head", np.int64),  # the ring buffer's oldest row and number of rows
        ("seen_count", np.int64),
        ("axes", np.float64, (3,)),  # the step's deflection, each in [-1, 1]
        ("button", np.bool_),
        ("action", np.int64),
        ("error", np.int64),
        ("plan_due", np.bool_),  # a planning pause is due before the step's first move
        ("moving_since", np.float64),  # s: the start of the current run of moving steps
        ("pause_kind", np.int64),  # the action code of the current pause
    ]
)
"""The simulated user's state, one row."""

USER_PARAMS = np.dtype(
    [
        ("speed", np.float64),
        ("min_speed", np.float64),
        ("fine_radius", np.float64),  # m
        ("fine_angle", np.float64),  # rad
        ("reaction_delay", np.float64),  # s
        ("switch_dwell", np.float64),  # s
        ("press_gap", np.float64),  # s
        ("pause_rate", np.float64),  # per minute
        ("log_pause_mean", np.float64),  # log of the median pause, log s
        ("patience", np.float64),  # s
        ("lift", np.float64),  # m
        ("dt", np.float64),  # s: the period of the four noise factors
        ("direction_decay", np.float64),
        ("direction_spread", np.float64),  # rad
        ("magnitude_decay", np.float64),
        ("magnitude_spread", np.float64),
        ("lookahead", np.float64),  # m
        ("finish_margin", np.float64),
        ("stuck_time", np.float64),  # s
        ("style", np.int64),
        ("log_plan_pause", np.float64),  # log of the median planning pause, log s
        ("plan_pause", np.float64),  # s: the median planning pause, 0 none
        ("rotation_speed", np.float64),  # factor on the deflection in rotation
        ("rotation_noise", np.float64),  # factor on the direction noise in rotation
        ("check_every", np.float64),  # s: moving time between checks, 0 none
        ("check_time", np.float64),  # s
        ("acceptance", np.float64),  # m
    ]
)
"""The simulated user's constants, one row."""


_lift_height = compiled_lift_height()

# --- building state and constants (Python) ---------------------------------------------------


def _noise_factors(sigma: float, time_constant: float, dt: float) -> tuple[float, float]:
    """Decay and spread of an Ornstein-Uhlenbeck step of ``dt`` s (exact discretisation).

    ``value <- decay * value + spread * n`` with ``n`` standard normal keeps the
    stationary standard deviation ``sigma`` for the correlation time ``time_constant``.
    """
    decay = np.exp(-dt / time_constant)
    return float(decay), float(sigma * np.sqrt(1.0 - decay**2))


def user_params(params: UserParams, dt: float) -> np.ndarray:
    """The user's constants for a control period of ``dt`` s.

    Parameters
    ----------
    params : UserParams
    dt : float
        Control period, s (> 0).

    Returns
    -------
    numpy.ndarray, shape (1,), dtype USER_PARAMS
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise InvalidInputError(f"simulated user: expected a control period > 0, got {dt}")
    p = params
    out = np.zeros(1, USER_PARAMS)
    r = out[0]
    r["speed"], r["min_speed"] = p.speed, p.min_speed
    r["fine_radius"], r["fine_angle"] = p.fine_radius, p.fine_angle
    r["reaction_delay"], r["switch_dwell"] = p.reaction_delay, p.switch_dwell
    r["press_gap"] = p.press_gap
    r["pause_rate"], r["log_pause_mean"] = p.pause_rate, float(np.log(p.pause_mean))
    r["patience"], r["lift"], r["dt"] = p.patience, p.lift, dt
    r["direction_decay"], r["direction_spread"] = _noise_factors(
        p.direction_noise, p.noise_time, dt
    )
    r["magnitude_decay"], r["magnitude_spread"] = _noise_factors(
        p.magnitude_noise, p.noise_time, dt
    )
    r["lookahead"], r["finish_margin"], r["stuck_time"] = LOOKAHEAD, FINISH_MARGIN, STUCK_TIME
    r["style"] = _STYLES[p.style]
    r["plan_pause"] = p.plan_pause
    r["log_plan_pause"] = float(np.log(p.plan_pause)) if p.plan_pause > 0 else 0.0
    r["rotation_speed"], r["rotation_noise"] = p.rotation_speed, p.rotation_noise
    r["check_every"], r["check_time"] = p.check_every, p.check_time
    r["acceptance"] = p.acceptance
    return out


def new_user_state(params: UserParams, rng: np.random.Generator) -> np.ndarray:
    """A user's state before its first plan, the noise drawn at its stationary spread.

    Parameters
    ----------
    params : UserParams
    rng : numpy.random.Generator
        The user's generator: three normal draws (direction noise), then one (magnitude).

    Returns
    -------
    numpy.ndarray, shape (1,), dtype USER_STATE
    """
    out = np.zeros(1, USER_STATE)
    s = out[0]
    s["task"] = -1
    s["noise_direction"] = rng.normal(0.0, params.direction_noise, 3)
    s["noise_magnitude"] = rng.normal(0.0, params.magnitude_noise, 1)[0]
    for name in ("switch_until", "press_at", "pause_until", "avoid_until", "moving_since"):
        s[name] = -1.0
    s["avoided"] = GRIPPER
    s["axis"] = -1
    s["off_task"] = -1
    s["action"] = DONE
    return out


def fill_plan(
    plan: Sequence[UserTask], params: UserParams, plan_f: np.ndarray, plan_i: np.ndarray
) -> None:
    """Write the steps of ``plan`` into the first rows of ``plan_f`` and ``plan_i``.

    Parameters
    ----------
    plan : sequence of UserTask
        Targets with a 3-D position; a step's tolerances default to the user's.
    params : UserParams
    plan_f : numpy.ndarray, shape (n, PLAN_COLUMNS)
    plan_i : numpy.ndarray, shape (n, 3), int64
        ``n`` at least ``len(plan)``.
    """
    if len(plan) > plan_f.shape[0] or len(plan) > plan_i.shape[0]:
        raise InvalidInputError(
            f"simulated user: a plan of {len(plan)} steps, room for {plan_f.shape[0]}"
        )
    for i, task in enumerate(plan):
        target = task.target
        if target.dim != 3:
            raise InvalidInputError(
                f"simulated user: plan step {i} has a {target.dim}-D target; expected 3-D"
            )
        row = plan_f[i]
        row[:3] = target.position
        row[3:7] = target.quaternion
        row[P_TOLERANCE] = task.position_tolerance or params.position_tolerance
        row[P_ANGLE_TOLERANCE] = task.angle_tolerance or params.angle_tolerance
        upright = task.upright_axis
        if upright is not None:
            if np.shape(upright) != (3,):
                raise InvalidInputError(
                    f"simulated user: plan step {i}: upright_axis must have shape (3,)"
                )
            row[P_UPRIGHT : P_UPRIGHT + 3] = upright
        gripper = {None: NO_ACTION, "close": CLOSE, "open": OPEN}[task.gripper]
        plan_i[i] = (target.orientation is not None, gripper, upright is not None)


# --- kernels ---------------------------------------------------------------------------------


@kernel
def _begin(
    state: np.ndarray, params: np.ndarray, plan_f: np.ndarray, task: int, pose: np.ndarray,
    path: np.ndarray, segments: np.ndarray, blocks: np.ndarray,
) -> None:  # fmt: skip
    """Take up plan step ``task`` and plan its path from ``pose`` (7,).

    ``PATH_POINTS`` points straight from the position of ``pose`` to the target, for a
    lifting user raised by ``transit_lift(start, target, lift)`` times ``sin(pi s)``
    (``s`` from 0 to 1 along the path).
    """
    s = state[0]
    c = params[0]
    s["task"] = task
    sx, sy, sz = pose[0], pose[1], pose[2]
    gx, gy, gz = plan_f[task, 0], plan_f[task, 1], plan_f[task, 2]
    dx, dy, dz = gx - sx, gy - sy, gz - sz
    n = path.shape[1]
    for i in range(n):
        path[0, i] = sx + _S[i] * dx
        path[1, i] = sy + _S[i] * dy
        path[2, i] = sz + _S[i] * dz
    if c["style"] == STYLE_LIFT:
        lift = _lift_height(dx, dy, c["lift"])
        for i in range(n):
            path[2, i] = path[2, i] + lift * _SIN_S[i]
    _measure(path, segments, blocks)
    s["nearest"] = 0
    s["off_task"] = -1
    s["has_wait"] = False
    s["plan_due"] = c["plan_pause"] > 0.0


@kernel
def _measure(path: np.ndarray, segments: np.ndarray, blocks: np.ndarray) -> None:
    """The lengths of the segments of ``path`` (3, n) and its blocks' bounding spheres.

    ``segments`` (n - 1,), m; ``blocks`` (ceil(n / _BLOCK), 4): the centre (the mean) and
    radius of each run of ``_BLOCK`` points, m.
    """
    n = path.shape[1]
    for i in range(n - 1):
        a = path[0, i + 1] - path[0, i]
        b = path[1, i + 1] - path[1, i]
        e = path[2, i + 1] - path[2, i]
        segments[i] = math.sqrt(a * a + b * b + e * e)
    for blk in range(blocks.shape[0]):
        lo, hi = blk * _BLOCK, min(n, (blk + 1) * _BLOCK)
        for j in range(3):
            total = 0.0
            for i in range(lo, hi):
                total += path[j, i]
            blocks[blk, j] = total / (hi - lo)
        radius = 0.0
        for i in range(lo, hi):
            a = path[0, i] - blocks[blk, 0]
            b = path[1, i] - blocks[blk, 1]
            e = path[2, i] - blocks[blk, 2]
            radius = max(radius, math.sqrt(a * a + b * b + e * e))
        # Widened so that rounding never excludes the block that holds the nearest point.
        blocks[blk, 3] = radius * (1.0 + 1e-9) + 1e-12


@kernel
def _aim(
    state: np.ndarray, path: np.ndarray, pos: np.ndarray, segments: np.ndarray,
    blocks: np.ndarray, lookahead: float,
) -> int:  # fmt: skip
    """Index of the point ``lookahead`` (m) along ``path`` from its point nearest ``pos``.

    The nearest point is the first of equal nearest ones (``numpy.argmin`` of the squared
    distances); the index is the first ``j`` from it where the summed lengths of the
    segments ``nearest .. j`` reach ``lookahead`` (``numpy.searchsorted`` of their
    ``cumsum``), the last point if none does. Only runs of points whose bounding sphere
    can hold a point as near as the best so far are searched; the first bound is the
    distance of the last step's nearest point (``state["nearest"]``), which the user's
    position is usually still close to. A position that is not finite gives the first
    point whose distance is NaN.
    """
    s = state[0]
    n = path.shape[1]
    px, py, pz = pos[0], pos[1], pos[2]
    nearest = 0
    if not math.isfinite(px + py + pz):
        for i in range(n):
            a, b, e = path[0, i] - px, path[1, i] - py, path[2, i] - pz
            total = a * a + b * b + e * e
            if total != total:
                nearest = i
                break
    else:
        hint = s["nearest"]
        a, b, e = path[0, hint] - px, path[1, hint] - py, path[2, hint] - pz
        bound = a * a + b * b + e * e
        best = math.inf
        for blk in range(blocks.shape[0]):
            a, b, e = blocks[blk, 0] - px, blocks[blk, 1] - py, blocks[blk, 2] - pz
            gap = math.sqrt(a * a + b * b + e * e) - blocks[blk, 3]
            # A margin of 1e-9 of the squared distance keeps rounding out of the pruning.
            if gap > 0.0 and gap * gap > bound * (1.0 + 1e-9):
                continue
            for i in range(blk * _BLOCK, min(n, (blk + 1) * _BLOCK)):
                a, b, e = path[0, i] - px, path[1, i] - py, path[2, i] - pz
                total = a * a + b * b + e * e
                if total < best:
                    best = total
                    nearest = i
            bound = min(bound, best)
        s["nearest"] = nearest
    ahead = 0.0
    for j in range(nearest, n - 1):
        ahead += segments[j]
        if not ahead < lookahead:
            return j
    return n - 1


@kernel
def _offsets(
    state: np.ndarray, plan_f: np.ndarray, plan_i: np.ndarray, pose: np.ndarray
) -> tuple[float, float]:
    """Distance, m, and angle, rad, from ``pose`` (7,) to the current step's target.

    The angle is 0 for a target without orientation. Computed once per :func:`user_act`
    (``state["off_task"]`` is reset there; several decisions of a step need them).
    """
    s = state[0]
    task = s["task"]
    if s["off_task"] != task:
        dx = plan_f[task, 0] - pose[0]
        dy = plan_f[task, 1] - pose[1]
        dz = plan_f[task, 2] - pose[2]
        angle = 0.0
        if plan_i[task, 0]:
            angle = quat_angle(
                (pose[3], pose[4], pose[5], pose[6]),
                (plan_f[task, 3], plan_f[task, 4], plan_f[task, 5], plan_f[task, 6]),
            )
        s["off_distance"] = math.sqrt(dx * dx + dy * dy + dz * dz)
        s["off_angle"] = angle
        s["off_task"] = task
    return s["off_distance"], s["off_angle"]


@kernel
def _wanted_mode(
    state: np.ndarray, params: np.ndarray, plan_f: np.ndarray, plan_i: np.ndarray,
    pose: np.ndarray, gripper: float, current: int,
) -> int:  # fmt: skip
    """The mode the user needs now, ``NO_MODE`` when the step is done for the user.

    Upright first (a carried bottle tilted beyond the angle tolerance is turned back),
    then translation, rotation, the gripper; but a user who is rotating finishes the
    rotation unless the position has drifted by more than ``finish_margin`` times its
    tolerance meanwhile.
    """
    task = state[0]["task"]
    distance, angle = _offsets(state, plan_f, plan_i, pose)
    position_tolerance = plan_f[task, P_TOLERANCE]
    angle_tolerance = plan_f[task, P_ANGLE_TOLERANCE]
    angle_off = angle > angle_tolerance
    if plan_i[task, 2]:
        u = (plan_f[task, P_UPRIGHT], plan_f[task, P_UPRIGHT + 1], plan_f[task, P_UPRIGHT + 2])
        axis = qrotate((pose[3], pose[4], pose[5], pose[6]), u)
        if math.acos(min(max(axis[2], -1.0), 1.0)) > angle_tolerance:
            return ROTATION
    if (
        current == ROTATION
        and angle_off
        and distance <= params[0]["finish_margin"] * position_tolerance
    ):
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
def _deflect(
    state: np.ndarray, d0: float, d1: float, d2: float, magnitude: float, gain_noise: float
) -> tuple[float, float, float]:
    """Noisy deflection of ``magnitude`` along the unit direction ``d``, each in [-1, 1].

    The direction noise ``e`` (times ``gain_noise``), its component orthogonal to ``d``,
    turns it (the deflection's direction is ``d + e - (e . d) d`` normalised); the
    magnitude is scaled by ``1 +`` the magnitude noise (at least 0); an axis beyond 1
    scales all three down.
    """
    s = state[0]
    e = s["noise_direction"]
    e0, e1, e2 = gain_noise * e[0], gain_noise * e[1], gain_noise * e[2]
    along = e0 * d0 + e1 * d1 + e2 * d2
    n0, n1, n2 = (d0 + e0) - along * d0, (d1 + e1) - along * d1, (d2 + e2) - along * d2
    # Poses, targets and noise are finite (Pose and UserParams check them). A pose that
    # is not gives NaN axes: max() keeps a NaN first argument, and NaN > 1.0 is False.
    size = max(math.sqrt(n0 * n0 + n1 * n1 + n2 * n2), 1e-9)
    gain = max(0.0, 1.0 + s["noise_magnitude"])
    a0 = (n0 / size) * magnitude * gain
    a1 = (n1 / size) * magnitude * gain
    a2 = (n2 / size) * magnitude * gain
    peak = max(abs(a0), abs(a1), abs(a2))
    if peak > 1.0:
        return a0 / peak, a1 / peak, a2 / peak
    return a0, a1, a2


@kernel
def _translate(
    state: np.ndarray, params: np.ndarray, plan_f: np.ndarray, plan_i: np.ndarray,
    pose: np.ndarray, fine: bool, path: np.ndarray, segments: np.ndarray, blocks: np.ndarray,
) -> tuple[float, float, float]:  # fmt: skip
    """The deflection in translation towards the current step's target.

    Towards the aim point on the path (:func:`_aim`), straight at the target inside
    ``fine_radius``, or along the one axis of an axis-at-a-time user; ``speed`` slowed
    proportionally inside ``fine_radius`` down to ``min_speed`` (``min_speed`` when
    ``fine``). Acceptance: while the pose is within ``acceptance`` of its nearest path
    point, the user deflects along the path (from that point to the aim point) instead
    of back onto it, so an offset the robot made (assistance, or the user's own drift)
    stands; beyond it the user steers back to the path.
    """
    s = state[0]
    c = params[0]
    task = s["task"]
    gx, gy, gz = plan_f[task, 0], plan_f[task, 1], plan_f[task, 2]
    distance = _offsets(state, plan_f, plan_i, pose)[0]
    fine_radius = c["fine_radius"]
    if c["style"] == STYLE_AXIS:
        # The current axis is kept while its component is above half the tolerance and at
        # least half the largest one; otherwise the largest component's (the first).
        ex, ey, ez = gx - pose[0], gy - pose[1], gz - pose[2]
        size = (abs(ex), abs(ey), abs(ez))
        current = s["axis"]
        largest = max(size[0], size[1], size[2])
        tolerance = plan_f[task, P_TOLERANCE]
        if 0 <= current < 3 and size[current] > 0.5 * tolerance and 2.0 * size[current] >= largest:
            axis = current
        else:
            axis = 0
            for k in range(1, 3):
                if size[k] > size[axis]:
                    axis = k
        s["axis"] = axis
        delta = (
            ex if axis == 0 else 0.0,
            ey if axis == 1 else 0.0,
            ez if axis == 2 else 0.0,
        )
    elif distance < fine_radius:
        delta = (gx - pose[0], gy - pose[1], gz - pose[2])
    else:
        index = _aim(state, path, pose, segments, blocks, c["lookahead"])
        row = min(index, path.shape[1] - 1)
        delta = (path[0, row] - pose[0], path[1, row] - pose[1], path[2, row] - pose[2])
        if c["acceptance"] > 0.0 and row > s["nearest"]:
            near = s["nearest"]
            ox, oy = pose[0] - path[0, near], pose[1] - path[1, near]
            oz = pose[2] - path[2, near]
            if math.sqrt(ox * ox + oy * oy + oz * oz) <= c["acceptance"]:
                delta = (
                    path[0, row] - path[0, near],
                    path[1, row] - path[1, near],
                    path[2, row] - path[2, near],
                )
    scale = max(math.sqrt(delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]), 1e-9)
    speed = c["speed"]
    magnitude = speed * min(max(distance / fine_radius, c["min_speed"] / speed), 1.0)
    if fine:
        magnitude = c["min_speed"]
    return _deflect(state, delta[0] / scale, delta[1] / scale, delta[2] / scale, magnitude, 1.0)


@kernel
def _rotate(
    state: np.ndarray, params: np.ndarray, plan_f: np.ndarray, pose: np.ndarray, careful: bool
) -> tuple[float, float, float]:
    """The deflection in rotation about the axis of the remaining rotation to the target.

    ``speed`` slowed proportionally inside ``fine_angle`` down to ``min_speed``, both
    times ``rotation_speed``; the direction noise times ``rotation_noise`` unless
    ``careful`` (pouring: a person tilting a held bottle of liquid watches it).
    """
    c = params[0]
    task = state[0]["task"]
    target = (plan_f[task, 3], plan_f[task, 4], plan_f[task, 5], plan_f[task, 6])
    ex, ey, ez = rotation_error(target, (pose[3], pose[4], pose[5], pose[6]))
    angle = math.sqrt(ex * ex + ey * ey + ez * ez)
    scale = max(angle, 1e-9)
    speed = c["speed"]
    magnitude = speed * min(max(angle / c["fine_angle"], c["min_speed"] / speed), 1.0)
    magnitude *= c["rotation_speed"]
    gain = 1.0 if careful else c["rotation_noise"]
    return _deflect(state, ex / scale, ey / scale, ez / scale, magnitude, gain)


@kernel
def _observe(
    state: np.ndarray, params: np.ndarray, seen_t: np.ndarray, seen_p: np.ndarray,
    t: float, pose: np.ndarray,
) -> int:  # fmt: skip
    """Remember ``pose`` (7,) seen at ``t`` (s); the row of the pose the user acts on.

    That is the newest pose at least ``reaction_delay`` old (the oldest kept, if none
    is); older ones are dropped. -1 when the ring buffer is full.
    """
    s = state[0]
    cap = seen_t.shape[0]
    if s["seen_count"] >= cap:
        s["error"] = ERROR_SEEN
        return -1
    tail = (s["seen_head"] + s["seen_count"]) % cap
    seen_t[tail] = t
    for j in range(7):
        seen_p[tail, j] = pose[j]
    s["seen_count"] += 1
    delay = params[0]["reaction_delay"]
    while s["seen_count"] > 1 and seen_t[(s["seen_head"] + 1) % cap] <= t - delay:
        s["seen_head"] = (s["seen_head"] + 1) % cap
        s["seen_count"] -= 1
    return s["seen_head"]


@kernel
def _unstick(
    state: np.ndarray, params: np.ndarray, plan_f: np.ndarray, plan_i: np.ndarray,
    pose: np.ndarray, t: float, wanted: int,
) -> int:  # fmt: skip
    """The mode to work in, given that the wanted one may be getting nowhere.

    When translating (rotating) has not reduced the error of the current step (over its
    tolerance) by a tenth for ``stuck_time``, the user works on the other part of the
    error for as long, if it has one: as a person whose robot does not give way tries
    another way round.
    """
    s = state[0]
    if wanted != TRANSLATION and wanted != ROTATION:
        s["has_progress"] = False
        return wanted
    stuck_time = params[0]["stuck_time"]
    task = s["task"]
    distance, angle = _offsets(state, plan_f, plan_i, pose)
    e0 = distance / plan_f[task, P_TOLERANCE]
    e1 = angle / plan_f[task, P_ANGLE_TOLERANCE]
    other = ROTATION if wanted == TRANSLATION else TRANSLATION
    other_error = e0 if other == TRANSLATION else e1
    if t < s["avoid_until"] and wanted == s["avoided"]:
        return other if other_error > 1.0 else wanted
    error = e0 if wanted == TRANSLATION else e1
    if (
        not s["has_progress"]
        or s["progress_mode"] != wanted
        or s["progress_task"] != task
        or error < 0.9 * s["progress_error"]
    ):
        s["has_progress"] = True
        s["progress_mode"] = wanted
        s["progress_task"] = task
        s["progress_error"] = error
        s["progress_t"] = t
    elif t - s["progress_t"] > stuck_time and other_error > 1.0:
        s["avoided"] = wanted
        s["avoid_until"] = t + stuck_time
        s["has_progress"] = False
        return other
    return wanted


@kernel
def _assisted_rotation(
    state: np.ndarray, plan_f: np.ndarray, plan_i: np.ndarray, pose: np.ndarray, t: float
) -> bool:
    """Whether the robot turns towards the target by more than 0.02 rad/s by itself.

    Measured between the calls (the angle is remembered at each); False for a target
    without orientation.
    """
    s = state[0]
    if not plan_i[s["task"], 0]:
        return False
    angle = _offsets(state, plan_f, plan_i, pose)[1]
    had, previous_t, previous_angle = s["has_last_angle"], s["last_t"], s["last_angle"]
    s["has_last_angle"] = True
    s["last_t"] = t
    s["last_angle"] = angle
    if not had or t <= previous_t:
        return False
    return (previous_angle - angle) / (t - previous_t) > 0.02


@kernel
def _set_axes(state: np.ndarray, axes: tuple[float, float, float], action: int) -> int:
    s = state[0]
    out = s["axes"]
    out[0], out[1], out[2] = axes
    s["action"] = action
    return action


@kernel
def _pause(state: np.ndarray, until: float, kind: int) -> int:
    """Release the handle until ``until`` (s), a pause of action code ``kind``."""
    s = state[0]
    s["pause_until"] = until
    s["pause_kind"] = kind
    s["action"] = kind
    return kind


@kernel
def _move(state: np.ndarray, params: np.ndarray, axes: tuple[float, float, float], t: float) -> int:
    """Deflect ``axes``, or stop to check after ``check_every`` s of moving (move-and-check).

    The check lasts ``check_time`` s with the handle released; ``check_every`` 0 never.
    """
    s = state[0]
    c = params[0]
    if s["action"] != MOVING:
        s["moving_since"] = t
    elif c["check_every"] > 0.0 and t - s["moving_since"] >= c["check_every"]:
        return _pause(state, t + c["check_time"], CHECKING)
    return _set_axes(state, axes, MOVING)


@kernel
def user_start(
    state: np.ndarray, params: np.ndarray, plan_f: np.ndarray, n_steps: int,
    path: np.ndarray, segments: np.ndarray, blocks: np.ndarray, seen_t: np.ndarray,
    seen_p: np.ndarray, t: float, pose: np.ndarray,
) -> None:  # fmt: skip
    """Take up the plan of the first ``n_steps`` rows of ``plan_f`` (and ``plan_i``).

    From the end-effector pose ``pose`` (7,: position, m; quaternion) at time ``t`` (s):
    the first step's path starts there, and the user has seen only this pose.
    """
    s = state[0]
    s["n_steps"] = n_steps
    _begin(state, params, plan_f, 0, pose, path, segments, blocks)
    s["seen_head"] = 0
    s["seen_count"] = 1
    seen_t[0] = t
    for j in range(7):
        seen_p[0, j] = pose[j]
    s["has_last_angle"] = False
    s["has_progress"] = False


@kernel
def user_act(
    state: np.ndarray, params: np.ndarray, plan_f: np.ndarray, plan_i: np.ndarray,
    path: np.ndarray, segments: np.ndarray, blocks: np.ndarray, seen_t: np.ndarray,
    seen_p: np.ndarray, rng: np.random.Generator, t: float, pose: np.ndarray,
    gripper: float, mode: int, dt: float,
) -> int:  # fmt: skip
    """The joystick reading the user produces at time ``t`` (s); the action code.

    The user sees ``pose`` (7,) ``reaction_delay`` late. The reading is in
    ``state["axes"]`` (3,), ``state["button"]`` and ``state["action"]``.
    """
    s = state[0]
    c = params[0]
    out = s["axes"]
    out[0], out[1], out[2] = 0.0, 0.0, 0.0
    s["button"] = False
    s["off_task"] = -1
    if s["task"] < 0:
        s["action"] = DONE
        return DONE
    row = _observe(state, params, seen_t, seen_p, t, pose)
    if row < 0:
        s["action"] = DONE
        return DONE
    seen = seen_p[row]
    # The noise advances every step, direction then magnitude.
    noise = s["noise_direction"]
    decay, spread = c["direction_decay"], c["direction_spread"]
    for k in range(3):
        noise[k] = decay * noise[k] + spread * rng.standard_normal()
    s["noise_magnitude"] = (
        c["magnitude_decay"] * s["noise_magnitude"] + c["magnitude_spread"] * rng.standard_normal()
    )
    if t < s["switch_until"]:
        press = s["presses"] > 0 and t >= s["press_at"]
        if press:
            s["presses"] -= 1
            s["press_at"] = s["press_at"] + max(c["press_gap"], 2.0 * dt)
        s["button"] = press
        s["action"] = SWITCHING
        return SWITCHING
    if t < s["pause_until"]:
        s["action"] = s["pause_kind"]
        return s["pause_kind"]
    # A via point is dropped once the robot is nearer the step after it than the via is.
    while s["task"] + 1 < s["n_steps"]:
        nxt, via = s["task"] + 1, s["task"]
        ax, ay, az = plan_f[nxt, 0] - seen[0], plan_f[nxt, 1] - seen[1], plan_f[nxt, 2] - seen[2]
        bx = plan_f[nxt, 0] - plan_f[via, 0]
        by = plan_f[nxt, 1] - plan_f[via, 1]
        bz = plan_f[nxt, 2] - plan_f[via, 2]
        if math.sqrt(ax * ax + ay * ay + az * az) < math.sqrt(bx * bx + by * by + bz * bz):
            _begin(state, params, plan_f, nxt, seen, path, segments, blocks)
            s["plan_due"] = False  # passing a via point on the way is no new plan
        else:
            break
    wanted = _wanted_mode(state, params, plan_f, plan_i, seen, gripper, mode)
    while wanted == NO_MODE and s["task"] + 1 < s["n_steps"]:
        _begin(state, params, plan_f, s["task"] + 1, seen, path, segments, blocks)
        wanted = _wanted_mode(state, params, plan_f, plan_i, seen, gripper, mode)
    if wanted == NO_MODE:
        s["action"] = DONE
        return DONE
    if s["plan_due"]:
        # Planning the new step: look at its target before the first move.
        s["plan_due"] = False
        return _pause(state, t + rng.lognormal(c["log_plan_pause"], 0.5), PLANNING)
    wanted = _unstick(state, params, plan_f, plan_i, seen, t, wanted)
    if wanted == ROTATION and mode == TRANSLATION:
        # Patience: while assistance turns the wrist, keep translating (fine) instead.
        if _assisted_rotation(state, plan_f, plan_i, seen, t):
            if not s["has_wait"]:
                s["has_wait"] = True
                s["wait_since"] = t
            if t - s["wait_since"] < c["patience"]:
                axes = _translate(state, params, plan_f, plan_i, seen, True, path, segments, blocks)
                return _move(state, params, axes, t)
        s["has_wait"] = False
    if wanted != mode and c["check_every"] > 0.0 and s["action"] == MOVING:
        # Move-and-check: a user who was moving looks (the handle released for a
        # reaction time, so that the pose seen is the pose now) before leaving the mode.
        return _pause(state, t + c["reaction_delay"] + dt, LOOKING)
    if wanted != mode:
        # The button cycles TRANSLATION -> ROTATION -> GRIPPER: one or two presses. A
        # second press follows the first after press_gap, as people press twice, within
        # the one release of the handle.
        presses = (wanted - mode) % 3
        gap = max(c["press_gap"], 2.0 * dt)
        s["switch_until"] = t + max(c["switch_dwell"], 2.0 * dt) + (presses - 1) * gap
        s["press_at"] = t + 0.5 * c["switch_dwell"]
        s["presses"] = presses
        s["action"] = SWITCHING
        return SWITCHING
    if wanted != GRIPPER and rng.random() < c["pause_rate"] * dt / 60.0:
        return _pause(state, t + rng.lognormal(c["log_pause_mean"], 0.5), PAUSING)
    if wanted == TRANSLATION:
        axes = _translate(state, params, plan_f, plan_i, seen, False, path, segments, blocks)
        return _move(state, params, axes, t)
    if wanted == ROTATION:
        # Pouring: the bottle is held (fingers closed) and no longer kept upright.
        careful = gripper >= 0.5 and not plan_i[s["task"], 2]
        return _move(state, params, _rotate(state, params, plan_f, seen, careful), t)
    sign = 1.0 if plan_i[s["task"], 1] == CLOSE else -1.0
    return _set_axes(state, (0.0, 0.0, sign), GRIPPING)
