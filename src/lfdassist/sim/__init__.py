"""Simulated Kinova Mico worlds for the three-step pouring task (see ``docs/sim.md``).

Two backends behind one interface (:class:`World`): :class:`MujocoWorld` (the Mico
m1n6s200 under physics, a Cartesian velocity interface at 100 Hz tracked by damped
least-squares IK) and :class:`KinematicWorld` (ideal twist integration, pure numpy). Both
run the same task (:mod:`lfdassist.tasks`). Twists are ``(vx, vy, vz, wx, wy, wz)`` in m/s
and rad/s, base frame (z up, table top at ``z = 0``); quaternions are scalar-last. Around
them: a scripted operator, offscreen rendering (PNG, GIF) and a gymnasium environment.
"""

from lfdassist.sim._animation import (
    distance_beliefs,
    render_scene,
    render_trial,
    run_scripted_trial,
)
from lfdassist.sim._base import (
    DT,
    Observation,
    TaskWorld,
    World,
    pose_velocity,
    validate_command,
)
from lfdassist.sim._errors import RenderingUnavailableError
from lfdassist.sim._gripper import Gripper, finger_angle, gripper_opening
from lfdassist.sim._gym import MicoPourEnv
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
from lfdassist.sim._render import MAX_IMAGE_SIZE, SceneRenderer, gl_backend
from lfdassist.sim._scripted import ScriptedOperator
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
    "MAX_IMAGE_SIZE",
    "PAD_CLEARANCE",
    "REACH",
    "DifferentialIK",
    "Gripper",
    "KinematicWorld",
    "MicoPourEnv",
    "MujocoWorld",
    "Observation",
    "RenderingUnavailableError",
    "SceneRenderer",
    "ScriptedOperator",
    "TaskWorld",
    "World",
    "dh_forward",
    "dh_jacobian",
    "dh_transforms",
    "distance_beliefs",
    "finger_angle",
    "gl_backend",
    "gripper_opening",
    "home_pose",
    "make_world",
    "pose_velocity",
    "render_scene",
    "render_trial",
    "run_scripted_trial",
    "toppling_angle",
    "validate_command",
]
