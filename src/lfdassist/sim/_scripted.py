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

import numpy as np

from lfdassist.command import CommandScale
from lfdassist.sim._base import DT, Observation
from lfdassist.spatial import (
    Pose,
    quat_angle,
    quat_conjugate,
    quat_exp,
    quat_log,
    quat_multiply,
    quat_rotate,
)
from lfdassist.tasks import PourModel, SceneLayout, bottle_tilt

__all__ = ["ScriptedOperator"]

_GAIN = 2.5
"""Proportional gain of the pose controller, 1/s."""


def _radial(xy: np.ndarray) -> np.ndarray:
    """Hand orientation pointing horizontally away from the base towards ``xy``.

    z (approach) radial, x (finger closing) horizontal and tangential, y up.
    """
    yaw = float(np.arctan2(xy[1], xy[0]))
    base = np.array([0.5, 0.5, 0.5, 0.5])  # z_ee = +x, x_ee = +y, y_ee = +z
    return quat_multiply(quat_exp(np.array([0.0, 0.0, 0.5 * yaw])), base)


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
        pour_tilt: float = float(np.deg2rad(115.0)),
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

    def _mouth_in_ee(self) -> np.ndarray:
        assert self._ee_in_bottle is not None
        inv = quat_conjugate(self._ee_in_bottle.quaternion)
        mouth_in_bottle = np.array([0.0, 0.0, self.layout.bottle.height])
        return quat_rotate(inv, mouth_in_bottle - self._ee_in_bottle.position)

    def act(self, obs: Observation) -> tuple[np.ndarray, float]:
        """The command for the next step: a twist (m/s, rad/s) and a finger command."""
        bottle = self.layout.bottle
        stop = np.zeros(6)
        if obs.success:
            return self._retreat(obs)
        if obs.subtask.name == "reach":
            xy = obs.objects["bottle"].position[:2]
            grasp_q = _radial(xy)
            approach = quat_rotate(grasp_q, np.array([0.0, 0.0, 1.0]))
            grasp = Pose([xy[0], xy[1], 0.5 * bottle.height], grasp_q)
            if self.phase == "pregrasp":
                above = Pose(grasp.position - 0.05 * approach + [0, 0, 0.10], grasp_q)
                twist, reached = self._toward(obs, above)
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
        bowl = self.layout.bowl
        carry_q = _radial(bowl.xy)
        if self.phase == "lift":
            target = Pose([*obs.ee_pose.position[:2], 0.25], self._carry)
            twist, reached = self._toward(obs, target)
            if reached:
                self.phase = "carry"
            return twist
        mouth_ee = self._mouth_in_ee()
        roll = 0.0 if self.phase == "carry" else self.pour_tilt
        axis = quat_rotate(carry_q, np.array([0.0, 0.0, 1.0]))
        final_q = quat_multiply(quat_exp(0.5 * roll * axis), carry_q)
        mouth = self._mouth_target(final_q, mouth_ee)
        if self.phase == "carry":
            clear = self.layout.bowl.height + self.layout.bottle.height + 0.03
            above = np.array([mouth[0], mouth[1], clear])
            target = Pose(above - quat_rotate(carry_q, mouth_ee), carry_q)
            twist, reached = self._toward(obs, target)
            if reached:
                self.phase = "tilt"
            return twist
        current = obs.ee_pose.quaternion
        # Keep the bottle's base above the rim while it turns.
        tilt = bottle_tilt(obs.objects["bottle"])
        bottle = self.layout.bottle
        mouth[2] = bowl.height + max(0.10, bottle.height * float(np.cos(tilt)) + 0.03)
        position = mouth - quat_rotate(current, mouth_ee)
        twist, _ = self._toward(obs, Pose(position, final_q))
        return twist

    def _mouth_target(self, ee_q: np.ndarray, mouth_ee: np.ndarray) -> np.ndarray:
        """Mouth position whose stream, at hand orientation ``ee_q``, hits the bowl centre."""
        bowl = self.layout.bowl
        height = bowl.height + 0.10
        assert self._ee_in_bottle is not None
        bottle_q = quat_multiply(ee_q, quat_conjugate(self._ee_in_bottle.quaternion))
        axis = quat_rotate(bottle_q, np.array([0.0, 0.0, 1.0]))
        drop = height - bowl.height
        start = Pose(np.array([0.0, 0.0, drop]) - self.layout.bottle.height * axis, bottle_q)
        landing = PourModel().landing(start, self.layout.bottle.height, {})
        shift = landing.point[:2] - landing.mouth[:2]
        return np.array([bowl.xy[0] - shift[0], bowl.xy[1] - shift[1], height])

    def _return(self, obs: Observation) -> tuple[np.ndarray, float]:
        assert self._ee_in_bottle is not None
        spot = self.layout.bottle.pose
        if self.phase in ("lift", "carry", "tilt"):
            self.phase = "untilt"
        if self.phase == "untilt":
            carry_q = _radial(self.layout.bowl.xy)
            target = Pose(obs.ee_pose.position, carry_q)
            twist, reached = self._toward(obs, target)
            if reached:
                self.phase = "above"
            return twist, 0.0
        lift = 0.06 if self.phase == "above" else 0.003
        bottle_target = Pose(spot.position + [0.0, 0.0, lift], spot.quaternion)
        twist, reached = self._toward(obs, bottle_target.compose(self._ee_in_bottle))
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
