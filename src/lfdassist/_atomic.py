"""Atomic file writes: write to a temporary file beside the target, then rename it over.

A reader never sees a half-written file, and a writer that fails leaves an existing file
with its old content.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_write", "write_text_atomic"]


def _create_temp(path: Path) -> Path:
    """Create an empty, new temporary file next to ``path`` with the same suffix."""
    while True:
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp{path.suffix}")
        try:
            # Mode 0o666 lets the umask decide the permissions, as for any new file.
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Write a file atomically.

    Yields the path of a new, empty temporary file in the same directory as ``path`` and
    with the same suffix (so that writers that choose a format by extension work). When the
    ``with`` block ends normally the temporary file is flushed to disk and renamed onto
    ``path`` (``os.replace``); when it raises, the temporary file is removed and ``path`` is
    left untouched. An existing file's permissions are kept.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write. Missing parent directories are created.

    Yields
    ------
    pathlib.Path
        The temporary file to write to.

    Raises
    ------
    OSError
        If the directory or the temporary file cannot be created, or the rename fails.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _create_temp(target)
    done = False
    try:
        yield tmp
        with contextlib.suppress(FileNotFoundError):
            os.chmod(tmp, target.stat().st_mode & 0o7777)
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, target)
        done = True
    finally:
        if not done:
            tmp.unlink(missing_ok=True)


def write_text_atomic(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write`).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.
    text : str
        The whole content.
    encoding : str, optional
        Text encoding (default UTF-8).

    Raises
    ------
    OSError
        If the file cannot be written.
    """
    with atomic_write(path) as tmp:
        tmp.write_text(text, encoding=encoding)
