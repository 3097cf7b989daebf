"""Canonical system and Gaussian basis functions in phase (Ijspeert et al. 2013).

The phase decays as ``tau * xd = -alpha_x * x`` from 1. With ``tau`` equal to the movement
duration ``T``, the default ``alpha_x = ln(100)`` gives ``x(T) = 0.01``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfdassist.errors import InvalidInputError

__all__ = [
    "DEFAULT_ALPHA_X",
    "LOGIT_FLOOR",
    "MAX_BASIS",
    "MAX_ROLLOUT_SAMPLES",
    "BasisFunctions",
    "canonical_phase",
    "check_rollout",
    "demo_phase",
    "rollout_phases",
    "rollout_times",
]

MAX_BASIS = 1000
"""Most basis functions per dimension; the fit's normal matrix is ``n_basis**2`` doubles
(8 MB at 1000; a skill uses tens)."""

MAX_ROLLOUT_SAMPLES = 1_000_000
"""Most samples of one open-loop rollout (10,000 s at 100 Hz)."""

_MAX_FEATURE_VALUES = 25_000_000
"""Most ``samples * n_basis`` of a rollout: its feature matrix has twice that many doubles
(400 MB)."""

DEFAULT_ALPHA_X = float(np.log(100.0))
"""Phase decay constant such that ``x(T) = 0.01`` when ``tau = T``."""

LOGIT_FLOOR = -300.0
"""Basis activations are clamped below at ``e^-300`` of the largest one.

At ``5e-131`` of the largest, an activation cannot change a double-precision sum or
product that matters; left unclamped, most of them are subnormal or underflow in
products, which the CPU handles far slower than normal numbers (figures in
``docs/benchmarks.md``).
"""


def canonical_phase(t: npt.ArrayLike, tau: float, alpha_x: float = DEFAULT_ALPHA_X) -> np.ndarray:
    """Phase of the canonical system at times ``t``.

    Parameters
    ----------
    t : array-like, shape (...)
        Time since the start of the movement, s.
    tau : float
        Temporal scaling, s.
    alpha_x : float, optional
        Decay constant.

    Returns
    -------
    numpy.ndarray, shape (...)
        ``exp(-alpha_x * t / tau)``.
    """
    return np.exp(-alpha_x * np.asarray(t, dtype=float) / tau)


def rollout_times(
    duration: float | None, default: float, dt: float, n_basis: int = 1
) -> tuple[float, np.ndarray]:
    """Checked duration (which is also ``tau``) and sample times of an open-loop rollout.

    Parameters
    ----------
    duration : float or None
        Requested duration, s; ``None`` means ``default``.
    default : float
        The learned duration, s.
    dt : float
        Sample period, s.
    n_basis : int, optional
        Basis functions of the DMP (see :func:`check_rollout`).

    Returns
    -------
    tau : float
    t : numpy.ndarray, shape (K,)
        ``0, dt, ..., tau`` (rounded to whole periods).
    """
    tau, samples = check_rollout(duration, default, dt, n_basis)
    return tau, np.arange(samples) * dt


def check_rollout(
    duration: float | None,
    default: float,
    dt: float,
    n_basis: int = 1,
    names: tuple[str, str] = ("duration", "dt"),
) -> tuple[float, int]:
    """Check a rollout's duration and period and bound its size, before allocating.

    Parameters
    ----------
    duration : float or None
        Requested duration, s; ``None`` means ``default``.
    default : float
        The learned duration, s.
    dt : float
        Sample period, s.
    n_basis : int, optional
        Basis functions of the DMP (the feature matrix grows with it).
    names : (str, str), optional
        How messages name the duration and the period (a caller passes its options).

    Returns
    -------
    tau : float
        The duration, s.
    samples : int
        Number of samples, ``round(tau / dt) + 1``, at least 2.

    Raises
    ------
    InvalidInputError
        If the duration or period is not a positive finite number, the period is longer
        than the duration, or the rollout would exceed :data:`MAX_ROLLOUT_SAMPLES` samples
        (fewer with many bases).
    """
    what_t, what_dt = names
    tau = default if duration is None else float(duration)
    if not (math.isfinite(tau) and tau > 0):
        raise InvalidInputError(f"{what_t}: expected a positive number of s, got {tau:g}")
    if not (math.isfinite(dt) and dt > 0):
        raise InvalidInputError(f"{what_dt}: expected a positive number of s, got {dt:g}")
    if dt > tau:
        raise InvalidInputError(
            f"{what_dt}: expected at most the duration ({tau:g} s), got {dt:g} s"
        )
    steps = tau / dt
    limit = min(MAX_ROLLOUT_SAMPLES, _MAX_FEATURE_VALUES // max(int(n_basis), 1))
    if not steps < limit:
        raise InvalidInputError(
            f"{what_dt}: a rollout of {tau:g} s at {dt:g} s has {steps + 1:.4g} samples; "
            f"at most {limit} (choose a longer {what_dt} or a shorter {what_t})"
        )
    return tau, max(round(steps), 1) + 1


def rollout_phases(
    t: np.ndarray, tau: float, dt: float, alpha_x: float
) -> tuple[np.ndarray, np.ndarray]:
    """Phase at the sample times of a rollout and at the midpoints between them.

    Parameters
    ----------
    t : numpy.ndarray, shape (K,)
        Sample times from :func:`rollout_times`, s.
    tau, dt : float
        Temporal scaling and sample period, s.
    alpha_x : float
        Phase decay constant.

    Returns
    -------
    knots : numpy.ndarray, shape (K,)
    midpoints : numpy.ndarray, shape (K - 1,)
    """
    return canonical_phase(t, tau, alpha_x), canonical_phase(t[:-1] + 0.5 * dt, tau, alpha_x)


def demo_phase(t: np.ndarray, alpha_x: float) -> tuple[float, np.ndarray]:
    """Duration and canonical phase of a demonstration sampled at times ``t``.

    Parameters
    ----------
    t : numpy.ndarray, shape (N,)
        Sample times, s.
    alpha_x : float
        Phase decay constant.

    Returns
    -------
    tau : float
        ``t[-1] - t[0]``, s.
    x : numpy.ndarray, shape (N,)

    Raises
    ------
    InvalidInputError
        With fewer than 3 samples or times that do not increase.
    """
    if t.size < 3 or np.any(np.diff(t) <= 0):
        raise InvalidInputError("fit: each demonstration needs >= 3 samples, t increasing")
    tau = float(t[-1] - t[0])
    return tau, canonical_phase(t - t[0], tau, alpha_x)


@dataclass(frozen=True, eq=False)
class BasisFunctions:
    """Normalised Gaussian basis functions of the phase.

    Centres are spaced evenly in time over ``[0, tau]`` (so ``c_i = exp(-alpha_x i/(N-1))``),
    and each width is set from the gap to its neighbour, so neighbouring bases overlap
    by the same amount in time.

    Parameters
    ----------
    centers : numpy.ndarray, shape (N,)
        Centres in phase, decreasing from 1.
    widths : numpy.ndarray, shape (N,)
        Inverse squared widths ``h_i`` of ``psi_i(x) = exp(-h_i (x - c_i)^2)``.
    """

    centers: np.ndarray
    widths: np.ndarray

    @classmethod
    def make(cls, n_basis: int, alpha_x: float = DEFAULT_ALPHA_X) -> BasisFunctions:
        """Build ``n_basis`` bases for decay constant ``alpha_x``.

        Parameters
        ----------
        n_basis : int
            Number of basis functions per dimension, >= 2.
        alpha_x : float, optional
            Phase decay constant.
        """
        if not 2 <= n_basis <= MAX_BASIS:
            raise InvalidInputError(
                f"n_basis: expected 2 to {MAX_BASIS} basis functions, got {n_basis}"
            )
        if not (np.isfinite(alpha_x) and alpha_x > 0):
            raise InvalidInputError(f"alpha_x: expected a positive number, got {alpha_x}")
        centers = np.exp(-alpha_x * np.linspace(0.0, 1.0, n_basis))
        gaps = np.abs(np.diff(centers))
        gaps = np.append(gaps, gaps[-1])
        widths = 1.0 / gaps**2
        return cls(centers, widths)

    @property
    def size(self) -> int:
        """Number of basis functions."""
        return int(self.centers.size)

    def features(self, x: npt.ArrayLike) -> np.ndarray:
        """Regression features ``psi_i(x) x / sum_j psi_j(x)``.

        Parameters
        ----------
        x : array-like, shape (...)
            Phase values in ``(0, 1]``.

        Returns
        -------
        numpy.ndarray, shape (..., N)
            The forcing term is ``features(x) @ weights``.
        """
        x = np.asarray(x, dtype=float)
        shape = (self.size,) + (1,) * x.ndim
        # Bases along the first axis: every operation runs over long contiguous rows of
        # phases, and each goes in place (see docs/benchmarks.md for the measurement).
        psi = np.subtract(x, self.centers.reshape(shape))
        np.square(psi, out=psi)
        np.multiply(psi, -self.widths.reshape(shape), out=psi)
        # Normalising with the largest logit keeps the ratio finite far from all centres.
        psi -= np.max(psi, axis=0)
        np.maximum(psi, LOGIT_FLOOR, out=psi)
        np.exp(psi, out=psi)
        total = np.sum(psi, axis=0)
        psi *= x
        psi /= total
        return np.moveaxis(psi, 0, -1)
