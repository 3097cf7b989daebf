"""Gains of the DMP transformation system."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lfdassist.dmp._basis import DEFAULT_ALPHA_X
from lfdassist.errors import InvalidInputError

__all__ = ["DMPGains"]


@dataclass(frozen=True)
class DMPGains:
    """Gains of ``tau zd = alpha_z (beta_z (g - y) - z) + f`` and of the phase.

    Parameters
    ----------
    alpha_z : float, optional
        Damping gain (default 25).
    beta_z : float, optional
        Stiffness gain; default ``alpha_z / 4`` (critical damping).
    alpha_x : float, optional
        Phase decay; default ``ln(100)`` so that ``x(T) = 0.01`` with ``tau = T``.
    """

    alpha_z: float = 25.0
    beta_z: float = field(default=float("nan"))
    alpha_x: float = DEFAULT_ALPHA_X

    def __post_init__(self) -> None:
        if np.isnan(self.beta_z):
            object.__setattr__(self, "beta_z", self.alpha_z / 4.0)
        for name in ("alpha_z", "beta_z", "alpha_x"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidInputError(f"DMP gain {name}: expected a positive number, got {value}")

    @property
    def stiffness(self) -> float:
        """``K = alpha_z * beta_z``."""
        return self.alpha_z * self.beta_z
