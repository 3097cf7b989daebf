"""A scripted operator that does the whole task from observations (no learning involved).

It is the reference that shows the worlds and the task conditions work: it reaches the
bottle (from above and behind, the hand horizontal and pointing away from the robot),
closes the fingers, lifts, carries the bottle upright until its mouth is over the bowl,
rolls the hand about its approach axis to pour while keeping the mouth over the bowl,
rolls back once the pour subtask is done, puts the bottle back on its spot and opens the
fingers. Motion is a proportional pose controller on waypoints, with the speeds of the
joystick's full deflection at most.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from lfdassist.command import CommandScale
from lfdassist.sim._base import DT, Observation
from lfdassist.sim._worlds import make_world
from lfdassist.spatial import (
    Pose,
    quat_angle,
    quat_conjugate,
    quat_log,
    quat_multiply,
    quat_rotate,
)
from lfdassist.tasks import (
    POUR_TILT,
    SceneLayout,
    bottle_tilt,
    grasp_pose,
    hand_orientation,
    mouth_in_hand,
    over_container_pose,
    place_pose,
    pour_pose,
    pregrasp_pose,
)

__all__ = ["ScriptedOperator", "run_scripted_trial"]

_GAIN = 2.5
"""Proportional gain of the pose controller, 1/s."""


class ScriptedOperator:
    """Drives a world through the three subtasks.

    Parameters
    ----------
    layout : SceneLayout
        The scene (sizes and spots).
    scale : CommandScale, optional
        Speed limits (full deflection) of the commands it sends.
    pour_tilt : float, optional
        How far it tilts the bottle to pour, rad (default 115 degrees).
    """

    def __init__(
        self,
        layout: SceneLayout,
        scale: CommandScale | None = None,
        pour_tilt: float = POUR_TILT,
    ) -> None:
        self.layout = layout
        self.scale = scale or CommandScale()
        self.pour_tilt = pour_tilt
        self.phase = "pregrasp"
        self._ee_in_bottle: Pose | None = None
        self._carry: np.ndarray | None = None
        self._timer = 0.0

    def _toward(self, obs: Observation, target: Pose) -> tuple[np.ndarray, bool]:
        pose = obs.ee_pose
        dp = target.position - pose.position
        rot = 2.0 * quat_log(quat_multiply(target.quaternion, quat_conjugate(pose.quaternion)))
        v = _GAIN * dp
        w = _GAIN * rot
        v *= min(1.0, 0.9 * self.scale.linear / max(float(np.linalg.norm(v)), 1e-12))
        w *= min(1.0, 0.9 * self.scale.angular / max(float(np.linalg.norm(w)), 1e-12))
        reached = bool(
            np.linalg.norm(dp) < 0.004 and quat_angle(pose.quaternion, target.quaternion) < 0.03
        )
        return np.concatenate([v, w]), reached

    def act(self, obs: Observation) -> tuple[np.ndarray, float]:
        """The command for the next step: a twist (m/s, rad/s) and a finger command."""
        stop = np.zeros(6)
        if obs.success:
            return self._retreat(obs)
        if obs.subtask.name == "reach":
            grasp = grasp_pose(self.layout, obs.objects["bottle"].position[:2])
            if self.phase == "pregrasp":
                twist, reached = self._toward(obs, pregrasp_pose(grasp))
                if reached:
                    self.phase = "grasp"
                return twist, 0.0
            twist, reached = self._toward(obs, grasp)
            if reached or self.phase == "close":
                self.phase = "close"
                return stop, 1.0
            return twist, 0.0
        if self._ee_in_bottle is None:
            self._ee_in_bottle = obs.ee_pose.relative_to(obs.objects["bottle"])
            self._carry = obs.ee_pose.quaternion
            self.phase = "lift"
        if obs.subtask.name == "pour":
            return self._pour(obs), 0.0
        return self._return(obs)

    def _pour(self, obs: Observation) -> np.ndarray:
        assert self._ee_in_bottle is not None
        bowl = self.layout.bowl
        if self.phase == "lift":
            target = Pose([*obs.ee_pose.position[:2], 0.25], self._carry)
            twist, reached = self._toward(obs, target)
            if reached:
                self.phase = "carry"
            return twist
        if self.phase == "carry":
            twist, reached = self._toward(
                obs, over_container_pose(self.layout, self._ee_in_bottle, bowl)
            )
            if reached:
                self.phase = "tilt"
            return twist
        # Turn towards the pouring pose while keeping the mouth above its pouring point and
        # the bottle's base above the rim.
        final = pour_pose(self.layout, self._ee_in_bottle, bowl, self.pour_tilt)
        mouth_ee = mouth_in_hand(self.layout, self._ee_in_bottle)
        mouth = final.position + quat_rotate(final.quaternion, mouth_ee)
        tilt = bottle_tilt(obs.objects["bottle"])
        mouth[2] = bowl.height + max(0.10, self.layout.bottle.height * float(np.cos(tilt)) + 0.03)
        position = mouth - quat_rotate(obs.ee_pose.quaternion, mouth_ee)
        twist, _ = self._toward(obs, Pose(position, final.quaternion))
        return twist

    def _return(self, obs: Observation) -> tuple[np.ndarray, float]:
        assert self._ee_in_bottle is not None
        spot = self.layout.bottle.pose
        if self.phase in ("lift", "carry", "tilt"):
            self.phase = "untilt"
        if self.phase == "untilt":
            target = Pose(obs.ee_pose.position, hand_orientation(self.layout.bowl.xy))
            twist, reached = self._toward(obs, target)
            if reached:
                self.phase = "above"
            return twist, 0.0
        lift = 0.06 if self.phase == "above" else 0.003
        twist, reached = self._toward(obs, place_pose(spot, self._ee_in_bottle, lift))
        if self.phase == "above":
            if reached:
                self.phase = "lower"
            return twist, 0.0
        if self.phase == "lower":
            if reached:
                self.phase = "open"
            return twist, 0.0
        return np.zeros(6), -1.0

    def _retreat(self, obs: Observation) -> tuple[np.ndarray, float]:
        back = quat_rotate(obs.ee_pose.quaternion, np.array([0.0, 0.0, -1.0]))
        self._timer += DT
        if self._timer > 0.6:
            return np.zeros(6), 0.0
        return np.concatenate([0.1 * back, np.zeros(3)]), -1.0


def run_scripted_trial(
    backend: str = "mujoco",
    layout: SceneLayout | None = None,
    max_time: float = 60.0,
    progress: Callable[[float], None] | None = None,
) -> list[Observation]:
    """Record the scripted operator doing the task.

    Parameters
    ----------
    backend : str, optional
        ``"mujoco"`` (default) or ``"kinematic"``.
    layout : SceneLayout, optional
        Default :func:`~lfdassist.tasks.paper_layout`.
    max_time : float, optional
        Give up after this long, s.
    progress : callable, optional
        Called with the simulated time, s, after each step (a command shows its progress).

    Returns
    -------
    list of Observation
        From the reset to half a second after the last subtask succeeded (or ``max_time``).
    """
    world = make_world(backend, layout)
    obs = world.reset()
    operator = ScriptedOperator(world.layout)
    trace = [obs]
    after = 0
    while obs.t < max_time and after < round(0.5 / DT):
        twist, gripper = operator.act(obs)
        obs = world.step(twist, gripper)
        trace.append(obs)
        after += int(obs.success)
        if progress is not None:
            progress(obs.t)
    return trace
