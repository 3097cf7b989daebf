"""The axes of a frame given by a unit quaternion, without a general rotation.

The task's hot paths only need one axis of a frame (the bottle's axis, the finger closing
direction); a column of the rotation matrix is cheaper than rotating a vector.
"""

from __future__ import annotations

import numpy as np

__all__ = ["frame_axis"]


def frame_axis(q: np.ndarray, k: int) -> np.ndarray:
    """Axis ``k`` (0 = x, 1 = y, 2 = z) of the frame with orientation ``q``.

    Parameters
    ----------
    q : numpy.ndarray, shape (4,)
        Unit quaternion ``(qx, qy, qz, qw)``.
    k : int

    Returns
    -------
    numpy.ndarray, shape (3,)
        The ``k``-th column of the rotation matrix.
    """
    x, y, z, w = q.tolist() if type(q) is np.ndarray and q.shape == (4,) else map(float, q)
    if k == 0:
        return np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])
    if k == 1:
        return np.array([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)])
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
