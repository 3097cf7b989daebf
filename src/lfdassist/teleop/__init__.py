"""Live teleoperation of the simulated task: input devices, the 100 Hz loop, live views.

A :class:`TeleopLoop` polls an :class:`InputDevice` (:class:`GamepadInput` through SDL,
:class:`KeyboardInput` from a terminal), maps it through the Kinova joystick and the
shared-control controller of the current subtask to the world, stops the arm when the
input is gone or stale, records every step and saves one demonstration table per subtask.
See ``docs/teleop.md``.
"""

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
    LiveView,
    TeleopLoop,
    TeleopStep,
    closure,
)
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

__all__ = [
    "DEAD_ZONE",
    "KEY_HOLD",
    "RECORD_COLUMNS",
    "STALE_AFTER",
    "FrameWriter",
    "GamepadInput",
    "InputDevice",
    "InputDeviceError",
    "InputState",
    "KeyboardInput",
    "LiveView",
    "MujocoViewer",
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
    "sdl_library",
    "status_text",
]
