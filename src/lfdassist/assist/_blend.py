"""Blending of the user's command with the assistive command (paper eq. 9)."""

from __future__ import annotations

from typing import Literal

import numpy as np

from lfdassist.command import limit_to_unit_box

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
    norm_u = float(np.linalg.norm(user))
    if norm_u < _EPS:
        return np.zeros_like(user)
    a = assistive
    norm_a = float(np.linalg.norm(a))
    if mode == "direction" and norm_a > _EPS:
        a = a * (norm_u / norm_a)
    mixed = (1.0 - alpha) * user + alpha * a
    norm_m = float(np.linalg.norm(mixed))
    if norm_m < _EPS * max(1.0, norm_u):
        return limit_to_unit_box(user.copy())
    return limit_to_unit_box(mixed * (norm_u / norm_m))
