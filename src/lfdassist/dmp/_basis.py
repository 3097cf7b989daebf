"""Canonical system and Gaussian basis functions in phase (Ijspeert et al. 2013).

The phase decays as ``tau * xd = -alpha_x * x`` from 1. With ``tau`` equal to the movement
duration ``T``, the default ``alpha_x = ln(100)`` gives ``x(T) = 0.01``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfdassist.errors import InvalidInputError

__all__ = ["DEFAULT_ALPHA_X", "BasisFunctions", "canonical_phase"]

DEFAULT_ALPHA_X = float(np.log(100.0))
"""Phase decay constant such that ``x(T) = 0.01`` when ``tau = T``."""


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
        if n_basis < 2:
            raise InvalidInputError(f"n_basis: expected at least 2 basis functions, got {n_basis}")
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
        x = np.asarray(x, dtype=float)[..., None]
        logits = -self.widths * (x - self.centers) ** 2
        # Normalising with the largest logit keeps the ratio finite far from all centres.
        psi = np.exp(logits - np.max(logits, axis=-1, keepdims=True))
        return psi * x / np.sum(psi, axis=-1, keepdims=True)
