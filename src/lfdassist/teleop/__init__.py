"""Live teleoperation of the simulated task: input devices, the 100 Hz loop, live views.

A :class:`TeleopLoop` polls an :class:`InputDevice` (:class:`GamepadInput` through SDL,
:class:`KeyboardInput` from a terminal), maps it through the Kinova joystick and the
shared-control controller of the current subtask to the world, stops the arm when the
input is gone or stale, records every step and saves one demonstration table per subtask.
See ``docs/teleop.md``.

The names are loaded on first use: the ``lfdassist teleop`` command
(:mod:`lfdassist.teleop.command`) is registered by the CLI at start-up, and importing the
loop, the views and the input devices (MuJoCo, SDL) then would slow every command.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from lfdassist.teleop._input import (
        DEAD_ZONE,
        KEY_HOLD,
        GamepadInput,
        InputDevice,
        InputDeviceError,
        InputState,
        KeyboardInput,
        apply_dead_zone,
    )
    from lfdassist.teleop._loop import (
        RECORD_COLUMNS,
        STALE_AFTER,
        STOP_LEAD,
        LiveView,
        TeleopLoop,
        TeleopStep,
        closure,
    )
    from lfdassist.teleop._robot import RobotOptions, RobotRun, robot_loop
    from lfdassist.teleop._view import (
        FrameWriter,
        MujocoViewer,
        StatusLine,
        add_belief_markers,
        belief_of,
        has_display,
        overlay_text,
        status_text,
    )
    from lfdassist.teleop._virtual import VirtualJoystick, sdl_library

_WHERE = {
    "RobotOptions": "_robot",
    "RobotRun": "_robot",
    "robot_loop": "_robot",
    "DEAD_ZONE": "_input",
    "FrameWriter": "_view",
    "GamepadInput": "_input",
    "InputDevice": "_input",
    "InputDeviceError": "_input",
    "InputState": "_input",
    "KEY_HOLD": "_input",
    "KeyboardInput": "_input",
    "LiveView": "_loop",
    "MujocoViewer": "_view",
    "RECORD_COLUMNS": "_loop",
    "STALE_AFTER": "_loop",
    "STOP_LEAD": "_loop",
    "StatusLine": "_view",
    "TeleopLoop": "_loop",
    "TeleopStep": "_loop",
    "VirtualJoystick": "_virtual",
    "add_belief_markers": "_view",
    "apply_dead_zone": "_input",
    "belief_of": "_view",
    "closure": "_loop",
    "has_display": "_view",
    "overlay_text": "_view",
    "sdl_library": "_virtual",
    "status_text": "_view",
}
"""The module of each name served by :func:`__getattr__`."""


def __getattr__(name: str) -> object:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'lfdassist.teleop' has no attribute {name!r}")
    return getattr(importlib.import_module(f"lfdassist.teleop.{module}"), name)


__all__ = [
    "DEAD_ZONE",
    "KEY_HOLD",
    "RECORD_COLUMNS",
    "STALE_AFTER",
    "STOP_LEAD",
    "FrameWriter",
    "GamepadInput",
    "InputDevice",
    "InputDeviceError",
    "InputState",
    "KeyboardInput",
    "LiveView",
    "MujocoViewer",
    "RobotOptions",
    "RobotRun",
    "StatusLine",
    "TeleopLoop",
    "TeleopStep",
    "VirtualJoystick",
    "add_belief_markers",
    "apply_dead_zone",
    "belief_of",
    "closure",
    "has_display",
    "overlay_text",
    "robot_loop",
    "sdl_library",
    "status_text",
]
