"""A virtual SDL joystick, for tests and demonstrations without hardware.

SDL (2.0.14 and later, bundled in the pygame wheel) can attach a virtual joystick whose
axes and buttons a program sets; pygame sees it as a real device. This module reaches
that API with :mod:`ctypes` on the SDL library that pygame loaded.
"""

from __future__ import annotations

import ctypes
import glob
import os
from pathlib import Path

from lfdassist.teleop._input import InputDeviceError

__all__ = ["VirtualJoystick", "sdl_library"]

_SDL_JOYSTICK_TYPE_GAMECONTROLLER = 1


def sdl_library() -> ctypes.CDLL:
    """The SDL2 shared library that pygame uses.

    Raises
    ------
    InputDeviceError
        If it cannot be found or lacks the virtual-joystick API.
    """
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    base = Path(pygame.__file__).parent
    found = sorted(glob.glob(str(base.parent / "pygame.libs" / "libSDL2-2*")))
    found += sorted(glob.glob(str(base / "libSDL2-2*")))
    candidates = [*found, "libSDL2-2.0.so.0"]
    for path in candidates:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        if hasattr(lib, "SDL_JoystickAttachVirtual"):
            _declare(lib)
            return lib
    raise InputDeviceError("virtual joystick: no SDL2 library with SDL_JoystickAttachVirtual")


def _declare(lib: ctypes.CDLL) -> None:
    lib.SDL_JoystickAttachVirtual.argtypes = [ctypes.c_int] * 4
    lib.SDL_JoystickAttachVirtual.restype = ctypes.c_int
    lib.SDL_JoystickDetachVirtual.argtypes = [ctypes.c_int]
    lib.SDL_JoystickDetachVirtual.restype = ctypes.c_int
    lib.SDL_JoystickOpen.argtypes = [ctypes.c_int]
    lib.SDL_JoystickOpen.restype = ctypes.c_void_p
    lib.SDL_JoystickClose.argtypes = [ctypes.c_void_p]
    lib.SDL_JoystickClose.restype = None
    lib.SDL_JoystickSetVirtualAxis.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int16]
    lib.SDL_JoystickSetVirtualAxis.restype = ctypes.c_int
    lib.SDL_JoystickSetVirtualButton.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint8]
    lib.SDL_JoystickSetVirtualButton.restype = ctypes.c_int
    lib.SDL_GetError.argtypes = []
    lib.SDL_GetError.restype = ctypes.c_char_p


class VirtualJoystick:
    """A virtual game controller attached to SDL (6 axes, ``n_buttons`` buttons).

    Initialise pygame's joystick module first (:class:`GamepadInput` does); then the
    device appears at SDL device index :attr:`index`.

    Parameters
    ----------
    n_axes, n_buttons : int, optional

    Raises
    ------
    InputDeviceError
        If SDL refuses to attach it.
    """

    def __init__(self, n_axes: int = 6, n_buttons: int = 4) -> None:
        os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        import pygame

        if not pygame.display.get_init():
            pygame.display.init()
        pygame.joystick.init()
        self._sdl = sdl_library()
        index = self._sdl.SDL_JoystickAttachVirtual(
            _SDL_JOYSTICK_TYPE_GAMECONTROLLER, int(n_axes), int(n_buttons), 0
        )
        if index < 0:
            raise InputDeviceError(f"virtual joystick: {self._sdl.SDL_GetError().decode()}")
        self.index = int(index)
        self._handle: int | None = self._sdl.SDL_JoystickOpen(self.index)
        if not self._handle:
            self._sdl.SDL_JoystickDetachVirtual(self.index)
            raise InputDeviceError(f"virtual joystick: {self._sdl.SDL_GetError().decode()}")
        pygame.event.pump()

    @property
    def attached(self) -> bool:
        """Whether the device is still plugged in."""
        return self._handle is not None

    def set_axis(self, axis: int, value: float) -> None:
        """Deflect ``axis`` to ``value`` in ``[-1, 1]``."""
        if self._handle is None:
            return
        raw = round(max(-1.0, min(1.0, float(value))) * 32767)
        self._sdl.SDL_JoystickSetVirtualAxis(self._handle, int(axis), raw)

    def set_button(self, button: int, down: bool) -> None:
        """Press (``down=True``) or release ``button``."""
        if self._handle is None:
            return
        self._sdl.SDL_JoystickSetVirtualButton(self._handle, int(button), int(bool(down)))

    def detach(self) -> None:
        """Unplug the device (SDL reports it removed)."""
        if self._handle is None:
            return
        self._sdl.SDL_JoystickClose(self._handle)
        self._handle = None
        self._sdl.SDL_JoystickDetachVirtual(self.index)
