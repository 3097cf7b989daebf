"""How a learned forcing term adapts to a new start and goal.

Three modes:

``ijspeert``
    The paper's eq. 2: the forcing term of each dimension scales with ``g - y0``.
    Singular when ``g ~ y0`` in a dimension and mirrored when a new goal lies on the other
    side of the start.
``hoffmann``
    Hoffmann et al. / Pastor et al. 2009: ``F = K (f(x) - (g - y0) x)`` with a forcing
    term learned independently of the goal. No singularity; the shape stays in the
    world frame.
``similarity``
    The forcing vector is mapped by the similarity transform that takes the reference
    start-to-goal displacement onto the new one: a rotation about the vertical (z) axis
    and a uniform scale in 3-D, a planar rotation and scale in 2-D, a scale alone in other
    dimensions. "Lift, move over, lower" stays "lift, move over, lower" for any object on
    the table. For orientation, the rotation vector from start to goal plays the part of
    the displacement: it is mapped onto the new one by the smallest rotation and a uniform
    scale (:func:`alignment_transform`), so a skill applied with the demonstrated relative
    rotation keeps its forcing unchanged.
``planar``
    Like ``similarity`` in the horizontal plane (rotation about z and the scale of the
    horizontal displacement), while the vertical forcing stays as learned: a lift of
    8 cm stays 8 cm whatever the distance to the object. (The uniform scale of
    ``similarity`` also scales the vertical forcing that balances the demonstrated drop
    to the table, so a near object gets a dip instead of a lift.) Only a movement shorter
    than half the demonstrated displacement (:data:`PLANAR_FULL_LIFT`) gets a vertical
    forcing scaled down in proportion to its length: a movement restarted 2 cm from its
    goal (after a pause) does not replay the whole lift. In 2-D it equals
    ``similarity``; orientation is handled as in ``similarity``.
"""

from __future__ import annotations

import math
from typing import Literal, get_args

import numpy as np

from lfdassist.errors import InvalidInputError

__all__ = [
    "MODES",
    "PLANAR_FULL_LIFT",
    "Mode",
    "alignment_transform",
    "check_mode",
    "forcing_transform",
    "vertical_rotation",
]

Mode = Literal["ijspeert", "hoffmann", "similarity", "planar"]

PLANAR_FULL_LIFT = 0.5
"""``planar``: share of the reference displacement from which the vertical forcing is kept
as learned; a shorter movement scales it by its length over that."""
MODES: tuple[str, ...] = get_args(Mode)

_EPS = 1e-6


def check_mode(mode: str) -> Mode:
    """Return ``mode`` if it names a generalisation mode, else raise a clear error."""
    if mode not in MODES:
        raise InvalidInputError(f"mode: expected one of {', '.join(MODES)}, got {mode!r}")
    return mode  # type: ignore[return-value]


def vertical_rotation(reference: np.ndarray, new: np.ndarray) -> np.ndarray:
    """Rotation about z taking the horizontal part of ``reference`` onto that of ``new``.

    Parameters
    ----------
    reference, new : numpy.ndarray, shape (3,) or (2,)
        Displacements (for 2-D vectors, the planar rotation between them).

    Returns
    -------
    numpy.ndarray, shape (3, 3) or (2, 2)
        The identity when either horizontal part is (near) zero.
    """
    r0, r1 = reference[:2].tolist()
    n0, n1 = new[:2].tolist()
    return _vertical_rotation(r0, r1, n0, n1, reference.size)


def _vertical_rotation(r0: float, r1: float, n0: float, n1: float, dim: int) -> np.ndarray:
    """:func:`vertical_rotation` of the horizontal parts ``(r0, r1)`` and ``(n0, n1)``.

    In floats: a reset makes one per goal, and NumPy's calls on 2-vectors cost more than
    the arithmetic. Each operation is NumPy's, in its order (``norm(v)`` is
    ``sqrt(v @ v)``, a dot product summed left to right), so the result is the same bit
    for bit.
    """
    na, nb = math.sqrt(r0 * r0 + r1 * r1), math.sqrt(n0 * n0 + n1 * n1)
    rot = np.eye(dim)
    if na < _EPS or nb < _EPS:
        return rot
    angle = math.atan2(r0 * n1 - r1 * n0, r0 * n0 + r1 * n1)
    c, s = math.cos(angle), math.sin(angle)
    rot[0, 0], rot[0, 1], rot[1, 0], rot[1, 1] = c, -s, s, c
    return rot


def forcing_transform(
    mode: Mode,
    start: np.ndarray,
    goal: np.ndarray,
    ref_start: np.ndarray,
    ref_goal: np.ndarray,
) -> np.ndarray:
    """Matrix that maps the reference forcing vector to the one for a new start and goal.

    Used by ``ijspeert`` and ``similarity``; ``hoffmann`` needs no transform (identity).

    Parameters
    ----------
    mode : {"ijspeert", "hoffmann", "similarity", "planar"}
    start, goal : numpy.ndarray, shape (d,)
        New start and goal positions, m.
    ref_start, ref_goal : numpy.ndarray, shape (d,)
        Start and goal the forcing term was learned for, m.

    Returns
    -------
    numpy.ndarray, shape (d, d)
        The transform; exactly the identity when the new start and goal equal the
        reference ones.
    """
    d = start.size
    new = goal - start
    ref = ref_goal - ref_start
    if mode == "hoffmann":
        return np.eye(d)
    if mode == "ijspeert":
        # Per-dimension amplitude ratio (g - y0) / (g_ref - y0_ref); a reference amplitude
        # of zero has no defined ratio, and that dimension keeps the learned forcing.
        safe = np.abs(ref) > _EPS
        ratio = np.where(safe, new / np.where(safe, ref, 1.0), 1.0)
        return np.diag(ratio)
    if mode == "planar" and d == 3:
        # In floats, NumPy's operations in their order (see _vertical_rotation).
        (r0, r1, r2), (n0, n1, n2) = ref.tolist(), new.tolist()
        ref_h = math.sqrt(r0 * r0 + r1 * r1)
        scale_h = math.sqrt(n0 * n0 + n1 * n1) / ref_h if ref_h > _EPS else 1.0
        transform = _vertical_rotation(r0, r1, n0, n1, 3)
        transform[:2, :2] *= scale_h
        ref_length = math.sqrt((r0 * r0 + r1 * r1) + r2 * r2)
        if ref_length > _EPS:
            new_length = math.sqrt((n0 * n0 + n1 * n1) + n2 * n2)
            transform[2, 2] = min(1.0, new_length / (PLANAR_FULL_LIFT * ref_length))
        return transform
    ref_norm = np.linalg.norm(ref)
    scale = np.linalg.norm(new) / ref_norm if ref_norm > _EPS else 1.0
    if d in (2, 3):
        return scale * vertical_rotation(ref, new)
    return scale * np.eye(d)


def alignment_transform(reference: np.ndarray, new: np.ndarray) -> np.ndarray:
    """Smallest rotation taking ``reference`` onto the direction of ``new``, times the scale.

    Parameters
    ----------
    reference, new : numpy.ndarray, shape (3,)
        Reference and new displacement (e.g. rotation vectors, rad).

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        ``|new| / |reference| * R`` with ``R reference || new``; the identity when the
        reference is (near) zero, the scale alone when ``new`` is (near) zero.
    """
    # In floats, NumPy's operations in their order (see _vertical_rotation; np.cross is
    # a1 b2 - a2 b1 and so on); the 3 x 3 product stays NumPy's (its BLAS fuses the
    # multiply-adds).
    r0, r1, r2 = reference.tolist()
    n0, n1, n2 = new.tolist()
    nr = math.sqrt((r0 * r0 + r1 * r1) + r2 * r2)
    nn = math.sqrt((n0 * n0 + n1 * n1) + n2 * n2)
    if nr < _EPS:
        return np.eye(3)
    if nn < _EPS:
        return np.zeros((3, 3))
    a0, a1, a2 = r0 / nr, r1 / nr, r2 / nr
    b0, b1, b2 = n0 / nn, n1 / nn, n2 / nn
    x0, x1, x2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    sin = math.sqrt((x0 * x0 + x1 * x1) + x2 * x2)
    cos = (a0 * b0 + a1 * b1) + a2 * b2
    if sin < _EPS:
        if cos > 0:
            return (nn / nr) * np.eye(3)
        # Opposite directions: a half turn about any axis perpendicular to a.
        a = np.array([a0, a1, a2])
        perp = np.cross(a, np.eye(3)[int(np.argmin(np.abs(a)))])
        perp /= np.linalg.norm(perp)
        return (nn / nr) * (2.0 * np.outer(perp, perp) - np.eye(3))
    k0, k1, k2 = x0 / sin, x1 / sin, x2 / sin
    kx = np.array([[0.0, -k2, k1], [k2, 0.0, -k0], [-k1, k0, 0.0]])
    rot = np.eye(3) + sin * kx + (1.0 - cos) * kx @ kx
    return (nn / nr) * rot
