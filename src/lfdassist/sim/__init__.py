"""Simulated Kinova Mico worlds for the three-step pouring task (see ``docs/sim.md``).

Two backends behind one interface (:class:`World`): :class:`MujocoWorld` (the Mico
m1n6s200 under physics, a Cartesian velocity interface at 100 Hz tracked by damped
least-squares IK) and :class:`KinematicWorld` (ideal twist integration, pure numpy). Both
run the same task (:mod:`lfdassist.tasks`). Twists are ``(vx, vy, vz, wx, wy, wz)`` in m/s
and rad/s, base frame (z up, table top at ``z = 0``); quaternions are scalar-last. Around
them: a scripted operator. Images of the worlds are :mod:`lfdassist.render`, the
gymnasium environment :mod:`lfdassist.gym`.
"""

from lfdassist.sim._base import (
    DT,
    Observation,
    TaskWorld,
    World,
    pose_velocity,
    validate_command,
)
from lfdassist.sim._gripper import Gripper, finger_angle, gripper_opening
from lfdassist.sim._ik import DifferentialIK
from lfdassist.sim._kinematic import (
    PAD_CLEARANCE,
    REACH,
    KinematicWorld,
    home_pose,
    toppling_angle,
)
from lfdassist.sim._kinematics import dh_forward, dh_jacobian, dh_transforms
from lfdassist.sim._mico import (
    D1,
    HOME_JOINTS,
    JOINT_LOWER,
    JOINT_NAMES,
    JOINT_SPEED_LIMITS,
    JOINT_UPPER,
)
from lfdassist.sim._mujoco import MujocoWorld
from lfdassist.sim._scene import scene_xml
from lfdassist.sim._scripted import ScriptedOperator, run_scripted_trial
from lfdassist.sim._worlds import BACKENDS, make_world

__all__ = [
    "BACKENDS",
    "D1",
    "DT",
    "HOME_JOINTS",
    "JOINT_LOWER",
    "JOINT_NAMES",
    "JOINT_SPEED_LIMITS",
    "JOINT_UPPER",
    "PAD_CLEARANCE",
    "REACH",
    "DifferentialIK",
    "Gripper",
    "KinematicWorld",
    "MujocoWorld",
    "Observation",
    "ScriptedOperator",
    "TaskWorld",
    "World",
    "dh_forward",
    "dh_jacobian",
    "dh_transforms",
    "finger_angle",
    "gripper_opening",
    "home_pose",
    "make_world",
    "pose_velocity",
    "run_scripted_trial",
    "scene_xml",
    "toppling_angle",
    "validate_command",
]
