"""The Mico's two-finger gripper: finger geometry, opening and the finger command.

The opening is the distance between the two finger pads (the middle of the distal
phalanges), m. It follows from the finger angle (rad, 0 = open) through the finger joint
origins of the kinova-ros URDF (``kinova_finger_set.xacro``). The fingers move at a
constant speed proportional to the command, like the kinova-ros finger velocity command;
closing stops where the fingers meet an object (``stop_at``).
"""

from __future__ import annotations

import math
from functools import cache
from types import ModuleType

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import quat_multiply, quat_rotate

__all__ = ["FINGER_ANGLE_MAX", "Gripper", "finger_angle", "gripper_opening"]


@cache
def _kernels() -> ModuleType:
    """The kinematic world's and the gripper's kernels, imported on first use (with numba)."""
    from lfdassist.sim import _kernels

    return _kernels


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


class Gripper:
    """Opening state of the gripper, driven by a velocity command.

    The state is a one-row :data:`lfdassist.sim.kernels.GRIPPER_STATE` record
    (:attr:`state`), its constants a :data:`~lfdassist.sim.kernels.GRIPPER_PARAMS` record
    (:attr:`params`); :meth:`step` runs :func:`lfdassist.sim.kernels.gripper_step` on them.

    Parameters
    ----------
    closing_time : float, optional
        Time from fully open to fully closed at full command, s (default 1.2).
    opening : float, optional
        Initial opening, m; default fully open.
    """

    max_opening = float(_OPENINGS[0])
    """Opening when fully open, m."""
    min_opening = float(_OPENINGS[-1])
    """Opening when fully closed, m."""

    def __init__(self, closing_time: float = 1.2, opening: float = max_opening) -> None:
        if not (np.isfinite(closing_time) and closing_time > 0):
            raise InvalidInputError(f"gripper closing time: expected > 0 s, got {closing_time}")
        self.params = np.zeros(1, _kernels().GRIPPER_PARAMS)
        p = self.params[0]
        p["closing_time"] = closing_time
        p["min_opening"], p["max_opening"] = self.min_opening, self.max_opening
        self.state = np.zeros(1, _kernels().GRIPPER_STATE)
        self.state[0]["opening"] = opening

    @property
    def closing_time(self) -> float:
        """Time from fully open to fully closed at full command, s."""
        return float(self.params[0]["closing_time"])

    @property
    def opening(self) -> float:
        """Distance between the finger pads, m."""
        return float(self.state[0]["opening"])

    @opening.setter
    def opening(self, value: float) -> None:
        self.state[0]["opening"] = value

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
        stop = math.nan if stop_at is None else float(stop_at)
        return bool(_kernels().gripper_step(self.state, self.params, command, dt, stop))
