"""The ``lfdassist teleop`` command.

Only typer and the errors are imported here: the CLI registers the command at start-up,
and the command loads the loop, the world and the devices when it runs.
"""

from __future__ import annotations

import math
import signal
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from lfdassist.errors import InvalidInputError, LfdassistError

if TYPE_CHECKING:
    from lfdassist.teleop._loop import TeleopLoop

__all__ = ["CONTROLS", "INPUTS", "teleop_command"]

INPUTS = ("gamepad", "keyboard", "joy")
"""Input devices by name."""

CONTROLS = {
    "keyboard": (
        "keys: arrows/WASD = x-y, r/f = twist axis (z; fingers in gripper mode, r closes), "
        "space = mode (translation -> rotation -> gripper), x/backspace = reset, q = quit"
    ),
    "gamepad": (
        "gamepad: left stick = x-y, axis 2 (twist / right stick) = z, button 0 = mode "
        "(translation -> rotation -> gripper), button 1 = reset; ctrl-c quits"
    ),
    "joy": (
        "ROS /joy (sensor_msgs/Joy): --joy-axes (default -0,1,2) = x-y and twist axis, "
        "--joy-buttons (default 0,1) = mode, reset; ctrl-c quits"
    ),
}
"""One-line help per input device."""


# The robot options, defined once: ``lfdassist teleop`` and ``lfdassist session serve``
# take them with the same names, help and defaults (docs/robot.md, docs/session.md).
RobotOption = Annotated[
    str | None,
    typer.Option(help="A real arm: ros1:PREFIX (kinova-ros), ros2:kortex or ros2:servo."),
]
GoalsOption = Annotated[
    Path | None, typer.Option(help="Robot: goals file with bottle, cup, bowl (JSON).")
]
TfGoalsOption = Annotated[
    bool, typer.Option(help="Robot: objects from tf frames bottle, cup, bowl.")
]
BagOption = Annotated[
    Path | None, typer.Option(help="Robot: write the session's topics to this MCAP bag.")
]
DryRunOption = Annotated[
    bool, typer.Option(help="Robot: print the commands instead of publishing them.")
]
HomeOption = Annotated[bool, typer.Option(help="Robot: home the arm first (ROS 1).")]
JOY_AXES = "-0,1,2"
"""Default ``--joy-axes``: x, y, twist (``-`` inverts)."""
JoyAxesOption = Annotated[
    str, typer.Option(metavar="X,Y,TWIST", help="Joy axes x,y,twist (- inverts).")
]
JOY_BUTTONS = "0,1"
"""Default ``--joy-buttons``: mode, reset."""
JoyButtonsOption = Annotated[
    str, typer.Option(metavar="MODE,RESET", help="Joy buttons mode,reset.")
]
PoseTopicOption = Annotated[
    str | None, typer.Option(help="Robot (ROS 2): a PoseStamped topic instead of tf2.")
]
TfFramesOption = Annotated[
    str | None,
    typer.Option(metavar="BASE,EE", help="Robot (ROS 2): tf frames BASE,EE of the pose."),
]


def teleop_command(
    method: Annotated[str, typer.Option(help="Method: dmp, hindsight, distance or direct.")] = (
        "dmp"
    ),
    input: Annotated[
        str, typer.Option("--input", help="Input: keyboard, gamepad, or joy (with --robot).")
    ] = "keyboard",
    record: Annotated[
        Path | None, typer.Option(help="Folder for SKILL_K.parquet demonstrations.")
    ] = None,
    frames: Annotated[
        Path | None, typer.Option(help="Folder for offscreen PNG frames (headless view).")
    ] = None,
    backend: Annotated[str, typer.Option(help="Simulation backend: kinematic or mujoco.")] = (
        "mujoco"
    ),
    duration: Annotated[
        float | None,
        typer.Option(help="Stop after this much wall-clock time, s (default: success or quit)."),
    ] = None,
    robot: RobotOption = None,
    goals: GoalsOption = None,
    tf_goals: TfGoalsOption = False,
    bag: BagOption = None,
    dry_run: DryRunOption = False,
    home: HomeOption = False,
    joy_axes: JoyAxesOption = JOY_AXES,
    joy_buttons: JoyButtonsOption = JOY_BUTTONS,
    pose_topic: PoseTopicOption = None,
    tf_frames: TfFramesOption = None,
) -> None:
    """Teleoperate the simulated pouring task live at 100 Hz with shared control.

    The arm stops whenever the input device is gone, faulty or silent for 100 ms. Without a
    display, frames go to --frames and a status line to the terminal. Any error stops the
    arm (a zero command is published) and ends the command with one line. With --robot the
    same loop drives a real arm over ROS (docs/robot.md).
    """
    try:
        if robot is not None:
            _robot_teleop(
                robot,
                method,
                input,
                record,
                duration,
                goals=goals,
                tf_goals=tf_goals,
                bag=bag,
                dry_run=dry_run,
                home=home,
                joy_axes=joy_axes,
                joy_buttons=joy_buttons,
                pose_topic=pose_topic,
                tf_frames=tf_frames,
            )
        else:
            _teleop(method, input, record, frames, backend, duration)
    except LfdassistError:
        raise
    except Exception as exc:  # every other error: one line, not a traceback
        raise LfdassistError(f"teleop: {_one_line(exc)}") from exc


def _teleop(
    method: str,
    input: str,
    record: Path | None,
    frames: Path | None,
    backend: str,
    duration: float | None,
) -> None:
    from lfdassist.assist import make_controller
    from lfdassist.sim import BACKENDS, make_world
    from lfdassist.skills import shipped_skills
    from lfdassist.teleop._input import GamepadInput, InputDevice, KeyboardInput
    from lfdassist.teleop._loop import LiveView, TeleopLoop
    from lfdassist.teleop._view import FrameWriter, MujocoViewer, StatusLine, has_display

    _check_options(method, input, duration)
    if backend not in BACKENDS:
        raise InvalidInputError(
            f"--backend: expected one of {', '.join(BACKENDS)}, got {backend!r}"
        )
    if input == "joy":
        raise InvalidInputError("--input joy: needs --robot (the joystick comes over ROS)")
    skills = shipped_skills()
    world = make_world(backend)
    world.reset()
    views: list[LiveView] = []
    if has_display() and backend == "mujoco":
        try:
            views.append(MujocoViewer(world))
        except Exception as exc:  # any viewer failure falls back to the headless view
            typer.echo(f"the MuJoCo viewer did not open ({exc}); falling back", err=True)
    elif has_display():
        typer.echo("the MuJoCo viewer needs --backend mujoco; falling back", err=True)
    else:
        typer.echo("no display (DISPLAY unset): the MuJoCo viewer cannot open", err=True)
    if frames is not None:
        views.append(FrameWriter(frames, world.layout))
        typer.echo(f"writing a frame every 10 steps to {frames}", err=True)
    elif not views:
        typer.echo("pass --frames DIR for offscreen frames; status line below", err=True)
    views.append(StatusLine())
    device: InputDevice = GamepadInput() if input == "gamepad" else KeyboardInput()
    typer.echo(CONTROLS[input], err=True)
    loop = TeleopLoop(
        world, device, lambda name: make_controller(method, skills[name]), views=views
    )
    error: Exception | None = None
    failed_at = 0.0
    started = time.perf_counter()
    # SIGTERM ends the run as Ctrl-C does: the arm stopped, the summary, the recording.
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        final = loop.run(duration, realtime=True)
    except KeyboardInterrupt:
        final = loop.obs
    except Exception as exc:  # stop the arm first, then report it
        error, failed_at = exc, loop.obs.t
    finally:
        signal.signal(signal.SIGTERM, previous)
        closing = _stop_and_close(loop)
    if error is not None:
        raise LfdassistError(
            f"teleop: stopped the arm after an error at t = {failed_at:.2f} s: {_one_line(error)}"
        ) from error
    if closing is not None:
        raise LfdassistError(f"teleop: closing: {_one_line(closing)}")
    done = " ".join("x" if d else "-" for d in final.done)
    typer.echo(f"stopped at t = {final.t:.2f} s, subtasks [{done}], {loop.count} steps")
    wall = time.perf_counter() - started
    if final.t > 0 and wall > 1.05 * final.t:
        typer.echo(
            f"ran {wall / final.t:.1f}x slower than real time ({final.t:.2f} simulated s in "
            f"{wall:.2f} s): a 10 ms step (simulation{', frames' if frames else ''}, "
            "controller) took longer than 10 ms here",
            err=True,
        )
    if record is not None:
        try:
            paths = loop.save(record)
        except OSError as exc:
            raise LfdassistError(f"{record}: cannot write demonstrations: {exc}") from exc
        if paths:
            typer.echo(f"recorded {len(paths)} demonstration(s) -> {record}")
        else:
            typer.echo(
                f"recorded no demonstration -> {record}: a subtask is recorded when it is "
                f"finished, and none was (subtasks [{done}]; the reach ends with the bottle "
                "grasped)"
            )


def _robot_teleop(
    robot: str,
    method: str,
    input: str,
    record: Path | None,
    duration: float | None,
    **options: Any,
) -> None:
    """``--robot``: the same checks, then the loop on the real arm (``teleop._robot``)."""
    from lfdassist.assist import make_controller
    from lfdassist.skills import shipped_skills
    from lfdassist.teleop._robot import run_robot_session

    _check_options(method, input, duration)
    skills = shipped_skills()
    typer.echo(CONTROLS[input], err=True)
    run_robot_session(
        robot,
        lambda name: make_controller(method, skills[name]),
        input=input,
        record=record,
        duration=duration,
        frames=options.pop("tf_frames"),
        **options,
    )


def _check_options(method: str, input: str, duration: float | None) -> None:
    """The options both loops take: ``--method``, ``--input`` and ``--duration``."""
    from lfdassist.assist import CONTROLLERS

    if method not in CONTROLLERS:
        raise InvalidInputError(
            f"--method: expected one of {', '.join(sorted(CONTROLLERS))}, got {method!r}"
        )
    if input not in INPUTS:
        raise InvalidInputError(f"--input: expected one of {', '.join(INPUTS)}, got {input!r}")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InvalidInputError(f"--duration: expected a positive number of s, got {duration}")


def _interrupt(signum: int, frame: object) -> None:
    """SIGTERM as Ctrl-C: a KeyboardInterrupt where the loop is."""
    raise KeyboardInterrupt


def _one_line(exc: BaseException) -> str:
    """``Type: message`` of an exception on one line."""
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:300]


def _stop_and_close(loop: TeleopLoop) -> Exception | None:
    """Publish a zero command and close the loop; the first error of either, if any."""
    first: Exception | None = None
    for action in (loop.stop, loop.close):
        try:
            action()
        except Exception as exc:  # the arm is stopped whatever closing does
            first = first or exc
    return first
