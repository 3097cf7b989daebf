"""The kinematic backend: ideal twist integration, the same task, no physics, pure numpy.

For sweeps and fast tests. The end effector follows the commanded twist exactly
(position ``p += v dt``, orientation ``q <- exp(w dt / 2) q``), kept inside the Mico's
reach (0.70 m from the shoulder) and above the table (the finger pads 1 cm above it, a held
bottle standing on it at most). A held bottle moves rigidly with the hand. A released
bottle drops straight onto the table: it stands upright there if it was tilted less than
its toppling angle (``atan(radius / (height / 2))``), else it lies on its side. Arm joints
are not modelled (``Observation.joints`` is None).
"""

from __future__ import annotations

import math

import numpy as np

from lfdassist.sim._base import DT, TaskWorld
from lfdassist.sim._kinematics import dh_forward
from lfdassist.sim._mico import D1, HOME_JOINTS
from lfdassist.spatial import Pose, integrate_twist, quat_exp, quat_multiply, quat_rotate
from lfdassist.spatial import pose_from_floats as _pose
from lfdassist.tasks import Bottle, SceneLayout, TaskConfig, bottle_tilt

__all__ = ["KinematicWorld", "home_pose", "toppling_angle"]

REACH = 0.70
"""Largest distance of the end-effector origin from the shoulder, m."""
PAD_CLEARANCE = 0.01
"""Lowest height of the end-effector origin above the table, m."""


def _matrix_to_quat(rot: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(qx, qy, qz, qw)`` of a rotation matrix (Shepperd's method)."""
    m = rot
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s]
    quat = np.array(q)
    return quat / np.linalg.norm(quat)


def toppling_angle(bottle: Bottle) -> float:
    """Tilt, rad, beyond which a released bottle falls on its side: ``atan(r / (h / 2))``."""
    return math.atan2(bottle.radius, bottle.height / 2.0)


def home_pose() -> Pose:
    """End-effector pose of the Mico's home posture (``HOME_JOINTS``), base frame."""
    frame = dh_forward(HOME_JOINTS)
    return Pose(frame[:3, 3], _matrix_to_quat(frame[:3, :3]))


class KinematicWorld(TaskWorld):
    """The task with an ideal, massless end effector (see the module docstring).

    Parameters
    ----------
    layout : SceneLayout, optional
        Default: :func:`lfdassist.tasks.paper_layout`.
    config : TaskConfig, optional
    """

    def __init__(self, layout: SceneLayout | None = None, config: TaskConfig | None = None):
        super().__init__(layout, config)
        self._home = home_pose()
        self._ee = self._home
        self._bottle = self._layout.bottle.pose
        self._held: Pose | None = None
        self.reset()

    def _reset_backend(self) -> None:
        self._ee = self._home
        self._bottle = self._layout.bottle.pose
        self._held = None

    def _move(self, twist: np.ndarray) -> None:
        # Float arithmetic in the order of the array formulas: the same numbers, faster.
        moved = integrate_twist(self._ee, twist, DT)
        x, y, z = moved.position.tolist()
        quat = moved.quaternion.tolist()
        reach = np.array([x - 0.0, y - 0.0, z - D1])
        # numpy.linalg.norm of a vector is the square root of its dot product.
        dist = math.sqrt(reach.dot(reach))
        if dist > REACH:
            rx, ry, rz = reach.tolist()
            s = REACH / dist
            x, y, z = 0.0 + rx * s, 0.0 + ry * s, D1 + rz * s
        z = max(z, PAD_CLEARANCE)
        ee = _pose(x, y, z, quat)
        if self._held is not None:
            bottle = ee.compose(self._held)
            below = min(float(bottle.position[2]), 0.0)
            if below < 0.0:
                ee = _pose(x + 0.0, y + 0.0, z + -below, quat)
                bx, by, bz = bottle.position.tolist()
                bottle = _pose(bx + 0.0, by + 0.0, bz + -below, bottle.quaternion.tolist())
            self._bottle = bottle
        self._ee = ee

    def _attach(self) -> None:
        self._held = self._bottle.relative_to(self._ee)

    def _release(self) -> None:
        self._held = None
        bottle = self._layout.bottle
        pose = self._bottle
        heading = quat_rotate(pose.quaternion, np.array([1.0, 0.0, 0.0]))
        yaw = math.atan2(float(heading[1]), float(heading[0]))
        upright = quat_exp(np.array([0.0, 0.0, 0.5 * yaw]))
        if bottle_tilt(pose) <= toppling_angle(bottle):
            self._bottle = Pose([pose.position[0], pose.position[1], 0.0], upright)
        else:
            side = quat_multiply(upright, quat_exp(np.array([0.0, np.pi / 4.0, 0.0])))
            self._bottle = Pose([pose.position[0], pose.position[1], bottle.radius], side)

    def _ee_pose(self) -> Pose:
        return self._ee

    def _bottle_pose(self) -> Pose:
        return self._bottle

    def _joints(self) -> np.ndarray | None:
        return None
