"""Atomic file writes: write to a temporary file beside the target, then rename it over.

A reader never sees a half-written file, and a writer that fails leaves an existing file
with its old content. Every operating-system error of a write (a folder that cannot be
created or written, a target that is a folder, a parent that is a file, a full disk) is
raised as one :class:`~lfdassist.errors.OutputFileError` naming the target and the reason.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

from lfdassist.errors import OutputFileError

__all__ = ["atomic_write", "check_writable", "output_error", "write_text_atomic"]


def output_error(
    path: str | os.PathLike[str], exc: OSError, what: str = "write"
) -> OutputFileError:
    """The :class:`OutputFileError` of an OS error ``exc`` raised writing ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        The file or folder the caller wanted to write.
    exc : OSError
        What the operating system said.
    what : str, optional
        The verb of the message (``write``, ``create``).

    Returns
    -------
    OutputFileError
        ``"<path>: cannot <what>: <reason>"``.
    """
    if isinstance(exc, OutputFileError):
        return exc
    if isinstance(exc, IsADirectoryError):
        reason = "it is a folder; expected a file name"
    elif isinstance(exc, (NotADirectoryError, FileExistsError)):
        reason = "a part of the path is a file, not a folder"
    elif isinstance(exc, PermissionError):
        reason = "permission denied"
    else:
        reason = exc.strerror or str(exc)
    return OutputFileError(f"{path}: cannot {what}: {reason}")


def _check_target(target: Path) -> None:
    """Refuse a target that is a folder, or whose nearest existing ancestor is a file."""
    if target.is_dir():
        raise OutputFileError(f"{target}: cannot write: it is a folder; expected a file name")
    for parent in target.parents:
        if parent.exists() or parent.is_symlink():
            if not parent.is_dir():
                raise OutputFileError(f"{target}: cannot write: {parent} is a file, not a folder")
            return


def check_writable(path: str | os.PathLike[str]) -> None:
    """Check, before any work is done, that ``path`` can be written later.

    Creates the missing parent folders (as the write would) and a temporary file beside
    ``path``, and removes the file again.

    Parameters
    ----------
    path : str or os.PathLike

    Raises
    ------
    OutputFileError
        If ``path`` is a folder, lies under a file, or its folder is not writable.
    """
    target = Path(path)
    _check_target(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        _create_temp(target).unlink()
    except OSError as exc:
        raise output_error(target, exc) from exc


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
    OutputFileError
        (an :class:`OSError`) If ``path`` is a folder or lies under a file, the directory
        or the temporary file cannot be created, the block raises an :class:`OSError`, or
        the rename fails; the message names ``path``.
    """
    target = Path(path)
    _check_target(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = _create_temp(target)
    except OSError as exc:
        raise output_error(target, exc) from exc
    done = False
    try:
        yield tmp
        with contextlib.suppress(FileNotFoundError):
            os.chmod(tmp, target.stat().st_mode & 0o7777)
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, target)
        done = True
    except OSError as exc:
        raise output_error(target, exc) from exc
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
    OutputFileError
        (an :class:`OSError`) If the file cannot be written, naming ``path``.
    """
    with atomic_write(path) as tmp:
        tmp.write_text(text, encoding=encoding)
