"""The Kinova 3-axis joystick with mode switching (paper §II.C).

The handle has three axes, each in ``[-1, 1]``: left-right (positive = right), front-back
(positive = pushed forward) and twist (positive = counter-clockwise seen from above). A
button cycles the mode TRANSLATION -> ROTATION -> GRIPPER -> TRANSLATION:

- TRANSLATION: the axes give ``(vx, vy, vz)`` of the 6-axis command (base frame);
- ROTATION: the same axes give ``(wx, wy, wz)`` (base frame);
- GRIPPER: the twist axis gives the finger command (positive closes), no motion.

A command holds only the active mode's components. A mode switch happens on the press of
the button (its rising edge); the tick of the press moves nothing, as on the published
ADA teleoperation code.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from functools import cache
from types import ModuleType

import numpy as np
import numpy.typing as npt

from lfdassist._validation import finite_array
from lfdassist.errors import InvalidInputError

__all__ = ["JoystickMode", "JoystickOutput", "KinovaJoystick", "check_axes"]

_MAX_AXIS = 1.0 + 1e-9
"""Largest accepted axis deflection; the tolerance absorbs rounding in callers' scaling."""


class JoystickMode(enum.Enum):
    """Control mode of the Kinova joystick, in the order the button cycles them."""

    TRANSLATION = 0
    ROTATION = 1
    GRIPPER = 2

    def next(self) -> JoystickMode:
        """Return the mode that one button press leads to."""
        members = list(JoystickMode)
        return members[(members.index(self) + 1) % len(members)]


@dataclass(frozen=True, eq=False)
class JoystickOutput:
    """What one joystick reading commands.

    Attributes
    ----------
    command : numpy.ndarray, shape (6,)
        ``(vx, vy, vz, wx, wy, wz)`` in command space; only the active mode's axes non-zero.
    gripper : float
        Finger command in ``[-1, 1]``, positive closes (non-zero only in GRIPPER mode).
    mode : JoystickMode
        The mode after this reading.
    switched : bool
        Whether this reading switched the mode.
    operated : bool
        Whether the user operated the joystick without a translation or rotation command
        (a press of the mode button, or a finger command): input that a controller's
        pause timer counts (:func:`lfdassist.assist.notice_input`).
    """

    command: np.ndarray
    gripper: float
    mode: JoystickMode
    switched: bool
    operated: bool = False


class KinovaJoystick:
    """Maps handle axes and the mode button to commands.

    The mode logic is :func:`lfdassist.joystick.kernels.read_joystick` on this joystick's
    state record (the compiled study loop calls the same kernel).

    Parameters
    ----------
    mode : JoystickMode, optional
        The starting mode (TRANSLATION).
    """

    def __init__(self, mode: JoystickMode = JoystickMode.TRANSLATION) -> None:
        self._state = np.zeros(1, _kernels().JOYSTICK_STATE)
        self.reset(mode)

    @property
    def mode(self) -> JoystickMode:
        """The active mode."""
        return _MODES[int(self._state[0]["mode"])]

    @property
    def mode_switches(self) -> int:
        """Number of mode switches since the last :meth:`reset`."""
        return int(self._state[0]["switches"])

    def reset(self, mode: JoystickMode = JoystickMode.TRANSLATION) -> None:
        """Set the mode, release the button and zero the switch count."""
        if not isinstance(mode, JoystickMode):
            raise InvalidInputError(f"joystick mode: expected a JoystickMode, got {mode!r}")
        self._state[0] = (mode.value, False, 0, False, 0.0, False)

    def kernel_arrays(self) -> np.ndarray:
        """Its ``JOYSTICK_STATE`` record, live (for a loop that reads it in compiled code)."""
        return self._state

    def read(self, axes: npt.ArrayLike, button: bool = False) -> JoystickOutput:
        """Turn one reading of the handle into a command.

        Parameters
        ----------
        axes : array-like, shape (3,)
            ``(left_right, front_back, twist)``, each in ``[-1, 1]``.
        button : bool, optional
            Whether the mode button is held down now; pressing it (up -> down) switches
            the mode.

        Returns
        -------
        JoystickOutput

        Raises
        ------
        InvalidInputError
            If the axes are not three finite numbers in ``[-1, 1]``.
        """
        a = check_axes(axes)
        command = np.zeros(6)
        _kernels().read_joystick(self._state, a, bool(button), command)
        s = self._state[0]
        return JoystickOutput(
            command, float(s["gripper"]), self.mode, bool(s["switched"]), bool(s["operated"])
        )


def check_axes(axes: npt.ArrayLike) -> np.ndarray:
    """``axes`` as a contiguous float array, shape (3,), each finite and in ``[-1, 1]``.

    Raises
    ------
    InvalidInputError
        Naming what is wrong.
    """
    if type(axes) is np.ndarray and axes.shape == (3,) and axes.dtype == np.float64:
        # The common case without NumPy calls: a NaN can hide from max(), not from the
        # sum of three numbers each at most 1 in magnitude.
        values = axes.tolist()
        if max(map(abs, values)) <= _MAX_AXIS and math.isfinite(sum(values)):
            return np.ascontiguousarray(axes)
    a = finite_array(axes, "joystick axes", (3,))
    if np.any(np.abs(a) > _MAX_AXIS):
        raise InvalidInputError(f"joystick axes: each must lie in [-1, 1], got {a.tolist()}")
    return np.ascontiguousarray(a)


_MODES = tuple(JoystickMode)
"""Modes by code (the kernel's ``mode``)."""


@cache
def _kernels() -> ModuleType:
    """The kernel module, imported on first use (numba loads with it)."""
    from lfdassist.joystick import _kernels as module

    return module
