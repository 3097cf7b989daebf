"""Blending of the user's command with the assistive command (paper eq. 9).

The blend runs once per control step on two short vectors, where NumPy's per-call cost
for its dozen small operations is most of the work; it is therefore compiled
with numba on first use (and cached on disk). ``_blend_into`` is plain Python that numba
compiles as it is.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cache
from typing import Literal

import numpy as np

__all__ = ["BlendMode", "blend"]

BlendMode = Literal["direction", "literal"]

_EPS = 1e-12


def blend(
    user: np.ndarray, assistive: np.ndarray, alpha: float, mode: BlendMode = "direction"
) -> np.ndarray:
    """Blend ``u_r = (1 - alpha) u_h + alpha u_a`` and rescale to ``|u_h|``.

    Parameters
    ----------
    user : numpy.ndarray, shape (m,)
        ``u_h``, command space.
    assistive : numpy.ndarray, shape (m,)
        ``u_a``, command space.
    alpha : float
        Blending factor in ``[0, 1]``.
    mode : {"direction", "literal"}, optional
        ``direction`` (default) scales ``u_a`` to ``|u_h|`` first, so that ``alpha``
        weights directions; ``literal`` blends ``u_a`` as it is (the paper's eq. 9).

    Returns
    -------
    numpy.ndarray, shape (m,)
        The executed command, with the norm of ``u_h`` (zero input gives zero output),
        scaled down uniformly if an axis would exceed 1. If the blend cancels out
        (opposite commands at equal weight), the user's command is executed.
    """
    u = np.ascontiguousarray(user, dtype=float)
    out = np.empty_like(u)
    _compiled()(
        u, np.ascontiguousarray(assistive, dtype=float), float(alpha), mode == "direction", out
    )
    return out


@cache
def _compiled() -> Callable[..., None]:
    """The compiled :func:`_blend_into` (also called by ``lfdassist.engine``'s loop)."""
    from lfdassist._compile import kernel

    return kernel(_blend_into)


def _blend_into(
    user: np.ndarray, assistive: np.ndarray, alpha: float, direction: bool, out: np.ndarray
) -> None:
    """:func:`blend` into ``out`` (compiled by numba)."""
    m = user.size
    uu = 0.0
    aa = 0.0
    for i in range(m):
        uu += user[i] * user[i]
        aa += assistive[i] * assistive[i]
    norm_u, norm_a = math.sqrt(uu), math.sqrt(aa)
    if norm_u < _EPS:
        for i in range(m):
            out[i] = 0.0
        return
    scale = norm_u / norm_a if direction and norm_a > _EPS else 1.0
    mm = 0.0
    for i in range(m):
        out[i] = (1.0 - alpha) * user[i] + alpha * (assistive[i] * scale)
        mm += out[i] * out[i]
    norm_m = math.sqrt(mm)
    if norm_m < _EPS * max(1.0, norm_u):
        for i in range(m):
            out[i] = user[i]
    else:
        for i in range(m):
            out[i] = out[i] * (norm_u / norm_m)
    # Scale down uniformly so that no axis exceeds 1, as command.limit_to_unit_box.
    peak = 0.0
    for i in range(m):
        peak = max(peak, abs(out[i]))
    if peak > 1.0:
        for i in range(m):
            out[i] = out[i] / peak
