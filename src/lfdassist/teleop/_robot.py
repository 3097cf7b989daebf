"""``lfdassist teleop --robot ...``: the teleop loop on a real arm over ROS.

The same :class:`~lfdassist.teleop.TeleopLoop` as in simulation, with a
:class:`lfdassist.robot.RobotWorld` as its world. Whatever ends the session (the task
done, ``--duration``, ``q``, Ctrl-C, SIGTERM, an exception) publishes zero twists before
the process exits.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

import typer

from lfdassist.errors import InvalidInputError, LfdassistError
from lfdassist.sim import Observation
from lfdassist.teleop._input import InputDevice
from lfdassist.teleop._loop import TeleopStep

__all__ = ["BagView", "RobotOptions", "RobotRun", "robot_loop", "run_robot_session"]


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


@dataclass(frozen=True)
class RobotOptions:
    """The options of a loop on a real arm (``lfdassist teleop --robot`` and its companions).

    Attributes
    ----------
    robot : str
        ``ros1:PREFIX``, ``ros2:kortex`` or ``ros2:servo``.
    input : str
        ``gamepad``, ``keyboard`` or ``joy`` (``sensor_msgs/Joy`` over the robot's ROS).
    goals : Path or None
        Goals file with bottle, cup and bowl (JSON).
    tf_goals : bool
        The objects from tf frames ``bottle``, ``cup``, ``bowl``.
    bag : Path or None
        A new folder for the run's MCAP bag.
    dry_run : bool
        Read the robot, print the commands instead of publishing them.
    home : bool
        Home the arm at each reset (ROS 1).
    joy_axes, joy_buttons : str
        ``--joy-axes`` (``X,Y,TWIST``, ``-`` inverts) and ``--joy-buttons`` (``MODE,RESET``).
    pose_topic : str or None
        ROS 2: a ``PoseStamped`` topic instead of tf2.
    frames : str or None
        ROS 2: ``BASE,EE`` tf frames of the pose.
    """

    robot: str
    input: str
    goals: Path | None
    tf_goals: bool
    bag: Path | None
    dry_run: bool
    home: bool
    joy_axes: str
    joy_buttons: str
    pose_topic: str | None
    frames: str | None = None

    def check(self) -> Any:
        """Everything that can be checked before anything connects; the goals' layout.

        Raises
        ------
        InvalidInputError, LfdassistError
            One line naming the option.
        """
        from lfdassist.io import read_goals
        from lfdassist.robot import layout_from_goals, parse_robot
        from lfdassist.teleop._joy import parse_joy_axes, parse_joy_buttons

        family, _ = parse_robot(self.robot)
        parse_joy_axes(self.joy_axes)
        parse_joy_buttons(self.joy_buttons)
        if self.home and family == "ros2":
            raise LfdassistError(
                "--home: only for ros1 robots; over ROS 2 homing is the robot's own business "
                "(use its tools before the session)"
            )
        layout = None
        if self.goals is not None:
            try:
                layout = layout_from_goals(read_goals(self.goals))
            except InvalidInputError as exc:
                raise InvalidInputError(f"{self.goals}: {exc}") from None
        if self.bag is not None and self.bag.exists():
            raise LfdassistError(f"--bag: {self.bag} exists; a bag goes into a new folder")
        return layout


@dataclass(frozen=True, eq=False)
class RobotRun:
    """An open loop on a real arm (:func:`robot_loop`): the loop, its world and bridge."""

    loop: Any
    world: Any
    backend: Any
    recorder: Any


def _no_stage(stage: str) -> None:
    return None


@contextmanager
def robot_loop(
    options: RobotOptions,
    make_controller: Callable[[str], Any],
    views: Sequence[Any] = (),
    on_stage: Callable[[str], None] = _no_stage,
    cancel: threading.Event | None = None,
) -> Iterator[RobotRun]:
    """Connect to the robot, open the input and yield the teleop loop on the arm.

    Whatever ends the block (its end, an exception, Ctrl-C) stops the arm (zero twists,
    :meth:`lfdassist.robot.RobotWorld.close`) and closes the loop, its views and the
    device.

    Parameters
    ----------
    options : RobotOptions
        Checked here first (:meth:`RobotOptions.check`).
    make_controller : callable
        ``subtask name -> Controller``.
    views : sequence of LiveView, optional
        Besides the bag's (with ``options.bag``).
    on_stage : callable, optional
        Called with what is done next: ``"connecting to the robot"``, ``"opening the
        input device"``, ``"opening the bag"`` (with ``options.bag``), ``"waiting for the
        robot's pose"`` (the world's reset; with ``home``: ``"homing the arm and waiting
        for the robot's pose"``).
    cancel : threading.Event, optional
        Set by another thread, it ends the wait for the robot's first pose at once
        (:class:`lfdassist.robot.RobotWorld`'s ``cancel``).
    """
    from lfdassist.robot import BagRecorder, RobotWorld, open_joy, open_robot
    from lfdassist.teleop._input import GamepadInput, KeyboardInput
    from lfdassist.teleop._joy import JoyInput, parse_joy_axes, parse_joy_buttons
    from lfdassist.teleop._loop import LiveView, TeleopLoop

    layout = options.check()
    axes, invert = parse_joy_axes(options.joy_axes)
    mode_button, reset_button = parse_joy_buttons(options.joy_buttons)
    robot = options.robot
    on_stage("connecting to the robot")
    backend = open_robot(
        robot, dry_run=options.dry_run, pose_topic=options.pose_topic, frames=options.frames
    )
    world = RobotWorld(
        backend, layout=layout, tf_objects=options.tf_goals, home=options.home, cancel=cancel
    )
    loop_views: list[LiveView] = []
    device: InputDevice | None = None
    loop = None
    try:
        on_stage("opening the input device")
        joy = None
        if options.input == "joy":
            joy = open_joy(robot)
            device = JoyInput(joy, axes, invert, mode_button, reset_button)
        elif options.input == "gamepad":
            device = GamepadInput()
        else:
            device = KeyboardInput()
        recorder = None
        if options.bag is not None:
            on_stage("opening the bag")
            family = robot.split(":", 1)[0]
            stamped = getattr(getattr(backend, "target", None), "stamped", False)
            ctype = (
                "kinova_msgs/msg/PoseVelocity"
                if family == "ros1"
                else ("geometry_msgs/msg/TwistStamped" if stamped else "geometry_msgs/msg/Twist")
            )
            recorder = BagRecorder(
                options.bag,
                backend.command_topic,
                ctype,
                pose_topic=getattr(backend, "pose_topic", None) or "/lfdassist/ee_pose",
                frame=getattr(backend, "base_frame", "base_link"),
                joy_topic=getattr(joy, "topic", None),
            )
            loop_views.append(BagView(recorder, world, joy))
        loop_views.extend(views)
        home = "homing the arm and " if options.home else ""
        on_stage(f"{home}waiting for the robot's pose")  # the world's reset
        loop = TeleopLoop(world, device, make_controller, views=loop_views)
        yield RobotRun(loop, world, backend, recorder)
    finally:
        world.close()
        if loop is not None:
            loop.close()
        else:
            for view in loop_views:
                view.close()
            if device is not None:
                device.close()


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
    from lfdassist.teleop._view import StatusLine

    options = RobotOptions(
        robot, input, goals, tf_goals, bag, dry_run, home, joy_axes, joy_buttons, pose_topic, frames
    )
    options.check()
    handler = _StopOnSignal()
    previous_int = signal.getsignal(signal.SIGINT)
    if previous_int is not signal.SIG_IGN:  # a background job keeps ignoring Ctrl-C
        signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    run: RobotRun | None = None
    final: Observation | None = None
    try:
        with robot_loop(options, make_controller, [StatusLine()]) as run:
            typer.echo(f"{run.backend.name}: commands on {run.backend.command_topic}", err=True)
            handler.loop = run.loop
            final = run.loop.run(duration, realtime=True)
    except KeyboardInterrupt:
        final = run.loop.obs if run is not None else None
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        signal.signal(signal.SIGINT, previous_int)
    if run is None:
        return
    loop, world, recorder = run.loop, run.world, run.recorder
    if final is not None:
        done = " ".join("x" if d else "-" for d in final.done)
        typer.echo(
            f"stopped at t = {final.t:.2f} s, subtasks [{done}], {loop.count} steps, "
            f"{'would have published' if dry_run else 'published'} {world.published} twists, "
            f"{world.nonfinite} not finite (zeroed)"
        )
    if recorder is not None:
        counts = ", ".join(f"{topic} {n}" for topic, n in sorted(recorder.counts.items()))
        typer.echo(f"bag: {counts} -> {bag}")
    if record is not None:
        try:
            paths = loop.save(record)
        except OSError as exc:
            raise LfdassistError(f"{record}: cannot write demonstrations: {exc}") from exc
        typer.echo(f"recorded {len(paths)} demonstration(s) -> {record}")
