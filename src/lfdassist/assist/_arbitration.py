"""Arbitration: the map from the top goal's belief to the blending factor (eq. 10-11)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from lfdassist._validation import clip_float
from lfdassist.errors import InvalidInputError

__all__ = ["Arbitration", "LinearArbitration", "SigmoidArbitration"]


class Arbitration(Protocol):
    """A transfer function ``alpha = f(p*)`` from the top belief to ``[0, 1]``."""

    def __call__(self, confidence: float) -> float:
        """Blending factor for top-goal belief ``confidence``."""
        ...


@dataclass(frozen=True)
class LinearArbitration:
    """Paper eq. 11: ``alpha = clip((p* - p_min) / (p_max - p_min), 0, 1)``.

    Parameters
    ----------
    p_min : float, optional
        Belief below which there is no assistance (0.2).
    p_max : float, optional
        Belief above which assistance is full (0.9).
    """

    p_min: float = 0.2
    p_max: float = 0.9

    def __post_init__(self) -> None:
        if not (0.0 <= self.p_min < self.p_max <= 1.0):
            raise InvalidInputError(
                f"linear arbitration: need 0 <= p_min < p_max <= 1, got {self.p_min}, {self.p_max}"
            )

    def __call__(self, confidence: float) -> float:
        """Blending factor in ``[0, 1]``."""
        return clip_float((confidence - self.p_min) / (self.p_max - self.p_min), 0.0, 1.0)


@dataclass(frozen=True)
class SigmoidArbitration:
    """Logistic transfer ``alpha = 1 / (1 + exp(-k (p* - c)))`` (the paper's alternative).

    Parameters
    ----------
    center : float, optional
        Belief of half assistance (default 0.55, the midpoint of the linear ramp).
    steepness : float, optional
        ``k``, per unit of belief (default 10).
    """

    center: float = 0.55
    steepness: float = 10.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.steepness) and self.steepness > 0):
            raise InvalidInputError(
                f"sigmoid arbitration: steepness must be > 0, got {self.steepness}"
            )

    def __call__(self, confidence: float) -> float:
        """Blending factor in ``(0, 1)``."""
        return float(1.0 / (1.0 + np.exp(-self.steepness * (confidence - self.center))))
