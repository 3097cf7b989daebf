"""The Mico's two-finger gripper: finger geometry, opening and the finger command.

The opening is the distance between the two finger pads (the middle of the distal
phalanges), m. It follows from the finger angle (rad, 0 = open) through the finger joint
origins of the kinova-ros URDF (``kinova_finger_set.xacro``). The fingers move at a
constant speed proportional to the command, like the kinova-ros finger velocity command;
closing stops where the fingers meet an object (``stop_at``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import quat_multiply, quat_rotate

__all__ = ["FINGER_ANGLE_MAX", "Gripper", "finger_angle", "gripper_opening"]

FINGER_ANGLE_MAX = 1.3
"""Finger angle when fully closed, rad."""

_FINGER_ORIGINS = (
    (np.array([-0.0025, 0.03095, -0.11482]), (-1.570796327, 0.649262481663582, np.pi / 2)),
    (np.array([-0.0025, -0.03095, -0.11482]), (-1.570796327, 0.649262481663582, -np.pi / 2)),
)
_PAD = np.array([0.064, -0.003, 0.0])


def _axis_quat(axis: int, angle: float) -> np.ndarray:
    q = np.zeros(4)
    q[axis] = np.sin(angle / 2.0)
    q[3] = np.cos(angle / 2.0)
    return q


def _pad_positions(angle: float) -> list[np.ndarray]:
    """Pad positions of both fingers in the hand (link 6) frame, m."""
    pads = []
    for origin, (r, p, y) in _FINGER_ORIGINS:
        # URDF rpy: R = Rz(y) Ry(p) Rx(r); then the finger joint turns about its z.
        rot = quat_multiply(
            quat_multiply(quat_multiply(_axis_quat(2, y), _axis_quat(1, p)), _axis_quat(0, r)),
            _axis_quat(2, angle),
        )
        pads.append(origin + quat_rotate(rot, _PAD))
    return pads


_ANGLES = np.linspace(0.0, FINGER_ANGLE_MAX, 261)
_OPENINGS = np.array([float(np.linalg.norm(np.subtract(*_pad_positions(a)))) for a in _ANGLES])


def gripper_opening(angle: float) -> float:
    """Pad-to-pad opening, m, at finger angle ``angle`` (rad, 0 = open)."""
    return float(np.interp(angle, _ANGLES, _OPENINGS))


def finger_angle(opening: float) -> float:
    """Finger angle, rad, at which the pads are ``opening`` m apart (clipped to the range)."""
    return float(np.interp(opening, _OPENINGS[::-1], _ANGLES[::-1]))


@dataclass
class Gripper:
    """Opening state of the gripper, driven by a velocity command.

    Parameters
    ----------
    closing_time : float, optional
        Time from fully open to fully closed at full command, s (default 1.2).
    opening : float, optional
        Initial opening, m; default fully open.
    """

    closing_time: float = 1.2
    opening: float = float(_OPENINGS[0])

    max_opening = float(_OPENINGS[0])
    """Opening when fully open, m."""
    min_opening = float(_OPENINGS[-1])
    """Opening when fully closed, m."""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.closing_time) and self.closing_time > 0):
            raise InvalidInputError(
                f"gripper closing time: expected > 0 s, got {self.closing_time}"
            )

    @property
    def angle(self) -> float:
        """Finger angle, rad (0 = open)."""
        return finger_angle(self.opening)

    def step(self, command: float, dt: float, stop_at: float | None = None) -> bool:
        """Move the fingers for ``dt`` s.

        Parameters
        ----------
        command : float
            In ``[-1, 1]``, positive closes; 0 holds.
        dt : float
            s.
        stop_at : float, optional
            Opening, m, at which closing is blocked (an object between the fingers).

        Returns
        -------
        bool
            Whether closing was stopped at ``stop_at`` during this step.
        """
        speed = (self.max_opening - self.min_opening) / self.closing_time
        target = self.opening - command * speed * dt
        floor = self.min_opening
        blocked = False
        if stop_at is not None and command > 0 and self.opening >= stop_at - 1e-9:
            floor = max(floor, stop_at)
            blocked = target <= stop_at
        # numpy.clip of one number, without its overhead.
        self.opening = float(min(max(target, floor), self.max_opening))
        return blocked
