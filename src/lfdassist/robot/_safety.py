"""The limits every command to a real arm passes through.

:func:`safe_twist` turns a requested twist into the one that may be published: a twist
that is not six finite numbers becomes zero (and is reported); the linear and the angular
part are scaled down to the speed limits (the direction is kept); a component that would
carry the end effector out of the workspace box within one control period is cut so that
the motion stops at the box's face (a component moving back inside is untouched).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfdassist.errors import InvalidInputError

__all__ = ["SafetyLimits", "safe_twist"]


@dataclass(frozen=True)
class SafetyLimits:
    """Speed limits and workspace box of the commands sent to the arm.

    Parameters
    ----------
    linear : float
        Largest end-effector speed, m/s (default 0.20, the Mico's Cartesian speed at full
        joystick deflection).
    angular : float
        Largest angular speed, rad/s (default 0.6).
    lower, upper : tuple of 3 float
        Corners of the workspace box of the end-effector origin, m, in the base frame.
        Default ``x, y`` in ``[-0.75, 0.75]``, ``z`` in ``[0.02, 0.90]``: the arm's reach,
        2 cm above the table top.
    input_stale : float
        The input is stale after this long without a reading, s (default 0.1).
    state_stale : float
        The robot's state is stale after this long without a message, s (default 0.2).
    """

    linear: float = 0.20
    angular: float = 0.6
    lower: tuple[float, float, float] = (-0.75, -0.75, 0.02)
    upper: tuple[float, float, float] = (0.75, 0.75, 0.90)
    input_stale: float = 0.1
    state_stale: float = 0.2

    def __post_init__(self) -> None:
        for name in ("linear", "angular", "input_stale", "state_stale"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidInputError(f"safety limit {name}: expected a number > 0, got {value}")
        lo = np.asarray(self.lower, dtype=float)
        hi = np.asarray(self.upper, dtype=float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(np.r_[lo, hi])):
            raise InvalidInputError(
                f"workspace box: expected two corners of 3 finite numbers, got "
                f"{self.lower} and {self.upper}"
            )
        if not np.all(lo < hi):
            raise InvalidInputError(
                f"workspace box: lower corner {self.lower} must be below upper {self.upper}"
            )
        object.__setattr__(self, "lower", tuple(float(v) for v in lo))
        object.__setattr__(self, "upper", tuple(float(v) for v in hi))


def safe_twist(
    twist: npt.ArrayLike | None, position: npt.ArrayLike, limits: SafetyLimits, dt: float
) -> tuple[np.ndarray, bool]:
    """The twist that may be published, and whether the request was not finite.

    Parameters
    ----------
    twist : array-like, shape (6,), or None
        Requested ``(vx, vy, vz, wx, wy, wz)``, m/s and rad/s, base frame; None = stop.
    position : array-like, shape (3,)
        The end-effector origin now, m, base frame.
    limits : SafetyLimits
    dt : float
        Control period, s.

    Returns
    -------
    numpy.ndarray, shape (6,)
        Finite, within the speed limits; zero where the request was not six finite numbers.
    bool
        True when the request was replaced by zero because it was not finite (or not six
        numbers).
    """
    if twist is None:
        return np.zeros(6), False
    try:
        v = np.array(twist, dtype=float).reshape(6)
    except (TypeError, ValueError):
        return np.zeros(6), True
    if not np.all(np.isfinite(v)):
        return np.zeros(6), True
    lin = float(np.linalg.norm(v[:3]))
    if lin > limits.linear:
        v[:3] *= limits.linear / lin
    ang = float(np.linalg.norm(v[3:]))
    if ang > limits.angular:
        v[3:] *= limits.angular / ang
    p = np.asarray(position, dtype=float).reshape(3)
    if np.all(np.isfinite(p)):
        for j in range(3):
            lo, hi = limits.lower[j], limits.upper[j]
            if v[j] > 0.0:
                v[j] = min(v[j], max(hi - p[j], 0.0) / dt)
            elif v[j] < 0.0:
                v[j] = max(v[j], -max(p[j] - lo, 0.0) / dt)
    else:
        v[:] = 0.0
    return v, False
