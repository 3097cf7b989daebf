"""Exception types of lfdassist.

Every error that bad input can cause derives from :class:`LfdassistError`, so that the
command-line tool can print one clear line for it and exit non-zero.
"""

from __future__ import annotations

__all__ = [
    "DataFileError",
    "InvalidInputError",
    "LfdassistError",
    "OutputFileError",
    "SkillFileError",
]


class LfdassistError(Exception):
    """Base class of all errors raised by lfdassist for bad input."""


class InvalidInputError(LfdassistError, ValueError):
    """An argument is not what was expected (wrong shape, NaN/Inf, out of range)."""


class DataFileError(LfdassistError):
    """A table or goals file is missing, unreadable or malformed.

    The message names the file, the row or key, and what was expected.
    """


class SkillFileError(LfdassistError):
    """A skill file is missing, malformed, or of an unsupported format version."""


class OutputFileError(DataFileError, OSError):
    """An output file or folder cannot be written (unwritable, a folder, under a file).

    The message names the path and the reason. It is also an :class:`OSError`, so code
    that handles operating-system errors of a write keeps handling it.
    """
