"""The numba decorator of lfdassist's compiled kernels."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["kernel"]

_F = TypeVar("_F", bound=Callable[..., Any])


def kernel(function: _F) -> _F:
    """``numba.njit(cache=True)`` without numba's reference counting of array arguments.

    A compiled function that takes arrays takes and gives back a reference to each on
    every call (two atomic operations an array); in the compiled trial loop
    (``lfdassist.engine``) that was 40 % of a step. Functions compiled this way must never
    allocate an array, which is all the reference counting is for (numba refuses to
    compile one that does). ``_nrt`` is a numba option without documentation; numba is
    pinned to 0.68.
    """
    from numba import njit

    return njit(cache=True, _nrt=False)(function)  # type: ignore[call-overload]
