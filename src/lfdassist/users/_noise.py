"""Coloured (Ornstein-Uhlenbeck) noise for the user's hand."""

from __future__ import annotations

import numpy as np

__all__ = ["OrnsteinUhlenbeck"]


class OrnsteinUhlenbeck:
    """Stationary Ornstein-Uhlenbeck process with exact discretisation.

    Parameters
    ----------
    size : int
        Dimension of the process.
    sigma : float
        Stationary standard deviation.
    time_constant : float
        Correlation time, s.
    rng : numpy.random.Generator
    """

    def __init__(
        self, size: int, sigma: float, time_constant: float, rng: np.random.Generator
    ) -> None:
        self.sigma = float(sigma)
        self.time_constant = float(time_constant)
        self._rng = rng
        self.value = rng.normal(0.0, self.sigma, size)
        self._factors: tuple[float, float, float, np.floating, np.floating] | None = None

    def factors(self, dt: float) -> tuple[float, float]:
        """The decay and the spread of the innovation over a step of ``dt`` s.

        ``value <- decay * value + spread * n`` with ``n`` standard normal; they depend
        only on ``dt`` and the parameters and are computed once for them.
        """
        factors = self._factors
        if factors is None or factors[:3] != (dt, self.sigma, self.time_constant):
            decay = np.exp(-dt / self.time_constant)
            spread = self.sigma * np.sqrt(1.0 - decay**2)
            factors = (dt, self.sigma, self.time_constant, decay, spread)
            self._factors = factors
        return float(factors[3]), float(factors[4])

    def step(self, dt: float) -> np.ndarray:
        """Advance by ``dt`` (s) and return the new value, shape (size,)."""
        decay, spread = self.factors(dt)
        self.value = decay * self.value + spread * self._rng.normal(size=self.value.shape)
        return self.value
