"""Validation of numeric array inputs (finite values, shapes), shared by all modules."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfdassist.errors import InvalidInputError

FLOAT64 = np.dtype(np.float64)
"""The float64 dtype; numpy keeps one instance, so fast paths test ``a.dtype is FLOAT64``."""


def finite_array(
    value: npt.ArrayLike, name: str, shape: tuple[int | None, ...] | None = None
) -> np.ndarray:
    """Return ``value`` as a float array, refusing NaN/Inf and wrong shapes.

    Parameters
    ----------
    value : array-like
        The input.
    name : str
        Name used in the error message.
    shape : tuple of int or None, optional
        Expected shape; ``None`` entries match any size.

    Returns
    -------
    numpy.ndarray
        A float64 copy of ``value``.

    Raises
    ------
    InvalidInputError
        If ``value`` is not numeric, has the wrong shape or holds NaN or Inf.
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected numbers, got {value!r}") from exc
    if shape is not None and arr.shape != shape:
        ok = arr.ndim == len(shape) and all(
            s is None or s == a for s, a in zip(shape, arr.shape, strict=True)
        )
        if not ok:
            want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
            raise InvalidInputError(f"{name}: expected shape {want}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(f"{name}: contains NaN or Inf; expected finite numbers")
    return arr


def clip_float(x: float, lo: float, hi: float) -> float:
    """``float(numpy.clip(x, lo, hi))`` for one number, without NumPy's per-call cost.

    The same value bit for bit: ``x`` itself when ``lo <= x <= hi`` (a ``-0.0`` stays
    ``-0.0``), NaN stays NaN; bounds that are NaN or the wrong way round go to NumPy.

    Parameters
    ----------
    x : float
        The number.
    lo, hi : float
        Bounds.

    Returns
    -------
    float
    """
    if lo <= hi:
        y = lo if x < lo else x
        return float(hi if y > hi else y)
    return float(np.clip(x, lo, hi))
