"""Robots and ROS joystick sources by name: ``ros1:<prefix>``, ``ros2:kortex``, ``ros2:servo``."""

from __future__ import annotations

import re
from typing import Any

from lfdassist.errors import InvalidInputError
from lfdassist.robot._backend import DryRun, RobotBackend

__all__ = ["ROBOTS", "open_joy", "open_robot", "parse_robot"]

ROBOTS = ("ros1:<prefix> (e.g. ros1:m1n6s200, ros1:j2n6s300)", "ros2:kortex", "ros2:servo")
"""The robot names ``--robot`` accepts."""

_PREFIX = re.compile(r"^[a-z][a-z0-9]*[0-9]$")


def parse_robot(spec: str) -> tuple[str, str]:
    """``(family, name)`` of a robot name: ``("ros1", prefix)`` or ``("ros2", target)``.

    Raises
    ------
    InvalidInputError
        If ``spec`` is not one of :data:`ROBOTS`, naming what was given.
    """
    family, _, name = str(spec).partition(":")
    if family == "ros1" and _PREFIX.match(name):
        return family, name
    if family == "ros2" and name in ("kortex", "servo"):
        return family, name
    raise InvalidInputError(f"--robot: expected one of {', '.join(ROBOTS)}, got {spec!r}")


def open_robot(
    spec: str,
    dry_run: bool = False,
    pose_topic: str | None = None,
    frames: str | None = None,
) -> RobotBackend:
    """Connect to the named robot (a node of this process).

    Parameters
    ----------
    spec : str
        See :data:`ROBOTS`.
    dry_run : bool, optional
        Read the robot, print what would be published (:class:`DryRun`).
    pose_topic : str, optional
        ROS 2 only: read the pose from this ``geometry_msgs/PoseStamped`` topic, not tf2.
    frames : str, optional
        ROS 2 only: ``"BASE,EE"``, the tf frames of the base and the end effector.

    Raises
    ------
    InvalidInputError
        For a bad name.
    RosUnavailableError
        If the ROS client library of the family cannot be imported.
    """
    family, name = parse_robot(spec)
    pair: tuple[str, str] | None = None
    if frames is not None:
        parts = [p.strip() for p in frames.split(",")]
        if len(parts) != 2 or not all(parts):
            raise InvalidInputError(
                f"--tf-frames: expected BASE,EE (two tf frames), got {frames!r}"
            )
        pair = (parts[0], parts[1])
    backend: Any
    if family == "ros1":
        if pose_topic is not None or frames is not None:
            raise InvalidInputError(
                "--pose-topic and --tf-frames: only for ros2 robots (ros1 reads tool_pose)"
            )
        from lfdassist.robot._ros1 import Ros1KinovaBackend

        backend = Ros1KinovaBackend(name, dry_run=dry_run)
    else:
        from lfdassist.robot._ros2 import Ros2Backend, target_of

        backend = Ros2Backend(target_of(name), pose_topic=pose_topic, frames=pair, dry_run=dry_run)
    return DryRun(backend) if dry_run else backend


def open_joy(spec: str, topic: str = "/joy") -> Any:
    """A ``sensor_msgs/Joy`` source on ``topic`` of the robot's ROS (``latest()``, ``close()``)."""
    family, _ = parse_robot(spec)
    if family == "ros1":
        from lfdassist.robot._ros1 import Ros1JoySource

        return Ros1JoySource(topic)
    from lfdassist.robot._ros2 import Ros2JoySource

    return Ros2JoySource(topic)
