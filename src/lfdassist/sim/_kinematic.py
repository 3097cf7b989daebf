"""The kinematic backend: ideal twist integration, the same task, no physics.

For sweeps and fast tests. The end effector follows the commanded twist exactly
(position ``p += v dt``, orientation ``q <- exp(w dt / 2) q``), kept inside the Mico's
reach (0.70 m from the shoulder) and above the table (the finger pads 1 cm above it, a held
bottle standing on it at most). A held bottle moves rigidly with the hand. A released
bottle drops straight onto the table: it stands upright there if it was tilted less than
its toppling angle (``atan(radius / (height / 2))``), else it lies on its side. Arm joints
are not modelled (``Observation.joints`` is None).

The step is one compiled kernel, :func:`lfdassist.sim.kernels.kinematic_step`, which the
compiled study loop calls as well.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lfdassist.errors import InvalidInputError
from lfdassist.sim._base import DT, Observation, TaskWorld, WorldArrays, validate_command
from lfdassist.sim._gripper import _kernels
from lfdassist.sim._kinematics import dh_forward
from lfdassist.sim._mico import D1, HOME_JOINTS
from lfdassist.spatial import Pose, pose_from_record
from lfdassist.tasks import Bottle, SceneLayout, TaskConfig

__all__ = ["KinematicWorld", "home_pose", "kinematic_params", "toppling_angle"]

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


def kinematic_params(layout: SceneLayout) -> np.ndarray:
    """The :data:`lfdassist.sim.kernels.KINEMATIC_PARAMS` record of a trial on ``layout``.

    Returns
    -------
    numpy.ndarray, shape (1,), dtype KINEMATIC_PARAMS
    """
    params = np.zeros(1, _kernels().KINEMATIC_PARAMS)
    p = params[0]
    p["dt"], p["reach"], p["shoulder"], p["pad_clearance"] = DT, REACH, D1, PAD_CLEARANCE
    p["topple"], p["radius"] = toppling_angle(layout.bottle), layout.bottle.radius
    return params


_ERRORS = {
    1: "twist: expected 6 finite numbers whose squares have a finite sum",
    2: "gripper command: expected a number in [-1, 1]",
}
"""The message of each error code of :func:`lfdassist.sim.kernels.kinematic_step`."""


class KinematicWorld(TaskWorld):
    """The task with an ideal, massless end effector (see the module docstring).

    Its state is a one-row :data:`lfdassist.sim.kernels.KINEMATIC_STATE` record
    (:attr:`state`), its constants a :data:`~lfdassist.sim.kernels.KINEMATIC_PARAMS`
    record (:attr:`params`); :meth:`step` runs
    :func:`lfdassist.sim.kernels.kinematic_step` on them with the gripper's and the
    task's records (:attr:`gripper`, :attr:`task`).

    Parameters
    ----------
    layout : SceneLayout, optional
        Default: :func:`lfdassist.tasks.paper_layout`.
    config : TaskConfig, optional
    """

    def __init__(self, layout: SceneLayout | None = None, config: TaskConfig | None = None):
        super().__init__(layout, config)
        self._home = home_pose().as_array()
        self.params = kinematic_params(self._layout)
        self.reset()

    def _reset_backend(self) -> None:
        self.params = kinematic_params(self._layout)
        s = self.state[0]  # the time is reset by TaskWorld.reset
        s["ee"] = self._home
        s["bottle"] = self._layout.bottle.pose.as_array()
        s["held"] = 0.0
        s["holding"] = False

    def kernel_arrays(self) -> WorldArrays:
        """Its records and constants, live, for a compiled loop that steps it itself."""
        return WorldArrays(
            self.state, self.params, self.gripper.state, self.gripper.params,
            self.task.state, self.task.params,
        )  # fmt: skip

    def step(self, twist: npt.ArrayLike | None, gripper: float = 0.0) -> Observation:
        """Advance one control period (see :meth:`lfdassist.sim.World.step`)."""
        v, g = validate_command(twist, gripper)
        code = _kernels().kinematic_step(
            self.state,
            self.params,
            self._gripper.state,
            self._gripper.params,
            self._task.state,
            self._task.params,
            v,
            g,
        )
        if code != _kernels().STEP_OK:
            raise InvalidInputError(_ERRORS[code])
        return self._observe()

    def _ee_pose(self) -> Pose:
        return pose_from_record(self.state[0]["ee"])

    def _bottle_pose(self) -> Pose:
        return pose_from_record(self.state[0]["bottle"])

    def _joints(self) -> np.ndarray | None:
        return None
