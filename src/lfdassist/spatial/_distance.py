"""The pose distance that mixes position and rotation, ``sqrt(|dp|^2 + (rho * angle)^2)``."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfdassist.errors import InvalidInputError
from lfdassist.spatial._pose import Pose
from lfdassist.spatial._quaternion import quat_angle

__all__ = ["DEFAULT_RHO", "pose_distance", "pose_distances"]

DEFAULT_RHO = 0.1
"""Default weight of rotation in the pose distance, m/rad: 1 rad counts as 0.1 m.

At this weight the rotation a Mico wrist makes between grasp poses (tens of degrees)
counts as a few centimetres, comparable to the positioning tolerance of a grasp.
"""


def pose_distances(
    p_a: npt.ArrayLike,
    p_b: npt.ArrayLike,
    q_a: npt.ArrayLike | None = None,
    q_b: npt.ArrayLike | None = None,
    rho: float = DEFAULT_RHO,
) -> np.ndarray:
    """Vectorised pose distance ``sqrt(|dp|^2 + (rho * angle)^2)``.

    Parameters
    ----------
    p_a, p_b : array-like, shape (..., n)
        Positions in m.
    q_a, q_b : array-like, shape (..., 4), optional
        Unit quaternions; the rotation term is used only when both are given.
    rho : float, optional
        Weight of rotation, m/rad.

    Returns
    -------
    numpy.ndarray, shape (...)
        Distances in m.
    """
    a = np.asarray(p_a, dtype=float)
    b = np.asarray(p_b, dtype=float)
    if a.shape[-1:] != b.shape[-1:]:
        raise InvalidInputError(
            f"pose distance: positions of different dimension, {a.shape[-1:]} and {b.shape[-1:]}"
        )
    if not (np.isfinite(rho) and rho >= 0):
        raise InvalidInputError(f"pose distance: rho must be a finite number >= 0 m/rad, got {rho}")
    dp = a - b
    d2 = np.sum(dp * dp, axis=-1)
    if q_a is not None and q_b is not None:
        d2 = d2 + (rho * quat_angle(q_a, q_b)) ** 2
    return np.sqrt(d2)


def pose_distance(a: Pose, b: Pose, rho: float = DEFAULT_RHO) -> float:
    """Distance between two poses, m; the rotation term counts when both have orientations.

    Parameters
    ----------
    a, b : Pose
        Poses of the same position dimension.
    rho : float, optional
        Weight of rotation, m/rad.

    Returns
    -------
    float
    """
    return float(pose_distances(a.position, b.position, a.orientation, b.orientation, rho))
