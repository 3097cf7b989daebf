"""Files: trajectory tables (CSV/Parquet), goal lists (JSON) and atomic writes.

Every problem with a file raises :class:`~lfdassist.errors.DataFileError` with one line
that names the file, the row or key, and what was expected.
"""

from lfdassist._atomic import atomic_write, check_writable, output_error, write_text_atomic
from lfdassist.io._goals import goals_from_dict, goals_to_dict, read_goals, write_goals
from lfdassist.io._tables import (
    TABLE_EXTENSIONS,
    Trajectory,
    read_table,
    read_trajectory,
    trajectory_from_frame,
    trajectory_to_frame,
    write_table,
    write_trajectory,
)

__all__ = [
    "TABLE_EXTENSIONS",
    "Trajectory",
    "atomic_write",
    "check_writable",
    "goals_from_dict",
    "goals_to_dict",
    "output_error",
    "read_goals",
    "read_table",
    "read_trajectory",
    "trajectory_from_frame",
    "trajectory_to_frame",
    "write_goals",
    "write_table",
    "write_text_atomic",
    "write_trajectory",
]
