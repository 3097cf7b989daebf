"""How high an operator lifts the hand over the straight line of one movement.

People (and the demonstrator) lift the hand over a transit across the table, not over a
short final approach: going down from above a bottle to grasp it, nobody first raises the
hand again. The lift therefore grows with the horizontal distance of the movement, from
none at :data:`LIFT_START` to the full lift at :data:`LIFT_FULL`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LIFT_FULL", "LIFT_START", "transit_lift"]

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
    horizontal = float(np.hypot(goal[0] - start[0], goal[1] - start[1]))
    return lift * float(np.clip((horizontal - LIFT_START) / (LIFT_FULL - LIFT_START), 0.0, 1.0))
