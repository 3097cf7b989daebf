"""The MuJoCo backend: the Mico under physics, driven through a Cartesian velocity interface.

Every 10 ms control step: the Jacobian of the end-effector site is taken from MuJoCo,
:class:`~lfdassist.sim.DifferentialIK` turns the commanded twist into joint velocities
(joint and speed limits respected), ramped at most at ``MAX_ACCELERATION``; these go to
the arm's joint servos (an integrated-velocity servo whose activation is the joint's
position reference, plus velocity feed-forward), the fingers get their position from the
gripper model, and the physics runs five 2 ms substeps. The bottle is a free body: it
stands on the table, can be pushed by the arm, is held by a weld to the hand while the
fingers are closed on it, and falls and settles when they open. A twist of None (no
command) ramps all joint velocity commands to zero, so the arm stops and holds.
"""

from __future__ import annotations

from functools import cache
from types import ModuleType

import mujoco
import numpy as np
import numpy.typing as npt

from lfdassist.sim._base import DT, Observation, TaskWorld, WorldArrays, validate_command
from lfdassist.sim._gripper import finger_angle
from lfdassist.sim._ik import DifferentialIK
from lfdassist.sim._mico import HOME_JOINTS, JOINT_NAMES
from lfdassist.sim._scene import scene_xml
from lfdassist.spatial import Pose, pose_from_record
from lfdassist.tasks import SceneLayout, TaskConfig

__all__ = ["MujocoWorld"]

SUBSTEPS = 5
"""Physics steps per control step (2 ms each)."""
MAX_ACCELERATION = 10.0
"""Largest change of the joint velocity command, rad/s^2 (all joints scaled together, so
the direction of motion is kept): the joint controllers ramp the velocity, as the
Kinova's do, instead of jumping to it."""
MAX_LAG = 0.05
"""Largest distance, rad, between a joint's position reference and its angle; the servo's
reference is pulled back to it when the arm is blocked (by a contact), so that it does
not wind up."""


@cache
def _task_kernels() -> ModuleType:
    """The task's kernels and codes, imported on first use (numba loads with them)."""
    from lfdassist.tasks import kernels

    return kernels


@cache
def _sim_kernels() -> ModuleType:
    """The world's kernels and records, imported on first use."""
    from lfdassist.sim import _kernels

    return _kernels


@cache
def _arm_kernels() -> ModuleType:
    """The arm's control kernels, imported on first use (numba loads with them)."""
    from lfdassist.sim import _arm_kernels as module

    return module


def _wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    return np.array([q[1], q[2], q[3], q[0]])


def _xyzw_to_wxyz(q: np.ndarray) -> np.ndarray:
    return np.array([q[3], q[0], q[1], q[2]])


class MujocoWorld(TaskWorld):
    """The task in MuJoCo (see the module docstring).

    Parameters
    ----------
    layout : SceneLayout, optional
        Default: :func:`lfdassist.tasks.paper_layout`.
    config : TaskConfig, optional
    ik : DifferentialIK, optional
        The twist tracker (default: the Mico's limits).
    """

    def __init__(
        self,
        layout: SceneLayout | None = None,
        config: TaskConfig | None = None,
        ik: DifferentialIK | None = None,
    ) -> None:
        super().__init__(layout, config)
        self._quat = np.zeros(4)
        self._ik = ik or DifferentialIK()
        self._built_for: SceneLayout | None = None
        self._qd = np.zeros(len(JOINT_NAMES))
        self._build()
        self.reset()

    @property
    def model(self) -> mujoco.MjModel:
        """The compiled MuJoCo model of the current layout."""
        return self._model

    @property
    def data(self) -> mujoco.MjData:
        """The MuJoCo state."""
        return self._data

    def _build(self) -> None:
        m = mujoco.MjModel.from_xml_string(scene_xml(self._layout))
        self._model = m
        self._data = mujoco.MjData(m)
        joints = [m.joint(n) for n in JOINT_NAMES]
        self._qadr = np.array([int(j.qposadr[0]) for j in joints])
        self._dadr = np.array([int(j.dofadr[0]) for j in joints])
        arm_act = [m.actuator(n) for n in JOINT_NAMES]
        self._arm_ctrl = np.array([a.id for a in arm_act])
        self._arm_act = np.array([int(m.actuator_actadr[a.id]) for a in arm_act])
        self._arm_vel = np.array([m.actuator(f"{n}_velocity").id for n in JOINT_NAMES])
        self._finger_ctrl = np.array([m.actuator("finger_1").id, m.actuator("finger_2").id])
        self._finger_qadr = np.array(
            [int(m.joint("finger_1").qposadr[0]), int(m.joint("finger_2").qposadr[0])]
        )
        self._site = m.site("end_effector").id
        self._hand = m.body("link_6").id
        self._bottle = m.body("bottle").id
        self._bottle_qadr = int(m.joint("bottle").qposadr[0])
        self._weld = m.equality("grasp").id
        # One buffer for both Jacobians (rows 0-2 translation, 3-5 rotation).
        self._jac = np.zeros((6, m.nv))
        self._jacp = self._jac[:3]
        self._jacr = self._jac[3:]
        first = int(self._dadr[0])
        contiguous = np.array_equal(self._dadr, np.arange(first, first + len(self._dadr)))
        self._dof_span = slice(first, first + len(self._dadr)) if contiguous else None
        self._finger_for = (float("nan"), 0.0)
        self._built_for = self._layout
        # MjData's arrays as views into its memory, made once (each attribute access of
        # MjData makes a new view).
        d = self._data
        self._views = {
            "qpos": d.qpos, "act": d.act, "ctrl": d.ctrl, "site_xpos": d.site_xpos[self._site],
            "site_xmat": d.site_xmat[self._site], "xpos": d.xpos[self._bottle],
            "xquat": d.xquat[self._bottle],
        }  # fmt: skip

    def _reset_backend(self) -> None:
        if self._built_for is not self._layout:
            self._build()
        m, d = self._model, self._data
        mujoco.mj_resetData(m, d)
        d.qpos[self._qadr] = HOME_JOINTS
        d.act[self._arm_act] = HOME_JOINTS
        bottle = self._layout.bottle
        d.qpos[self._bottle_qadr : self._bottle_qadr + 3] = [bottle.xy[0], bottle.xy[1], 0.0]
        d.qpos[self._bottle_qadr + 3 : self._bottle_qadr + 7] = _xyzw_to_wxyz(
            bottle.pose.quaternion
        )
        d.eq_active[self._weld] = 0
        self._qd = np.zeros(len(JOINT_NAMES))
        mujoco.mj_forward(m, d)
        self._mirror()

    def kernel_arrays(self) -> WorldArrays:
        """Its records, live, for a compiled loop that calls :meth:`advance` back.

        The world's constants are the kinematic world's for its layout: its own step is
        :meth:`advance`, which the loop calls; the loop reads the records.
        """
        from lfdassist.sim._kinematic import kinematic_params

        return WorldArrays(
            self.state, kinematic_params(self.layout), self.gripper.state,
            self.gripper.params, self.task.state, self.task.params,
        )  # fmt: skip

    def step(self, twist: npt.ArrayLike | None, gripper: float = 0.0) -> Observation:
        """Advance one control period (see :meth:`lfdassist.sim.World.step`)."""
        v, g = validate_command(twist, gripper)
        self.advance(v, g)
        return self._observe()

    def advance(self, twist: np.ndarray, gripper: float) -> None:
        """One control period on a checked command, without an observation.

        The order of :func:`lfdassist.sim.kernels.kinematic_step`, with MuJoCo moving the
        arm and the bottle: where closing fingers would meet the bottle, the fingers,
        grasp or release, the motion, the time, the task. :attr:`state` mirrors the time
        and the poses after it (the compiled study loop reads them there).

        Parameters
        ----------
        twist : numpy.ndarray, shape (6,)
            Finite, m/s and rad/s, base frame.
        gripper : float
            Finger command in ``[-1, 1]``, positive closes.
        """
        kernels, tasks, task, hand = _sim_kernels(), _task_kernels(), self._task, self._gripper
        event = kernels.fingers(
            self.state, hand.state, hand.params, task.state, task.params, gripper, DT
        )
        if event == tasks.EVENT_GRASP:
            self._attach()
        elif event == tasks.EVENT_RELEASE:
            self._release()
        self._move(twist)
        views = self._views
        mujoco.mju_mat2Quat(self._quat, views["site_xmat"])
        kernels.settle(
            self.state, task.state, task.params, views["site_xpos"], self._quat,
            views["xpos"], views["xquat"], float(self.state[0]["t"]) + DT, DT,
        )  # fmt: skip

    def _mirror(self) -> None:
        """The poses of the end effector and the bottle in :attr:`state`."""
        views, s, kernels = self._views, self.state[0], _sim_kernels()
        mujoco.mju_mat2Quat(self._quat, views["site_xmat"])
        kernels.store_pose(s["ee"], views["site_xpos"], self._quat)
        kernels.store_pose(s["bottle"], views["xpos"], views["xquat"])

    def _move(self, twist: np.ndarray) -> None:
        """Move the arm for one period under ``twist``: IK, servos, fingers, physics."""
        m, d, views = self._model, self._data, self._views
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self._site)
        dofs = self._dof_span
        if dofs is None:
            jac = np.vstack([self._jacp[:, self._dadr], self._jacr[:, self._dadr]])
        else:
            # The arm's columns of both Jacobians side by side in one buffer: a view.
            jac = self._jac[:, dofs]
        ik = self._ik
        _arm_kernels().arm_command(
            jac, twist, views["qpos"], self._qadr, views["act"], self._arm_act, views["ctrl"],
            self._arm_ctrl, self._arm_vel, self._qd, ik.limits, ik.gains, DT,
            MAX_ACCELERATION * DT, MAX_LAG,
        )  # fmt: skip
        opening = self._gripper.opening
        if opening != self._finger_for[0]:
            self._finger_for = (opening, finger_angle(opening))
        views["ctrl"][self._finger_ctrl] = self._finger_for[1]
        mujoco.mj_step(m, d, SUBSTEPS)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)

    def _attach(self) -> None:
        """Weld the bottle to the hand where it is now."""
        m, d = self._model, self._data
        hand = Pose(d.xpos[self._hand], _wxyz_to_xyzw(d.xquat[self._hand]))
        bottle = self._bottle_pose()
        rel = bottle.relative_to(hand)
        eq = m.eq_data[self._weld]
        eq[:3] = 0.0
        eq[3:6] = rel.position
        eq[6:10] = _xyzw_to_wxyz(rel.quaternion)
        d.eq_active[self._weld] = 1

    def _release(self) -> None:
        """Let the bottle go."""
        self._data.eq_active[self._weld] = 0

    def _ee_pose(self) -> Pose:
        return pose_from_record(self.state[0]["ee"])

    def _bottle_pose(self) -> Pose:
        return pose_from_record(self.state[0]["bottle"])

    def _joints(self) -> np.ndarray | None:
        return np.array(self._data.qpos[self._qadr])
