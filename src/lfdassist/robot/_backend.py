"""What a robot world needs from a ROS bridge: publish a twist and the fingers, read state.

A backend owns the ROS side (node, publishers, subscriptions, action clients). Its
callbacks store the newest state with the time it arrived (:func:`time.monotonic`, s),
and the robot world reads it once per control step.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, Protocol, TextIO

import numpy as np

from lfdassist.spatial import Pose

__all__ = [
    "DryRun",
    "JoyBuffer",
    "JoyMessage",
    "RobotBackend",
    "RobotState",
    "fill_pose_msg",
    "pose_of_msg",
    "wait_tick",
]

JoyMessage = tuple[tuple[float, ...], tuple[int, ...], float]
"""A ``sensor_msgs/Joy`` as ``(axes, buttons, arrival time s)`` (``time.monotonic``)."""


def pose_of_msg(msg: Any) -> Pose:
    """The pose of a ``geometry_msgs/PoseStamped`` (ROS 1 or ROS 2): position m, quaternion."""
    p, q = msg.pose.position, msg.pose.orientation
    return Pose([p.x, p.y, p.z], [q.x, q.y, q.z, q.w])


def fill_pose_msg(msg: Any, pose: Pose) -> None:
    """Write ``pose`` into a ``geometry_msgs/PoseStamped`` (ROS 1 or ROS 2); not its stamp."""
    p, q = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = (float(x) for x in pose.position)
    q.x, q.y, q.z, q.w = (float(x) for x in pose.quaternion)


def wait_tick(next_tick: float, period: float) -> float:
    """Sleep until ``next_tick + period`` (``time.monotonic``, s); the new tick.

    A loop already late starts counting again from now instead of catching up.
    """
    next_tick += period
    delay = next_tick - time.monotonic()
    if delay > 0:
        time.sleep(delay)
        return next_tick
    return time.monotonic()


class JoyBuffer:
    """The ``sensor_msgs/Joy`` messages of a subscription: the newest and those not drained.

    The ROS 1 and ROS 2 joy sources subscribe :meth:`on_joy`; it runs on the middleware's
    thread, the teleop loop reads :meth:`latest` and a bag :meth:`drain`.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._last: JoyMessage | None = None
        self._new: list[JoyMessage] = []

    def on_joy(self, msg: Any, arrived: float | None = None) -> None:
        """Keep a ``sensor_msgs/Joy`` with its arrival time.

        Parameters
        ----------
        msg : sensor_msgs/Joy
        arrived : float, optional
            When it arrived (:func:`time.monotonic`, s), where the middleware says
            (ROS 2's reception time); default now, when the callback runs.
        """
        now = time.monotonic() if arrived is None else arrived
        with self._lock:
            self._last = (tuple(msg.axes), tuple(msg.buttons), now)
            self._new.append(self._last)
            del self._new[:-1000]  # nobody drains: keep the newest only

    def drain(self) -> list[JoyMessage]:
        """Every message since the last call, oldest first (for bags)."""
        with self._lock:
            out, self._new = self._new, []
        return out

    def latest(self) -> JoyMessage | None:
        """``(axes, buttons, arrival time s)`` of the newest message, or None."""
        with self._lock:
            return self._last


class RobotState(NamedTuple):
    """The newest state a backend received.

    Attributes
    ----------
    pose : Pose or None
        End-effector pose in the base frame (None before the first message).
    pose_time : float or None
        When it arrived, s (:func:`time.monotonic`).
    opening : float or None
        Distance between the finger pads, m (None when the robot reports no fingers).
    """

    pose: Pose | None
    pose_time: float | None
    opening: float | None


class RobotBackend(Protocol):
    """A ROS bridge to one arm (see :class:`lfdassist.robot.RobotWorld`)."""

    name: str
    """Short name for messages, e.g. ``ros1:m1n6s200``."""
    command_topic: str
    """Where twists go."""

    def state(self) -> RobotState:
        """The newest state (never blocks)."""
        ...

    def publish(self, twist: np.ndarray) -> None:
        """Publish one twist ``(vx, vy, vz, wx, wy, wz)``, m/s and rad/s, base frame.

        The caller guarantees six finite numbers within the limits.
        """
        ...

    def set_fingers(self, opening: float) -> None:
        """Move the fingers towards ``opening`` (m between the pads); never blocks."""
        ...

    def home(self, timeout: float) -> None:
        """Send the arm to its home position and wait up to ``timeout`` s."""
        ...

    def object_poses(self, names: Sequence[str]) -> dict[str, Pose]:
        """The poses of the named objects' frames in the base frame (tf), as found now."""
        ...

    def close(self) -> None:
        """Release the node's publishers and subscriptions."""
        ...


class DryRun:
    """A backend that reads the real robot but prints what it would publish.

    Parameters
    ----------
    backend : RobotBackend
        The real bridge (its state and tf are used; its publishers never are).
    out : text stream, optional
        Where the lines go (default standard output).
    every : int, optional
        Print every ``every``-th twist (default 10: 10 lines a second at 100 Hz); a change
        between zero and non-zero is always printed.
    """

    def __init__(self, backend: RobotBackend, out: TextIO | None = None, every: int = 10):
        self._backend = backend
        self.name = f"{backend.name} (dry run)"
        self.command_topic = backend.command_topic
        self._out = out
        self._every = max(int(every), 1)
        self._count = 0
        self._was_zero = True
        self.state: Callable[[], RobotState] = backend.state
        self.object_poses: Callable[[Sequence[str]], dict[str, Pose]] = backend.object_poses

    def _print(self, text: str) -> None:
        print(text, file=self._out or sys.stdout, flush=True)

    def publish(self, twist: np.ndarray) -> None:
        """Print the twist that would be published on the command topic."""
        zero = not np.any(twist)
        if self._count % self._every == 0 or zero != self._was_zero:
            values = " ".join(f"{v:+.4f}" for v in twist)
            self._print(f"dry run: {self.command_topic} <- twist [{values}]")
        self._was_zero = zero
        self._count += 1

    def set_fingers(self, opening: float) -> None:
        """Print the finger goal that would be sent."""
        self._print(f"dry run: fingers -> opening {opening:.4f} m")

    def home(self, timeout: float) -> None:
        """Print the homing request that would be sent."""
        self._print("dry run: home the arm")

    def close(self) -> None:
        """Close the real bridge."""
        self._backend.close()
