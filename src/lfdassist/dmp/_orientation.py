"""Quaternion (orientation) DMP in the style of Ude et al. 2014.

``tau eta_dot = alpha_z (beta_z 2 log(g * conj(q)) - eta) + F(x)``,
``tau q_dot = 1/2 eta * q`` (``eta = tau * omega``, omega the angular velocity in the base
frame, rad/s), integrated with the exponential map so that ``q`` stays a unit quaternion.
Demonstrations are made sign-continuous before differentiation, so ``q``/``-q`` jumps in
recorded data do no harm.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lfdassist._validation import finite_array
from lfdassist.dmp._basis import BasisFunctions, canonical_phase, demo_phase, rollout_times
from lfdassist.dmp._gains import DMPGains
from lfdassist.dmp._generalisation import (
    Mode,
    alignment_transform,
    check_mode,
    forcing_transform,
)
from lfdassist.dmp._position import DEFAULT_REGULARIZATION, fit_forcing_weights
from lfdassist.errors import InvalidInputError
from lfdassist.spatial import (
    mean_quaternion,
    normalize_quaternion,
    quat_conjugate,
    quat_exp,
    quat_log,
    quat_multiply,
    smooth_sign_flips,
)

__all__ = ["QuaternionDMP", "angular_velocity", "orientation_error"]


def orientation_error(goal: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotation vector from ``q`` to ``goal``, ``2 log(goal * conj(q))``, shape (..., 3), rad."""
    return 2.0 * quat_log(quat_multiply(goal, quat_conjugate(q)))


def angular_velocity(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Base-frame angular velocity of a sign-continuous quaternion sequence.

    Central differences of the rotation between neighbouring samples (one-sided at the
    ends).

    Parameters
    ----------
    t : numpy.ndarray, shape (N,)
        Times, s, strictly increasing.
    q : numpy.ndarray, shape (N, 4)
        Unit quaternions.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        rad/s.
    """
    omega = np.empty((t.size, 3))
    omega[1:-1] = orientation_error(q[2:], q[:-2]) / (t[2:] - t[:-2])[:, None]
    omega[0] = orientation_error(q[1], q[0]) / (t[1] - t[0])
    omega[-1] = orientation_error(q[-1], q[-2]) / (t[-1] - t[-2])
    return omega


@dataclass(frozen=True, eq=False)
class QuaternionDMP:
    """A discrete DMP over unit-quaternion orientations.

    Parameters
    ----------
    weights : numpy.ndarray, shape (N, 3)
        Forcing-term weights for the reference start and goal.
    basis : BasisFunctions
    tau : float
        Learned duration, s.
    ref_start, ref_goal : numpy.ndarray, shape (4,)
        Reference orientations (scalar-last).
    mode : {"ijspeert", "hoffmann", "similarity", "planar"}
        ``ijspeert`` scales each axis of the forcing term by the ratio of the new to the
        reference rotation vector ``2 log(g * conj(q0))`` (eq. 2 applied to orientation);
        ``hoffmann`` uses ``F = K (f(x) - 2 log(g * conj(q0)) x)``; ``similarity`` and
        ``planar`` map the
        forcing term by the smallest rotation and the scale that take the reference
        rotation vector ``2 log(g * conj(q0))`` onto the new one.
    gains : DMPGains
    """

    weights: np.ndarray
    basis: BasisFunctions
    tau: float
    ref_start: np.ndarray
    ref_goal: np.ndarray
    mode: Mode = "planar"
    gains: DMPGains = field(default_factory=DMPGains)

    def transform(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Forcing transform for a start and goal orientation (shape (4,) each), (3, 3).

        Stacks of shape (n, 4) give (n, 3, 3).
        """
        if np.ndim(start) == 2:
            return np.stack([self.transform(a, b) for a, b in zip(start, goal, strict=True)])
        new = orientation_error(goal, start)
        ref = orientation_error(self.ref_goal, self.ref_start)
        if self.mode == "ijspeert":
            zero = np.zeros(3)
            return forcing_transform("ijspeert", zero, new, zero, ref)
        if self.mode in ("similarity", "planar"):
            return alignment_transform(ref, new)
        return np.eye(3)

    def forcing(
        self, x: np.ndarray | float, start: np.ndarray, goal: np.ndarray, transform: np.ndarray
    ) -> np.ndarray:
        """Forcing term, shape (3,) or (K, 3), for phase ``x`` (scalar or shape (K,)).

        Broadcasts like :meth:`PositionDMP.forcing`.
        """
        raw = self.basis.features(x) @ self.weights
        if self.mode == "hoffmann":
            xs = np.asarray(x, dtype=float)[..., None]
            return self.gains.stiffness * (raw - orientation_error(goal, start) * xs)
        return (transform @ raw[..., None])[..., 0]

    def _advance(
        self, q: np.ndarray, eta: np.ndarray, f: np.ndarray, goal: np.ndarray, dt: float, tau: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Semi-implicit Euler step on the group: velocity first, then the exponential map."""
        g = self.gains
        eta_dot = (g.alpha_z * (g.beta_z * orientation_error(goal, q) - eta) + f) / tau
        eta = eta + dt * eta_dot
        q = quat_multiply(quat_exp(0.5 * dt * eta / tau), q)
        return q / np.linalg.norm(q, axis=-1, keepdims=True), eta

    def step(
        self,
        orientation: np.ndarray,
        angular_velocity: np.ndarray,
        phase: float | np.ndarray,
        dt: float,
        start: np.ndarray,
        goal: np.ndarray,
        tau: float | None = None,
        transform: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance one period from an arbitrary state at a given phase.

        All arguments broadcast over a leading batch of ``n`` movements.

        Parameters
        ----------
        orientation : numpy.ndarray, shape (4,) or (n, 4)
        angular_velocity : numpy.ndarray, shape (3,) or (n, 3)
            rad/s, base frame.
        phase : float or numpy.ndarray, shape (n,)
        dt : float
            Period, s.
        start, goal : numpy.ndarray, shape (4,) or (n, 4)
        tau : float, optional
            Temporal scaling, s; default the learned duration.
        transform : numpy.ndarray, shape (3, 3) or (n, 3, 3), optional
            :meth:`transform` of ``start`` and ``goal``, if already known.

        Returns
        -------
        orientation : numpy.ndarray, shape (4,) or (n, 4)
        angular_velocity : numpy.ndarray, shape (3,) or (n, 3)
            rad/s.
        """
        tau = self.tau if tau is None else tau
        if transform is None:
            transform = self.transform(start, goal)
        f = self.forcing(phase, start, goal, transform)
        q, eta = self._advance(orientation, tau * angular_velocity, f, goal, dt, tau)
        return q, eta / tau

    def rollout(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        duration: float | None = None,
        dt: float = 0.01,
        start_velocity: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Integrate open loop with the canonical phase.

        Returns
        -------
        t : numpy.ndarray, shape (K,)
        orientation : numpy.ndarray, shape (K, 4)
        angular_velocity : numpy.ndarray, shape (K, 3)
            rad/s.
        """
        tau, t = rollout_times(duration, self.tau, dt)
        start = normalize_quaternion(finite_array(start, "start orientation", (4,)))
        goal = normalize_quaternion(finite_array(goal, "goal orientation", (4,)))
        n = t.size - 1
        transform = self.transform(start, goal)
        forces = self.forcing(canonical_phase(t, tau, self.gains.alpha_x), start, goal, transform)
        qs = np.empty((n + 1, 4))
        etas = np.empty((n + 1, 3))
        q = start
        eta = np.zeros(3) if start_velocity is None else tau * np.asarray(start_velocity)
        qs[0], etas[0] = q, eta
        for k in range(n):
            q, eta = self._advance(q, eta, forces[k], goal, dt, tau)
            qs[k + 1], etas[k + 1] = q, eta
        return t, qs, etas / tau

    @classmethod
    def fit(
        cls,
        demos: Sequence[tuple[np.ndarray, np.ndarray]],
        n_basis: int = 50,
        mode: str = "planar",
        gains: DMPGains | None = None,
        regularization: float = DEFAULT_REGULARIZATION,
    ) -> QuaternionDMP:
        """Fit to one or several orientation demonstrations.

        Parameters
        ----------
        demos : sequence of (t, q)
            ``t`` shape (N_k,), s; ``q`` shape (N_k, 4), unit quaternions (any signs).
        n_basis : int, optional
        mode : {"ijspeert", "hoffmann", "similarity", "planar"}, optional
        gains : DMPGains, optional
        regularization : float, optional

        Returns
        -------
        QuaternionDMP
        """
        gains = DMPGains() if gains is None else gains
        checked = check_mode(mode)
        if not demos:
            raise InvalidInputError("fit: expected at least one demonstration")
        seqs = [
            (np.asarray(t, dtype=float), smooth_sign_flips(normalize_quaternion(q)))
            for t, q in demos
        ]
        starts = np.array([q[0] for _, q in seqs])
        goals = np.array([q[-1] for _, q in seqs])
        ref_start = mean_quaternion(starts)
        ref_goal = mean_quaternion(goals)
        basis = BasisFunctions.make(n_basis, gains.alpha_x)
        model = cls(np.zeros((n_basis, 3)), basis, 1.0, ref_start, ref_goal, checked, gains)
        phases, targets, durations = [], [], []
        for t, q in seqs:
            tau, x = demo_phase(t, gains.alpha_x)
            omega = angular_velocity(t, q)
            omega_dot = np.gradient(omega, t, axis=0, edge_order=2)
            err = orientation_error(q[-1], q)
            force = tau**2 * omega_dot - gains.alpha_z * (gains.beta_z * err - tau * omega)
            if checked == "hoffmann":
                target = force / gains.stiffness + orientation_error(q[-1], q[0]) * x[:, None]
            else:
                transform = model.transform(q[0], q[-1])
                target = force @ np.linalg.pinv(transform).T
            phases.append(x)
            targets.append(target)
            durations.append(tau)
        weights = fit_forcing_weights(phases, targets, basis, regularization)
        return cls(weights, basis, float(np.mean(durations)), ref_start, ref_goal, checked, gains)
