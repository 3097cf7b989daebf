"""The demonstrator: an expert who teleoperates the skills with direct control.

A different model from the study's users, so that the study does not measure itself:
where a :class:`~lfdassist.users.SimulatedUser` pursues a path with constant deflection,
noise and pauses, the demonstrator plans a minimum-jerk reference in time (a
bell-shaped speed profile, lifting by a fixed height on the way) and tracks it with a
feedforward-plus-feedback law, one joystick mode at a time: first the position, then the
orientation, then the gripper, as a researcher recording demonstrations with a Kinova
joystick does.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lfdassist.command import CommandScale
from lfdassist.joystick import JoystickMode
from lfdassist.spatial import Pose, quat_angle, quat_conjugate, quat_log, quat_multiply, slerp
from lfdassist.users._lift import transit_lift
from lfdassist.users._task import UserTask
from lfdassist.users._user import UserAction

__all__ = ["Demonstrator", "DemonstratorParams"]


def _min_jerk(s: float) -> tuple[float, float]:
    """Minimum-jerk progress and its derivative at normalised time ``s`` in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4


@dataclass(frozen=True)
class DemonstratorParams:
    """Style of the demonstrator.

    Parameters
    ----------
    lift : float
        Lift over the straight line, m.
    mean_speed : float
        Average translation speed of a movement, m/s (sets its duration).
    mean_turn_rate : float
        Average rotation speed, rad/s.
    gain : float
        Feedback gain on the tracking error, 1/s.
    switch_dwell : float
        Time a mode switch costs, s.
    position_tolerance, angle_tolerance : float
        When the demonstrator considers the pose reached (m, rad).
    """

    lift: float = 0.08
    mean_speed: float = 0.08
    mean_turn_rate: float = 0.2
    gain: float = 4.0
    switch_dwell: float = 0.4
    position_tolerance: float = 0.004
    angle_tolerance: float = 0.03


class Demonstrator:
    """Expert teleoperator that records demonstrations under direct control.

    Parameters
    ----------
    params : DemonstratorParams, optional
    scale : CommandScale, optional
        Velocity at full deflection.
    """

    def __init__(
        self, params: DemonstratorParams | None = None, scale: CommandScale | None = None
    ) -> None:
        self.params = DemonstratorParams() if params is None else params
        self.scale = CommandScale() if scale is None else scale
        self._task: UserTask | None = None
        self._steps: list[UserTask] = []
        self._phase = "translate"
        self._t0 = 0.0
        self._start = Pose(np.zeros(3))
        self._duration = 1.0
        self._switch_until = -1.0
        self._press_pending = False

    def start(self, plan: UserTask | Sequence[UserTask], pose: Pose, t: float) -> None:
        """Plan the movement of a new subtask (one step or several) from ``pose`` at ``t``."""
        steps = [plan] if isinstance(plan, UserTask) else list(plan)
        self._steps = steps[1:]
        self._plan(steps[0], pose, t)

    def _plan(self, task: UserTask, pose: Pose, t: float) -> None:
        self._task = task
        self._start = pose
        self._t0 = t
        self._phase = "translate"
        distance = float(np.linalg.norm(task.target.position - pose.position))
        self._duration = max(1.0, distance / self.params.mean_speed)

    def _begin(self, phase: str, pose: Pose, t: float) -> None:
        assert self._task is not None
        self._phase = phase
        self._start = pose
        self._t0 = t
        if phase == "rotate" and self._task.target.orientation is not None:
            angle = float(quat_angle(pose.quaternion, self._task.target.orientation))
            self._duration = max(0.5, angle / self.params.mean_turn_rate)

    def act(
        self, t: float, pose: Pose, gripper: float, mode: JoystickMode, dt: float
    ) -> UserAction:
        """Joystick reading at time ``t``; same signature as :meth:`SimulatedUser.act`."""
        zero = np.zeros(3)
        if self._task is None:
            return UserAction(zero, False, "done")
        if t < self._switch_until:
            press = self._press_pending and t >= self._switch_until - 0.5 * self.params.switch_dwell
            if press:
                self._press_pending = False
            return UserAction(zero, press, "switching")
        p = self.params
        target = self._task.target
        wanted = {
            "translate": JoystickMode.TRANSLATION,
            "rotate": JoystickMode.ROTATION,
            "grip": JoystickMode.GRIPPER,
        }.get(self._phase)
        if wanted is None:
            return UserAction(zero, False, "done")
        if wanted != mode:
            self._switch_until = t + max(p.switch_dwell, 2.0 * dt)
            self._press_pending = True
            return UserAction(zero, False, "switching")
        s = (t - self._t0) / self._duration
        if self._phase == "translate":
            progress, rate = _min_jerk(s)
            start, goal = self._start.position, target.position
            ref = start + progress * (goal - start)
            vel = rate / self._duration * (goal - start)
            if ref.size == 3:
                lift = transit_lift(start, goal, p.lift)
                ref[2] += lift * np.sin(np.pi * progress)
                vel[2] += lift * np.pi * np.cos(np.pi * progress) * rate / self._duration
            twist = vel + p.gain * (ref - pose.position)
            tol = min(p.position_tolerance, self._task.position_tolerance or np.inf)
            if s >= 1.0 and np.linalg.norm(goal - pose.position) < tol:
                self._begin("rotate" if target.orientation is not None else "grip", pose, t)
                return UserAction(zero, False, "moving")
            return UserAction(self._axes(twist, self.scale.linear), False, "moving")
        if self._phase == "rotate":
            assert target.orientation is not None
            progress, _ = _min_jerk(s)
            ref = slerp(self._start.quaternion, target.orientation, progress)
            nxt = slerp(
                self._start.quaternion, target.orientation, _min_jerk(s + dt / self._duration)[0]
            )
            omega = 2.0 * quat_log(quat_multiply(nxt, quat_conjugate(ref))) / dt
            omega = omega + p.gain * 2.0 * quat_log(
                quat_multiply(ref, quat_conjugate(pose.quaternion))
            )
            tol = min(p.angle_tolerance, self._task.angle_tolerance or np.inf)
            if s >= 1.0 and quat_angle(pose.quaternion, target.orientation) < tol:
                self._begin("grip", pose, t)
                return UserAction(zero, False, "moving")
            return UserAction(self._axes(omega, self.scale.angular), False, "moving")
        action = self._task.gripper
        if (
            action is None
            or (action == "close" and gripper >= 0.95)
            or (action == "open" and gripper <= 0.05)
        ):
            if self._steps:
                self._plan(self._steps.pop(0), pose, t)
                return UserAction(zero, False, "moving")
            self._phase = "done"
            return UserAction(zero, False, "done")
        return UserAction(
            np.array([0.0, 0.0, 1.0 if action == "close" else -1.0]), False, "gripping"
        )

    @staticmethod
    def _axes(velocity: np.ndarray, limit: float) -> np.ndarray:
        axes = velocity / limit
        peak = float(np.max(np.abs(axes)))
        return axes / peak if peak > 1.0 else axes
