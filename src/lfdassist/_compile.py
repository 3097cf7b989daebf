"""The numba decorators of lfdassist's compiled kernels, and where their cache lives.

Every compiled function of the package is made by :func:`kernel` (no numba runtime, the
loops' kernels) or :func:`compiled` (with the runtime, for functions that allocate).
Both cache the machine code on disk. numba's own cache is invalidated only by a change
of the file that defines a function, not of the files whose kernels it calls, so the
cache directory is keyed by a hash of every source file of the package that defines a
kernel: a change to any of them starts a fresh cache, and kernels may call each other
across modules and packages.

With ``NUMBA_DISABLE_JIT=1`` every kernel runs as plain Python (for debugging).
"""

from __future__ import annotations

import hashlib
import os
import re
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any, TypeVar

__all__ = [
    "cache_directory",
    "compiled",
    "entry_for",
    "jit_disabled",
    "kernel",
    "source_digest",
]

_F = TypeVar("_F", bound=Callable[..., Any])

_PACKAGE = Path(__file__).resolve().parent
_DEFINES_KERNELS = re.compile(
    rb"^\s*@(kernel|compiled|intrinsic)\b|\b(kernel|compiled)\(|^# lfdassist: kernel constants$",
    re.M,
)
"""A module that defines a kernel (a decorator, or ``kernel(function)`` called) or the
constants that kernels read at their import (marked ``# lfdassist: kernel constants``)."""


@cache
def cache_directory() -> Path:
    """The directory of this source tree's compiled kernels.

    ``$NUMBA_CACHE_DIR`` (or ``$XDG_CACHE_HOME/lfdassist``, default ``~/.cache/lfdassist``)
    joined with ``numba-`` and the first 16 hex digits of the SHA-256 of every module of
    the package that defines a kernel.
    """
    root = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "lfdassist"
    )
    return Path(root) / f"numba-{source_digest(_PACKAGE)}"


def source_digest(package: Path) -> str:
    """First 16 hex digits of the SHA-256 of the modules below ``package`` that define kernels."""
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        text = path.read_bytes()
        if _DEFINES_KERNELS.search(text):
            digest.update(path.relative_to(package).as_posix().encode())
            digest.update(text)
    return digest.hexdigest()[:16]


def _use_cache_directory() -> None:
    from numba import config

    config.CACHE_DIR = str(cache_directory())  # type: ignore[attr-defined]


def jit_disabled() -> bool:
    """Whether numba runs every kernel as Python (``NUMBA_DISABLE_JIT=1``)."""
    from numba import config

    return bool(config.DISABLE_JIT)  # type: ignore[attr-defined]


def entry_for(function: Callable[..., Any], args: tuple[Any, ...]) -> Callable[..., Any]:
    """The compiled code of ``function`` for the types of ``args``, without the dispatch.

    numba resolves the type of every argument on every call (for a bundle of 45 arrays,
    twice the time of the DMP controller's step itself). A caller whose arguments keep
    their types (the same arrays, or arrays of the same dtypes, dimensions and layouts)
    takes this once and calls it instead; it must take it again whenever an argument may
    have another type (the DMP controller does at each new bundle). With the JIT
    disabled it is ``function`` itself.
    """
    if jit_disabled():
        return function
    dispatcher: Any = function
    signature = tuple(dispatcher.typeof_pyval(a) for a in args)
    entry: Callable[..., Any] = dispatcher.compile(signature)
    return entry


def kernel(function: _F) -> _F:
    """``numba.njit(cache=True)`` without numba's reference counting of array arguments.

    A compiled function that takes arrays takes and gives back a reference to each on
    every call (two atomic operations an array). Functions compiled this way must never
    allocate an array, which is all the reference counting is for (numba refuses to
    compile one that does). ``_nrt`` is a numba option without documentation; numba is
    pinned to 0.68.
    """
    from numba import njit

    _use_cache_directory()
    return njit(cache=True, _nrt=False)(function)  # type: ignore[call-overload]


def compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, in this tree's cache: for kernels that allocate."""
    from numba import njit

    _use_cache_directory()
    return njit(cache=True)(function)  # type: ignore[return-value]
