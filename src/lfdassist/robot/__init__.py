"""Real Kinova arms over ROS behind the world interface (see ``docs/robot.md``).

:class:`RobotWorld` is a world like the simulated ones (a twist per 100 Hz step in, the
end-effector pose and the fingers out) whose arm is a real one behind a ROS bridge:
:class:`Ros1KinovaBackend` (kinova-ros, Gen2 arms; ``kinova_msgs`` generated at run time,
:func:`kinova_msgs`) or :class:`Ros2Backend` (rclpy: ros2_kortex's twist controller or
MoveIt Servo). Every command passes :func:`safe_twist` (speed limits, workspace box, never
NaN). The fake drivers (:class:`Ros1FakeDriver`, :class:`Ros2FakeDriver`) offer the real
drivers' topics for dry runs and tests; :class:`BagRecorder` writes a session as a ROS 2
MCAP bag.

The names are loaded on first use, and ROS (rospy, rclpy) only when a bridge is opened,
so ``import lfdassist`` never needs ROS.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from lfdassist.robot._backend import DryRun, RobotBackend, RobotState
    from lfdassist.robot._bag import BagRecorder
    from lfdassist.robot._open import ROBOTS, open_joy, open_robot, parse_robot
    from lfdassist.robot._ros1 import (
        FINGER_TURNS,
        Ros1FakeDriver,
        Ros1JoySource,
        Ros1KinovaBackend,
        check_ros_master,
        init_ros1_node,
        opening_of_turns,
        turns_of_opening,
    )
    from lfdassist.robot._ros1env import MSG_DIR, RosUnavailableError, kinova_msgs, ros1
    from lfdassist.robot._ros2 import (
        TARGETS,
        Ros2Backend,
        Ros2FakeDriver,
        Ros2JoySource,
        Ros2Target,
        ros2,
        target_of,
    )
    from lfdassist.robot._safety import SafetyLimits, safe_twist
    from lfdassist.robot._world import (
        OBJECTS,
        STATE_LEAD,
        RobotError,
        RobotWorld,
        goal_problem,
        layout_from_goals,
    )

_WHERE = {
    "BagRecorder": "_bag",
    "DryRun": "_backend",
    "FINGER_TURNS": "_ros1",
    "MSG_DIR": "_ros1env",
    "OBJECTS": "_world",
    "ROBOTS": "_open",
    "RobotBackend": "_backend",
    "RobotError": "_world",
    "RobotState": "_backend",
    "RobotWorld": "_world",
    "Ros1FakeDriver": "_ros1",
    "Ros1JoySource": "_ros1",
    "Ros1KinovaBackend": "_ros1",
    "Ros2Backend": "_ros2",
    "Ros2FakeDriver": "_ros2",
    "Ros2JoySource": "_ros2",
    "Ros2Target": "_ros2",
    "RosUnavailableError": "_ros1env",
    "STATE_LEAD": "_world",
    "SafetyLimits": "_safety",
    "TARGETS": "_ros2",
    "check_ros_master": "_ros1",
    "goal_problem": "_world",
    "init_ros1_node": "_ros1",
    "kinova_msgs": "_ros1env",
    "layout_from_goals": "_world",
    "open_joy": "_open",
    "open_robot": "_open",
    "opening_of_turns": "_ros1",
    "parse_robot": "_open",
    "ros1": "_ros1env",
    "ros2": "_ros2",
    "safe_twist": "_safety",
    "target_of": "_ros2",
    "turns_of_opening": "_ros1",
}
"""The module of each name served by :func:`__getattr__`."""


def __getattr__(name: str) -> object:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'lfdassist.robot' has no attribute {name!r}")
    return getattr(importlib.import_module(f"lfdassist.robot.{module}"), name)


__all__ = [
    "FINGER_TURNS",
    "MSG_DIR",
    "OBJECTS",
    "ROBOTS",
    "STATE_LEAD",
    "TARGETS",
    "BagRecorder",
    "DryRun",
    "RobotBackend",
    "RobotError",
    "RobotState",
    "RobotWorld",
    "Ros1FakeDriver",
    "Ros1JoySource",
    "Ros1KinovaBackend",
    "Ros2Backend",
    "Ros2FakeDriver",
    "Ros2JoySource",
    "Ros2Target",
    "RosUnavailableError",
    "SafetyLimits",
    "check_ros_master",
    "goal_problem",
    "init_ros1_node",
    "kinova_msgs",
    "layout_from_goals",
    "open_joy",
    "open_robot",
    "opening_of_turns",
    "parse_robot",
    "ros1",
    "ros2",
    "safe_twist",
    "target_of",
    "turns_of_opening",
]
