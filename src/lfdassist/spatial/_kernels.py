"""Compiled scalar kernels of quaternions and 3-vectors (scalar-last ``(x, y, z, w)``).

The per-step kernels of every package (DMP steps, predictors, the simulated user, the
kinematic world, the task) call these; they take arrays or tuples of floats and return
tuples, so that nothing allocates. Their formulas are those of :mod:`lfdassist.spatial`
(``tests/test_spatial_kernels.py`` holds them to it to a tolerance).
"""

from __future__ import annotations

import math

from lfdassist._compile import kernel

__all__ = [
    "qconj",
    "qexp",
    "qlog",
    "qmul",
    "qrotate",
    "quat_angle",
    "rotation_error",
]

_SMALL = 1e-12
"""``spatial._quaternion._SMALL``: the quaternion log's small-angle threshold."""

_SINC_EPS = 2.220446049250313e-16
"""What ``numpy.sinc`` puts in place of a zero argument (the float64 machine epsilon)."""


@kernel
def qmul(p, q):  # type: ignore[no-untyped-def]
    """Hamilton product ``p * q`` (``spatial.quat_multiply``)."""
    px, py, pz, pw = p[0], p[1], p[2], p[3]
    qx, qy, qz, qw = q[0], q[1], q[2], q[3]
    return (
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
        pw * qw - px * qx - py * qy - pz * qz,
    )


@kernel
def qconj(q):  # type: ignore[no-untyped-def]
    """Conjugate (the inverse of a unit quaternion)."""
    return (-q[0], -q[1], -q[2], q[3])


@kernel
def qexp(v):  # type: ignore[no-untyped-def]
    """Exponential map of a half rotation vector (``spatial.quat_exp``)."""
    theta = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    y = math.pi * (theta / math.pi)
    if y == 0.0:
        y = _SINC_EPS
    s = math.sin(y) / y
    return v[0] * s, v[1] * s, v[2] * s, math.cos(theta)


@kernel
def qlog(q):  # type: ignore[no-untyped-def]
    """Logarithm of a unit quaternion, the half rotation vector (``spatial.quat_log``).

    Of the hemisphere ``w >= 0`` (``q`` and ``-q`` give the same rotation).
    """
    sign = -1.0 if q[3] < 0.0 else 1.0
    x, y, z, w = q[0] * sign, q[1] * sign, q[2] * sign, q[3] * sign
    vn = math.sqrt(x * x + y * y + z * z)
    if vn > _SMALL:
        factor = math.atan2(vn, w) / vn
        return (x * factor, y * factor, z * factor)
    return (x, y, z)


@kernel
def rotation_error(goal, q):  # type: ignore[no-untyped-def]
    """``2 log(goal * conj(q))``, rad: the rotation vector from ``q`` to ``goal``."""
    lx, ly, lz = qlog(qmul(goal, (-q[0], -q[1], -q[2], q[3])))
    return 2.0 * lx, 2.0 * ly, 2.0 * lz


@kernel
def quat_angle(q0, q1):  # type: ignore[no-untyped-def]
    """Angle between two orientations, rad in ``[0, pi]`` (``spatial.quat_angle``)."""
    d = qmul((-q0[0], -q0[1], -q0[2], q0[3]), q1)
    return 2.0 * math.atan2(math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), abs(d[3]))


@kernel
def qrotate(q, v):  # type: ignore[no-untyped-def]
    """``v`` rotated by the unit quaternion ``q`` (``spatial.quat_rotate``)."""
    ux, uy, uz, w = q[0], q[1], q[2], q[3]
    vx, vy, vz = v[0], v[1], v[2]
    tx = 2.0 * (uy * vz - uz * vy)
    ty = 2.0 * (uz * vx - ux * vz)
    tz = 2.0 * (ux * vy - uy * vx)
    return (
        vx + w * tx + (uy * tz - uz * ty),
        vy + w * ty + (uz * tx - ux * tz),
        vz + w * tz + (ux * ty - uy * tx),
    )
