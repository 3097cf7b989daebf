"""ROS 2 bridge (rclpy, Jazzy) to a twist-driven arm, its fake driver, and /joy.

Two command targets (:data:`TARGETS`):

- ``kortex``: ros2_kortex's ``twist_controller`` (Gen3, Gen3 lite), ``geometry_msgs/Twist``
  on ``/twist_controller/commands``, base frame;
- ``servo``: MoveIt Servo (a JACO2 through ada_ros2 or jaco_ros2), ``geometry_msgs/
  TwistStamped`` on ``/servo_node/delta_twist_cmds``, stamped in the base frame.

The end-effector pose comes from tf2 (``base_frame`` -> ``ee_frame``) where ``tf2_ros`` is
importable (every ROS 2 installation), or from a ``geometry_msgs/PoseStamped`` topic
(``pose_topic``; the fake driver publishes one, for machines with rclpy from the wheels
only, which have no tf2_ros). The fingers: a ``control_msgs/GripperCommand`` action where
``control_msgs`` is importable and the robot has one, their state from
``sensor_msgs/JointState`` on ``/joint_states``.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import os
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.robot._backend import JoyBuffer, RobotState, fill_pose_msg, pose_of_msg
from lfdassist.robot._fake import FakeArm
from lfdassist.robot._ros1env import RosUnavailableError
from lfdassist.sim import gripper_opening, home_pose
from lfdassist.spatial import Pose

__all__ = [
    "TARGETS",
    "Ros2Backend",
    "Ros2FakeDriver",
    "Ros2JoySource",
    "Ros2Target",
    "ros2",
    "target_of",
]

LOG = logging.getLogger("lfdassist.robot")

_OPEN = gripper_opening(0.0)


@dataclass(frozen=True)
class Ros2Target:
    """Where and how twists go on a ROS 2 arm.

    Attributes
    ----------
    name : str
    topic : str
    stamped : bool
        ``geometry_msgs/TwistStamped`` (True) or ``geometry_msgs/Twist``.
    base_frame, ee_frame : str
        tf frames of the base and the end effector.
    gripper_action : str
        The ``control_msgs/GripperCommand`` action.
    gripper_joint : str
        The finger joint in ``/joint_states``.
    closed_position : float
        That joint's position when closed (0 is open), rad.
    """

    name: str
    topic: str
    stamped: bool
    base_frame: str
    ee_frame: str
    gripper_action: str
    gripper_joint: str
    closed_position: float = 0.8


TARGETS = {
    "kortex": Ros2Target(
        "kortex",
        "/twist_controller/commands",
        False,
        "base_link",
        "end_effector_link",
        "/robotiq_gripper_controller/gripper_cmd",
        "robotiq_85_left_knuckle_joint",
    ),
    "servo": Ros2Target(
        "servo",
        "/servo_node/delta_twist_cmds",
        True,
        "j2n6s200_link_base",
        "j2n6s200_end_effector",
        "/gripper_controller/gripper_cmd",
        "j2n6s200_joint_finger_1",
        1.3,
    ),
}
"""The command targets by name."""


def target_of(name: str) -> Ros2Target:
    """The target named ``name`` (``kortex`` or ``servo``)."""
    if name not in TARGETS:
        raise InvalidInputError(f"ROS 2 target: expected one of {', '.join(TARGETS)}, got {name!r}")
    return TARGETS[name]


@cache
def ros2() -> SimpleNamespace:
    """Rclpy and the message packages, imported once; the context started.

    Discovery stays on this machine unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` says
    otherwise.

    Raises
    ------
    RosUnavailableError
        If rclpy or the messages cannot be imported.
    """
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    try:
        import geometry_msgs.msg
        import rclpy
        import rclpy.duration
        import rclpy.executors
        import rclpy.qos
        import rclpy.time
        import sensor_msgs.msg
    except ImportError as exc:
        raise RosUnavailableError(
            f"ROS 2 is not available ({exc}); install lfdassist[ros2] (rclpy from the "
            "ros-jazzy-* wheels) or source a ROS 2 Jazzy installation"
        ) from exc
    if not hasattr(geometry_msgs.msg, "TwistStamped") or not hasattr(
        geometry_msgs.msg.Twist, "get_fields_and_field_types"
    ):
        raise RosUnavailableError(
            "ROS 2 is not available: geometry_msgs here is ROS 1's (one process speaks one)"
        )
    if not rclpy.ok():
        # lfdassist handles SIGINT and SIGTERM itself: a zero twist goes out before exit,
        # which needs the context that rclpy's own handlers would shut down first.
        from rclpy.signals import SignalHandlerOptions

        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    executor = rclpy.executors.SingleThreadedExecutor()
    thread = threading.Thread(target=executor.spin, name="rclpy", daemon=True)
    thread.start()

    def shutdown() -> None:
        """Stop spinning and close the context before the interpreter goes."""
        with contextlib.suppress(Exception):
            executor.shutdown(timeout_sec=1.0)
        with contextlib.suppress(Exception):
            rclpy.try_shutdown()
        thread.join(timeout=1.0)

    atexit.register(shutdown)
    try:
        import tf2_ros
    except ImportError:
        tf2_ros = None
    try:
        import control_msgs.action
    except ImportError:
        control_msgs = None
    else:
        control_msgs = control_msgs.action
    return SimpleNamespace(
        rclpy=rclpy,
        executor=executor,
        geometry_msgs=geometry_msgs.msg,
        sensor_msgs=sensor_msgs.msg,
        qos=rclpy.qos,
        tf2_ros=tf2_ros,
        control_msgs=control_msgs,
    )


def _node(name: str) -> Any:
    r = ros2()
    node = r.rclpy.create_node(name)
    r.executor.add_node(node)
    return node


def _drop_node(node: Any) -> None:
    r = ros2()
    with contextlib.suppress(Exception):
        r.executor.remove_node(node)
        node.destroy_node()


def _now_msg(node: Any) -> Any:
    return node.get_clock().now().to_msg()


def arrival_of(info: Any) -> float:
    """When a message arrived, by the middleware's reception time (:func:`time.monotonic`, s).

    The executor runs callbacks on one Python thread, which waits for the GIL behind the
    control loop: a callback can run tens of ms after its message came in. The DDS
    reception time (``received_timestamp`` of the callback's message info, system clock
    ns) is taken where the message is received, so a staleness rule keyed on it measures
    from the message, not from the callback. Where the info has none, or it lies in the
    future (the system clock stepped back), the time is now.

    Parameters
    ----------
    info : dict
        rclpy's message info (``received_timestamp``, int ns since the epoch).

    Returns
    -------
    float
        Monotonic time of the reception, s; never later than now.
    """
    now = time.monotonic()
    try:
        received = int(info["received_timestamp"])
    except (TypeError, KeyError, ValueError):
        return now
    if received <= 0:
        return now
    return now - max(time.time_ns() - received, 0) * 1e-9


class Ros2Backend:
    """A ROS 2 arm driven by twists (see the module docstring).

    Parameters
    ----------
    target : Ros2Target
    pose_topic : str, optional
        Read the pose from this ``geometry_msgs/PoseStamped`` topic instead of tf2.
    discovery : float, optional
        How long to wait for the command topic's subscriber (discovery), s.
    frames : tuple of 2 str, optional
        The base and end-effector tf frames, instead of the target's.
    dry_run : bool, optional
        Read the robot only: no command publisher is created.
    """

    def __init__(
        self,
        target: Ros2Target,
        pose_topic: str | None = None,
        discovery: float = 3.0,
        frames: tuple[str, str] | None = None,
        dry_run: bool = False,
    ) -> None:
        r = ros2()
        if frames is not None:
            target = replace(target, base_frame=frames[0], ee_frame=frames[1])
        self._r = r
        self.target = target
        self.name = f"ros2:{target.name}"
        self.command_topic = target.topic
        self.base_frame = target.base_frame
        self._lock = threading.Lock()
        self._pose: Pose | None = None
        self._pose_time: float | None = None
        self._opening: float | None = None
        self._node = _node("lfdassist")
        gm = r.geometry_msgs
        self._stamped = target.stamped
        self._msg = gm.TwistStamped() if target.stamped else gm.Twist()
        # A dry run never creates the command publisher: nothing can reach the robot.
        self._pub: Any = (
            None
            if dry_run
            else self._node.create_publisher(
                gm.TwistStamped if target.stamped else gm.Twist, target.topic, 1
            )
        )
        self._subs = [
            self._node.create_subscription(
                r.sensor_msgs.JointState, "/joint_states", self._on_joints, 10
            )
        ]
        self.pose_topic = pose_topic
        self._tf: tuple[Any, Any] | None = None
        self._tf_stamp = -1
        if pose_topic is not None:
            self._subs.append(
                self._node.create_subscription(gm.PoseStamped, pose_topic, self._on_pose, 1)
            )
        elif r.tf2_ros is not None:
            buffer = r.tf2_ros.Buffer()
            self._tf = (buffer, r.tf2_ros.TransformListener(buffer, self._node))
        else:
            raise RosUnavailableError(
                f"{self.name}: tf2_ros is not importable here (rclpy from the wheels has "
                "none); source a ROS 2 installation or pass --pose-topic TOPIC (PoseStamped)"
            )
        self._gripper: Any = None
        if r.control_msgs is not None:
            from rclpy.action import ActionClient

            self._gripper = ActionClient(
                self._node, r.control_msgs.GripperCommand, target.gripper_action
            )
        self._gripper_warned = False
        deadline = time.monotonic() + float(discovery)
        while (
            self._pub is not None
            and self._pub.get_subscription_count() == 0
            and time.monotonic() < deadline
        ):
            time.sleep(0.02)

    def _on_pose(self, msg: Any, info: Any) -> None:
        pose = pose_of_msg(msg)
        arrived = arrival_of(info)
        with self._lock:
            self._pose, self._pose_time = pose, arrived

    def _on_joints(self, msg: Any) -> None:
        names = list(msg.name)
        if self.target.gripper_joint in names:
            position = float(msg.position[names.index(self.target.gripper_joint)])
            closure = min(max(position / self.target.closed_position, 0.0), 1.0)
            with self._lock:
                self._opening = _OPEN * (1.0 - closure)

    def _lookup(self, child: str, timeout: float = 0.0) -> tuple[Pose, int] | None:
        """The frame ``child`` in the base frame and its stamp (ns), or None."""
        assert self._tf is not None
        rclpy = self._r.rclpy
        try:
            tf = self._tf[0].lookup_transform(
                self.base_frame,
                child,
                rclpy.time.Time(),
                timeout=rclpy.duration.Duration(seconds=timeout),
            )
        except Exception:  # tf2's lookup errors: not (yet) known
            return None
        t, q = tf.transform.translation, tf.transform.rotation
        stamp = int(tf.header.stamp.sec) * 1_000_000_000 + int(tf.header.stamp.nanosec)
        return Pose([t.x, t.y, t.z], [q.x, q.y, q.z, q.w]), stamp

    def state(self) -> RobotState:
        """The newest pose (tf2 or the pose topic), when it came, and the finger opening.

        With tf2 the pose is as fresh as the transform's stamp: a stamp that does not
        change (tf no longer updated) lets the pose go stale.
        """
        if self._tf is not None:
            found = self._lookup(self.target.ee_frame)
            if found is not None:
                pose, stamp = found
                with self._lock:
                    if stamp != self._tf_stamp:
                        self._tf_stamp = stamp
                        self._pose, self._pose_time = pose, time.monotonic()
        with self._lock:
            return RobotState(self._pose, self._pose_time, self._opening)

    def publish(self, twist: np.ndarray) -> None:
        """Publish one ``Twist`` (or ``TwistStamped`` in the base frame)."""
        m = self._msg
        body = m.twist if self._stamped else m
        if self._stamped:
            m.header.stamp = _now_msg(self._node)
            m.header.frame_id = self.base_frame
        v = [float(x) for x in twist]
        body.linear.x, body.linear.y, body.linear.z = v[0], v[1], v[2]
        body.angular.x, body.angular.y, body.angular.z = v[3], v[4], v[5]
        if self._pub is not None:
            self._pub.publish(m)

    def set_fingers(self, opening: float) -> None:
        """Send a ``GripperCommand`` goal for ``opening`` (where the robot has the action)."""
        if self._gripper is None or not self._gripper.server_is_ready():
            if not self._gripper_warned:
                LOG.error(
                    "%s: no control_msgs/GripperCommand action %s: the fingers do not move",
                    self.name,
                    self.target.gripper_action,
                )
                self._gripper_warned = True
            return
        goal = self._r.control_msgs.GripperCommand.Goal()
        goal.command.position = (1.0 - opening / _OPEN) * self.target.closed_position
        goal.command.max_effort = 0.0
        self._gripper.send_goal_async(goal)

    def home(self, timeout: float) -> None:
        """ROS 2 drivers have no common homing interface: refused with a clear message."""
        raise InvalidInputError(
            f"{self.name}: homing is not offered over ROS 2 (use the robot's own tools)"
        )

    def object_poses(self, names: Sequence[str]) -> dict[str, Pose]:
        """The named tf frames in the base frame (those tf knows now)."""
        if self._tf is None:
            LOG.error("%s: goals from tf need tf2_ros", self.name)
            return {}
        out = {}
        for name in names:
            found = self._lookup(name, timeout=0.5)
            if found is not None:
                out[name] = found[0]
        return out

    def close(self) -> None:
        """Destroy the node (after a last zero twist, sent by the world)."""
        _drop_node(self._node)


class Ros2JoySource(JoyBuffer):
    """The newest ``sensor_msgs/Joy`` on a topic, with when it arrived (:func:`arrival_of`)."""

    def __init__(self, topic: str = "/joy") -> None:
        r = ros2()
        self.topic = topic
        super().__init__()
        self._node = _node("lfdassist_joy")
        self._sub = self._node.create_subscription(r.sensor_msgs.Joy, topic, self._on_joy, 10)

    def _on_joy(self, msg: Any, info: Any) -> None:
        self.on_joy(msg, arrival_of(info))

    def close(self) -> None:
        """Destroy the node."""
        _drop_node(self._node)


class Ros2FakeDriver(FakeArm):
    """A stand-in twist controller (or MoveIt Servo) that integrates the commands.

    At 100 Hz it integrates the newest twist (older than ``hold`` s counts as zero) and
    publishes the pose on ``pose_topic`` (``geometry_msgs/PoseStamped``) and the finger
    joint on ``/joint_states`` (open: the wheels have no control_msgs for a gripper
    action).

    Parameters
    ----------
    target : Ros2Target
    pose_topic : str, optional
    start : Pose, optional
    hold : float, optional
    record : path, optional
        CSV file, a line per command: ``twist,t,vx,vy,vz,wx,wy,wz`` (``t`` monotonic, s:
        when the message was received, :func:`arrival_of`),
        and a ``frozen,t`` line when the state freezes (:meth:`freeze`), ``t`` the moment
        of the last state published before it.
    objects : dict of str to Pose, optional
        Not broadcast (no tf2_ros with the wheels); accepted for the same command line.
    """

    def __init__(
        self,
        target: Ros2Target,
        pose_topic: str = "/lfdassist_fake/ee_pose",
        start: Pose | None = None,
        hold: float = 0.05,
        record: str | Path | None = None,
        objects: dict[str, Pose] | None = None,
    ) -> None:
        r = ros2()
        self._r = r
        self.target = target
        super().__init__(start or home_pose(), hold, record)
        self._node = _node("fake_twist_driver")
        gm = r.geometry_msgs
        self._sub = self._node.create_subscription(
            gm.TwistStamped if target.stamped else gm.Twist, target.topic, self._on_twist, 10
        )
        self._pose_pub = self._node.create_publisher(gm.PoseStamped, pose_topic, 1)
        self._joint_pub = self._node.create_publisher(r.sensor_msgs.JointState, "/joint_states", 1)
        self._pose_msg = gm.PoseStamped()
        self._pose_msg.header.frame_id = target.base_frame
        self._joints = r.sensor_msgs.JointState()
        self._joints.name = [target.gripper_joint]
        self._joints.position = [0.0]
        self._start()

    def _on_twist(self, msg: Any, info: Any) -> None:
        body = msg.twist if self.target.stamped else msg
        v = np.array(
            [
                body.linear.x,
                body.linear.y,
                body.linear.z,
                body.angular.x,
                body.angular.y,
                body.angular.z,
            ]
        )
        # When it reached this process (a C++ driver acts on it then), not when this
        # Python callback got to run.
        self._take_twist(v, arrival_of(info))

    def _publish(self, state: Pose) -> None:
        stamp = _now_msg(self._node)
        self._pose_msg.header.stamp = stamp
        fill_pose_msg(self._pose_msg, state)
        self._pose_pub.publish(self._pose_msg)
        self._joints.header.stamp = stamp
        self._joint_pub.publish(self._joints)

    def close(self) -> None:
        """Stop and destroy the node."""
        self._stop.set()
        self._thread.join(timeout=1.0)
        _drop_node(self._node)
        self._close_arm()
