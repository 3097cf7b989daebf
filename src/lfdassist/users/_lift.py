"""How high an operator lifts the hand over the straight line of one movement.

People (and the demonstrator) lift the hand over a transit across the table, not over a
short final approach: going down from above a bottle to grasp it, nobody first raises the
hand again. The lift therefore grows with the horizontal distance of the movement, from
none at :data:`LIFT_START` to the full lift at :data:`LIFT_FULL`.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np

__all__ = ["LIFT_FULL", "LIFT_START", "lift_height", "transit_lift"]

LIFT_START = 0.05
"""Horizontal distance up to which a movement is an approach without lift, m."""

LIFT_FULL = 0.20
"""Horizontal distance from which a movement gets the operator's full lift, m."""


def transit_lift(start: np.ndarray, goal: np.ndarray, lift: float) -> float:
    """Height of the mid-course lift of a movement from ``start`` to ``goal``.

    Parameters
    ----------
    start, goal : numpy.ndarray, shape (3,)
        Positions, m.
    lift : float
        The operator's lift over a long transit, m.

    Returns
    -------
    float
        Lift of this movement, m: 0 for a horizontal distance up to ``LIFT_START``,
        ``lift`` from ``LIFT_FULL`` on, linear in between.
    """
    return float(lift_height(goal[0] - start[0], goal[1] - start[1], lift))


def lift_height(dx: float, dy: float, lift: float) -> float:
    """:func:`transit_lift` of a movement by ``(dx, dy)`` horizontally, m.

    Plain Python that numba compiles as it is (:func:`compiled_lift_height`), for the
    simulated user's kernels.
    """
    horizontal = np.hypot(dx, dy)
    return lift * min(max((horizontal - LIFT_START) / (LIFT_FULL - LIFT_START), 0.0), 1.0)


@cache
def compiled_lift_height() -> Callable[[float, float, float], float]:
    """The compiled :func:`lift_height` (loads numba)."""
    from lfdassist._compile import kernel

    return kernel(lift_height)
