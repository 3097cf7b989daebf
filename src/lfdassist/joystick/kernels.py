"""The joystick's compiled kernel and its state record, for other packages' loops.

Not user API: :class:`lfdassist.joystick.KinovaJoystick` is.
"""

from lfdassist.joystick._kernels import (
    GRIPPER,
    JOYSTICK_STATE,
    N_MODES,
    ROTATION,
    TRANSLATION,
    read_joystick,
)

__all__ = ["GRIPPER", "JOYSTICK_STATE", "N_MODES", "ROTATION", "TRANSLATION", "read_joystick"]
