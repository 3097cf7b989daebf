"""Unit quaternions, scalar-last ``(qx, qy, qz, qw)`` throughout lfdassist.

The order is the one of ROS messages, of lfdassist's files and of
:class:`scipy.spatial.transform.Rotation`, so no conversion is ever needed at a boundary.
All functions broadcast over leading dimensions: a single quaternion has shape ``(4,)``,
a batch ``(..., 4)``; rotation vectors have shape ``(..., 3)``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lfdassist._validation import FLOAT64
from lfdassist.errors import InvalidInputError

__all__ = [
    "IDENTITY_QUATERNION",
    "mean_quaternion",
    "normalize_quaternion",
    "quat_angle",
    "quat_conjugate",
    "quat_exp",
    "quat_log",
    "quat_multiply",
    "quat_rotate",
    "quat_to_matrix",
    "slerp",
    "smooth_sign_flips",
]

IDENTITY_QUATERNION = np.array([0.0, 0.0, 0.0, 1.0])
"""The identity rotation, shape (4,), scalar-last."""

_SMALL = 1e-12
_EPS = float(np.finfo(float).eps)

# Fast paths. Most calls are on one quaternion or one 3-vector, where numpy's per-call
# overhead dominates; for those, plain float arithmetic in the same order as the array
# formulas gives bit-identical results (elementwise IEEE operations; numpy sums few
# elements left to right; ``sin``, ``cos`` and ``sqrt`` agree with the math module's).
# ``arctan2`` of one pair is ``math.atan2`` (the C library's, as in the compiled kernels of
# ``lfdassist.dmp``, ``lfdassist.predict`` and ``lfdassist.engine``); NumPy's vectorised
# ``arctan2`` of the array formulas differs from it in the last bit for a few % of
# arguments, so single and batched results agree to an ulp or two, not bit for bit.


def _floats(a: object, n: int) -> list[float] | None:
    """The entries of a float64 vector of length ``n`` as floats, else None."""
    if type(a) is np.ndarray and a.shape == (n,) and a.dtype is FLOAT64:
        values: list[float] = a.tolist()
        return values
    return None


def _mul(p: list[float], q: list[float]) -> list[float]:
    """Hamilton product of two quaternions given as floats (as :func:`quat_multiply`)."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    return [
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
        pw * qw - px * qx - py * qy - pz * qz,
    ]


def _conj(q: list[float]) -> list[float]:
    """Conjugate of a quaternion given as floats."""
    return [-q[0], -q[1], -q[2], q[3]]


def _rotate(q: list[float], v: list[float]) -> list[float]:
    """A 3-vector rotated by a quaternion, floats in and out (as :func:`quat_rotate`)."""
    ux, uy, uz, w = q
    vx, vy, vz = v
    tx = 2.0 * (uy * vz - uz * vy)
    ty = 2.0 * (uz * vx - ux * vz)
    tz = 2.0 * (ux * vy - uy * vx)
    return [
        vx + w * tx + (uy * tz - uz * ty),
        vy + w * ty + (uz * tx - ux * tz),
        vz + w * tz + (ux * ty - uy * tx),
    ]


def _exp(v: list[float]) -> list[float] | None:
    """:func:`quat_exp` of one finite half rotation vector given as floats, else None."""
    x, y, z = v
    theta = math.sqrt(x * x + y * y + z * z)
    if not math.isfinite(theta):
        return None
    # numpy.sinc(theta / pi), step by step.
    arg = math.pi * (theta / math.pi)
    if arg == 0.0:
        arg = _EPS
    s = math.sin(arg) / arg
    return [x * s, y * s, z * s, math.cos(theta)]


def _log(q: list[float]) -> list[float]:
    """:func:`quat_log` of one quaternion given as floats."""
    sign = -1.0 if q[3] < 0.0 else 1.0
    x, y, z, w = q[0] * sign, q[1] * sign, q[2] * sign, q[3] * sign
    vn = math.sqrt(x * x + y * y + z * z)
    if vn > _SMALL:
        factor = math.atan2(vn, w) / vn
        return [x * factor, y * factor, z * factor]
    return [x, y, z]


_HUGE = 1e150
"""Above this magnitude a component's square may overflow in a norm."""


def normalize_quaternion(q: npt.ArrayLike, name: str = "quaternion") -> np.ndarray:
    """Scale quaternions to unit norm.

    Parameters
    ----------
    q : array-like, shape (..., 4)
        Quaternions ``(qx, qy, qz, qw)``, any non-zero norm.
    name : str, optional
        Name used in error messages.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions.

    Raises
    ------
    InvalidInputError
        If a quaternion is not finite or has (near) zero norm.
    """
    one = _floats(q, 4)
    if one is not None:
        x, y, z, w = one
        # One quaternion: the formula below in floats, in ``numpy.linalg.norm``'s order.
        if max(abs(x), abs(y), abs(z), abs(w)) <= _HUGE:  # False for NaN and Inf too
            norm = math.sqrt(((x * x + y * y) + z * z) + w * w)
            if norm >= 1e-9:
                return np.array([x / norm, y / norm, z / norm, w / norm])
    arr = np.asarray(q, dtype=float)
    if arr.shape[-1:] != (4,):
        raise InvalidInputError(f"{name}: expected shape (..., 4), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name}: contains NaN or Inf; expected finite numbers")
    # A finite quaternion whose squared norm overflows (components near 1e155 and above)
    # is scaled down by its largest component first; others are divided as they are, so a
    # result is the same bit for bit as before.
    peak = np.max(np.abs(arr), axis=-1, keepdims=True)
    huge = peak > _HUGE
    if np.any(huge):
        arr = np.where(huge, arr / np.where(huge, peak, 1.0), arr)
    norm = np.linalg.norm(arr, axis=-1, keepdims=True)
    if np.any(norm < 1e-9):
        raise InvalidInputError(f"{name}: has zero norm; expected a unit quaternion")
    return arr / norm


def quat_multiply(p: npt.ArrayLike, q: npt.ArrayLike) -> np.ndarray:
    """Hamilton product ``p * q`` (apply ``q`` first, then ``p``).

    Parameters
    ----------
    p, q : array-like, shape (..., 4)
        Quaternions, scalar-last.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
    """
    pl = _floats(p, 4)
    if pl is not None:
        ql = _floats(q, 4)
        if ql is not None:
            return np.array(_mul(pl, ql))
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    px, py, pz, pw = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qx, qy, qz, qw = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(np.broadcast_shapes(p.shape, q.shape))
    out[..., 0] = pw * qx + px * qw + py * qz - pz * qy
    out[..., 1] = pw * qy - px * qz + py * qw + pz * qx
    out[..., 2] = pw * qz + px * qy - py * qx + pz * qw
    out[..., 3] = pw * qw - px * qx - py * qy - pz * qz
    return out


def quat_conjugate(q: npt.ArrayLike) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion), shape (..., 4)."""
    ql = _floats(q, 4)
    if ql is not None:
        return np.array(_conj(ql))
    q = np.asarray(q, dtype=float)
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def quat_log(q: npt.ArrayLike) -> np.ndarray:
    """Logarithm of unit quaternions, taken on the shortest-rotation representative.

    ``q`` and ``-q`` are the same rotation; the log is computed for the one with
    ``qw >= 0``, so ``2 * quat_log(q)`` is the rotation vector of the rotation, with norm
    (the angle) in ``[0, pi]``.

    Parameters
    ----------
    q : array-like, shape (..., 4)
        Unit quaternions.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``v`` with ``quat_exp(v) == +-q``; ``|v|`` is half the rotation angle (rad).
    """
    ql = _floats(q, 4)
    if ql is not None:
        return np.array(_log(ql))
    q = np.asarray(q, dtype=float)
    sign = np.where(q[..., 3:] < 0.0, -1.0, 1.0)
    v = q[..., :3] * sign
    w = q[..., 3] * sign[..., 0]
    vn = np.sqrt(np.sum(v * v, axis=-1))
    half_angle = np.arctan2(vn, w)
    # half_angle / sin(half_angle) -> 1 as the angle -> 0 (vn ~ sin(half_angle) there).
    factor = np.where(vn > _SMALL, half_angle / np.maximum(vn, _SMALL), 1.0)
    return v * factor[..., None]


def quat_exp(v: npt.ArrayLike) -> np.ndarray:
    """Exponential map from ``R^3`` to unit quaternions.

    Parameters
    ----------
    v : array-like, shape (..., 3)
        Half rotation vectors: ``quat_exp(r / 2)`` is the rotation by rotation vector ``r``.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        ``(sin|v| v/|v|, cos|v|)``.
    """
    vl = _floats(v, 3)
    if vl is not None:
        e = _exp(vl)
        if e is not None:
            return np.array(e)
    v = np.asarray(v, dtype=float)
    theta = np.sqrt(np.sum(v * v, axis=-1, keepdims=True))
    # np.sinc(x) = sin(pi x)/(pi x): smooth through theta = 0.
    return np.concatenate([v * np.sinc(theta / np.pi), np.cos(theta)], axis=-1)


def quat_angle(q0: npt.ArrayLike, q1: npt.ArrayLike) -> np.ndarray:
    """Angle of the rotation from ``q0`` to ``q1``.

    Parameters
    ----------
    q0, q1 : array-like, shape (..., 4)
        Unit quaternions.

    Returns
    -------
    numpy.ndarray, shape (...)
        Angle in rad, in ``[0, pi]``; insensitive to the sign of either quaternion.
    """
    al = _floats(q0, 4)
    if al is not None:
        bl = _floats(q1, 4)
        if bl is not None:
            x, y, z, w = _mul(_conj(al), bl)
            # A NumPy scalar, as the batch formula gives for one pair.
            angle = 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))
            return np.float64(angle)  # type: ignore[return-value]
    d = quat_multiply(quat_conjugate(q0), q1)
    v = d[..., :3]
    return 2.0 * np.arctan2(np.sqrt(np.sum(v * v, axis=-1)), np.abs(d[..., 3]))


def slerp(q0: npt.ArrayLike, q1: npt.ArrayLike, t: npt.ArrayLike) -> np.ndarray:
    """Spherical linear interpolation along the shortest arc.

    Parameters
    ----------
    q0, q1 : array-like, shape (..., 4)
        Unit quaternions at ``t = 0`` and ``t = 1``.
    t : array-like, shape (...)
        Interpolation parameter; values outside ``[0, 1]`` extrapolate.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
    """
    q0 = np.asarray(q0, dtype=float)
    t = np.asarray(t, dtype=float)
    delta = quat_log(quat_multiply(quat_conjugate(q0), q1))
    return quat_multiply(q0, quat_exp(delta * t[..., None]))


def quat_rotate(q: npt.ArrayLike, v: npt.ArrayLike) -> np.ndarray:
    """Rotate 3-vectors by unit quaternions.

    Parameters
    ----------
    q : array-like, shape (..., 4)
    v : array-like, shape (..., 3)

    Returns
    -------
    numpy.ndarray, shape (..., 3)
    """
    ql = _floats(q, 4)
    if ql is not None:
        vl = _floats(v, 3)
        if vl is not None:
            return np.array(_rotate(ql, vl))
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    u = q[..., :3]
    w = q[..., 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_to_matrix(q: npt.ArrayLike) -> np.ndarray:
    """Rotation matrices of unit quaternions, shape (..., 3, 3)."""
    eye = np.eye(3)
    q = np.asarray(q, dtype=float)
    cols = [quat_rotate(q, np.broadcast_to(eye[i], (*q.shape[:-1], 3))) for i in range(3)]
    return np.stack(cols, axis=-1)


def smooth_sign_flips(q: npt.ArrayLike) -> np.ndarray:
    """Make a quaternion sequence continuous by choosing the sign of each sample.

    Recorded orientations often jump between ``q`` and ``-q`` (the same rotation);
    finite differences across such a jump are meaningless. Each sample is negated when
    its dot product with the previous (already corrected) sample is negative.

    Parameters
    ----------
    q : array-like, shape (N, 4)
        Unit quaternions in time order.

    Returns
    -------
    numpy.ndarray, shape (N, 4)
        The same rotations with consistent signs.
    """
    q = np.array(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != 4:
        raise InvalidInputError(f"quaternion sequence: expected shape (N, 4), got {q.shape}")
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    # A flip of sample i changes the sign relation of every later pair: cumulative parity.
    flips = np.concatenate([[1.0], np.cumprod(np.where(dots < 0.0, -1.0, 1.0))])
    return q * flips[:, None]


def mean_quaternion(q: npt.ArrayLike) -> np.ndarray:
    """Average rotation of unit quaternions, insensitive to their signs.

    The principal eigenvector of ``sum_k q_k q_k^T`` (Markley et al. 2007).

    Parameters
    ----------
    q : array-like, shape (K, 4)

    Returns
    -------
    numpy.ndarray, shape (4,)
        Unit quaternion with ``qw >= 0``.
    """
    arr = normalize_quaternion(q)
    _, vecs = np.linalg.eigh(arr.T @ arr)
    mean = vecs[:, -1]
    return mean if mean[3] >= 0 else -mean
