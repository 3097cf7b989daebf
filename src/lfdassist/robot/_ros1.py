"""ROS 1 bridge to a Kinova Gen2 arm under kinova-ros, its fake driver, and /joy.

kinova-ros's driver node ``<prefix>_driver`` (``m1n6s200`` for a 2-finger Mico,
``j2n6s300`` for a 3-finger JACO2) takes:

- ``/<prefix>_driver/in/cartesian_velocity`` (``kinova_msgs/PoseVelocity``, m/s and rad/s
  in the base frame ``<prefix>_link_base``), which it expects at 100 Hz; it stops the arm
  when the messages stop;
- the ``/<prefix>_driver/fingers_action/finger_positions`` action
  (``kinova_msgs/SetFingersPositionAction``, finger positions in encoder turns, 0 open);
- the ``/<prefix>_driver/in/home_arm`` service (``kinova_msgs/HomeArm``);

and publishes ``/<prefix>_driver/out/tool_pose`` (``geometry_msgs/PoseStamped``) and
``/<prefix>_driver/out/finger_position`` (``kinova_msgs/FingerPosition``).
:class:`Ros1KinovaBackend` speaks exactly that; :class:`Ros1FakeDriver` is a driver node
with the same interface that integrates the commanded twist (for dry runs and tests).
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lfdassist.robot._backend import JoyBuffer, RobotState, fill_pose_msg, pose_of_msg
from lfdassist.robot._fake import FakeArm
from lfdassist.robot._ros1env import kinova_msgs, ros1
from lfdassist.robot._world import RobotError
from lfdassist.sim import DT, finger_angle, gripper_opening, home_pose
from lfdassist.spatial import Pose

__all__ = [
    "FINGER_TURNS",
    "Ros1FakeDriver",
    "Ros1JoySource",
    "Ros1KinovaBackend",
    "check_ros_master",
    "init_ros1_node",
    "opening_of_turns",
    "turns_of_opening",
]

LOG = logging.getLogger("lfdassist.robot")

FINGER_TURNS = 6800.0
"""kinova-ros's finger position when fully closed (encoder turns; 0 is open)."""

_CLOSED_ANGLE = finger_angle(0.0)
"""The simulated fingers' angle when closed, rad."""


def opening_of_turns(turns: float, closed: float = FINGER_TURNS) -> float:
    """The pad-to-pad opening, m, of a finger position in turns (closure taken linear)."""
    angle = min(max(float(turns) / closed, 0.0), 1.0) * _CLOSED_ANGLE
    return gripper_opening(angle)


def turns_of_opening(opening: float, closed: float = FINGER_TURNS) -> float:
    """The finger position, turns, at which the pads are ``opening`` m apart."""
    return finger_angle(opening) / _CLOSED_ANGLE * closed


def init_ros1_node(name: str) -> Any:
    """Start this process's ROS 1 node (once; anonymous; Ctrl-C left to Python).

    Returns
    -------
    module
        ``rospy``.
    """
    rospy = ros1().rospy
    if not rospy.core.is_initialized():
        check_ros_master()
        rospy.init_node(name, anonymous=True, disable_signals=True)
    return rospy


MASTER_TIMEOUT = 3.0
"""How long to wait for the ROS master to answer, s (rospy itself waits forever)."""


def check_ros_master(uri: str | None = None, timeout: float = MASTER_TIMEOUT) -> None:
    """Refuse, within ``timeout``, a ROS master that does not answer.

    Parameters
    ----------
    uri : str, optional
        The master's URI; default ``ROS_MASTER_URI`` (``http://localhost:11311``).
    timeout : float, optional
        s.

    Raises
    ------
    RobotError
        Naming the URI and what to change (start ``roscore``, set ``ROS_MASTER_URI``).
    """
    import os
    import socket
    import xmlrpc.client
    from urllib.parse import urlsplit

    uri = uri or os.environ.get("ROS_MASTER_URI") or "http://localhost:11311"
    try:
        parts = urlsplit(uri)
        host, port = parts.hostname, parts.port or 11311
    except ValueError:
        host = None
    if not host:
        raise RobotError(f"ROS_MASTER_URI: expected http://HOST:PORT, got {uri!r}")
    fix = "start roscore there, or set ROS_MASTER_URI to the robot's master"
    try:
        with socket.create_connection((host, port), timeout=timeout):
            pass
    except socket.gaierror:
        raise RobotError(f"ROS_MASTER_URI: unknown host {host!r} in {uri}; {fix}") from None
    except OSError as exc:
        why = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise RobotError(f"no ROS master at {uri} ({why}); {fix}") from None
    socket_timeout = socket.getdefaulttimeout()
    socket.setdefaulttimeout(timeout)
    try:
        answer: Any = xmlrpc.client.ServerProxy(uri).getPid("/lfdassist_check")
        code = answer[0]
    except (OSError, xmlrpc.client.Error) as exc:
        raise RobotError(f"no ROS master at {uri} (it does not answer: {exc}); {fix}") from None
    finally:
        socket.setdefaulttimeout(socket_timeout)
    if code != 1:
        raise RobotError(f"no ROS master at {uri} (getPid answered {code!r}); {fix}")


class Ros1KinovaBackend:
    """A kinova-ros Gen2 arm (see the module docstring).

    Parameters
    ----------
    prefix : str, optional
        The robot type, e.g. ``m1n6s200`` (Mico, 2 fingers) or ``j2n6s300`` (3 fingers).
    fingers : int, optional
        How many fingers the goals carry (default: the last digit of the prefix, 2 or 3).
    finger_turns : float, optional
        Finger position when closed, turns (:data:`FINGER_TURNS`).
    server_wait : float, optional
        How long to wait for the fingers action server, s.
    dry_run : bool, optional
        Read the robot only: no command publisher is created (see
        :class:`lfdassist.robot.DryRun`).
    """

    def __init__(
        self,
        prefix: str = "m1n6s200",
        fingers: int | None = None,
        finger_turns: float = FINGER_TURNS,
        server_wait: float = 3.0,
        dry_run: bool = False,
    ) -> None:
        r = ros1()
        k = kinova_msgs()
        self._r, self._k = r, k
        rospy = init_ros1_node("lfdassist")
        self.prefix = prefix
        self.name = f"ros1:{prefix}"
        driver = f"/{prefix}_driver"
        self.command_topic = f"{driver}/in/cartesian_velocity"
        self.pose_topic = f"{driver}/out/tool_pose"
        self.finger_topic = f"{driver}/out/finger_position"
        self.action_name = f"{driver}/fingers_action/finger_positions"
        self.home_service = f"{driver}/in/home_arm"
        self.base_frame = f"{prefix}_link_base"
        self.fingers = int(fingers) if fingers is not None else (3 if prefix.endswith("3") else 2)
        self.finger_turns = float(finger_turns)
        self._lock = threading.Lock()
        self._pose: Pose | None = None
        self._pose_time: float | None = None
        self._opening: float | None = None
        self._msg = k.PoseVelocity()
        # A dry run never advertises the command topic: nothing can reach the driver.
        self._pub: Any = (
            None
            if dry_run
            else rospy.Publisher(self.command_topic, k.PoseVelocity, queue_size=1, tcp_nodelay=True)
        )
        self._subs = [
            rospy.Subscriber(
                self.pose_topic,
                r.geometry_msgs.PoseStamped,
                self._on_pose,
                queue_size=1,
                tcp_nodelay=True,
            ),
            rospy.Subscriber(
                self.finger_topic,
                k.FingerPosition,
                self._on_fingers,
                queue_size=1,
                tcp_nodelay=True,
            ),
        ]
        self._client = r.actionlib.SimpleActionClient(self.action_name, k.SetFingersPositionAction)
        self._server_wait = float(server_wait)
        self._server_ok: bool | None = None
        self._tf: tuple[Any, Any] | None = None
        # The first twists would be lost while the driver's subscription connects.
        deadline = time.monotonic() + self._server_wait
        while (
            self._pub is not None
            and self._pub.get_num_connections() == 0
            and time.monotonic() < deadline
        ):
            time.sleep(0.01)

    def _on_pose(self, msg: Any) -> None:
        pose = pose_of_msg(msg)
        with self._lock:
            self._pose, self._pose_time = pose, time.monotonic()

    def _on_fingers(self, msg: Any) -> None:
        opening = opening_of_turns(msg.finger1, self.finger_turns)
        with self._lock:
            self._opening = opening

    def state(self) -> RobotState:
        """The newest tool pose (and when it came) and finger opening."""
        with self._lock:
            return RobotState(self._pose, self._pose_time, self._opening)

    def publish(self, twist: np.ndarray) -> None:
        """Publish one ``kinova_msgs/PoseVelocity``."""
        m = self._msg
        (
            m.twist_linear_x,
            m.twist_linear_y,
            m.twist_linear_z,
            m.twist_angular_x,
            m.twist_angular_y,
            m.twist_angular_z,
        ) = (float(v) for v in twist)
        if self._pub is not None:
            self._pub.publish(m)

    def set_fingers(self, opening: float) -> None:
        """Send a finger goal (turns for ``opening``); the previous goal is preempted."""
        if self._server_ok is None:
            self._server_ok = bool(
                self._client.wait_for_server(self._r.rospy.Duration(self._server_wait))
            )
            if not self._server_ok:
                LOG.error("%s: no fingers action server on %s", self.name, self.action_name)
        if not self._server_ok:
            return
        turns = turns_of_opening(opening, self.finger_turns)
        goal = self._k.SetFingersPositionGoal()
        goal.fingers.finger1 = turns
        goal.fingers.finger2 = turns
        goal.fingers.finger3 = turns if self.fingers == 3 else 0.0
        self._client.send_goal(goal)

    def home(self, timeout: float) -> None:
        """Call ``in/home_arm`` and wait for it (it returns when the arm is home)."""
        rospy = self._r.rospy
        rospy.wait_for_service(self.home_service, timeout=timeout)
        rospy.ServiceProxy(self.home_service, self._k.HomeArm)()

    def object_poses(self, names: Sequence[str]) -> dict[str, Pose]:
        """The named tf frames in ``<prefix>_link_base`` (those tf knows now)."""
        import tf2_ros

        rospy = self._r.rospy
        if self._tf is None:
            buffer = tf2_ros.Buffer()
            self._tf = (buffer, tf2_ros.TransformListener(buffer))
            time.sleep(0.5)
        buffer = self._tf[0]
        out: dict[str, Pose] = {}
        for name in names:
            try:
                tf = buffer.lookup_transform(
                    self.base_frame, name, rospy.Time(0), rospy.Duration(0.5)
                )
            except tf2_ros.TransformException as exc:
                LOG.warning("%s: no tf frame %r: %s", self.name, name, exc)
                continue
            t, q = tf.transform.translation, tf.transform.rotation
            out[name] = Pose([t.x, t.y, t.z], [q.x, q.y, q.z, q.w])
        return out

    def close(self) -> None:
        """Unregister the publisher and the subscriptions (the node stays)."""
        for sub in self._subs:
            sub.unregister()
        if self._pub is not None:
            self._pub.unregister()


class Ros1JoySource(JoyBuffer):
    """The newest ``sensor_msgs/Joy`` on a topic (``/joy``), with when it arrived.

    Parameters
    ----------
    topic : str, optional
    """

    def __init__(self, topic: str = "/joy") -> None:
        r = ros1()
        rospy = init_ros1_node("lfdassist")
        self.topic = topic
        super().__init__()
        self._sub = rospy.Subscriber(topic, r.sensor_msgs.Joy, self.on_joy, tcp_nodelay=True)

    def close(self) -> None:
        """Unsubscribe."""
        self._sub.unregister()


class Ros1FakeDriver(FakeArm):
    """A stand-in for kinova-ros's driver node: same topics, action and service.

    At 100 Hz it integrates the newest ``PoseVelocity`` into the tool pose (a command older
    than ``hold`` s counts as zero: the arm stops when the messages stop), moves the fingers
    towards the action's goal at full speed ``finger_speed`` turns/s, and publishes
    ``out/tool_pose`` and ``out/finger_position``. ``in/home_arm`` puts the pose back home
    and opens the fingers, as kinova-ros's does.

    Parameters
    ----------
    prefix : str, optional
    start : Pose, optional
        The pose it starts in (default the Mico's home, :func:`lfdassist.sim.home_pose`).
    hold : float, optional
        How long one command is applied, s.
    finger_speed : float, optional
        Turns per second.
    record : path, optional
        CSV file that gets a line per received command: ``kind,t,values...`` with ``t``
        from :func:`time.monotonic` (``twist`` lines carry 6 values, ``fingers`` lines 3),
        and a ``frozen,t`` line when the state freezes (:meth:`freeze`), ``t`` the moment
        of the last state published before it.
    objects : dict of str to Pose, optional
        Frames to broadcast on tf (static, parent ``<prefix>_link_base``).
    """

    def __init__(
        self,
        prefix: str = "m1n6s200",
        start: Pose | None = None,
        hold: float = 0.05,
        finger_speed: float = FINGER_TURNS,
        record: str | Path | None = None,
        objects: dict[str, Pose] | None = None,
    ) -> None:
        r = ros1()
        k = kinova_msgs()
        self._r, self._k = r, k
        rospy = init_ros1_node("fake_kinova_driver")
        driver = f"/{prefix}_driver"
        self.prefix = prefix
        self.home_pose = start or home_pose()
        super().__init__(self.home_pose, hold, record)
        self.finger_speed = float(finger_speed)
        self.fingers = np.zeros(3)
        self.finger_goal = np.zeros(3)
        self._pose_msg = r.geometry_msgs.PoseStamped()
        self._finger_msg = k.FingerPosition()
        self._pose_pub = rospy.Publisher(
            f"{driver}/out/tool_pose", r.geometry_msgs.PoseStamped, queue_size=1
        )
        self._finger_pub = rospy.Publisher(
            f"{driver}/out/finger_position", k.FingerPosition, queue_size=1
        )
        self._sub = rospy.Subscriber(
            f"{driver}/in/cartesian_velocity", k.PoseVelocity, self._on_twist, tcp_nodelay=True
        )
        self._home = rospy.Service(f"{driver}/in/home_arm", k.HomeArm, self._on_home)
        self._server = r.actionlib.SimpleActionServer(
            f"{driver}/fingers_action/finger_positions",
            k.SetFingersPositionAction,
            execute_cb=self._on_fingers_goal,
            auto_start=False,
        )
        self._server.start()
        self._frame = f"{prefix}_link_base"
        self._static: Any = None
        if objects:
            self._broadcast(objects)
        self._pose_msg.header.frame_id = self._frame
        self._start()

    def _on_twist(self, msg: Any) -> None:
        v = np.array(
            [
                msg.twist_linear_x,
                msg.twist_linear_y,
                msg.twist_linear_z,
                msg.twist_angular_x,
                msg.twist_angular_y,
                msg.twist_angular_z,
            ]
        )
        self._take_twist(v, time.monotonic())

    def _on_home(self, request: Any) -> Any:
        with self._lock:  # kinova-ros homes the arm and initialises (opens) the fingers
            self.pose = self.home_pose
            self.finger_goal = np.zeros(3)
        time.sleep(0.5)
        return self._k.HomeArmResponse(homearm_result="fake driver: the arm is home")

    def _on_fingers_goal(self, goal: Any) -> None:
        f = goal.fingers
        target = np.array([f.finger1, f.finger2, f.finger3], dtype=float)
        self._write("fingers", time.monotonic(), target)
        with self._lock:
            self.finger_goal = np.clip(target, 0.0, FINGER_TURNS)
        rospy = self._r.rospy
        while not rospy.is_shutdown() and not self._stop.is_set():
            if self._server.is_preempt_requested():
                self._server.set_preempted()
                return
            with self._lock:
                reached = bool(np.all(np.abs(self.fingers - self.finger_goal) < 1.0))
                now = self.fingers.copy()
            if reached:
                break
            feedback = self._k.SetFingersPositionFeedback()
            feedback.fingers.finger1, feedback.fingers.finger2, feedback.fingers.finger3 = now
            self._server.publish_feedback(feedback)
            time.sleep(DT)
        result = self._k.SetFingersPositionResult()
        result.fingers.finger1, result.fingers.finger2, result.fingers.finger3 = self.fingers
        self._server.set_succeeded(result)

    def _broadcast(self, objects: dict[str, Pose]) -> None:
        import tf2_ros

        r = self._r
        self._static = tf2_ros.StaticTransformBroadcaster()
        out = []
        for name, pose in objects.items():
            tf = r.geometry_msgs.TransformStamped()
            tf.header.stamp = r.rospy.Time.now()
            tf.header.frame_id = self._frame
            tf.child_frame_id = name
            (tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z) = (
                float(v) for v in pose.position
            )
            q = pose.quaternion
            (
                tf.transform.rotation.x,
                tf.transform.rotation.y,
                tf.transform.rotation.z,
                tf.transform.rotation.w,
            ) = (float(v) for v in q)
            out.append(tf)
        self._static.sendTransform(out)

    def _advance(self, now: float) -> tuple[Pose, np.ndarray]:
        pose = super()._advance(now)
        step = self.finger_speed * DT
        self.fingers += np.clip(self.finger_goal - self.fingers, -step, step)
        return pose, self.fingers.copy()

    def _publish(self, state: tuple[Pose, np.ndarray]) -> None:
        pose, f = state
        msg, fingers = self._pose_msg, self._finger_msg
        msg.header.stamp = self._r.rospy.Time.now()
        fill_pose_msg(msg, pose)
        self._pose_pub.publish(msg)
        fingers.finger1, fingers.finger2, fingers.finger3 = (float(x) for x in f)
        self._finger_pub.publish(fingers)

    def _running(self) -> bool:
        return super()._running() and not self._r.rospy.is_shutdown()

    def close(self) -> None:
        """Stop publishing and close the record."""
        self._stop.set()
        self._thread.join(timeout=1.0)
        with contextlib.suppress(Exception):
            self._sub.unregister()
            self._pose_pub.unregister()
            self._finger_pub.unregister()
            self._home.shutdown()
        self._close_arm()
