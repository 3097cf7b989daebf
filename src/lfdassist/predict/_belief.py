"""A goal belief kept in log space and normalised with log-sum-exp.

The plain product of per-step likelihoods (paper eq. 7) underflows within seconds at
100 Hz; log-beliefs do not.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfdassist._validation import finite_array
from lfdassist.errors import InvalidInputError

__all__ = ["LogBelief"]


class LogBelief:
    """Normalised log-probabilities over ``n`` candidate goals.

    Parameters
    ----------
    n : int
        Number of candidates; the prior is uniform.
    floor : float or None, optional
        If given, after each update no log-belief is left more than ``-floor`` below the
        top one (e.g. ``floor=20`` keeps every ratio above ``exp(-20)``), so that the
        belief can recover quickly when the user changes goal. ``None`` (default) is the
        paper's unbounded product.
    """

    def __init__(self, n: int, floor: float | None = None) -> None:
        if n < 1:
            raise InvalidInputError(f"belief: expected at least one candidate goal, got {n}")
        if floor is not None and not (np.isfinite(floor) and floor > 0):
            raise InvalidInputError(f"belief floor: expected a positive number, got {floor}")
        self._floor = floor
        self._floor_value = np.inf if floor is None else float(floor)
        self._log = np.full(n, -np.log(n))

    @property
    def log(self) -> np.ndarray:
        """Normalised log-beliefs, shape (n,) (a copy)."""
        return self._log.copy()

    @property
    def array(self) -> np.ndarray:
        """The normalised log-beliefs themselves, shape (n,), for compiled updates in place."""
        return self._log

    @property
    def floor_value(self) -> float:
        """The floor in nats; ``inf`` for none."""
        return self._floor_value

    @property
    def probabilities(self) -> np.ndarray:
        """Beliefs, shape (n,), summing to 1."""
        p = np.exp(self._log)
        return p / p.sum()

    def update(self, log_likelihood: npt.ArrayLike) -> None:
        """Add per-goal log-likelihoods and renormalise.

        Parameters
        ----------
        log_likelihood : array-like, shape (n,)
            ``log p(observation | goal)`` for each goal; finite.
        """
        ll = finite_array(log_likelihood, "log-likelihood", self._log.shape)
        self._normalise(self._log + ll)

    def set_log(self, log_belief: npt.ArrayLike) -> None:
        """Replace the log-beliefs (unnormalised allowed) and renormalise.

        Parameters
        ----------
        log_belief : array-like, shape (n,)
            Finite log-beliefs, up to an additive constant.
        """
        self._normalise(finite_array(log_belief, "log-belief", self._log.shape))

    def _normalise(self, log_belief: np.ndarray) -> None:
        """Log-sum-exp normalisation (and the floor) of checked, finite log-beliefs."""
        lb = log_belief - np.max(log_belief)
        if self._floor is not None:
            lb = np.maximum(lb, -self._floor)
        self._log = lb - np.log(np.sum(np.exp(lb)))
