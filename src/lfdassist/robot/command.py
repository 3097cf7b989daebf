"""The ``lfdassist robot`` commands: ``fake-driver ros1|ros2``.

Only typer and the errors are imported here: the CLI registers the commands at start-up;
ROS is imported when one runs.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Annotated

import typer

from lfdassist.errors import InvalidInputError

if TYPE_CHECKING:
    from lfdassist.robot._ros1 import Ros1FakeDriver
    from lfdassist.robot._ros2 import Ros2FakeDriver

__all__ = ["fake_driver_command", "robot_app"]

robot_app = typer.Typer(no_args_is_help=True, help="Real arms over ROS (see docs/robot.md).")


def _stop_on_signals(stop: threading.Event) -> None:
    def handler(signum: int, frame: FrameType | None) -> None:
        stop.set()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)


@robot_app.command("fake-driver")
def fake_driver_command(
    ros: Annotated[str, typer.Argument(help="ros1 (kinova-ros driver) or ros2 (twist/servo).")],
    prefix: Annotated[str, typer.Option(help="ROS 1: the robot prefix, e.g. m1n6s200.")] = (
        "m1n6s200"
    ),
    target: Annotated[
        str, typer.Option(help="ROS 2: kortex (twist_controller) or servo (MoveIt Servo).")
    ] = "kortex",
    record: Annotated[
        Path | None, typer.Option(help="CSV file: one line per received command.")
    ] = None,
    objects: Annotated[
        Path | None, typer.Option(help="Goals file whose goals are broadcast as tf frames.")
    ] = None,
    duration: Annotated[
        float | None, typer.Option(help="Stop after this long, s (default: until killed).")
    ] = None,
) -> None:
    """A stand-in driver: integrates the commanded twist, moves the fingers, publishes state.

    It offers the real driver's topics (see docs/robot.md), for dry runs and tests.
    """
    if ros not in ("ros1", "ros2"):
        raise InvalidInputError(f"fake-driver: expected ros1 or ros2, got {ros!r}")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InvalidInputError(f"--duration: expected a positive number of s, got {duration}")
    frames = None
    if objects is not None:
        from lfdassist.io import read_goals

        frames = {g.name: g.pose for g in read_goals(objects)}
    stop = threading.Event()
    _stop_on_signals(stop)
    driver: Ros1FakeDriver | Ros2FakeDriver
    if ros == "ros1":
        from lfdassist.robot._ros1 import Ros1FakeDriver

        driver = Ros1FakeDriver(prefix, record=record, objects=frames)
    else:
        from lfdassist.robot._ros2 import Ros2FakeDriver, target_of

        driver = Ros2FakeDriver(target_of(target), record=record, objects=frames)
    # SIGUSR1 freezes the state topics (the robot's state goes stale), SIGUSR2 thaws them.
    signal.signal(signal.SIGUSR1, lambda signum, frame: driver.freeze())
    signal.signal(signal.SIGUSR2, lambda signum, frame: driver.thaw())
    typer.echo(f"fake {ros} driver running", err=True)
    end = math.inf if duration is None else time.monotonic() + duration
    try:
        while not stop.is_set() and time.monotonic() < end:
            stop.wait(0.05)
    finally:
        driver.close()
        if ros == "ros1":
            # rospy's timers and the action server run in threads that are not daemons:
            # the process can exit only once the node is shut down.
            from lfdassist.robot._ros1env import ros1

            ros1().rospy.signal_shutdown("the fake driver was stopped")
