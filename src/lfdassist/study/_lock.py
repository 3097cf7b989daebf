"""One study per folder at a time: an exclusive lock on the study folder itself.

The lock is ``flock`` on the folder's own file descriptor (no lock file is left behind):
the kernel releases it when the process ends, however it ends. A second study started in
the same folder is refused with the process that holds it, read from ``/proc/locks``
where the system has it.
"""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from lfdassist.errors import InvalidInputError
from lfdassist.io import output_error

__all__ = ["study_lock"]


@contextmanager
def study_lock(folder: Path) -> Iterator[None]:
    """Hold the study folder ``folder`` (created if missing) for as long as the block runs.

    Raises
    ------
    InvalidInputError
        If another process holds it, naming the folder and that process.
    OutputFileError
        If the folder cannot be created or opened, naming it.
    """
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(folder, os.O_RDONLY)
    except OSError as exc:
        raise output_error(folder, exc, "create the study folder") from exc
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            who = f"process {holder}" if holder is not None else "another process"
            raise InvalidInputError(
                f"{folder}: a study is running there ({who}); wait for it to end or choose "
                "another --out"
            ) from None
        yield
    finally:
        os.close(fd)  # releases the lock


def _holder(fd: int) -> int | None:
    """The PID that holds a ``flock`` on the file of ``fd``, from ``/proc/locks``."""
    stat = os.fstat(fd)
    inode = f"{os.major(stat.st_dev):02x}:{os.minor(stat.st_dev):02x}:{stat.st_ino}"
    try:
        lines = Path("/proc/locks").read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        fields = line.split()
        # "1: FLOCK  ADVISORY  WRITE 1234 08:01:5678 0 EOF"
        if len(fields) >= 6 and fields[1] == "FLOCK" and fields[5] == inode:
            return int(fields[4])
    return None
