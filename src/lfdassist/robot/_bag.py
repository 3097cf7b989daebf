"""A session's topics as a ROS 2 bag in MCAP (rosbags: no ROS needed to write it).

The bag folder (``metadata.yaml`` and one ``.mcap`` file) opens in Foxglove and with
``ros2 bag info`` / ``ros2 bag play``. Its topics: the command topic with the type the
robot takes (``kinova_msgs/msg/PoseVelocity``, ``geometry_msgs/msg/Twist`` or
``geometry_msgs/msg/TwistStamped``), the end-effector pose the world used
(``geometry_msgs/msg/PoseStamped`` on the robot's pose topic, or ``/lfdassist/ee_pose``
for tf), the finger opening (``std_msgs/msg/Float64`` on ``/lfdassist/gripper_opening``,
m) and, with a ROS joystick, every ``sensor_msgs/msg/Joy`` received on ``/joy``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.robot._ros1env import MSG_DIR
from lfdassist.spatial import Pose

__all__ = ["BagRecorder"]

_KINOVA = ("PoseVelocity", "FingerPosition")


class BagRecorder:
    """Writes a session's messages into a new ROS 2 MCAP bag folder.

    Parameters
    ----------
    path : path-like
        The bag folder; it must not exist yet.
    command_topic : str
    command_type : str
        ``kinova_msgs/msg/PoseVelocity``, ``geometry_msgs/msg/Twist`` or
        ``geometry_msgs/msg/TwistStamped``.
    pose_topic : str, optional
    frame : str, optional
        The base frame, for headers.
    joy_topic : str, optional
        Record joystick messages on this topic.

    Raises
    ------
    InvalidInputError
        If ``path`` exists or the command type is not one of the three.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        command_topic: str,
        command_type: str,
        pose_topic: str = "/lfdassist/ee_pose",
        frame: str = "base_link",
        joy_topic: str | None = None,
    ) -> None:
        try:
            from rosbags.rosbag2 import StoragePlugin, Writer
            from rosbags.typesys import Stores, get_types_from_msg, get_typestore
        except ImportError:
            raise InvalidInputError(
                "--bag needs the rosbags package: pip install 'lfdassist[ros2]'"
            ) from None

        self.path = Path(path)
        if self.path.exists():
            raise InvalidInputError(f"--bag: {self.path} exists; a bag goes into a new folder")
        if command_type not in (
            "kinova_msgs/msg/PoseVelocity",
            "geometry_msgs/msg/Twist",
            "geometry_msgs/msg/TwistStamped",
        ):
            raise InvalidInputError(f"bag: unknown command type {command_type!r}")
        ts = get_typestore(Stores.ROS2_JAZZY)
        for name in _KINOVA:
            ts.register(
                get_types_from_msg((MSG_DIR / f"{name}.msg").read_text(), f"kinova_msgs/msg/{name}")
            )
        self._ts = ts
        self._types = ts.types
        self.frame = frame
        self.command_type = command_type
        self.counts: dict[str, int] = {}
        self._writer: Any = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        w = self._writer
        self._conn = {
            "command": (w.add_connection(command_topic, command_type, typestore=ts), command_type),
            "pose": (
                w.add_connection(pose_topic, "geometry_msgs/msg/PoseStamped", typestore=ts),
                "geometry_msgs/msg/PoseStamped",
            ),
            "opening": (
                w.add_connection(
                    "/lfdassist/gripper_opening", "std_msgs/msg/Float64", typestore=ts
                ),
                "std_msgs/msg/Float64",
            ),
        }
        if joy_topic is not None:
            self._conn["joy"] = (
                w.add_connection(joy_topic, "sensor_msgs/msg/Joy", typestore=ts),
                "sensor_msgs/msg/Joy",
            )

    def _header(self, t_ns: int) -> Any:
        types = self._types
        stamp = types["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
        return types["std_msgs/msg/Header"](stamp=stamp, frame_id=self.frame)

    def _write(self, key: str, message: Any, t_ns: int) -> None:
        conn, msgtype = self._conn[key]
        self._writer.write(conn, t_ns, self._ts.serialize_cdr(message, msgtype))
        self.counts[conn.topic] = self.counts.get(conn.topic, 0) + 1

    def write_command(self, twist: np.ndarray, t_ns: int) -> None:
        """One published twist (m/s, rad/s) at ``t_ns`` (ns since the epoch)."""
        v = [float(x) for x in twist]
        types = self._types
        if self.command_type == "kinova_msgs/msg/PoseVelocity":
            msg = types["kinova_msgs/msg/PoseVelocity"](*v)
        else:
            vec = types["geometry_msgs/msg/Vector3"]
            msg = types["geometry_msgs/msg/Twist"](linear=vec(*v[:3]), angular=vec(*v[3:]))
            if self.command_type.endswith("TwistStamped"):
                msg = types["geometry_msgs/msg/TwistStamped"](header=self._header(t_ns), twist=msg)
        self._write("command", msg, t_ns)

    def write_state(self, pose: Pose, opening: float, t_ns: int) -> None:
        """The end-effector pose and the finger opening (m) the world used."""
        types = self._types
        p, q = [float(x) for x in pose.position], [float(x) for x in pose.quaternion]
        body = types["geometry_msgs/msg/Pose"](
            position=types["geometry_msgs/msg/Point"](*p),
            orientation=types["geometry_msgs/msg/Quaternion"](*q),
        )
        msg = types["geometry_msgs/msg/PoseStamped"](header=self._header(t_ns), pose=body)
        self._write("pose", msg, t_ns)
        self._write("opening", types["std_msgs/msg/Float64"](data=float(opening)), t_ns)

    def write_joy(self, axes: tuple[float, ...], buttons: tuple[int, ...], t_ns: int) -> None:
        """One joystick message."""
        if "joy" not in self._conn:
            return
        msg = self._types["sensor_msgs/msg/Joy"](
            header=self._header(t_ns),
            axes=np.asarray(axes, dtype=np.float32),
            buttons=np.asarray(buttons, dtype=np.int32),
        )
        self._write("joy", msg, t_ns)

    def close(self) -> None:
        """Finish the bag (metadata with the message counts); safe to call twice."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
