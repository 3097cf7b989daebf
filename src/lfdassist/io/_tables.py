"""Trajectory tables (demonstrations, logs) in CSV or Parquet, chosen by file extension.

Columns, one row per sample:

- ``t``: time, s, strictly increasing;
- ``x, y`` and optionally ``z``: position, m, base frame (2-D tables have no ``z``);
- optionally ``qx, qy, qz, qw``: orientation, unit quaternion, scalar last (needs ``z``);
- optionally the user twist: ``vx, vy, vz, wx, wy, wz`` (m/s, rad/s) in tables with a
  quaternion, else the translational ones matching the position (``vx, vy[, vz]``);
- optionally ``gripper``;
- optionally the target object's pose ``target_x, target_y[, target_z]`` and
  ``target_qx, target_qy, target_qz, target_qw``, the same in every row.

Other columns are ignored. Every problem with a file is reported as one
:class:`~lfdassist.errors.DataFileError` line that names the file, the row (1-based data
row: the first row after the header is row 1) or column, and what was expected.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
import pandas as pd
import pyarrow as pa

from lfdassist._atomic import atomic_write
from lfdassist._validation import finite_array
from lfdassist.errors import DataFileError, InvalidInputError, OutputFileError
from lfdassist.spatial import Pose, normalize_quaternion, smooth_sign_flips

__all__ = [
    "TABLE_EXTENSIONS",
    "Trajectory",
    "read_table",
    "read_trajectory",
    "trajectory_from_frame",
    "trajectory_to_frame",
    "write_table",
    "write_trajectory",
]

TABLE_EXTENSIONS: tuple[str, ...] = (".csv", ".parquet", ".pq")
"""File extensions of tables: CSV, or Parquet under either extension."""

_POSITION = ("x", "y", "z")
_QUATERNION = ("qx", "qy", "qz", "qw")
_TWIST = ("vx", "vy", "vz", "wx", "wy", "wz")
_TARGET_POSITION = ("target_x", "target_y", "target_z")
_TARGET_QUATERNION = ("target_qx", "target_qy", "target_qz", "target_qw")
_COLUMNS = "columns t, x, y[, z][, qx, qy, qz, qw][, vx, ...][, gripper][, target_x, ...]"
_EXPECTED = f"expected {_COLUMNS}"
# Rows whose norm is this close to 1 are kept bit for bit, so that a trajectory written
# and read back is reproduced exactly (re-normalising a unit quaternion may change a bit).
_UNIT_TOLERANCE = 1e-15
_ZERO_NORM = 1e-9
_SHOW_CHARS = 40


def _table_format(path: str | os.PathLike[str]) -> Literal["csv", "parquet"]:
    """Return the table format chosen by the extension of ``path``."""
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix in (".parquet", ".pq"):
        return "parquet"
    shown = repr(suffix) if suffix else "none"
    raise DataFileError(
        f"{path}: unsupported file extension ({shown}); expected .csv, .parquet or .pq"
    )


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A time series of end-effector poses with the user's twist and the target's pose.

    All arrays are copied to float64 and made read-only on construction.

    Parameters
    ----------
    t : array-like, shape (N,)
        Time stamps, s, strictly increasing, ``N >= 2``.
    position : array-like, shape (N, n)
        Positions, m, base frame; ``n`` is 2 or 3.
    orientation : array-like, shape (N, 4), optional
        Unit quaternions ``(qx, qy, qz, qw)``; needs ``n == 3``. Rows are normalised (rows
        already of unit norm to 1e-15 are kept as they are) and made sign-continuous with
        :func:`~lfdassist.spatial.smooth_sign_flips`.
    twist : array-like, shape (N, 6) or (N, n), optional
        The user's twist ``(vx, vy, vz, wx, wy, wz)`` in m/s and rad/s when the trajectory
        has an orientation, else the ``n`` translational velocities, m/s.
    gripper : array-like, shape (N,), optional
        Gripper command or state (unitless; e.g. 0 open, 1 closed).
    target : Pose, optional
        Pose of the target object, base frame; its position has ``n`` coordinates.
    source : str, optional
        Where the data came from (a file path), used in error messages.

    Raises
    ------
    InvalidInputError
        If an array has the wrong shape, is not finite, ``t`` is not strictly increasing,
        or a quaternion has zero norm. The message starts with ``source``.
    """

    t: np.ndarray
    position: np.ndarray
    orientation: np.ndarray | None = None
    twist: np.ndarray | None = None
    gripper: np.ndarray | None = None
    target: Pose | None = None
    source: str = "<memory>"

    def __post_init__(self) -> None:
        if not isinstance(self.source, str):
            raise InvalidInputError(f"trajectory source: expected a str, got {self.source!r}")
        src = self.source
        t = finite_array(self.t, f"{src}: t", (None,))
        n = t.size
        if n < 2:
            raise InvalidInputError(f"{src}: t: expected at least 2 samples, got {n}")
        step = np.flatnonzero(~(np.diff(t) > 0.0))
        if step.size:
            i = int(step[0]) + 1
            raise InvalidInputError(
                f"{src}: t[{i}] = {float(t[i])!r} is not greater than "
                f"t[{i - 1}] = {float(t[i - 1])!r}; "
                "expected strictly increasing times"
            )
        position = finite_array(self.position, f"{src}: position", (n, None))
        dim = position.shape[1]
        if dim not in (2, 3):
            raise InvalidInputError(
                f"{src}: position: expected shape (N, 2) or (N, 3), got {position.shape}"
            )
        fields: dict[str, np.ndarray | None] = {"t": t, "position": position}
        fields["orientation"] = (
            None if self.orientation is None else _unit_quaternions(self.orientation, n, dim, src)
        )
        width = 6 if self.orientation is not None else dim
        fields["twist"] = (
            None if self.twist is None else finite_array(self.twist, f"{src}: twist", (n, width))
        )
        fields["gripper"] = (
            None if self.gripper is None else finite_array(self.gripper, f"{src}: gripper", (n,))
        )
        for name, value in fields.items():
            if value is not None:
                value.flags.writeable = False
                object.__setattr__(self, name, value)
        if self.target is not None:
            if not isinstance(self.target, Pose):
                raise InvalidInputError(f"{src}: target: expected a Pose, got {self.target!r}")
            if self.target.dim != dim:
                raise InvalidInputError(
                    f"{src}: target: expected a {dim}-D position like the trajectory, "
                    f"got {self.target.dim}-D"
                )

    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """Time from the first to the last sample, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def dim(self) -> int:
        """Number of position coordinates (2 or 3)."""
        return int(self.position.shape[1])

    @property
    def has_orientation(self) -> bool:
        """Whether the trajectory has orientations."""
        return self.orientation is not None

    def pose(self, i: int) -> Pose:
        """Return the pose of sample ``i`` (negative indices count from the end).

        Parameters
        ----------
        i : int
            Sample index.

        Returns
        -------
        Pose
            Position, m, and orientation (if the trajectory has one).
        """
        if self.orientation is None:
            return Pose(self.position[i])
        return Pose(self.position[i], self.orientation[i])


def _unit_quaternions(value: npt.ArrayLike, n: int, dim: int, src: str) -> np.ndarray:
    """Validate, normalise and sign-smooth an orientation sequence, shape (n, 4)."""
    if dim != 3:
        raise InvalidInputError(f"{src}: orientation needs a 3-D position, got {dim}-D")
    quat = finite_array(value, f"{src}: orientation", (n, 4))
    norm = np.linalg.norm(quat, axis=1)
    bad = np.flatnonzero(~(norm >= _ZERO_NORM) | ~np.isfinite(norm))
    if bad.size:
        i = int(bad[0])
        what = "zero norm" if norm[i] < _ZERO_NORM else "a norm too large to compute"
        raise InvalidInputError(
            f"{src}: orientation[{i}]: quaternion has {what}; expected a unit quaternion "
            "(qx, qy, qz, qw)"
        )
    off = np.abs(norm - 1.0) > _UNIT_TOLERANCE
    if np.any(off):
        quat[off] = normalize_quaternion(quat[off], f"{src}: orientation")
    return smooth_sign_flips(quat)


def _columns_phrase(names: Sequence[str]) -> str:
    """``column 'a'`` or ``columns 'a', 'b'``."""
    quoted = ", ".join(f"'{name}'" for name in names)
    return f"column {quoted}" if len(names) == 1 else f"columns {quoted}"


def _show(value: object) -> str:
    """Return a short one-line representation of a cell."""
    text = repr(value)
    return text if len(text) <= _SHOW_CHARS else text[: _SHOW_CHARS - 3] + "..."


def _cell_problem(cell: object) -> str | None:
    """Describe what is wrong with a cell, or return None for a finite number."""
    if cell is None or cell is pd.NA or (isinstance(cell, str) and not cell.strip()):
        return "is empty; expected a number"
    try:
        value = float(cell)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return f"is {_show(cell)}; expected a number"
    if math.isfinite(value):
        return None
    if isinstance(cell, str):
        return f"is {_show(cell)}; expected a finite number"
    return f"is {value!r}{' (or null)' if math.isnan(value) else ''}; expected a finite number"


def _numeric(values: np.ndarray, column: str, src: str) -> np.ndarray:
    """Convert one column to float64, naming the first bad cell (1-based row)."""
    try:
        result = values.astype(np.float64)
    except (TypeError, ValueError):
        result = None
    if result is not None and bool(np.all(np.isfinite(result))):
        return result
    for row, cell in enumerate(values, start=1):
        problem = _cell_problem(cell)
        if problem is not None:
            raise DataFileError(f"{src}: row {row}: column '{column}' {problem}")
    raise DataFileError(f"{src}: column '{column}': expected finite numbers")  # unreachable


def _optional_group(
    present: set[str], expected: Sequence[str], allowed: Sequence[str], src: str, what: str
) -> bool:
    """Check an all-or-none column group; return whether it is present.

    ``allowed`` are all names of the group, ``expected`` those that this table needs.
    """
    given = [name for name in allowed if name in present]
    if not given:
        return False
    missing = [name for name in expected if name not in present]
    if missing:
        raise DataFileError(
            f"{src}: missing {_columns_phrase(missing)}; expected {what} columns "
            f"{', '.join(expected)} (all or none)"
        )
    extra = [name for name in given if name not in expected]
    if extra:
        raise DataFileError(
            f"{src}: unexpected {_columns_phrase(extra)} in this table; expected {what} "
            f"columns {', '.join(expected)} (all or none)"
        )
    return True


def _check_quaternion_rows(quat: np.ndarray, names: Sequence[str], src: str) -> None:
    """Refuse rows of zero (or overflowing) norm, naming the first such row."""
    norm = np.linalg.norm(quat, axis=1)
    bad = np.flatnonzero(~(norm >= _ZERO_NORM) | ~np.isfinite(norm))
    if bad.size:
        i = int(bad[0])
        what = "zero norm" if norm[i] < _ZERO_NORM else "a norm too large to compute"
        raise DataFileError(
            f"{src}: row {i + 1}: {_columns_phrase(names)} have {what}; expected a unit "
            "quaternion (any non-zero norm is normalised)"
        )


def _constant_target(values: dict[str, np.ndarray], src: str) -> None:
    """Refuse target columns that change over the rows, naming the first row that does."""
    first: tuple[int, str] | None = None
    for name, column in values.items():
        differs = np.flatnonzero(column != column[0])
        if differs.size and (first is None or differs[0] < first[0]):
            first = (int(differs[0]), name)
    if first is not None:
        i, name = first
        column = values[name]
        raise DataFileError(
            f"{src}: row {i + 1}: column '{name}' is {float(column[i])!r}, differs from "
            f"{float(column[0])!r} in row 1; expected the same target pose in every row"
        )


def _trajectory_from_columns(
    columns: Mapping[str, np.ndarray], n_rows: int, src: str
) -> Trajectory:
    """Build a trajectory from raw columns (any dtype), with row-level error messages."""
    present = set(columns)
    missing = [name for name in ("t", "x", "y") if name not in present]
    if missing:
        raise DataFileError(f"{src}: missing {_columns_phrase(missing)}; {_EXPECTED}")
    dim = 3 if "z" in present else 2
    has_quat = _optional_group(present, _QUATERNION, _QUATERNION, src, "quaternion")
    if has_quat and dim != 3:
        raise DataFileError(
            f"{src}: missing column 'z'; quaternion columns qx, qy, qz, qw need a 3-D "
            "position x, y, z"
        )
    twist_names = _TWIST if has_quat else _TWIST[:dim]
    has_twist = _optional_group(present, twist_names, _TWIST, src, "twist")
    has_target = _optional_group(
        present, _TARGET_POSITION[:dim], _TARGET_POSITION, src, "target position"
    )
    has_target_quat = _optional_group(
        present, _TARGET_QUATERNION, _TARGET_QUATERNION, src, "target quaternion"
    )
    if has_target_quat and not (has_target and dim == 3):
        raise DataFileError(
            f"{src}: missing {_columns_phrase(_TARGET_POSITION)}; target quaternion columns "
            "need a 3-D target position"
        )
    if n_rows < 2:
        raise DataFileError(f"{src}: expected at least 2 data rows, got {n_rows}")

    def get(names: Sequence[str]) -> np.ndarray:
        return np.column_stack([_numeric(np.asarray(columns[c]), c, src) for c in names])

    t = get(["t"])[:, 0]
    step = np.flatnonzero(~(np.diff(t) > 0.0))
    if step.size:
        i = int(step[0]) + 1
        raise DataFileError(
            f"{src}: row {i + 1}: column 't' is {float(t[i])!r}, not greater than "
            f"{float(t[i - 1])!r} in row {i}; expected strictly increasing times, s"
        )
    position = get(_POSITION[:dim])
    orientation = None
    if has_quat:
        orientation = get(_QUATERNION)
        _check_quaternion_rows(orientation, _QUATERNION, src)
    twist = get(twist_names) if has_twist else None
    gripper = get(["gripper"])[:, 0] if "gripper" in present else None
    target = None
    if has_target:
        names = list(_TARGET_POSITION[:dim]) + (list(_TARGET_QUATERNION) if has_target_quat else [])
        values = get(names)
        _constant_target(dict(zip(names, values.T, strict=True)), src)
        target_quat = None
        if has_target_quat:
            target_quat = values[:1, dim:]
            _check_quaternion_rows(target_quat, _TARGET_QUATERNION, src)
        try:
            target = Pose(values[0, :dim], None if target_quat is None else target_quat[0])
        except InvalidInputError as exc:
            raise DataFileError(f"{src}: target pose: {exc}") from exc
    try:
        return Trajectory(t, position, orientation, twist, gripper, target, source=src)
    except InvalidInputError as exc:
        raise DataFileError(str(exc)) from exc


def _check_file(path: Path, src: str, what: str) -> None:
    """Refuse a missing, non-regular or empty file before parsing it."""
    if not path.exists():
        raise DataFileError(f"{src}: file not found; expected {what}")
    if path.is_dir():
        raise DataFileError(f"{src}: is a directory; expected {what}")
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise DataFileError(f"{src}: cannot read ({exc.strerror}); expected {what}") from exc
    if size == 0:
        raise DataFileError(f"{src}: file is empty; expected {what}")


def _read_csv_columns(path: Path, src: str) -> tuple[dict[str, np.ndarray], int]:
    """Read a CSV file as columns of strings, with one-line errors naming the row."""
    header: list[str] | None = None
    rows: list[list[str]] = []
    try:
        with path.open(newline="", encoding="utf-8-sig") as handle:
            reader = csv.reader(handle)
            try:
                for row in reader:
                    if not row or (len(row) == 1 and not row[0].strip()):
                        continue  # blank line
                    if header is None:
                        header = [name.strip() for name in row]
                    elif len(row) != len(header):
                        raise DataFileError(
                            f"{src}: row {len(rows) + 1}: expected {len(header)} fields like "
                            f"the header, got {len(row)}"
                        )
                    else:
                        rows.append(row)
            except csv.Error as exc:
                raise DataFileError(
                    f"{src}: row {len(rows) + 1}: malformed CSV ({exc}); expected "
                    "comma-separated numbers"
                ) from exc
    except UnicodeDecodeError as exc:
        raise DataFileError(
            f"{src}: cannot read: not UTF-8 text (byte {exc.start}); expected a CSV table"
        ) from exc
    except OSError as exc:
        raise DataFileError(f"{src}: cannot read ({exc.strerror}); expected a CSV table") from exc
    if header is None:
        raise DataFileError(f"{src}: file is empty; {_EXPECTED} in a header row")
    seen: set[str] = set()
    for name in header:
        if name and name in seen:
            raise DataFileError(
                f"{src}: duplicate column '{name}' in the header; expected each column once"
            )
        seen.add(name)
    cells = list(zip(*rows, strict=True)) if rows else [() for _ in header]
    columns = {
        name: np.array(column, dtype=object) for name, column in zip(header, cells, strict=True)
    }
    return columns, len(rows)


def _frame_columns(frame: pd.DataFrame, src: str) -> dict[str, np.ndarray]:
    """Return the columns of a data frame by name, refusing duplicate names."""
    names = [str(name) for name in frame.columns]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise DataFileError(f"{src}: duplicate column '{name}'; expected each column once")
    return {name: frame.iloc[:, i].to_numpy() for i, name in enumerate(names)}


def _read_parquet(path: Path, src: str) -> pd.DataFrame:
    """Read a Parquet file into a data frame, with a one-line error."""
    try:
        return pd.read_parquet(path)
    except (OSError, ValueError, TypeError, pa.ArrowException) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise DataFileError(
            f"{src}: cannot read Parquet file ({reason}); expected a Parquet table"
        ) from exc


def read_trajectory(path: str | os.PathLike[str]) -> Trajectory:
    """Read a trajectory table, CSV or Parquet by extension (see the module docstring).

    Quaternions are normalised and made sign-continuous. Extra columns are ignored.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.csv``, ``.parquet`` or ``.pq`` file.

    Returns
    -------
    Trajectory
        With ``source`` set to ``str(path)``.

    Raises
    ------
    DataFileError
        One line ``<path>: row <r>: column '<c>' ...; expected ...`` (or without the row
        for problems with the header or the file as a whole).
    """
    src = str(path)
    fmt = _table_format(path)
    file = Path(path)
    _check_file(file, src, f"a trajectory table with {_COLUMNS}")
    if fmt == "csv":
        columns, n_rows = _read_csv_columns(file, src)
    else:
        frame = _read_parquet(file, src)
        columns, n_rows = _frame_columns(frame, src), len(frame)
    return _trajectory_from_columns(columns, n_rows, src)


def trajectory_from_frame(frame: pd.DataFrame, source: str = "<memory>") -> Trajectory:
    """Build a trajectory from a data frame with the table columns.

    Parameters
    ----------
    frame : pandas.DataFrame
        Columns as in a trajectory file; one row per sample.
    source : str, optional
        Name used in error messages and stored in the result.

    Returns
    -------
    Trajectory

    Raises
    ------
    DataFileError
        As :func:`read_trajectory`, with ``source`` in place of the path.
    """
    return _trajectory_from_columns(_frame_columns(frame, source), len(frame), source)


def trajectory_to_frame(trajectory: Trajectory) -> pd.DataFrame:
    """Lay out a trajectory as a table (the columns of the module docstring).

    Parameters
    ----------
    trajectory : Trajectory
        The data.

    Returns
    -------
    pandas.DataFrame
        Columns ``t, x, y[, z][, qx..qw][, vx..][, gripper][, target_*]``, float64,
        one row per sample.
    """
    n, dim = len(trajectory), trajectory.dim
    data: dict[str, np.ndarray] = {"t": trajectory.t}
    data.update(zip(_POSITION[:dim], trajectory.position.T, strict=True))
    if trajectory.orientation is not None:
        data.update(zip(_QUATERNION, trajectory.orientation.T, strict=True))
    if trajectory.twist is not None:
        names = _TWIST if trajectory.has_orientation else _TWIST[:dim]
        data.update(zip(names, trajectory.twist.T, strict=True))
    if trajectory.gripper is not None:
        data["gripper"] = trajectory.gripper
    target = trajectory.target
    if target is not None:
        data.update(
            (name, np.full(n, value))
            for name, value in zip(_TARGET_POSITION[:dim], target.position, strict=True)
        )
        if target.orientation is not None:
            data.update(
                (name, np.full(n, value))
                for name, value in zip(_TARGET_QUATERNION, target.orientation, strict=True)
            )
    return pd.DataFrame({name: np.array(column, dtype=np.float64) for name, column in data.items()})


def read_table(path: str | os.PathLike[str]) -> pd.DataFrame:
    """Read any table, CSV or Parquet by extension, without interpreting its columns.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.csv``, ``.parquet`` or ``.pq`` file.

    Returns
    -------
    pandas.DataFrame
        The table. From CSV, a column whose cells all parse as numbers is float64; other
        columns hold the cells as strings.

    Raises
    ------
    DataFileError
        If the file is missing, empty, unreadable or malformed.
    """
    src = str(path)
    fmt = _table_format(path)
    file = Path(path)
    _check_file(file, src, "a table")
    if fmt == "parquet":
        return _read_parquet(file, src)
    columns, _ = _read_csv_columns(file, src)
    data: dict[str, np.ndarray] = {}
    for name, column in columns.items():
        try:
            data[name] = column.astype(np.float64)
        except (TypeError, ValueError):
            data[name] = column
    return pd.DataFrame(data)


def _zstd_options(frame: pd.DataFrame) -> dict[str, Any]:
    """Parquet options of ``write_table(..., zstd=True)`` for ``frame``'s columns."""
    floats = [str(c) for c, dtype in frame.dtypes.items() if pd.api.types.is_float_dtype(dtype)]
    others = [str(c) for c in frame.columns if str(c) not in floats]
    return {
        "compression_level": ZSTD_LEVEL,
        "use_byte_stream_split": floats,
        "use_dictionary": others,  # a byte_stream_split column is not dictionary-encoded
    }


def _parquet_bytes(frame: pd.DataFrame, **options: Any) -> Any:
    """The Parquet file of ``frame`` (without the index) in memory, the bytes of ``to_parquet``.

    What ``DataFrame.to_parquet`` does (``pyarrow.Table.from_pandas``, then
    ``pyarrow.parquet.write_table`` with ``options``), into a buffer instead of through a
    file handle, which pyarrow writes in many small pieces: the same bytes in about two
    thirds of the time (a study writes two files per trial). ``options`` as
    ``pyarrow.parquet.write_table`` takes them.
    """
    import pyarrow.parquet as pq

    if frame.attrs:  # ``to_parquet`` keeps them in the schema's metadata
        return frame.to_parquet(None, index=False, **options)
    table = pa.Table.from_pandas(frame, preserve_index=False)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, **options)
    return sink.getvalue()


ZSTD_LEVEL = 3
"""zstd's level for ``write_table(..., zstd=True)`` (levels 1-9 give within 1 % the
same size for step logs; measured with ``benchmarks/log_codecs.py``)."""


def write_table(frame: pd.DataFrame, path: str | os.PathLike[str], zstd: bool = False) -> None:
    """Write a table atomically, CSV or Parquet by extension; without the index.

    Floats in CSV are written with 17 significant digits, so that they read back exactly.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table.
    path : str or os.PathLike
        A ``.csv``, ``.parquet`` or ``.pq`` file; missing directories are created.
    zstd : bool, optional
        Parquet only: compress with zstd (level :data:`ZSTD_LEVEL`) and store the float
        columns in Parquet's ``BYTE_STREAM_SPLIT`` encoding (the bytes of each value by
        position, so that the slowly varying high bytes of a smooth signal compress):
        lossless, about two thirds of the default (snappy) for step logs. Any Parquet
        reader reads it. Default: pandas' default (snappy).

    Raises
    ------
    DataFileError
        If the extension is not supported or the file cannot be written.
    """
    fmt = _table_format(path)
    try:
        with atomic_write(path) as tmp:
            if fmt == "csv":
                frame.to_csv(tmp, index=False, float_format="%.17g", lineterminator="\n")
            elif zstd:
                tmp.write_bytes(_parquet_bytes(frame, compression="zstd", **_zstd_options(frame)))
            else:
                tmp.write_bytes(_parquet_bytes(frame, compression="snappy"))
    except OutputFileError:
        raise
    except OSError as exc:
        raise DataFileError(f"{path}: cannot write ({exc.strerror or exc})") from exc


def write_trajectory(trajectory: Trajectory, path: str | os.PathLike[str]) -> None:
    """Write a trajectory atomically, CSV or Parquet by extension.

    :func:`read_trajectory` reproduces the arrays exactly from either format.

    Parameters
    ----------
    trajectory : Trajectory
        The data.
    path : str or os.PathLike
        A ``.csv``, ``.parquet`` or ``.pq`` file; missing directories are created.

    Raises
    ------
    DataFileError
        If the extension is not supported or the file cannot be written.
    """
    write_table(trajectory_to_frame(trajectory), path)
