"""Differential inverse kinematics: a twist in, joint velocities out (damped least squares).

The Kinova driver's Cartesian velocity mode does the same job on the real arm: every
control period it turns the commanded end-effector twist into joint velocities. Here the
solve (the kernel of ``sim/_arm_kernels.py``) is a damped least-squares pseudo-inverse
whose damping only switches on near a singularity (so that away from singularities the
twist is tracked exactly), joints that would cross a position limit within the period are
frozen and the rest re-solved, and the result is scaled down uniformly (direction kept)
until every joint respects its speed limit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.sim._mico import JOINT_LOWER, JOINT_SPEED_LIMITS, JOINT_UPPER

__all__ = ["DifferentialIK"]


@dataclass(frozen=True, eq=False)
class DifferentialIK:
    """Damped least-squares resolved-rate control with joint and speed limits.

    Parameters
    ----------
    lower, upper : numpy.ndarray, shape (n,)
        Joint limits, rad (``-inf`` / ``inf`` for joints that turn freely). Defaults: the
        Mico's.
    speed_limits : numpy.ndarray, shape (n,)
        Joint speed limits, rad/s. Default: the Mico's.
    singular_threshold : float
        Smallest singular value of the Jacobian (m or rad per rad) below which damping
        starts, default 0.02.
    max_damping : float
        Damping at a singularity, default 0.05.
    limit_margin : float
        Distance to a joint limit, rad, at which a joint moving towards it is frozen,
        default 0.02.
    """

    lower: np.ndarray = field(default_factory=JOINT_LOWER.copy)
    upper: np.ndarray = field(default_factory=JOINT_UPPER.copy)
    speed_limits: np.ndarray = field(default_factory=JOINT_SPEED_LIMITS.copy)
    singular_threshold: float = 0.02
    max_damping: float = 0.05
    limit_margin: float = 0.02
    _lower: np.ndarray = field(init=False, repr=False)
    _upper: np.ndarray = field(init=False, repr=False)
    _speed: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = np.asarray(self.speed_limits).shape
        if np.asarray(self.lower).shape != n or np.asarray(self.upper).shape != n:
            raise InvalidInputError("inverse kinematics: limits of different lengths")
        if not np.all(np.asarray(self.speed_limits) > 0):
            raise InvalidInputError("inverse kinematics: speed limits must be > 0 rad/s")
        if not (self.singular_threshold > 0 and self.max_damping >= 0):
            raise InvalidInputError("inverse kinematics: expected threshold > 0, damping >= 0")
        # The limits as the kernel takes them (float arrays), once.
        object.__setattr__(self, "_lower", np.ascontiguousarray(self.lower, dtype=float))
        object.__setattr__(self, "_upper", np.ascontiguousarray(self.upper, dtype=float))
        object.__setattr__(self, "_speed", np.ascontiguousarray(self.speed_limits, dtype=float))

    @property
    def limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Lower and upper position limits (rad) and speed limits (rad/s), as float arrays."""
        return self._lower, self._upper, self._speed

    @property
    def gains(self) -> tuple[float, float, float]:
        """The singular-value threshold, the damping at a singularity and the limit margin."""
        return float(self.singular_threshold), float(self.max_damping), float(self.limit_margin)

    def joint_velocities(
        self, jacobian: np.ndarray, twist: np.ndarray, joints: np.ndarray, dt: float
    ) -> np.ndarray:
        """Joint velocities that realise ``twist`` as far as the limits allow.

        Parameters
        ----------
        jacobian : numpy.ndarray, shape (6, n)
            Geometric Jacobian at the end-effector origin, base frame.
        twist : numpy.ndarray, shape (6,)
            ``(vx, vy, vz, wx, wy, wz)``, m/s and rad/s, base frame.
        joints : numpy.ndarray, shape (n,)
            Current joint angles, rad.
        dt : float
            Control period, s (how far ahead the joint limits are checked).

        Returns
        -------
        numpy.ndarray, shape (n,)
            Joint velocities, rad/s, each within its speed limit.
        """
        from lfdassist.sim._arm_kernels import joint_velocities

        return joint_velocities(
            np.asarray(jacobian, dtype=float), np.asarray(twist, dtype=float),
            np.asarray(joints, dtype=float), float(dt), *self.limits, *self.gains,
        )  # fmt: skip
