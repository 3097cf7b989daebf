"""A ROS joystick (``sensor_msgs/Joy`` on ``/joy``) as the Kinova 3-axis joystick.

The ``joy`` node publishes a joystick's (a Kinova joystick's, a gamepad's) axes and
buttons; :class:`JoyInput` maps three of its axes to the handle's ``(left_right,
front_back, twist)`` and two buttons to mode and reset, like :class:`GamepadInput`. The
loop's staleness rule uses the arrival time of the newest message (``last_input``), so a
joystick whose messages stop for 100 ms stops the arm: run ``joy`` with
``autorepeat_rate`` of 20 Hz or more (its default).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.teleop._input import DEAD_ZONE, InputState, apply_dead_zone

__all__ = ["JoyInput", "JoySource", "parse_joy_axes", "parse_joy_buttons"]


class JoySource(Protocol):
    """The newest joystick message of a ROS subscription."""

    def latest(self) -> tuple[tuple[float, ...], tuple[int, ...], float] | None:
        """``(axes, buttons, arrival time s)``, or None before the first message."""
        ...

    def close(self) -> None:
        """Unsubscribe."""
        ...


def parse_joy_axes(text: str) -> tuple[tuple[int, int, int], tuple[bool, bool, bool]]:
    """Axis numbers and inversions from ``"-0,1,2"`` (a minus sign negates that axis).

    Raises
    ------
    InvalidInputError
        Unless three non-negative integers, each optionally signed with ``-``.
    """
    parts = [p.strip() for p in str(text).split(",")]
    try:
        numbers = [int(p.lstrip("-")) for p in parts]
    except ValueError:
        numbers = []
    if len(parts) != 3 or len(numbers) != 3 or any(p.startswith("--") for p in parts):
        raise InvalidInputError(
            f"--joy-axes: expected three axis numbers like -0,1,2 (- inverts), got {text!r}"
        )
    inv = tuple(p.startswith("-") for p in parts)
    return (numbers[0], numbers[1], numbers[2]), (inv[0], inv[1], inv[2])


def parse_joy_buttons(text: str) -> tuple[int, int]:
    """Mode and reset button numbers from ``"0,1"``.

    Raises
    ------
    InvalidInputError
        Unless two non-negative integers.
    """
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 2 or not all(p.isdigit() for p in parts):
        raise InvalidInputError(f"--joy-buttons: expected mode,reset like 0,1, got {text!r}")
    return int(parts[0]), int(parts[1])


class JoyInput:
    """A ``sensor_msgs/Joy`` source as an :class:`~lfdassist.teleop.InputDevice`.

    Parameters
    ----------
    source : JoySource
    axes : sequence of 3 int, optional
        Joy axis numbers of ``(left_right, front_back, twist)``; default ``(0, 1, 2)``
        (left stick, then the twist axis of a 3-axis joystick).
    invert : sequence of 3 bool, optional
        Which to negate; default ``(True, False, False)``: the joy node reads a stick pushed
        left as positive.
    mode_button, reset_button : int, optional
    dead_zone : float, optional
    """

    def __init__(
        self,
        source: JoySource,
        axes: Sequence[int] = (0, 1, 2),
        invert: Sequence[bool] = (True, False, False),
        mode_button: int = 0,
        reset_button: int = 1,
        dead_zone: float = DEAD_ZONE,
    ) -> None:
        self.source = source
        self._axes = [int(a) for a in axes]
        self._sign = np.where(np.asarray(invert, dtype=bool), -1.0, 1.0)
        self._mode = int(mode_button)
        self._reset = int(reset_button)
        self._dead_zone = float(dead_zone)
        self.last_input: float | None = None

    def poll(self) -> InputState:
        """The newest message mapped (not alive before the first one, or if it is short)."""
        latest = self.source.latest()
        if latest is None:
            return InputState(np.zeros(3), False, False, False)
        axes, buttons, stamp = latest
        self.last_input = stamp
        need = max(self._axes) + 1
        if len(axes) < need or len(buttons) <= max(self._mode, self._reset):
            return InputState(np.zeros(3), False, False, False)
        raw = np.array([axes[a] for a in self._axes], dtype=float)
        return InputState(
            apply_dead_zone(raw * self._sign, self._dead_zone),
            bool(buttons[self._mode]),
            bool(buttons[self._reset]),
            True,
        )

    def close(self) -> None:
        """Close the source."""
        self.source.close()
