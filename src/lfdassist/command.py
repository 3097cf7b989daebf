"""The joystick's normalised command space and its map to twists.

A command has one entry per controlled axis, each in ``[-1, 1]``; full deflection is the
velocity limit of the axis, so ``twist = scale * command``. For a 6-DoF end effector the
axes are ``(vx, vy, vz, wx, wy, wz)``; for a position-only problem of dimension ``n`` they
are the ``n`` translational axes. Cosine similarities, blending and norm preservation are
all done in command space, where metres and radians are commensurate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfdassist.errors import InvalidInputError

__all__ = ["AXES", "CommandScale", "command_size", "limit_to_unit_box"]

AXES = ("vx", "vy", "vz", "wx", "wy", "wz")
"""Twist components, in the order of command vectors."""


@dataclass(frozen=True)
class CommandScale:
    """Velocity at full joystick deflection.

    Parameters
    ----------
    linear : float
        Translation speed at full deflection, m/s (default 0.2, the published ADA
        teleoperation value for the Mico).
    angular : float
        Rotation speed at full deflection, rad/s (default 0.4).
    """

    linear: float = 0.2
    angular: float = 0.4

    def __post_init__(self) -> None:
        for name in ("linear", "angular"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidInputError(f"command scale {name}: expected > 0, got {value}")

    def vector(self, size: int) -> np.ndarray:
        """Per-axis scale for a command of ``size`` axes, shape (size,).

        ``size`` 6 means ``(vx, vy, vz, wx, wy, wz)``; any other size means translation
        axes only.
        """
        if size == 6:
            return np.array([self.linear] * 3 + [self.angular] * 3)
        return np.full(size, self.linear)

    def to_twist(self, command: npt.ArrayLike) -> np.ndarray:
        """Twist (m/s, rad/s) of a command, shape like ``command``."""
        c = np.asarray(command, dtype=float)
        return c * self.vector(c.shape[-1])

    def to_command(self, twist: npt.ArrayLike) -> np.ndarray:
        """Command-space vector of a twist (m/s, rad/s), shape like ``twist``."""
        v = np.asarray(twist, dtype=float)
        return v / self.vector(v.shape[-1])


def command_size(dim: int, has_orientation: bool) -> int:
    """Number of command axes for poses of position dimension ``dim``."""
    return 6 if has_orientation else dim


def limit_to_unit_box(command: np.ndarray) -> np.ndarray:
    """Scale a command down uniformly so that no axis exceeds 1 in magnitude.

    Keeps the direction, unlike per-axis clipping.

    Parameters
    ----------
    command : numpy.ndarray, shape (m,)

    Returns
    -------
    numpy.ndarray, shape (m,)
    """
    peak = float(np.max(np.abs(command))) if command.size else 0.0
    return command / peak if peak > 1.0 else command
