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
from functools import cached_property

import numpy as np

from lfdassist._validation import finite_array
from lfdassist.dmp._basis import (
    LOGIT_FLOOR,
    BasisFunctions,
    canonical_phase,
    demo_phase,
    rollout_times,
)
from lfdassist.dmp._gains import DMPGains
from lfdassist.dmp._generalisation import (
    Mode,
    alignment_transform,
    check_mode,
    forcing_transform,
)
from lfdassist.dmp._position import (
    DEFAULT_REGULARIZATION,
    ForcingTargets,
    _check_weights,
    broadcast_rows,
    fit_forcing_weights,
    step_maps,
)
from lfdassist.errors import InvalidInputError
from lfdassist.spatial import (
    mean_quaternion,
    normalize_quaternion,
    quat_conjugate,
    quat_log,
    quat_multiply,
    smooth_sign_flips,
)

__all__ = ["QuaternionDMP", "angular_velocity", "orientation_error"]


def _transform(mode: Mode, start: np.ndarray, goal: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Forcing transform of one start and goal orientation, (3, 3); see ``transform``.

    ``ref`` is the reference rotation vector ``orientation_error(ref_goal, ref_start)``
    (3,), rad.
    """
    new = orientation_error(goal, start)
    if mode == "ijspeert":
        zero = np.zeros(3)
        return forcing_transform("ijspeert", zero, new, zero, ref)
    if mode in ("similarity", "planar"):
        return alignment_transform(ref, new)
    return np.eye(3)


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

    @cached_property
    def _reference_error(self) -> np.ndarray:
        """The reference rotation vector ``2 log(ref_goal * conj(ref_start))``, (3,), rad.

        It depends on the skill alone: computed once, read-only (every transform needs it).
        """
        ref = orientation_error(self.ref_goal, self.ref_start)
        ref.flags.writeable = False
        return ref

    def transform(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Forcing transform for a start and goal orientation (shape (4,) each), (3, 3).

        Stacks of shape (n, 4) give (n, 3, 3).
        """
        if np.ndim(start) == 2:
            return np.stack([self.transform(a, b) for a, b in zip(start, goal, strict=True)])
        return _transform(self.mode, start, goal, self._reference_error)

    def forcing(
        self, x: np.ndarray | float, start: np.ndarray, goal: np.ndarray, transform: np.ndarray
    ) -> np.ndarray:
        """Forcing term, shape (3,) or (K, 3), for phase ``x`` (scalar or shape (K,)).

        Broadcasts like :meth:`PositionDMP.forcing`.
        """
        return self._forcing(self.basis.features(x) @ self.weights, x, start, goal, transform)

    def _forcing(
        self,
        raw: np.ndarray,
        x: np.ndarray | float,
        start: np.ndarray,
        goal: np.ndarray,
        transform: np.ndarray,
    ) -> np.ndarray:
        """:meth:`forcing` from the learned forcing ``raw = basis.features(x) @ weights``."""
        if self.mode == "hoffmann":
            xs = np.asarray(x, dtype=float)[..., None]
            return self.gains.stiffness * (raw - orientation_error(goal, start) * xs)
        if transform.ndim == 2 and raw.ndim == 2:
            return raw @ transform.T
        return (transform @ raw[..., None])[..., 0]

    def _forcing_map(
        self, start: np.ndarray, goal: np.ndarray, transform: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` with ``F(x) = A @ (features(x) @ weights) + b * x``, for the kernels.

        Parameters
        ----------
        start, goal : numpy.ndarray, shape (n, 4)
        transform : numpy.ndarray, shape (n, 3, 3), optional
            :meth:`transform` of ``start`` and ``goal``, if already computed.

        Returns
        -------
        A : numpy.ndarray, shape (n, 3, 3)
        b : numpy.ndarray, shape (n, 3)
        """
        n = start.shape[0]
        if self.mode == "hoffmann":
            k = self.gains.stiffness
            return (
                np.broadcast_to(k * np.eye(3), (n, 3, 3)).copy(),
                -k * orientation_error(goal, start),
            )
        if transform is None:
            transform = self.transform(start, goal)
        return transform, np.zeros((n, 3))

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
        from lfdassist.dmp import _kernels

        tau = self.tau if tau is None else tau
        vectors = (orientation, angular_velocity, start, goal)
        lead, (q, w, s, g), x = broadcast_rows(vectors, phase, 4, 3, 4, 4)
        a, b = step_maps(self, start, goal, s, g, transform)
        q_out, w_out = np.empty_like(q), np.empty_like(w)
        basis, gains = self.basis, self.gains
        _check_weights(self.weights, basis, 3)
        _kernels.orientation_steps(
            q, w, x, a, b, g, basis.centers, basis.widths, LOGIT_FLOOR, self.weights,
            float(tau), float(dt), gains.alpha_z, gains.beta_z, q_out, w_out,
        )  # fmt: skip
        return q_out.reshape(lead + (4,)), w_out.reshape(lead + (3,))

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
        tau, t = rollout_times(duration, self.tau, dt, self.basis.size)
        start = normalize_quaternion(finite_array(start, "start orientation", (4,)))
        goal = normalize_quaternion(finite_array(goal, "goal orientation", (4,)))
        x = canonical_phase(t, tau, self.gains.alpha_x)
        eta0 = np.zeros(3) if start_velocity is None else tau * np.asarray(start_velocity)
        raw = self.basis.features(x) @ self.weights
        qs, etas = self._rollout(start, goal, eta0, tau, dt, x, raw)
        return t, qs, etas / tau

    def _rollout(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        eta0: np.ndarray,
        tau: float,
        dt: float,
        x: np.ndarray,
        raw: np.ndarray,
        transform: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rollout (compiled) from checked inputs and the learned forcing of the phases ``x``.

        ``raw`` is ``features(x) @ weights``, (K, 3); ``transform`` :meth:`transform` of
        ``start`` and ``goal`` if already computed. Returns the orientations (K, 4) and the
        scaled angular velocities ``tau * omega`` (K, 3).
        """
        from lfdassist.dmp import _kernels

        if transform is None:
            transform = self.transform(start, goal)
        forces = self._forcing(raw, x, start, goal, transform)
        qs = np.empty((x.size, 4))
        etas = np.empty((x.size, 3))
        a = self.gains
        _kernels.quaternion_rollout(
            start, np.asarray(eta0, dtype=float), goal, forces, tau, dt, a.alpha_z, a.beta_z,
            qs, etas,
        )  # fmt: skip
        return qs, etas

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
        data = cls.forcing_targets(demos, checked, gains)
        basis = BasisFunctions.make(n_basis, gains.alpha_x)
        weights = fit_forcing_weights(data.phases, data.targets, basis, regularization)
        return cls(weights, basis, data.tau, data.ref_start, data.ref_goal, checked, gains)

    @staticmethod
    def forcing_targets(
        demos: Sequence[tuple[np.ndarray, np.ndarray]], mode: Mode, gains: DMPGains
    ) -> ForcingTargets:
        """Phases and forcing-term targets of demonstrations, as :meth:`fit` regresses them.

        Parameters
        ----------
        demos : sequence of (t, q)
            As for :meth:`fit`.
        mode : {"ijspeert", "hoffmann", "similarity", "planar"}
        gains : DMPGains

        Returns
        -------
        ForcingTargets
        """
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
        ref = orientation_error(ref_goal, ref_start)
        phases, targets, durations = [], [], []
        for t, q in seqs:
            tau, x = demo_phase(t, gains.alpha_x)
            omega = angular_velocity(t, q)
            omega_dot = np.gradient(omega, t, axis=0, edge_order=2)
            err = orientation_error(q[-1], q)
            force = tau**2 * omega_dot - gains.alpha_z * (gains.beta_z * err - tau * omega)
            if mode == "hoffmann":
                target = force / gains.stiffness + orientation_error(q[-1], q[0]) * x[:, None]
            else:
                transform = _transform(mode, q[0], q[-1], ref)
                target = force @ np.linalg.pinv(transform).T
            phases.append(x)
            targets.append(target)
            durations.append(tau)
        return ForcingTargets(phases, targets, float(np.mean(durations)), ref_start, ref_goal)
