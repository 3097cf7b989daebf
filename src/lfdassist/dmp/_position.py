"""Position DMP of any dimension: fitting, open-loop rollout and the online step."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np
import numpy.typing as npt

from lfdassist._validation import finite_array
from lfdassist.dmp._basis import (
    LOGIT_FLOOR,
    BasisFunctions,
    demo_phase,
    rollout_phases,
    rollout_times,
)
from lfdassist.dmp._gains import DMPGains
from lfdassist.dmp._generalisation import Mode, check_mode, forcing_transform
from lfdassist.errors import InvalidInputError

__all__ = ["ForcingTargets", "PositionDMP", "derivatives", "fit_forcing_weights"]

DEFAULT_REGULARIZATION = 1e-9
"""Ridge weight of the forcing regression, relative to the mean feature energy."""


def derivatives(
    y: np.ndarray, z: np.ndarray, f: np.ndarray, goal: np.ndarray, tau: float, gains: DMPGains
) -> tuple[np.ndarray, np.ndarray]:
    """Right-hand side of the transformation system.

    The compiled integrators (``_kernels``) evaluate this expression per scalar, in this
    order; ``tests/test_fast_paths.py`` builds its RK4 reference from this function.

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


class _Stepped(Protocol):
    """What :func:`step_maps` needs of a position or quaternion DMP."""

    @property
    def mode(self) -> str: ...
    @property
    def ref_start(self) -> np.ndarray: ...
    @property
    def ref_goal(self) -> np.ndarray: ...

    def _forcing_map(
        self, start: np.ndarray, goal: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]: ...


def broadcast_rows(
    vectors: Sequence[npt.ArrayLike], phase: npt.ArrayLike, *sizes: int
) -> tuple[tuple[int, ...], list[np.ndarray], np.ndarray]:
    """Broadcast the arguments of a ``step`` to rows, for the compiled step kernels.

    Parameters
    ----------
    vectors : sequence of array-like, shape (..., k_i)
        Per-movement vectors (state, start, goal); they broadcast over the leading axes.
    phase : array-like, shape (...)
    *sizes : int
        The expected last-axis length ``k_i`` of each vector; one size stands for all.

    Returns
    -------
    lead : tuple of int
        The broadcast leading shape (``()`` for a single movement).
    rows : list of numpy.ndarray, shape (n, k_i)
        C-contiguous float arrays, ``n = prod(lead)``.
    x : numpy.ndarray, shape (n,)

    Raises
    ------
    InvalidInputError
        If a vector's last axis is not its expected size.
    """
    arrays = [np.asarray(a, dtype=float) for a in vectors]
    want = sizes * len(arrays) if len(sizes) == 1 else sizes
    for a, k in zip(arrays, want, strict=True):
        if a.shape[-1:] != (k,):
            raise InvalidInputError(f"step: expected vectors of length {k}, got shape {a.shape}")
    x = np.asarray(phase, dtype=float)
    if x.ndim == 0 and all(a.ndim == 1 for a in arrays):
        return (), [np.ascontiguousarray(a).reshape(1, a.size) for a in arrays], x.reshape(1)
    lead = np.broadcast_shapes(x.shape, *(a.shape[:-1] for a in arrays))
    n = math.prod(lead)
    rows = [
        np.ascontiguousarray(np.broadcast_to(a, lead + a.shape[-1:])).reshape(n, a.shape[-1])
        for a in arrays
    ]
    return lead, rows, np.ascontiguousarray(np.broadcast_to(x, lead)).reshape(n)


def step_maps(
    dmp: _Stepped,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    start_rows: np.ndarray,
    goal_rows: np.ndarray,
    transform: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Forcing maps ``(A, b)`` of a ``step``'s rows.

    A single start and goal (the common case: one movement stepped again and again) is
    mapped once and remembered until they change; a ``transform`` given by the caller is
    used as it is (``hoffmann`` ignores it, as its forcing does).

    Returns
    -------
    A : numpy.ndarray, shape (n, k, k)
    b : numpy.ndarray, shape (n, k)
    """
    n = start_rows.shape[0]
    if transform is not None and dmp.mode != "hoffmann":
        t = np.asarray(transform, dtype=float)
        k = t.shape[-1]
        a = np.ascontiguousarray(np.broadcast_to(t, (n, k, k)) if t.ndim == 2 else t)
        return a.reshape(n, k, k), np.zeros((n, k))
    if np.ndim(start) == 1 and np.ndim(goal) == 1:
        key = (start_rows[0].tobytes(), goal_rows[0].tobytes(), dmp.ref_start.tobytes(),
               dmp.ref_goal.tobytes())  # fmt: skip
        memo = dmp.__dict__.get("_step_memo")
        if memo is None or memo[0] != key:
            memo = (key, *dmp._forcing_map(start_rows[:1], goal_rows[:1]))
            object.__setattr__(dmp, "_step_memo", memo)
        a, b = memo[1], memo[2]
        if n == 1:
            return a, b
        return (
            np.ascontiguousarray(np.broadcast_to(a, (n, *a.shape[1:]))),
            np.ascontiguousarray(np.broadcast_to(b, (n, b.shape[1]))),
        )
    return dmp._forcing_map(start_rows, goal_rows)


def _check_weights(weights: np.ndarray, basis: BasisFunctions, k: int) -> None:
    """Refuse weights that do not fit the basis (the compiled kernels index them)."""
    if weights.shape != (basis.size, k) or basis.widths.shape != basis.centers.shape:
        raise InvalidInputError(
            f"DMP: weights of shape {weights.shape} do not fit {basis.size} bases and "
            f"{k} dimensions"
        )


class ForcingTargets(NamedTuple):
    """What a fit regresses: the forcing-term targets of every demonstration.

    Attributes
    ----------
    phases : list of numpy.ndarray, shape (N_k,)
        Canonical phase of each sample of demonstration ``k``.
    targets : list of numpy.ndarray, shape (N_k, d)
        Forcing-term target of each sample, in the reference frame of the weights.
    tau : float
        Mean demonstration duration, s.
    ref_start, ref_goal : numpy.ndarray
        Reference start and goal of the weights.
    """

    phases: list[np.ndarray]
    targets: list[np.ndarray]
    tau: float
    ref_start: np.ndarray
    ref_goal: np.ndarray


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
        return self._forcing(self.basis.features(x) @ self.weights, x, start, goal, transform)

    def _forcing(
        self,
        raw: np.ndarray,
        x: np.ndarray | float,
        start: np.ndarray,
        goal: np.ndarray,
        transform: np.ndarray,
    ) -> np.ndarray:
        """:meth:`forcing` from the learned forcing ``raw = basis.features(x) @ weights``.

        ``raw`` depends on the skill and the phases only, so a rollout's is computed once
        for every start and goal (``PoseDMP``'s kept forcing).
        """
        if self.mode == "hoffmann":
            xs = np.asarray(x, dtype=float)[..., None]
            return self.gains.stiffness * (raw - (goal - start) * xs)
        if transform.ndim == 2 and raw.ndim == 2:
            return raw @ transform.T
        return (transform @ raw[..., None])[..., 0]

    def _forcing_map(
        self, start: np.ndarray, goal: np.ndarray, transform: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` with ``F(x) = A @ (features(x) @ weights) + b * x``, for the kernels.

        Parameters
        ----------
        start, goal : numpy.ndarray, shape (n, d)
        transform : numpy.ndarray, shape (n, d, d), optional
            :meth:`transform` of ``start`` and ``goal``, if already computed.

        Returns
        -------
        A : numpy.ndarray, shape (n, d, d)
        b : numpy.ndarray, shape (n, d)
        """
        if self.mode == "hoffmann":
            k = self.gains.stiffness
            n, d = start.shape
            return np.broadcast_to(k * np.eye(d), (n, d, d)).copy(), -k * (goal - start)
        if transform is None:
            transform = self.transform(start, goal)
        return transform, np.zeros(start.shape)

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
        robot's progress (:class:`~lfdassist.dmp.PhaseEstimator`), not integrated. All
        arguments broadcast, so a batch of ``n`` movements (one per candidate goal) steps
        in one call.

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
        from lfdassist.dmp import _kernels

        tau = self.tau if tau is None else tau
        d = self.dim
        lead, (y, v, s, g), x = broadcast_rows((position, velocity, start, goal), phase, d)
        a, b = step_maps(self, start, goal, s, g, transform)
        y_out, v_out = np.empty_like(y), np.empty_like(v)
        basis, gains = self.basis, self.gains
        _check_weights(self.weights, basis, d)
        _kernels.position_steps(
            y, v, x, a, b, g, basis.centers, basis.widths, LOGIT_FLOOR, self.weights,
            float(tau), float(dt), gains.alpha_z, gains.beta_z, y_out, v_out,
        )  # fmt: skip
        return y_out.reshape(lead + (d,)), v_out.reshape(lead + (d,))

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
        tau, t = rollout_times(duration, self.tau, dt, self.basis.size)
        start = finite_array(start, "start", (self.dim,))
        goal = finite_array(goal, "goal", (self.dim,))
        v0 = np.zeros(self.dim) if start_velocity is None else np.asarray(start_velocity)
        x_knots, x_mid = rollout_phases(t, tau, dt, self.gains.alpha_x)
        raw = self.basis.features(np.concatenate([x_knots, x_mid])) @ self.weights
        ys, zs = self._rollout(start, goal, tau * v0, tau, dt, x_knots, x_mid, raw)
        return t, ys, zs / tau

    def _rollout(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        z0: np.ndarray,
        tau: float,
        dt: float,
        x_knots: np.ndarray,
        x_mid: np.ndarray,
        raw: np.ndarray,
        transform: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """RK4 rollout (compiled) from checked inputs and the learned forcing of its phases.

        ``raw`` (``features @ weights``, shape (2K - 1, d)) holds the rows of ``x_knots``
        (K) then those of ``x_mid`` (K - 1); ``transform`` is :meth:`transform` of
        ``start`` and ``goal`` if already computed. Returns the positions and the scaled
        velocities ``z = tau * v``, shape (K, d).
        """
        from lfdassist.dmp import _kernels

        k = x_knots.size
        if transform is None:
            transform = self.transform(start, goal)
        forces = self._forcing(raw, np.concatenate([x_knots, x_mid]), start, goal, transform)
        ys = np.empty((k, self.dim))
        zs = np.empty((k, self.dim))
        a = self.gains
        _kernels.position_rollout(
            start, np.asarray(z0, dtype=float), goal, forces[:k], forces[k:], tau, dt,
            a.alpha_z, a.beta_z, ys, zs,
        )  # fmt: skip
        return ys, zs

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
        demos : sequence of (t, y)
            As for :meth:`fit`.
        mode : {"ijspeert", "hoffmann", "similarity", "planar"}
        gains : DMPGains

        Returns
        -------
        ForcingTargets
        """
        if not demos:
            raise InvalidInputError("fit: expected at least one demonstration")
        dims = {np.shape(y)[1] if np.ndim(y) == 2 else -1 for _, y in demos}
        if len(dims) != 1 or -1 in dims:
            raise InvalidInputError(
                "fit: every demonstration needs positions of shape (N, d) with the same d"
            )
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
            if mode == "hoffmann":
                target = force / gains.stiffness + (goal - start) * x[:, None]
            else:
                transform = forcing_transform(mode, start, goal, ref_start, ref_goal)
                target = force @ np.linalg.pinv(transform).T
            phases.append(x)
            targets.append(target)
            durations.append(tau)
        return ForcingTargets(phases, targets, float(np.mean(durations)), ref_start, ref_goal)
