"""Position DMP of any dimension: fitting, open-loop rollout and the online step."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lfdassist._validation import finite_array
from lfdassist.dmp._basis import BasisFunctions, canonical_phase, demo_phase, rollout_times
from lfdassist.dmp._gains import DMPGains
from lfdassist.dmp._generalisation import Mode, check_mode, forcing_transform
from lfdassist.errors import InvalidInputError

__all__ = ["PositionDMP", "derivatives", "fit_forcing_weights"]

DEFAULT_REGULARIZATION = 1e-9
"""Ridge weight of the forcing regression, relative to the mean feature energy."""


def derivatives(
    y: np.ndarray, z: np.ndarray, f: np.ndarray, goal: np.ndarray, tau: float, gains: DMPGains
) -> tuple[np.ndarray, np.ndarray]:
    """Right-hand side of the transformation system.

    Parameters
    ----------
    y, z : numpy.ndarray, shape (..., d)
        Position (m) and scaled velocity ``z = tau * yd`` (m).
    f : numpy.ndarray, shape (..., d)
        Forcing term.
    goal : numpy.ndarray, shape (..., d)
        Goal position, m.
    tau : float
        Temporal scaling, s.
    gains : DMPGains

    Returns
    -------
    yd, zd : numpy.ndarray, shape (..., d)
    """
    zd = (gains.alpha_z * (gains.beta_z * (goal - y) - z) + f) / tau
    return z / tau, zd


def _rk4(
    y: np.ndarray,
    z: np.ndarray,
    dt: float,
    forces: tuple[np.ndarray, np.ndarray, np.ndarray],
    goal: np.ndarray,
    tau: float,
    gains: DMPGains,
) -> tuple[np.ndarray, np.ndarray]:
    """One classical Runge-Kutta step; ``forces`` at the start, middle and end of the step."""
    f0, fm, f1 = forces
    k1y, k1z = derivatives(y, z, f0, goal, tau, gains)
    k2y, k2z = derivatives(y + 0.5 * dt * k1y, z + 0.5 * dt * k1z, fm, goal, tau, gains)
    k3y, k3z = derivatives(y + 0.5 * dt * k2y, z + 0.5 * dt * k2z, fm, goal, tau, gains)
    k4y, k4z = derivatives(y + dt * k3y, z + dt * k3z, f1, goal, tau, gains)
    y_new = y + dt / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
    z_new = z + dt / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z)
    return y_new, z_new


def fit_forcing_weights(
    phases: Sequence[np.ndarray],
    targets: Sequence[np.ndarray],
    basis: BasisFunctions,
    regularization: float = DEFAULT_REGULARIZATION,
) -> np.ndarray:
    """Least-squares weights of the forcing term over all samples of all demonstrations.

    Parameters
    ----------
    phases : sequence of numpy.ndarray, shape (N_k,)
        Phase of each sample of demonstration ``k``.
    targets : sequence of numpy.ndarray, shape (N_k, d)
        Forcing-term target of each sample, in the reference frame of the weights.
    basis : BasisFunctions
    regularization : float, optional
        Ridge weight relative to the mean diagonal of the normal matrix.

    Returns
    -------
    numpy.ndarray, shape (N, d)
    """
    phi = np.concatenate([basis.features(x) for x in phases], axis=0)
    rhs = np.concatenate(list(targets), axis=0)
    gram = phi.T @ phi
    lam = regularization * float(np.mean(np.diag(gram)))
    weights: np.ndarray = np.linalg.solve(gram + lam * np.eye(basis.size), phi.T @ rhs)
    return weights


@dataclass(frozen=True, eq=False)
class PositionDMP:
    """A discrete DMP over ``d`` position dimensions (Ijspeert et al. 2013).

    ``tau zd = alpha_z (beta_z (g - y) - z) + F(x)``, ``tau yd = z``,
    ``tau xd = -alpha_x x``, with the forcing ``F`` adapted to each start and goal by the
    generalisation ``mode``.

    Parameters
    ----------
    weights : numpy.ndarray, shape (N, d)
        Forcing-term weights for the reference start and goal.
    basis : BasisFunctions
    tau : float
        Duration of the learned movement, s (the default temporal scaling).
    ref_start, ref_goal : numpy.ndarray, shape (d,)
        Start and goal the weights were learned for, m.
    mode : {"ijspeert", "hoffmann", "similarity", "planar"}
    gains : DMPGains
    """

    weights: np.ndarray
    basis: BasisFunctions
    tau: float
    ref_start: np.ndarray
    ref_goal: np.ndarray
    mode: Mode = "planar"
    gains: DMPGains = field(default_factory=DMPGains)

    @property
    def dim(self) -> int:
        """Number of position dimensions."""
        return int(self.weights.shape[1])

    def transform(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Forcing transform for a start and goal, shape (d, d) (see ``_generalisation``).

        ``start`` and ``goal`` may also be stacks of shape (n, d); the result is then
        (n, d, d).
        """
        if np.ndim(start) == 2:
            return np.stack([self.transform(a, b) for a, b in zip(start, goal, strict=True)])
        return forcing_transform(self.mode, start, goal, self.ref_start, self.ref_goal)

    def forcing(
        self, x: np.ndarray | float, start: np.ndarray, goal: np.ndarray, transform: np.ndarray
    ) -> np.ndarray:
        """Forcing term ``F(x)`` for a start and goal.

        Everything broadcasts: one phase per time step (rollout) or one per goal (a batch
        of goals stepped together).

        Parameters
        ----------
        x : float or numpy.ndarray, shape (K,)
            Phase.
        start, goal : numpy.ndarray, shape (d,) or (K, d)
            Start and goal, m.
        transform : numpy.ndarray, shape (d, d) or (K, d, d)
            From :meth:`transform` (computed once per start and goal).

        Returns
        -------
        numpy.ndarray, shape (d,) or (K, d)
        """
        raw = self.basis.features(x) @ self.weights
        if self.mode == "hoffmann":
            xs = np.asarray(x, dtype=float)[..., None]
            return self.gains.stiffness * (raw - (goal - start) * xs)
        return (transform @ raw[..., None])[..., 0]

    def step(
        self,
        position: np.ndarray,
        velocity: np.ndarray,
        phase: float | np.ndarray,
        dt: float,
        start: np.ndarray,
        goal: np.ndarray,
        tau: float | None = None,
        transform: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance the system one period from an arbitrary state at a given phase.

        The phase is held constant over the step: online, it is estimated from the
        robot's progress (DESIGN §4), not integrated. All arguments broadcast, so a
        batch of ``n`` movements (one per candidate goal) steps in one call.

        Parameters
        ----------
        position, velocity : numpy.ndarray, shape (d,) or (n, d)
            Current position (m) and velocity (m/s).
        phase : float or numpy.ndarray, shape (n,)
            Phase ``x`` in ``(0, 1]``.
        dt : float
            Period, s.
        start, goal : numpy.ndarray, shape (d,) or (n, d)
            Start and goal of the movement, m.
        tau : float, optional
            Temporal scaling, s; default the learned duration.
        transform : numpy.ndarray, shape (d, d) or (n, d, d), optional
            :meth:`transform` of ``start`` and ``goal``, if already known.

        Returns
        -------
        position, velocity : numpy.ndarray, shape (d,) or (n, d)
            State after the step (m, m/s).
        """
        tau = self.tau if tau is None else tau
        if transform is None:
            transform = self.transform(start, goal)
        f = self.forcing(phase, start, goal, transform)
        y, z = _rk4(position, tau * velocity, dt, (f, f, f), goal, tau, self.gains)
        return y, z / tau

    def rollout(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        duration: float | None = None,
        dt: float = 0.01,
        start_velocity: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Integrate the DMP open loop with the canonical phase.

        Parameters
        ----------
        start, goal : numpy.ndarray, shape (d,)
            Start and goal, m.
        duration : float, optional
            Movement duration, s, which is also ``tau``; default the learned duration.
        dt : float, optional
            Output and integration period, s.
        start_velocity : numpy.ndarray, shape (d,), optional
            Initial velocity, m/s; default zero.

        Returns
        -------
        t : numpy.ndarray, shape (K,)
            Times from 0 to ``duration``, s.
        position : numpy.ndarray, shape (K, d)
        velocity : numpy.ndarray, shape (K, d)
        """
        tau, t = rollout_times(duration, self.tau, dt)
        start = finite_array(start, "start", (self.dim,))
        goal = finite_array(goal, "goal", (self.dim,))
        n = t.size - 1
        transform = self.transform(start, goal)
        f_knots = self.forcing(canonical_phase(t, tau, self.gains.alpha_x), start, goal, transform)
        f_mid = self.forcing(
            canonical_phase(t[:-1] + 0.5 * dt, tau, self.gains.alpha_x), start, goal, transform
        )
        ys = np.empty((n + 1, self.dim))
        zs = np.empty((n + 1, self.dim))
        y = start.copy()
        z = np.zeros(self.dim) if start_velocity is None else tau * np.asarray(start_velocity)
        ys[0], zs[0] = y, z
        for k in range(n):
            y, z = _rk4(y, z, dt, (f_knots[k], f_mid[k], f_knots[k + 1]), goal, tau, self.gains)
            ys[k + 1], zs[k + 1] = y, z
        return t, ys, zs / tau

    @classmethod
    def fit(
        cls,
        demos: Sequence[tuple[np.ndarray, np.ndarray]],
        n_basis: int = 50,
        mode: str = "planar",
        gains: DMPGains | None = None,
        regularization: float = DEFAULT_REGULARIZATION,
    ) -> PositionDMP:
        """Fit a DMP to one or several demonstrations, regressing all samples jointly.

        Each demonstration keeps its own time base; its forcing-term targets are mapped
        into the frame of the reference start and goal (the mean over demonstrations)
        by the inverse of the mode's transform, then one least-squares problem over all
        samples gives the weights. ``tau`` is the mean duration.

        Parameters
        ----------
        demos : sequence of (t, y)
            ``t`` shape (N_k,), s, strictly increasing; ``y`` shape (N_k, d), m.
        n_basis : int, optional
            Basis functions per dimension.
        mode : {"ijspeert", "hoffmann", "similarity", "planar"}, optional
        gains : DMPGains, optional
        regularization : float, optional
            Relative ridge weight.

        Returns
        -------
        PositionDMP
        """
        gains = DMPGains() if gains is None else gains
        checked = check_mode(mode)
        if not demos:
            raise InvalidInputError("fit: expected at least one demonstration")
        dims = {np.shape(y)[1] if np.ndim(y) == 2 else -1 for _, y in demos}
        if len(dims) != 1 or -1 in dims:
            raise InvalidInputError(
                "fit: every demonstration needs positions of shape (N, d) with the same d"
            )
        basis = BasisFunctions.make(n_basis, gains.alpha_x)
        ref_start = np.mean([np.asarray(y)[0] for _, y in demos], axis=0)
        ref_goal = np.mean([np.asarray(y)[-1] for _, y in demos], axis=0)
        phases, targets, durations = [], [], []
        for t, y in demos:
            t = np.asarray(t, dtype=float)
            y = np.asarray(y, dtype=float)
            tau, x = demo_phase(t, gains.alpha_x)
            vel = np.gradient(y, t, axis=0, edge_order=2)
            acc = np.gradient(vel, t, axis=0, edge_order=2)
            start, goal = y[0], y[-1]
            force = tau**2 * acc - gains.alpha_z * (gains.beta_z * (goal - y) - tau * vel)
            if checked == "hoffmann":
                target = force / gains.stiffness + (goal - start) * x[:, None]
            else:
                transform = forcing_transform(checked, start, goal, ref_start, ref_goal)
                target = force @ np.linalg.pinv(transform).T
            phases.append(x)
            targets.append(target)
            durations.append(tau)
        weights = fit_forcing_weights(phases, targets, basis, regularization)
        return cls(weights, basis, float(np.mean(durations)), ref_start, ref_goal, checked, gains)
