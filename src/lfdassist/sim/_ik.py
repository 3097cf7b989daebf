"""Differential inverse kinematics: a twist in, joint velocities out (damped least squares).

The Kinova driver's Cartesian velocity mode does the same job on the real arm: every
control period it turns the commanded end-effector twist into joint velocities. Here the
solve is a damped least-squares pseudo-inverse whose damping only switches on near a
singularity (so that away from singularities the twist is tracked exactly), joints that
would cross a position limit within the period are frozen and the rest re-solved, and the
result is scaled down uniformly (direction kept) until every joint respects its speed
limit.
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

    def __post_init__(self) -> None:
        n = np.asarray(self.speed_limits).shape
        if np.asarray(self.lower).shape != n or np.asarray(self.upper).shape != n:
            raise InvalidInputError("inverse kinematics: limits of different lengths")
        if not np.all(np.asarray(self.speed_limits) > 0):
            raise InvalidInputError("inverse kinematics: speed limits must be > 0 rad/s")
        if not (self.singular_threshold > 0 and self.max_damping >= 0):
            raise InvalidInputError("inverse kinematics: expected threshold > 0, damping >= 0")

    def _solve(self, jac: np.ndarray, twist: np.ndarray) -> np.ndarray:
        u, s, vt = np.linalg.svd(jac, full_matrices=False)
        ratio = min(float(s[-1]) / self.singular_threshold, 1.0)
        damping2 = (1.0 - ratio * ratio) * self.max_damping**2
        gain = s / (s * s + damping2 + 1e-12)
        return np.asarray(vt.T @ (gain * (u.T @ twist)))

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
        n = jacobian.shape[1]
        qd = np.zeros(n)
        # The limit checks on floats (the same comparisons as the array formulas).
        hi = (self.upper - self.limit_margin).tolist()
        lo = (self.lower + self.limit_margin).tolist()
        angles = np.asarray(joints).tolist()
        free = [True] * n
        for _ in range(n):
            if all(free):
                # Every joint free (the usual case): the whole Jacobian, no masking.
                qd = self._solve(jacobian, twist)
            else:
                qd = np.zeros(n)
                if not any(free):
                    break
                mask = np.array(free)
                qd[mask] = self._solve(jacobian[:, mask], twist)
            blocked = [
                f and ((a + v * dt > h and v > 0) or (a + v * dt < low and v < 0))
                for f, a, v, h, low in zip(free, angles, qd.tolist(), hi, lo, strict=True)
            ]
            if not any(blocked):
                break
            free = [f and not b for f, b in zip(free, blocked, strict=True)]
        else:
            qd[~np.array(free, dtype=bool)] = 0.0
        peak = float(np.max(np.abs(qd) / self.speed_limits))
        return qd / peak if peak > 1.0 else qd
