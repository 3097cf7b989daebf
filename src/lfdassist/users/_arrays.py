"""The named bundle of the simulated user's arrays, as its compiled act takes them.

The shapes and meanings: :mod:`lfdassist.users.kernels`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["UserArrays"]


class UserArrays(NamedTuple):
    """What ``users.kernels.user_act`` works on (``SimulatedUser.kernel_arrays``)."""

    state: np.ndarray
    """(1,) ``USER_STATE`` record."""
    params: np.ndarray
    """(1,) ``USER_PARAMS`` record, for one control period."""
    plan_f: np.ndarray
    """(n, ``PLAN_COLUMNS``) the plan's float columns."""
    plan_i: np.ndarray
    """(n, 3) int64, the plan's integer columns."""
    path: np.ndarray
    """(3, ``PATH_POINTS``) the current step's path, points as columns, m."""
    segments: np.ndarray
    """(``PATH_POINTS - 1``,) its segments' lengths, m."""
    blocks: np.ndarray
    """(``PATH_BLOCKS``, 4) the bounding spheres of its runs of 16 points."""
    seen_t: np.ndarray
    """(cap,) the ring buffer of the poses the user has seen: times, s."""
    seen_p: np.ndarray
    """(cap, 7) their poses (position, quaternion)."""
