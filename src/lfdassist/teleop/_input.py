"""Input devices for live teleoperation: a game controller (SDL via pygame) or a terminal.

Every device answers :meth:`InputDevice.poll` with an :class:`InputState`: the three
handle axes of the Kinova joystick (``left_right``, ``front_back``, ``twist``, each in
``[-1, 1]``), whether the mode button and the reset button are held, and whether the
device is alive (plugged in, terminal open). Axes inside the dead zone read zero.
"""

from __future__ import annotations

import contextlib
import os
import select
import termios
import time
import tty
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from lfdassist.errors import LfdassistError

__all__ = [
    "DEAD_ZONE",
    "KEY_HOLD",
    "GamepadInput",
    "InputDevice",
    "InputDeviceError",
    "InputState",
    "KeyboardInput",
    "apply_dead_zone",
]

DEAD_ZONE = 0.1
"""Axis magnitude below which an axis reads zero (unitless, of full deflection)."""

KEY_HOLD = 0.15
"""A key counts as held for this long after its last (repeated) byte, s."""


class InputDeviceError(LfdassistError):
    """An input device cannot be opened (none plugged in, stdin not a terminal, ...)."""


class InputState(NamedTuple):
    """One reading of an input device.

    Attributes
    ----------
    axes : numpy.ndarray, shape (3,)
        ``(left_right, front_back, twist)`` in ``[-1, 1]``: positive = right, pushed
        forward, counter-clockwise seen from above.
    button_mode : bool
        Whether the mode-switch button is held.
    button_reset : bool
        Whether the reset button is held.
    alive : bool
        Whether the device is present and answering; False stops the arm.
    """

    axes: np.ndarray
    button_mode: bool
    button_reset: bool
    alive: bool


@runtime_checkable
class InputDevice(Protocol):
    """Anything that can be polled once per control step."""

    def poll(self) -> InputState:
        """Read the device now (never blocks)."""
        ...

    def close(self) -> None:
        """Release the device."""
        ...


def apply_dead_zone(axes: npt.ArrayLike, dead_zone: float = DEAD_ZONE) -> np.ndarray:
    """Zero the axes whose magnitude is below ``dead_zone`` and clip the rest to ``[-1, 1]``.

    Parameters
    ----------
    axes : array-like, shape (3,)
    dead_zone : float, optional

    Returns
    -------
    numpy.ndarray, shape (3,)
        Non-finite values read zero.
    """
    a = np.asarray(axes, dtype=float).reshape(3).copy()
    a[~np.isfinite(a)] = 0.0
    a[np.abs(a) < dead_zone] = 0.0
    return np.clip(a, -1.0, 1.0)


_STILL = np.zeros(3)


class GamepadInput:
    """A game controller or joystick through pygame's SDL joystick interface.

    Parameters
    ----------
    index : int, optional
        Which joystick (SDL device index) to open.
    axes : sequence of 3 int, optional
        SDL axis numbers of ``(left_right, front_back, twist)``; default ``(0, 1, 2)``:
        left stick x, left stick y and, on a 3-axis joystick, the twist (on a game
        controller, map the right stick x, e.g. ``(0, 1, 3)`` or ``(0, 1, 2)`` by driver).
    invert : sequence of 3 bool, optional
        Which axes to negate; default ``(False, True, False)``: SDL's y grows downwards,
        so pushing the stick forward reads positive.
    mode_button, reset_button : int, optional
        SDL button numbers (default 0, "A", and 1, "B").
    dead_zone : float, optional

    Raises
    ------
    InputDeviceError
        If pygame finds no joystick at ``index``.

    Notes
    -----
    A controller that is unplugged reads ``alive = False`` (the arm stops); one plugged in
    again (any device) is opened and used.
    """

    def __init__(
        self,
        index: int = 0,
        axes: Sequence[int] = (0, 1, 2),
        invert: Sequence[bool] = (False, True, False),
        mode_button: int = 0,
        reset_button: int = 1,
        dead_zone: float = DEAD_ZONE,
    ) -> None:
        os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        import pygame

        self._pg = pygame
        if not pygame.display.get_init():
            pygame.display.init()
        pygame.joystick.init()
        pygame.event.pump()
        if pygame.joystick.get_count() <= index:
            raise InputDeviceError(
                f"gamepad: no joystick at index {index} ({pygame.joystick.get_count()} found); "
                "plug one in or use --input keyboard"
            )
        self._axes = [int(a) for a in axes]
        self._sign = np.where(np.asarray(invert, dtype=bool), -1.0, 1.0)
        self._mode_button = int(mode_button)
        self._reset_button = int(reset_button)
        self._dead_zone = float(dead_zone)
        self._stick: Any = pygame.joystick.Joystick(index)
        self._stick.init()
        self._instance = int(self._stick.get_instance_id())
        self._alive = True

    @property
    def name(self) -> str:
        """The device's name as SDL reports it."""
        return str(self._stick.get_name()) if self._stick is not None else "(unplugged)"

    def poll(self) -> InputState:
        """Pump SDL's events and read the sticks and buttons (see :class:`InputState`)."""
        pg = self._pg
        for event in pg.event.get((pg.JOYDEVICEREMOVED, pg.JOYDEVICEADDED)):
            if event.type == pg.JOYDEVICEREMOVED and event.instance_id == self._instance:
                self._alive = False
                self._stick = None
            elif event.type == pg.JOYDEVICEADDED and not self._alive:
                self._stick = pg.joystick.Joystick(event.device_index)
                self._stick.init()
                self._instance = int(self._stick.get_instance_id())
                self._alive = True
        pg.event.clear()
        if not self._alive or self._stick is None:
            return InputState(_STILL.copy(), False, False, False)
        try:
            raw = np.array([self._stick.get_axis(a) for a in self._axes])
            mode = bool(self._stick.get_button(self._mode_button))
            reset = bool(self._stick.get_button(self._reset_button))
        except pg.error:
            self._alive = False
            return InputState(_STILL.copy(), False, False, False)
        return InputState(apply_dead_zone(raw * self._sign, self._dead_zone), mode, reset, True)

    def close(self) -> None:
        """Release the joystick."""
        if self._stick is not None:
            self._stick.quit()
            self._stick = None


_ARROWS = {b"A": "up", b"B": "down", b"C": "right", b"D": "left"}
_KEYS = {
    b"w": "up",
    b"s": "down",
    b"d": "right",
    b"a": "left",
    b"r": "raise",
    b"f": "lower",
    b" ": "mode",
    b"x": "reset",
    b"\x7f": "reset",
    b"\x08": "reset",
}
_AXIS_OF = {
    "right": (0, 1.0),
    "left": (0, -1.0),
    "up": (1, 1.0),
    "down": (1, -1.0),
    "raise": (2, 1.0),
    "lower": (2, -1.0),
}


class KeyboardInput:
    """Keys of a terminal as the joystick: arrows or WASD for x-y, r/f for the twist axis.

    Controls: arrows / ``w a s d`` = left-right and front-back at ``gain`` deflection;
    ``r`` / ``f`` = twist axis (z up / down in translation mode, close / open the fingers
    in gripper mode); space = mode button; backspace or ``x`` = reset; ``q`` (or ctrl-c)
    quits. A terminal sends a held key as repeats, so a key counts as held for
    :data:`KEY_HOLD` s after its last byte.

    Parameters
    ----------
    fd : int, optional
        File descriptor of a terminal; default standard input. It is put in raw mode until
        :meth:`close`.
    gain : float, optional
        Deflection of a held key, in ``(0, 1]`` (default 0.6).
    hold : float, optional
        Key-hold time, s.
    clock : callable, optional
        Time source, s (default :func:`time.monotonic`).

    Raises
    ------
    InputDeviceError
        If ``fd`` is not a terminal.
    """

    def __init__(
        self,
        fd: int | None = None,
        gain: float = 0.6,
        hold: float = KEY_HOLD,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._fd = 0 if fd is None else int(fd)
        if not os.isatty(self._fd):
            raise InputDeviceError(
                f"keyboard: file descriptor {self._fd} is not a terminal; run in a terminal "
                "or use --input gamepad"
            )
        self._gain = float(gain)
        self._hold = float(hold)
        self._clock = clock
        self._saved: list[Any] | None = termios.tcgetattr(self._fd)
        tty.setraw(self._fd, termios.TCSANOW)
        self._last: dict[str, float] = {}
        self._pending = b""
        self._quit = False

    @property
    def quit_requested(self) -> bool:
        """Whether ``q`` (or ctrl-c) was pressed."""
        return self._quit

    def _read_bytes(self) -> bytes:
        chunks = []
        while True:
            ready, _, _ = select.select([self._fd], [], [], 0.0)
            if not ready:
                break
            try:
                data = os.read(self._fd, 1024)
            except OSError:
                self._quit = True
                break
            if not data:
                self._quit = True
                break
            chunks.append(data)
        return b"".join(chunks)

    def _parse(self, data: bytes, now: float) -> None:
        buf = self._pending + data
        self._pending = b""
        i = 0
        while i < len(buf):
            byte = buf[i : i + 1]
            if byte == b"\x1b":
                if i + 2 >= len(buf):
                    self._pending = buf[i:]
                    return
                if buf[i + 1 : i + 2] in (b"[", b"O") and buf[i + 2 : i + 3] in _ARROWS:
                    self._last[_ARROWS[buf[i + 2 : i + 3]]] = now
                    i += 3
                    continue
                i += 1
                continue
            low = byte.lower()
            if low in (b"q", b"\x03", b"\x04"):
                self._quit = True
            elif low in _KEYS:
                self._last[_KEYS[low]] = now
            i += 1

    def poll(self) -> InputState:
        """Read the keys that arrived and return the held ones (see :class:`InputState`)."""
        now = self._clock()
        if self._saved is not None and not self._quit:
            self._parse(self._read_bytes(), now)
        held = {k for k, t in self._last.items() if now - t <= self._hold}
        axes = np.zeros(3)
        for key in held & set(_AXIS_OF):
            axis, sign = _AXIS_OF[key]
            axes[axis] += sign * self._gain
        alive = not self._quit and self._saved is not None
        return InputState(
            apply_dead_zone(axes) if alive else _STILL.copy(),
            alive and "mode" in held,
            alive and "reset" in held,
            alive,
        )

    def close(self) -> None:
        """Give the terminal its settings back."""
        if self._saved is not None:
            with contextlib.suppress(termios.error):
                termios.tcsetattr(self._fd, termios.TCSADRAIN, self._saved)
            self._saved = None
