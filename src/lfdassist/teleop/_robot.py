"""``lfdassist teleop --robot ...``: the teleop loop on a real arm over ROS.

The same :class:`~lfdassist.teleop.TeleopLoop` as in simulation, with a
:class:`lfdassist.robot.RobotWorld` as its world. Whatever ends the session (the task
done, ``--duration``, ``q``, Ctrl-C, SIGTERM, an exception) publishes zero twists before
the process exits.
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable
from pathlib import Path
from types import FrameType
from typing import Any

import typer

from lfdassist.errors import InvalidInputError, LfdassistError
from lfdassist.sim import Observation
from lfdassist.teleop._input import InputDevice
from lfdassist.teleop._loop import TeleopStep

__all__ = ["BagView", "run_robot_session"]


class BagView:
    """A live view that writes each step's state and published twist into a bag."""

    def __init__(self, bag: Any, world: Any, joy: Any = None) -> None:
        self.bag = bag
        self.world = world
        self.joy = joy

    def update(self, step: TeleopStep, count: int) -> None:
        """Write the twist the world published and the state it used."""
        now = time.time_ns()
        self.bag.write_command(self.world.last_twist, now)
        self.bag.write_state(step.obs.ee_pose, step.obs.gripper, now)
        if self.joy is not None:
            # Every message that arrived, stamped with its arrival (epoch ns).
            offset = now - time.monotonic_ns()
            for axes, buttons, arrived in self.joy.drain():
                self.bag.write_joy(axes, buttons, offset + round(arrived * 1e9))

    def close(self) -> None:
        """Finish the bag."""
        self.bag.close()


class _StopOnSignal:
    """SIGTERM and Ctrl-C: end the running loop at its next step, else interrupt.

    While the loop runs, a signal only asks it to stop before its next step (at most one
    period, 10 ms, later), so no step is cut between the twist it published and the bag
    and log that record it; before or after the loop it raises :class:`KeyboardInterrupt`.
    """

    def __init__(self) -> None:
        self.loop: Any = None

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        if self.loop is not None and self.loop.running:
            self.loop.stop_requested = True
        else:
            raise KeyboardInterrupt


def run_robot_session(
    robot: str,
    make_controller: Callable[[str], Any],
    input: str,
    goals: Path | None,
    tf_goals: bool,
    record: Path | None,
    bag: Path | None,
    dry_run: bool,
    home: bool,
    duration: float | None,
    joy_axes: str,
    joy_buttons: str,
    pose_topic: str | None,
    frames: str | None = None,
) -> None:
    """Run the teleop loop on the named robot until success, ``duration`` or quit.

    See ``lfdassist teleop --help`` and ``docs/robot.md``.
    """
    from lfdassist.io import read_goals
    from lfdassist.robot import BagRecorder, RobotWorld, layout_from_goals, open_joy, open_robot
    from lfdassist.teleop._input import GamepadInput, KeyboardInput
    from lfdassist.teleop._joy import JoyInput, parse_joy_axes, parse_joy_buttons
    from lfdassist.teleop._loop import LiveView, TeleopLoop
    from lfdassist.teleop._view import StatusLine

    axes, invert = parse_joy_axes(joy_axes)
    mode_button, reset_button = parse_joy_buttons(joy_buttons)
    if home and robot.split(":", 1)[0] == "ros2":
        raise LfdassistError(
            "--home: only for ros1 robots; over ROS 2 homing is the robot's own business "
            "(use its tools before the session)"
        )
    layout = None
    if goals is not None:
        try:
            layout = layout_from_goals(read_goals(goals))
        except InvalidInputError as exc:
            raise InvalidInputError(f"{goals}: {exc}") from None
    if bag is not None and bag.exists():
        raise LfdassistError(f"--bag: {bag} exists; a bag goes into a new folder")
    handler = _StopOnSignal()
    previous_int = signal.getsignal(signal.SIGINT)
    if previous_int is not signal.SIG_IGN:  # a background job keeps ignoring Ctrl-C
        signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    backend = open_robot(robot, dry_run=dry_run, pose_topic=pose_topic, frames=frames)
    world = RobotWorld(backend, layout=layout, tf_objects=tf_goals, home=home)
    views: list[LiveView] = []
    device: InputDevice | None = None
    joy = None
    loop = None
    recorder = None
    final: Observation | None = None
    try:
        if input == "joy":
            joy = open_joy(robot)
            device = JoyInput(joy, axes, invert, mode_button, reset_button)
        elif input == "gamepad":
            device = GamepadInput()
        else:
            device = KeyboardInput()
        if bag is not None:
            family = robot.split(":", 1)[0]
            stamped = getattr(getattr(backend, "target", None), "stamped", False)
            ctype = (
                "kinova_msgs/msg/PoseVelocity"
                if family == "ros1"
                else ("geometry_msgs/msg/TwistStamped" if stamped else "geometry_msgs/msg/Twist")
            )
            recorder = BagRecorder(
                bag,
                backend.command_topic,
                ctype,
                pose_topic=getattr(backend, "pose_topic", None) or "/lfdassist/ee_pose",
                frame=getattr(backend, "base_frame", "base_link"),
                joy_topic=getattr(joy, "topic", None),
            )
            views.append(BagView(recorder, world, joy))
        views.append(StatusLine())
        typer.echo(f"{backend.name}: commands on {backend.command_topic}", err=True)
        loop = TeleopLoop(world, device, make_controller, views=views)
        handler.loop = loop
        final = loop.run(duration, realtime=True)
    except KeyboardInterrupt:
        final = loop.obs if loop is not None else None
    finally:
        world.close()
        if loop is not None:
            loop.close()
        else:
            for view in views:
                view.close()
            if device is not None:
                device.close()
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        signal.signal(signal.SIGINT, previous_int)
    if final is not None and loop is not None:
        done = " ".join("x" if d else "-" for d in final.done)
        typer.echo(
            f"stopped at t = {final.t:.2f} s, subtasks [{done}], {loop.count} steps, "
            f"{'would have published' if dry_run else 'published'} {world.published} twists, "
            f"{world.nonfinite} not finite (zeroed)"
        )
    if recorder is not None:
        counts = ", ".join(f"{topic} {n}" for topic, n in sorted(recorder.counts.items()))
        typer.echo(f"bag: {counts} -> {bag}")
    if record is not None and loop is not None:
        try:
            paths = loop.save(record)
        except OSError as exc:
            raise LfdassistError(f"{record}: cannot write demonstrations: {exc}") from exc
        typer.echo(f"recorded {len(paths)} demonstration(s) -> {record}")
