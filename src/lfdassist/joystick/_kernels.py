"""The joystick's reading as a compiled kernel: the one implementation of the mode logic.

:class:`lfdassist.joystick.KinovaJoystick` holds a :data:`JOYSTICK_STATE` record and calls
:func:`read_joystick`; the compiled study loop calls it on its own record.

State fields (one-row structured array, ``numpy.zeros(1, JOYSTICK_STATE)``):

- ``mode``: the active mode, 0 translation, 1 rotation, 2 gripper;
- ``button_down``: whether the button was held at the last reading;
- ``switches``: mode switches since the reset;
- ``switched``, ``gripper``, ``operated``: outputs of the last reading (whether it
  switched the mode; the finger command in ``[-1, 1]``, positive closes; whether the user
  operated the joystick without a translation or rotation command: a press of the mode
  button or a finger command, which a controller's pause timer counts as input).
"""

from __future__ import annotations

import numpy as np

from lfdassist._compile import kernel

__all__ = ["GRIPPER", "JOYSTICK_STATE", "N_MODES", "ROTATION", "TRANSLATION", "read_joystick"]

TRANSLATION = 0
ROTATION = 1
GRIPPER = 2
N_MODES = 3

JOYSTICK_STATE = np.dtype(
    [
        ("mode", np.int64),
        ("button_down", np.bool_),
        ("switches", np.int64),
        ("switched", np.bool_),
        ("gripper", np.float64),
        ("operated", np.bool_),
    ]
)


@kernel
def read_joystick(state: np.ndarray, axes: np.ndarray, button: bool, command: np.ndarray) -> None:
    """One reading of the handle: the command of the active mode, or a mode switch.

    Parameters
    ----------
    state : numpy.ndarray, shape (1,), dtype JOYSTICK_STATE
        Updated in place (``mode``, ``button_down``, ``switches``, ``switched``,
        ``gripper``, ``operated``).
    axes : numpy.ndarray, shape (3,)
        ``(left_right, front_back, twist)``, each in ``[-1, 1]`` (checked by the caller).
    button : bool
        Whether the mode button is held now; its press (up -> down) switches the mode,
        and that reading commands nothing.
    command : numpy.ndarray, shape (6,)
        Out: ``(vx, vy, vz, wx, wy, wz)`` in command space, only the active mode's axes.
    """
    s = state[0]
    pressed = button and not s["button_down"]
    s["button_down"] = button
    for j in range(6):
        command[j] = 0.0
    s["gripper"] = 0.0
    s["switched"] = pressed
    s["operated"] = pressed
    if pressed:
        s["mode"] = (s["mode"] + 1) % N_MODES
        s["switches"] = s["switches"] + 1
        return
    mode = s["mode"]
    if mode == TRANSLATION:
        for j in range(3):
            command[j] = axes[j]
    elif mode == ROTATION:
        for j in range(3):
            command[3 + j] = axes[j]
    else:
        s["gripper"] = axes[2]
        s["operated"] = axes[2] != 0.0
