"""A simulated joystick user driving in closed loop on what the robot actually does.

The user holds an intended target per subtask and looks at the robot's pose as it was a
reaction time ago. Each control step it decides which joystick mode it needs (translation
while the position is off, rotation while the orientation is off, the gripper mode for
the final grasp or release), switches modes with the button when needed (a switch costs a
dwell time with the handle released), and deflects the three axes of the active mode:
towards the next point of its own path (straight, or lifting like the demonstrations),
slowing down near the target, with coloured direction and magnitude noise, and with
spontaneous pauses. When the robot turns the wrist by itself (assistance), the user keeps
translating for a while instead of switching to rotation, so good assistance saves mode
switches.
"""

from __future__ import annotations

import math
import sys
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np

from lfdassist._validation import clip_float
from lfdassist.joystick import JoystickMode
from lfdassist.spatial import (
    Pose,
    quat_angle,
    quat_conjugate,
    quat_log,
    quat_multiply,
    quat_rotate,
)
from lfdassist.users._lift import transit_lift
from lfdassist.users._noise import OrnsteinUhlenbeck
from lfdassist.users._params import UserParams
from lfdassist.users._task import UserTask

__all__ = ["FINISH_MARGIN", "STUCK_TIME", "SimulatedUser", "UserAction"]

FINISH_MARGIN = 3.0
"""A user who is rotating goes back to translation only once the position is off by more
than this many times its tolerance (a person finishes the turn in hand first)."""

STUCK_TIME = 4.0
"""How long a user keeps working in one mode without getting closer before trying the
other part of the error (translation or rotation) for as long, s."""

_LOOKAHEAD = 0.04
"""Distance along the path ahead of the nearest point that the user aims at, m."""

_F64 = np.dtype(np.float64)


@dataclass(frozen=True, eq=False)
class UserAction:
    """One joystick reading.

    Attributes
    ----------
    axes : numpy.ndarray, shape (3,)
        Left-right, front-back and twist deflection, each in ``[-1, 1]``.
    button : bool
        Whether the mode button is pressed.
    state : str
        What the user is doing: ``moving``, ``switching``, ``pausing``, ``gripping`` or
        ``done``.
    """

    axes: np.ndarray
    button: bool
    state: str


class SimulatedUser:
    """A joystick user with an individual style.

    Parameters
    ----------
    params : UserParams
    seed : int, optional
        Seed of the user's noise, pauses and decisions.
    """

    def __init__(self, params: UserParams, seed: int = 0) -> None:
        self.params = params
        self._rng = np.random.default_rng(seed)
        p = params
        self._direction = OrnsteinUhlenbeck(3, p.direction_noise, p.noise_time, self._rng)
        self._magnitude = OrnsteinUhlenbeck(1, p.magnitude_noise, p.noise_time, self._rng)
        self._task: UserTask | None = None
        self._steps: list[UserTask] = []
        self._path = np.zeros((0, 3))
        self._segments = np.zeros(0)
        self._compiled_path = False
        self._offsets_memo: tuple[Pose, UserTask, float, float] | None = None
        self._seen: deque[tuple[float, Pose]] = deque()
        self._switch_until = -1.0
        self._press_at = -1.0
        self._press_pending = False
        self._pause_until = -1.0
        self._wait_since: float | None = None
        self._last_angle: tuple[float, float] | None = None
        self._progress: tuple[tuple[JoystickMode, int], float, float] | None = None
        self._avoided = JoystickMode.GRIPPER
        self._avoid_until = -1.0
        self._axis = -1

    @property
    def task(self) -> UserTask | None:
        """The current intention."""
        return self._task

    def start(self, plan: UserTask | Sequence[UserTask], pose: Pose, t: float) -> None:
        """Take up a new subtask from the robot's pose ``pose`` at time ``t`` (s).

        Parameters
        ----------
        plan : UserTask or sequence of UserTask
            The steps of the subtask in order (e.g. above the bottle, at the grasp,
            close); the user moves on to the next step when one is reached.
        pose : Pose
            The robot's pose now.
        t : float
            Time, s.
        """
        steps = [plan] if isinstance(plan, UserTask) else list(plan)
        self._steps = steps[1:]
        self._begin(steps[0], pose)
        self._seen.clear()
        self._seen.append((t, pose))
        self._last_angle = None
        self._progress = None

    def _begin(self, task: UserTask, pose: Pose) -> None:
        """Plan the path of one step from ``pose``."""
        self._task = task
        start = pose.position
        goal = task.target.position
        s = np.linspace(0.0, 1.0, 201)[:, None]
        path = start + s * (goal - start)
        if self.params.style == "lift" and path.shape[1] == 3:
            path[:, 2] += transit_lift(start, goal, self.params.lift) * np.sin(np.pi * s[:, 0])
        self._path = path
        # The lengths of the path's segments, once per path (``_translate`` needs them).
        self._segments = np.linalg.norm(np.diff(path, axis=0), axis=1)
        self._compiled_path = _compilable(path, self._segments)
        self._wait_since = None

    def _observed(self, t: float, pose: Pose) -> Pose:
        """The pose as the user perceives it: ``reaction_delay`` old."""
        self._seen.append((t, pose))
        while len(self._seen) > 1 and self._seen[1][0] <= t - self.params.reaction_delay:
            self._seen.popleft()
        return self._seen[0][1]

    def _wanted_mode(
        self, pose: Pose, gripper: float, current: JoystickMode
    ) -> JoystickMode | None:
        """The mode the user needs now, or None when the subtask is done for the user.

        Translation first, then rotation, then the gripper; but a user who is rotating
        finishes the rotation unless the position has drifted by more than
        ``FINISH_MARGIN`` times its tolerance meanwhile.
        """
        assert self._task is not None
        distance, angle = self._offsets(pose)
        task = self._task
        position_tolerance, angle_tolerance = self._tolerances()
        angle_off = angle > angle_tolerance
        if task.upright_axis is not None and pose.orientation is not None:
            axis = quat_rotate(pose.orientation, task.upright_axis)
            if math.acos(clip_float(float(axis[2]), -1.0, 1.0)) > angle_tolerance:
                return JoystickMode.ROTATION
        if (
            current == JoystickMode.ROTATION
            and angle_off
            and distance <= FINISH_MARGIN * position_tolerance
        ):
            return JoystickMode.ROTATION
        if distance > position_tolerance:
            return JoystickMode.TRANSLATION
        if angle_off:
            return JoystickMode.ROTATION
        action = self._task.gripper
        if (action == "close" and gripper < 0.95) or (action == "open" and gripper > 0.05):
            return JoystickMode.GRIPPER
        return None

    def _skip_passed_vias(self, pose: Pose) -> None:
        """Drop a via point once the robot is nearer the step after it than the via is.

        Assistance that heads straight for the goal can leave a via point behind; a
        person then goes on to the goal instead of turning back.
        """
        while self._task is not None and self._steps:
            nxt = self._steps[0].target.position
            via = self._task.target.position
            if _norm(nxt - pose.position) < _norm(nxt - via):
                self._begin(self._steps.pop(0), pose)
            else:
                return

    def _assisted_rotation(self, t: float, pose: Pose) -> bool:
        """Whether the robot is turning towards the target by itself (the user waits)."""
        assert self._task is not None
        target = self._task.target
        if target.orientation is None or pose.orientation is None:
            return False
        angle = self._offsets(pose)[1]
        previous = self._last_angle
        self._last_angle = (t, angle)
        if previous is None or t <= previous[0]:
            return False
        rate = (previous[1] - angle) / (t - previous[0])
        return rate > 0.02

    def _offsets(self, pose: Pose) -> tuple[float, float]:
        """Distance, m, and angle, rad, from ``pose`` to the current step's target.

        The angle is 0 unless both have an orientation. Several decisions of one step
        need them for the same (immutable) pose and step: they are computed once.
        """
        task = self._task
        assert task is not None
        memo = self._offsets_memo
        if memo is not None and memo[0] is pose and memo[1] is task:
            return memo[2], memo[3]
        target = task.target
        distance = _norm(target.position - pose.position)
        angle = 0.0
        if target.orientation is not None and pose.orientation is not None:
            angle = float(quat_angle(pose.orientation, target.orientation))
        self._offsets_memo = (pose, task, distance, angle)
        return distance, angle

    def _tolerances(self) -> tuple[float, float]:
        """Position (m) and angle (rad) tolerance of the current step: its own or the user's."""
        assert self._task is not None
        p, task = self.params, self._task
        return (
            task.position_tolerance or p.position_tolerance,
            task.angle_tolerance or p.angle_tolerance,
        )

    def _errors(self, pose: Pose) -> tuple[float, float]:
        """Position and orientation error to the current step over their tolerances."""
        distance, angle = self._offsets(pose)
        position_tolerance, angle_tolerance = self._tolerances()
        return distance / position_tolerance, angle / angle_tolerance

    def _unstick(self, t: float, pose: Pose, wanted: JoystickMode) -> JoystickMode:
        """The mode to work in, given that the wanted one may be getting nowhere.

        When translating (rotating) has not reduced the error of the current step by a
        tenth for ``STUCK_TIME``, the user works on the other part of the error for as
        long (if it has one), as a person whose robot does not give way tries another
        way round.
        """
        if wanted not in (JoystickMode.TRANSLATION, JoystickMode.ROTATION):
            self._progress = None
            return wanted
        errors = self._errors(pose)
        other = (
            JoystickMode.ROTATION
            if wanted == JoystickMode.TRANSLATION
            else JoystickMode.TRANSLATION
        )
        other_error = errors[0] if other == JoystickMode.TRANSLATION else errors[1]
        if t < self._avoid_until and wanted == self._avoided:
            return other if other_error > 1.0 else wanted
        error = errors[0] if wanted == JoystickMode.TRANSLATION else errors[1]
        key = (wanted, id(self._task))
        if self._progress is None or self._progress[0] != key or error < 0.9 * self._progress[1]:
            self._progress = (key, error, t)
        elif t - self._progress[2] > STUCK_TIME and other_error > 1.0:
            self._avoided, self._avoid_until = wanted, t + STUCK_TIME
            self._progress = None
            return other
        return wanted

    def act(
        self, t: float, pose: Pose, gripper: float, mode: JoystickMode, dt: float
    ) -> UserAction:
        """Read the joystick the user produces at time ``t``.

        Parameters
        ----------
        t : float
            Time, s.
        pose : Pose
            The robot's current end-effector pose (the user sees it delayed).
        gripper : float
            Finger closure in ``[0, 1]`` (0 open, 1 closed).
        mode : JoystickMode
            The joystick's active mode.
        dt : float
            Control period, s.

        Returns
        -------
        UserAction
        """
        zero = np.zeros(3)
        if self._task is None:
            return UserAction(zero, False, "done")
        p = self.params
        seen = self._observed(t, pose)
        noise_dir = self._direction.step(dt)
        noise_mag = float(self._magnitude.step(dt)[0])
        if t < self._switch_until:
            press = self._press_pending and t >= self._press_at
            if press:
                self._press_pending = False
            return UserAction(zero, press, "switching")
        if t < self._pause_until:
            return UserAction(zero, False, "pausing")
        self._skip_passed_vias(seen)
        wanted = self._wanted_mode(seen, gripper, mode)
        while wanted is None and self._steps:
            self._begin(self._steps.pop(0), seen)
            wanted = self._wanted_mode(seen, gripper, mode)
        if wanted is None:
            return UserAction(zero, False, "done")
        wanted = self._unstick(t, seen, wanted)
        if wanted == JoystickMode.ROTATION and mode == JoystickMode.TRANSLATION:
            # Patience: while assistance turns the wrist, keep translating (fine) instead.
            if self._assisted_rotation(t, seen):
                self._wait_since = t if self._wait_since is None else self._wait_since
                if t - self._wait_since < p.patience:
                    return UserAction(
                        self._translate(seen, noise_dir, noise_mag, fine=True), False, "moving"
                    )
            self._wait_since = None
        if wanted != mode:
            self._switch_until = t + max(p.switch_dwell, 2.0 * dt)
            self._press_at = t + 0.5 * p.switch_dwell
            self._press_pending = True
            return UserAction(zero, False, "switching")
        if wanted != JoystickMode.GRIPPER and self._rng.random() < p.pause_rate * dt / 60.0:
            self._pause_until = t + float(self._rng.lognormal(np.log(p.pause_mean), 0.5))
            return UserAction(zero, False, "pausing")
        if wanted == JoystickMode.TRANSLATION:
            return UserAction(self._translate(seen, noise_dir, noise_mag), False, "moving")
        if wanted == JoystickMode.ROTATION:
            return UserAction(self._rotate(seen, noise_dir, noise_mag), False, "moving")
        sign = 1.0 if self._task.gripper == "close" else -1.0
        return UserAction(np.array([0.0, 0.0, sign]), False, "gripping")

    def _translate(
        self, pose: Pose, noise_dir: np.ndarray, noise_mag: float, fine: bool = False
    ) -> np.ndarray:
        assert self._task is not None
        p = self.params
        pos = pose.position
        goal = self._task.target.position
        distance = self._offsets(pose)[0]  # |goal - pos|
        if p.style == "axis":
            delta = self._one_axis(goal - pos, self._tolerances()[0])
        elif distance < p.fine_radius:
            delta = goal - pos
        else:
            # The point _LOOKAHEAD along the path ahead of the point nearest ``pos``.
            path = self._path
            if (
                self._compiled_path
                and pos.dtype is _F64
                and pos.shape == (path.shape[1],)
                and "numba" in sys.modules
            ):
                index: int = _compiled_aim()(path, pos, self._segments, _LOOKAHEAD)
            else:
                index = _aim_index(path, pos, self._segments)
            delta = path[min(index, path.shape[0] - 1)] - pos
        direction = delta / max(_norm(delta), 1e-9)
        magnitude = p.speed * clip_float(distance / p.fine_radius, p.min_speed / p.speed, 1.0)
        if fine:
            magnitude = p.min_speed
        return _deflect(direction, magnitude, noise_dir, noise_mag)

    def _one_axis(self, error: np.ndarray, tolerance: float) -> np.ndarray:
        """``error`` (translation) reduced to the axis an axis-at-a-time user deflects now."""
        axis = _largest_axis(error, self._axis, tolerance)
        self._axis = axis
        single = np.zeros(3)
        single[axis] = error[axis]
        return single

    def _rotate(self, pose: Pose, noise_dir: np.ndarray, noise_mag: float) -> np.ndarray:
        assert self._task is not None and self._task.target.orientation is not None
        p = self.params
        error = 2.0 * quat_log(
            quat_multiply(self._task.target.orientation, quat_conjugate(pose.quaternion))
        )
        angle = _norm(error)
        direction = error / max(angle, 1e-9)
        magnitude = p.speed * clip_float(angle / p.fine_angle, p.min_speed / p.speed, 1.0)
        return _deflect(direction, magnitude, noise_dir, noise_mag)


def _largest_axis(error: np.ndarray, current: int, tolerance: float) -> int:
    """The joystick axis an axis-at-a-time user works on for ``error``, shape (3,).

    The current axis is kept while its component is above half the tolerance and at
    least half the largest component; otherwise the largest component's axis.
    """
    size = np.abs(error)
    if 0 <= current < 3 and size[current] > 0.5 * tolerance and 2.0 * size[current] >= size.max():
        return current
    return int(np.argmax(size))


def _deflect(
    direction: np.ndarray, magnitude: float, noise_dir: np.ndarray, noise_mag: float
) -> np.ndarray:
    """Noisy deflection of ``magnitude`` along ``direction``, each axis within [-1, 1]."""
    if not (
        type(direction) is np.ndarray
        and direction.dtype is _F64
        and direction.shape == (3,)
        and type(noise_dir) is np.ndarray
        and noise_dir.dtype is _F64
        and noise_dir.shape == (3,)
    ):
        noisy = direction + noise_dir - (noise_dir @ direction) * direction
        noisy = noisy / max(float(np.linalg.norm(noisy)), 1e-9)
        axes = noisy * magnitude * max(0.0, 1.0 + noise_mag)
        peak = float(np.max(np.abs(axes)))
        return axes / peak if peak > 1.0 else axes
    # The same elementwise operations on floats (the dot products stay NumPy's).
    along = float(noise_dir @ direction)
    (d0, d1, d2), (e0, e1, e2) = direction.tolist(), noise_dir.tolist()
    n0, n1, n2 = (d0 + e0) - along * d0, (d1 + e1) - along * d1, (d2 + e2) - along * d2
    size = max(_norm(np.array([n0, n1, n2])), 1e-9)
    gain = max(0.0, 1.0 + noise_mag)
    a0, a1, a2 = (
        (n0 / size) * magnitude * gain,
        (n1 / size) * magnitude * gain,
        (n2 / size) * magnitude * gain,
    )
    if math.isnan(a0 + a1 + a2):
        peak = float(np.max(np.abs(np.array([a0, a1, a2]))))  # NaN propagates, as in NumPy
    else:
        peak = max(abs(a0), abs(a1), abs(a2))
    if peak > 1.0:
        return np.array([a0 / peak, a1 / peak, a2 / peak])
    return np.array([a0, a1, a2])


def _norm(v: np.ndarray) -> float:
    """``float(numpy.linalg.norm(v))``; for a contiguous float64 vector without overhead."""
    if v.dtype is _F64 and v.ndim == 1 and v.flags.c_contiguous:
        # What numpy.linalg.norm computes for a vector: the root of its dot product.
        return math.sqrt(v.dot(v))
    return float(np.linalg.norm(v))


def _aim_index(path: np.ndarray, pos: np.ndarray, segments: np.ndarray) -> int:
    """Index of the point ``_LOOKAHEAD`` along ``path`` from its point nearest ``pos``.

    The same numbers as ::

        nearest = int(np.argmin(np.sum((path - pos) ** 2, axis=1)))
        ahead = np.cumsum(segments[nearest:])
        index = nearest + int(np.searchsorted(ahead, _LOOKAHEAD))

    (``segments`` the lengths of the path's segments, as ``_begin`` computes them); may
    be past the last point. Compiled for paths of 2-D and 3-D points once numba is loaded
    (the controllers load it; a trial with direct control alone does not pay for it),
    else those NumPy calls without their Python wrappers.
    """
    if (
        _compilable(path, segments)
        and pos.dtype is _F64
        and pos.shape == (path.shape[1],)
        and "numba" in sys.modules
    ):
        index: int = _compiled_aim()(path, pos, segments, _LOOKAHEAD)
        return index
    squares = path - pos
    squares *= squares  # ** 2
    nearest = int(np.add.reduce(squares, axis=1).argmin())
    return nearest + int(np.add.accumulate(segments[nearest:]).searchsorted(_LOOKAHEAD))


def _compilable(path: np.ndarray, segments: np.ndarray) -> bool:
    """Whether the compiled :func:`_aim_index` takes ``path`` and its ``segments``."""
    return (
        path.ndim == 2
        and path.shape[1] in (2, 3)
        and path.shape[0] == segments.shape[0] + 1
        and path.dtype is _F64
        and path.flags.c_contiguous
        and segments.dtype is _F64
    )


@cache
def _compiled_aim() -> Callable[..., int]:
    from numba import njit

    kernel: Callable[..., int] = njit(cache=True)(_aim_index_loop)
    return kernel


def _aim_index_loop(
    path: np.ndarray, pos: np.ndarray, segments: np.ndarray, lookahead: float
) -> int:
    """:func:`_aim_index` as loops (compiled by numba).

    A row's squared distance adds the squared components left to right, as NumPy's sum
    over a row of 2 or 3 does; the first minimum (or NaN) wins, as in ``numpy.argmin``.
    The running sum is ``numpy.cumsum``'s; the first index where it is not below
    ``lookahead`` is ``numpy.searchsorted``'s (which sorts NaN last).
    """
    n, dim = path.shape
    nearest = 0
    best = 0.0
    for i in range(n):
        d = path[i, 0] - pos[0]
        total = d * d
        for k in range(1, dim):
            d = path[i, k] - pos[k]
            total += d * d
        if total != total:
            nearest = i
            break
        if i == 0 or total < best:
            nearest = i
            best = total
    ahead = 0.0
    for j in range(nearest, n - 1):
        ahead += segments[j]
        if not ahead < lookahead:
            return j
    return n - 1
