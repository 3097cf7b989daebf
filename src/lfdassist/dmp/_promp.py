"""Probabilistic movement primitives of a skill's positions (Paraschos et al., NIPS 2013).

A ProMP is a Gaussian distribution over trajectories: ``y(s) = Phi(s) w`` with ``Phi`` the
normalised Gaussian features of the progress ``s`` in [0, 1] and ``w ~ N(mu_w, Sigma_w)``,
learned from several demonstrations (one weight vector per demonstration by ridge
regression; their mean and covariance). The skill's goal predictor uses it: under each
candidate goal's ProMP, conditioned on the movement's start, the positions observed so far
have a likelihood, and each new via point both counts as evidence and conditions the
ProMP further (the Kalman update of the weights; Paraschos et al., eq. 5).

To apply a ProMP learned on a few demonstrations to any start and goal, each demonstration
is expressed relative to its own goal and mapped back into the frame of the skill's
reference movement (``ref_start`` to ``ref_goal``) by the inverse of the transform of its
start-to-goal displacement: a rotation about the vertical axis and the scale of the
horizontal displacement, with the vertical kept as demonstrated (``planar``, the skill's
default generalisation), or a rotation and a uniform scale (``similarity``). For a new
start ``y0`` and goal ``g`` the trajectory distribution is ``g + T(y0, g) z(s)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from lfdassist.dmp._generalisation import forcing_transform
from lfdassist.errors import InvalidInputError

__all__ = ["DEFAULT_PROMP_BASIS", "ProMP", "promp_scratch"]

DEFAULT_PROMP_BASIS = 12
"""Basis functions per dimension of a fitted ProMP."""

DEFAULT_NOISE = 0.01
"""Observation noise of a via point, m (standard deviation per axis)."""

DEFAULT_SPREAD = 0.02
"""Weight standard deviation added to the demonstrations' spread, m: a prior that keeps the
covariance of a few demonstrations full rank."""

_RIDGE = 1e-6
"""Ridge of the per-demonstration weight regression."""

MAX_MAGNITUDE = 100.0
"""Largest mean weight, reference coordinate or standard deviation of a ProMP, m (a
reach of an arm is about 1 m: anything near this is a broken file, not a movement)."""

MAX_CONDITION = 1e12
"""Largest condition number of a ProMP's weight covariance (its conditioning at a via
point is a solve with it: beyond this it loses every digit)."""

_SYMMETRY_TOLERANCE = 1e-9
"""Largest ``|cov - cov.T|``, relative to the largest entry of ``cov``."""


@cache
def _kernels() -> Any:
    """The compiled ProMP kernels (``dmp._kernels``, imported on first use)."""
    from lfdassist.dmp import _kernels

    return _kernels


def _observe() -> Callable[..., float]:
    """The compiled conditioning step (``dmp.kernels.promp_observe``)."""
    kernel: Callable[..., float] = _kernels().promp_observe
    return kernel


@dataclass(frozen=True, eq=False)
class ProMP:
    """A trajectory distribution over positions, in the frame of a reference movement.

    Parameters
    ----------
    centers : numpy.ndarray, shape (K,)
        Basis centres in progress, in [0, 1].
    width : float
        Basis width (standard deviation in progress).
    mean : numpy.ndarray, shape (K * d,)
        Mean weights, ``mean[k * d + j]`` for basis ``k`` and dimension ``j``, m.
    cov : numpy.ndarray, shape (K * d, K * d)
        Weight covariance, m^2.
    ref_start, ref_goal : numpy.ndarray, shape (d,)
        The reference movement, m.
    noise : float
        Observation noise of a via point, m.
    mode : {"planar", "similarity"}
        How the distribution generalises to a new start and goal.

    Raises
    ------
    InvalidInputError
        If a part does not fit: shapes, NaN or Inf, centres outside [0, 1], magnitudes
        over :data:`MAX_MAGNITUDE`, a covariance that is not symmetric or not positive
        definite, or whose condition number is over :data:`MAX_CONDITION`.
    """

    centers: np.ndarray
    width: float
    mean: np.ndarray
    cov: np.ndarray
    ref_start: np.ndarray
    ref_goal: np.ndarray
    noise: float = DEFAULT_NOISE
    mode: str = "planar"

    def __post_init__(self) -> None:
        k = self.centers.size
        d = self.ref_start.size
        if self.mode not in ("planar", "similarity"):
            raise InvalidInputError(
                f"promp mode: expected 'planar' or 'similarity', got {self.mode!r}"
            )
        if k < 2 or self.centers.ndim != 1:
            raise InvalidInputError(
                f"promp centers: expected >= 2 values, got {self.centers.shape}"
            )
        if self.ref_goal.shape != (d,) or self.mean.shape != (k * d,):
            raise InvalidInputError(
                f"promp: mean of shape {self.mean.shape} does not fit {k} bases in {d}-D"
            )
        if self.cov.shape != (k * d, k * d):
            raise InvalidInputError(
                f"promp: covariance of shape {self.cov.shape}, expected {(k * d, k * d)}"
            )
        for name in ("centers", "mean", "cov", "ref_start", "ref_goal"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise InvalidInputError(f"promp {name}: contains NaN or Inf")
        if not (np.isfinite(self.width) and self.width > 0):
            raise InvalidInputError(f"promp width: expected > 0, got {self.width}")
        if not (np.isfinite(self.noise) and 0 < self.noise <= MAX_MAGNITUDE):
            raise InvalidInputError(
                f"promp noise: expected > 0 and at most {MAX_MAGNITUDE:g} m, got {self.noise}"
            )
        if not self.width <= 1.0:
            raise InvalidInputError(f"promp width: expected at most 1 (progress), got {self.width}")
        if np.any(self.centers < 0.0) or np.any(self.centers > 1.0):
            raise InvalidInputError("promp centers: expected values in [0, 1] (progress)")
        for name in ("mean", "ref_start", "ref_goal"):
            largest = float(np.max(np.abs(getattr(self, name))))
            if largest > MAX_MAGNITUDE:
                raise InvalidInputError(
                    f"promp {name}: a value of {largest:.3g} m; expected at most "
                    f"{MAX_MAGNITUDE:g} m in magnitude"
                )
        _check_covariance(self.cov)

    @property
    def dim(self) -> int:
        """Position dimension ``d``."""
        return int(self.ref_start.size)

    @property
    def n_basis(self) -> int:
        """Basis functions per dimension ``K``."""
        return int(self.centers.size)

    def features(self, s: np.ndarray) -> np.ndarray:
        """Normalised Gaussian features of progress ``s``, shape (len(s), K)."""
        return _features(np.asarray(s, dtype=float), self.centers, self.width)

    def transform(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The map from the reference frame to the movement ``start`` -> ``goal``, (d, d)."""
        return forcing_transform(
            self.mode,  # type: ignore[arg-type]
            np.asarray(start, dtype=float),
            np.asarray(goal, dtype=float),
            self.ref_start,
            self.ref_goal,
        )

    def conditioned(self, start: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Weight mean and covariance of the movement ``start`` -> ``goal``, given its start.

        Returns
        -------
        mean : numpy.ndarray, shape (K * d,)
        cov : numpy.ndarray, shape (K * d, K * d)
        """
        start = np.asarray(start, dtype=float)
        goal = np.asarray(goal, dtype=float)
        mean, cov = self.mean.copy(), self.cov.copy()
        _observe()(
            start - goal, 0.0, self.centers, self.width, self.transform(start, goal), mean, cov,
            self.noise, *promp_scratch(self.n_basis, self.dim),
        )  # fmt: skip
        return mean, cov

    def mean_path(self, start: np.ndarray, goal: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Mean positions of the movement ``start`` -> ``goal`` at progress ``s``, (len(s), d)."""
        mean, _ = self.conditioned(start, goal)
        z = self.features(s) @ mean.reshape(self.n_basis, self.dim)
        return np.asarray(goal, dtype=float) + z @ self.transform(start, goal).T

    @classmethod
    def fit(
        cls,
        demos: Sequence[tuple[np.ndarray, np.ndarray]],
        ref_start: np.ndarray,
        ref_goal: np.ndarray,
        n_basis: int = DEFAULT_PROMP_BASIS,
        mode: str = "planar",
        noise: float = DEFAULT_NOISE,
        spread: float = DEFAULT_SPREAD,
    ) -> ProMP:
        """Learn a ProMP from demonstrations.

        Parameters
        ----------
        demos : sequence of (t, position)
            Times (s, increasing), shape (N,), and positions (m), shape (N, d).
        ref_start, ref_goal : numpy.ndarray, shape (d,)
            The reference movement (the skill's DMP's).
        n_basis : int, optional
        mode : {"planar", "similarity"}, optional
        noise : float, optional
            Observation noise, m.
        spread : float, optional
            Weight standard deviation added to the demonstrations' covariance, m.

        Returns
        -------
        ProMP
        """
        if not demos:
            raise InvalidInputError("promp fit: expected at least one demonstration")
        if not (2 <= n_basis <= 100):
            raise InvalidInputError(f"promp fit: n_basis must be in 2..100, got {n_basis}")
        ref_start = np.asarray(ref_start, dtype=float)
        ref_goal = np.asarray(ref_goal, dtype=float)
        centers = np.linspace(0.0, 1.0, n_basis)
        width = 0.5 / (n_basis - 1)
        weights = []
        for i, (t, y) in enumerate(demos):
            t = np.asarray(t, dtype=float)
            y = np.asarray(y, dtype=float)
            if y.ndim != 2 or y.shape[1] != ref_start.size or t.shape != (y.shape[0],):
                raise InvalidInputError(
                    f"promp fit: demonstration {i + 1}: expected times (N,) and "
                    f"{ref_start.size}-D positions (N, {ref_start.size})"
                )
            if y.shape[0] < 2 or not t[-1] > t[0]:
                raise InvalidInputError(f"promp fit: demonstration {i + 1}: too short")
            s = (t - t[0]) / (t[-1] - t[0])
            inverse = np.linalg.pinv(forcing_transform(mode, y[0], y[-1], ref_start, ref_goal))  # type: ignore[arg-type]
            z = (y - y[-1]) @ inverse.T
            phi = _features(s, centers, width)
            gram = phi.T @ phi + _RIDGE * np.eye(n_basis)
            weights.append(np.linalg.solve(gram, phi.T @ z).reshape(-1))
        w = np.array(weights)
        mean = w.mean(axis=0)
        cov = np.zeros((mean.size, mean.size)) if len(w) < 2 else np.cov(w, rowvar=False)
        cov = 0.5 * (cov + cov.T) + spread**2 * np.eye(mean.size)
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))):
            raise InvalidInputError("promp fit: the fitted weights are not finite")
        return cls(centers, float(width), mean, cov, ref_start, ref_goal, float(noise), mode)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (the ``promp`` key of a skill file)."""
        return {
            "centers": self.centers.tolist(),
            "width": self.width,
            "mean": self.mean.tolist(),
            "cov": self.cov.tolist(),
            "ref_start": self.ref_start.tolist(),
            "ref_goal": self.ref_goal.tolist(),
            "noise": self.noise,
            "mode": self.mode,
        }

    @classmethod
    def from_dict(cls, data: Any, source: str) -> ProMP:
        """Rebuild from :meth:`to_dict`; errors name ``source`` and the key."""
        if not isinstance(data, dict):
            raise InvalidInputError(f"{source}: key 'promp': expected an object")
        arrays = {}
        for key, ndim in (
            ("centers", 1),
            ("mean", 1),
            ("cov", 2),
            ("ref_start", 1),
            ("ref_goal", 1),
        ):
            try:
                arrays[key] = np.array(data[key], dtype=float)
            except (KeyError, TypeError, ValueError) as exc:
                raise InvalidInputError(f"{source}: key 'promp.{key}': expected numbers") from exc
            if arrays[key].ndim != ndim:
                raise InvalidInputError(
                    f"{source}: key 'promp.{key}': wrong shape {arrays[key].shape}"
                )
        try:
            width, noise = float(data["width"]), float(data["noise"])
            mode = str(data.get("mode", "planar"))
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidInputError(f"{source}: key 'promp': {exc}") from exc
        try:
            return cls(width=width, noise=noise, mode=mode, **arrays)
        except InvalidInputError as exc:
            raise InvalidInputError(f"{source}: key 'promp': {exc}") from exc


def _check_covariance(cov: np.ndarray) -> None:
    """Refuse a weight covariance that is not symmetric positive definite and well-conditioned.

    Parameters
    ----------
    cov : numpy.ndarray, shape (n, n)
        Finite, m^2.
    """
    scale = float(np.max(np.abs(cov)))
    if float(np.max(np.abs(cov - cov.T))) > _SYMMETRY_TOLERANCE * scale:
        raise InvalidInputError("promp cov: expected a symmetric matrix")
    if scale > MAX_MAGNITUDE**2:
        raise InvalidInputError(
            f"promp cov: an entry of {scale:.3g} m^2; expected at most {MAX_MAGNITUDE**2:g} m^2"
        )
    eigen = np.linalg.eigvalsh(cov)
    if not eigen[0] > 0.0:
        raise InvalidInputError(
            f"promp cov: expected positive definite, its smallest eigenvalue is {eigen[0]:.3g}"
        )
    if eigen[-1] / eigen[0] > MAX_CONDITION:
        raise InvalidInputError(
            f"promp cov: condition number {eigen[-1] / eigen[0]:.3g}; expected at most "
            f"{MAX_CONDITION:.0e}"
        )


def promp_scratch(n_basis: int, dim: int) -> tuple[np.ndarray, ...]:
    """The scratch arrays of ``dmp.kernels.promp_observe`` for ``n_basis`` bases in ``dim``-D."""
    size = n_basis * dim
    return (
        np.zeros((dim, size)), np.zeros((size, dim)), np.zeros(n_basis), np.zeros((5, 3)),
        np.zeros((2, 3, 3)),
    )  # fmt: skip


def _features(s: np.ndarray, centers: np.ndarray, width: float) -> np.ndarray:
    """Normalised Gaussian features, shape (len(s), K) (``dmp.kernels.promp_features``)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    out = np.empty((s.size, centers.size))
    features = _kernels().promp_features
    for i in range(s.size):
        features(float(s[i]), centers, float(width), out[i])
    return out
