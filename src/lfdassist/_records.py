"""Recorded results: the files under ``docs/data/`` that the docs' figures are made of.

A record is a JSON file (``docs/data/README.md`` describes the format)::

    {"format": "lfdassist.record", "version": 1,
     "what": "what was measured", "command": "the command that wrote it",
     "measured": "when and where", "source": "run",
     "table": {"header": ["call", "median"], "rows": [["step", "24.0"], ...]},
     "tables": {"ring": {"header": [...], "rows": [...]}, ...},
     "figures": {"step_3_goals_us": "24.0", ...}}

``table`` (a markdown table, every cell text as the docs print it), ``tables`` (more
tables, by name) and ``figures`` (inline figures by key, text) are all optional, but a
record has at least one table or figure.
``source`` is ``"run"`` when the command wrote the file, else a sentence saying where the
figures come from (for example figures transcribed from an earlier page, whose runs left
no file). :func:`write_record` writes one (the benchmark scripts' ``--record FILE``);
:func:`read_record` reads and checks one.
"""

from __future__ import annotations

import json
import os
import platform
import shlex
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from lfdassist.errors import InvalidInputError
from lfdassist.io import write_text_atomic

__all__ = [
    "FORMAT",
    "Record",
    "duration",
    "folder_bytes",
    "keep_evaluation",
    "machine",
    "read_record",
    "set_sizes",
    "sizes_record",
    "suite_record",
    "timed",
    "write_record",
]

FORMAT = "lfdassist.record"
"""The ``format`` of a record file."""


@dataclass(frozen=True)
class Record:
    """One record file's content.

    Attributes
    ----------
    what : str
        What was measured.
    command : str
        The command that wrote it (or that gave the figures).
    measured : str
        When and on what machine.
    source : str
        ``"run"`` or where the figures come from.
    header : tuple of str
        The table's header (empty: no table).
    rows : tuple of tuple of str
        The table's rows, each as long as ``header``.
    figures : mapping of str to str
        Inline figures by key.
    tables : mapping of str to (header, rows)
        More tables, by name.
    """

    what: str
    command: str
    measured: str
    source: str = "run"
    header: tuple[str, ...] = ()
    rows: tuple[tuple[str, ...], ...] = ()
    figures: Mapping[str, str] = field(default_factory=dict)
    tables: Mapping[str, tuple[tuple[str, ...], tuple[tuple[str, ...], ...]]] = field(
        default_factory=dict
    )

    def table(self, name: str = "") -> tuple[tuple[str, ...], tuple[tuple[str, ...], ...]] | None:
        """The table ``name`` (``""``: the record's ``table``) as (header, rows), or None."""
        if not name:
            return (self.header, self.rows) if self.header else None
        return self.tables.get(name)

    def as_dict(self) -> dict[str, object]:
        """The record as its file holds it."""
        out: dict[str, object] = {
            "format": FORMAT,
            "version": 1,
            "what": self.what,
            "command": self.command,
            "measured": self.measured,
            "source": self.source,
        }
        if self.header:
            out["table"] = {"header": list(self.header), "rows": [list(r) for r in self.rows]}
        if self.tables:
            out["tables"] = {
                k: {"header": list(h), "rows": [list(r) for r in rows]}
                for k, (h, rows) in self.tables.items()
            }
        if self.figures:
            out["figures"] = dict(self.figures)
        return out


def machine() -> str:
    """The running machine in words: date (UTC), CPUs, OS, Python, NumPy, load average."""
    import numpy as np

    load = ", ".join(f"{v:.1f}" for v in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return (
        f"{datetime.now(UTC):%Y-%m-%d}, {os.cpu_count()} CPUs ({platform.machine()}), "
        f"{platform.system()} {platform.release()}, Python {platform.python_version()}, "
        f"NumPy {np.__version__}, load average {load}"
    )


def write_record(
    path: str | os.PathLike[str],
    what: str,
    header: Sequence[str] = (),
    rows: Sequence[Sequence[object]] = (),
    figures: Mapping[str, object] | None = None,
    command: str | None = None,
    measured: str | None = None,
    source: str = "run",
    tables: Mapping[str, tuple[Sequence[str], Sequence[Sequence[object]]]] | None = None,
) -> Record:
    """Write a record file (atomically) and return it.

    Parameters
    ----------
    path : path-like
        The JSON file to write.
    what : str
        What was measured.
    header : sequence of str, optional
        The table's header.
    rows : sequence of sequences, optional
        The table's rows; each cell is written as ``str(cell)``, so format numbers first.
    figures : mapping, optional
        Inline figures by key (``str(value)`` each).
    command : str, optional
        Default: this process's command line.
    measured : str, optional
        Default: :func:`machine`.
    source : str, optional
    tables : mapping of str to (header, rows), optional
        More tables, by name.

    Raises
    ------
    InvalidInputError
        A row whose length is not the header's, or neither a table nor figures.
    """
    record = Record(
        what,
        command if command is not None else " ".join(["python", *sys.argv]),
        measured if measured is not None else machine(),
        source,
        tuple(str(h) for h in header),
        tuple(tuple(str(c) for c in r) for r in rows),
        {str(k): str(v) for k, v in (figures or {}).items()},
        {
            str(k): (tuple(str(c) for c in h), tuple(tuple(str(c) for c in r) for r in rows))
            for k, (h, rows) in (tables or {}).items()
        },
    )
    _check(record, str(path))
    write_text_atomic(path, json.dumps(record.as_dict(), indent=1, ensure_ascii=False) + "\n")
    return record


def _check(record: Record, name: str) -> None:
    if not record.header and not record.figures and not record.tables:
        raise InvalidInputError(f"{name}: a record needs a table or figures")
    named = [("table", (record.header, record.rows))]
    named += [(f"table {k!r}", t) for k, t in record.tables.items()]
    for label, (header, rows) in named:
        for i, row in enumerate(rows):
            if len(row) != len(header):
                raise InvalidInputError(
                    f"{name}: {label} row {i + 1} has {len(row)} cells; expected "
                    f"{len(header)} (the header's)"
                )


def read_record(path: str | os.PathLike[str]) -> Record:
    """Read and check a record file.

    Raises
    ------
    InvalidInputError
        A missing file, not JSON, another format, or a malformed table (the file named).
    """
    name = str(path)
    if not Path(path).is_file():
        raise InvalidInputError(f"{name}: no such record")
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{name}: not JSON ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise InvalidInputError(f"{name}: expected a record with format {FORMAT!r}")
    table = data.get("table") or {}
    tables = data.get("tables") or {}
    figures = data.get("figures") or {}
    if not all(isinstance(x, dict) for x in (table, tables, figures, *tables.values())):
        raise InvalidInputError(f"{name}: 'table', 'tables' and 'figures' must be objects")
    record = Record(
        str(data.get("what", "")),
        str(data.get("command", "")),
        str(data.get("measured", "")),
        str(data.get("source", "")),
        tuple(str(h) for h in table.get("header", [])),
        tuple(tuple(str(c) for c in r) for r in table.get("rows", [])),
        {str(k): str(v) for k, v in figures.items()},
        {
            str(k): (
                tuple(str(h) for h in t.get("header", [])),
                tuple(tuple(str(c) for c in r) for r in t.get("rows", [])),
            )
            for k, t in tables.items()
        },
    )
    _check(record, name)
    return record


EVALUATION_KEYS = ("format", "version", "command", "floor", "bins", "predictors", "sets", "summary")
"""What an evaluation's record keeps of its ``evaluation.json`` (not the curves, the
calibration bins or the movements: the docs show the summary)."""


def keep_evaluation(source: str | os.PathLike[str], target: str | os.PathLike[str]) -> None:
    """Write the part of an ``evaluation.json`` that the docs show (atomically).

    Parameters
    ----------
    source : path-like
        ``evaluation.json`` of ``lfdassist evaluate run``.
    target : path-like
        The record (``docs/data/evaluation/default.json``).

    Raises
    ------
    InvalidInputError
        If ``source`` is not an evaluation.
    """
    path = Path(source)
    if not path.is_file():
        raise InvalidInputError(f"{path}: no such evaluation")
    data = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict) or data.get("format") != "lfdassist.evaluation":
        raise InvalidInputError(f"{path}: expected an evaluation (format 'lfdassist.evaluation')")
    kept = {k: data[k] for k in EVALUATION_KEYS if k in data}
    write_text_atomic(target, json.dumps(kept, indent=1, ensure_ascii=False) + "\n")


def set_sizes(
    folder: str | os.PathLike[str], target: str | os.PathLike[str], command: str | None = None
) -> Record:
    """Record the labelled sets in ``folder``: each set's movements and rows (a table).

    Parameters
    ----------
    folder : path-like
        A folder of set folders (``lfdassist evaluate sets --out``).
    target : path-like
        The record to write.
    command : str, optional
        The command to record (default: this process's).
    """
    from lfdassist.evaluate import read_sets

    sets = read_sets([folder])
    rows = [
        (s.name, len(s.movements), f"{sum(len(m.log) for m in s.movements):,}".replace(",", " "))
        for s in sets
    ]
    return write_record(
        target,
        f"the labelled sets of {Path(folder).name}: movements and rows",
        ("set", "movements", "rows"),
        rows,
        command=command,
    )


def suite_record(
    source: str | os.PathLike[str],
    target: str | os.PathLike[str],
    only: Sequence[str] = (),
    command: str | None = None,
) -> Record:
    """Record the figures of a timing-suite run (``lfdassist bench --json FILE``).

    The table has a row per figure (``figure``, ``unit``, ``median``, ``p99``,
    ``target``) and the figures hold each median by the figure's name
    (``study.throughput.kinematic``), all rounded as the suite prints them (four
    significant digits), so that a page shows the suite's own numbers.

    Parameters
    ----------
    source : path-like
        The suite's JSON (``{"machine": ..., "figures": [...]}``).
    target : path-like
        The record to write.
    only : sequence of str, optional
        Keep the figures whose name starts with one of these prefixes (default: all).
    command : str, optional
        The command to record (default: this process's).

    Raises
    ------
    InvalidInputError
        If ``source`` is not a suite's JSON, or no figure matches ``only``.
    """
    path = Path(source)
    if not path.is_file():
        raise InvalidInputError(f"{path}: no such timing-suite output")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path}: not JSON ({exc.msg}, line {exc.lineno})") from None
    entries = data.get("figures") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not all(
        isinstance(e, dict) and {"name", "unit", "median", "p99"} <= set(e) for e in entries
    ):
        raise InvalidInputError(
            f"{path}: expected the timing suite's JSON (lfdassist bench --json FILE): "
            '{"figures": [{"name", "unit", "median", "p99", ...}]}'
        )
    kept = [e for e in entries if not only or any(str(e["name"]).startswith(p) for p in only)]
    if not kept:
        raise InvalidInputError(f"{path}: no figure starts with {', '.join(only)}")

    def shown(value: object) -> str:
        return "" if value is None else f"{float(str(value)):.4g}"

    rows = [
        (
            str(e["name"]),
            str(e["unit"]),
            shown(e["median"]),
            shown(e["p99"]),
            shown(e.get("target")),
        )
        for e in kept
    ]
    info = data.get("machine") or {}
    versions = info.get("versions") or {}
    measured = (
        f"{info.get('cpu', '?')}, {info.get('cores', '?')} cores, {info.get('platform', '?')}, "
        f"Python {versions.get('python', '?')}, NumPy {versions.get('numpy', '?')}"
        if isinstance(info, dict) and info
        else None
    )
    return write_record(
        target,
        "timing-suite figures (lfdassist bench): medians, p99 (a rate's 1st percentile)",
        ("figure", "unit", "median", "p99", "target"),
        rows,
        figures={r[0]: r[2] for r in rows},
        command=command,
        measured=measured,
    )


def folder_bytes(folder: str | os.PathLike[str]) -> int:
    """The bytes of every file under ``folder`` (``du -sb`` less the directories' own)."""
    return sum(p.stat().st_size for p in Path(folder).rglob("*") if p.is_file())


def sizes_record(
    target: str | os.PathLike[str],
    what: str,
    rows: Sequence[tuple[str, str | os.PathLike[str]]],
    command: str | None = None,
) -> Record:
    """Record the size of study folders: a row per folder, the whole and its ``logs/``.

    The cells read ``64 MB`` (MB = 10^6 bytes; one decimal under 10 MB); the figures hold
    each row's ``LABEL`` and ``LABEL.logs``.

    Parameters
    ----------
    target : path-like
        The record to write.
    what : str
    rows : sequence of (label, folder)
    command : str, optional
        The command to record (default: this process's).

    Raises
    ------
    InvalidInputError
        A folder that does not exist, or no row.
    """
    if not rows:
        raise InvalidInputError(f"{target}: expected at least one folder")

    def mb(n: int) -> str:
        return f"{n / 1e6:.1f} MB" if n < 10e6 else f"{n / 1e6:.0f} MB"

    table, figures = [], {}
    for label, folder in rows:
        if not Path(folder).is_dir():
            raise InvalidInputError(f"{folder}: no such folder ({label})")
        whole = mb(folder_bytes(folder))
        logs = mb(folder_bytes(Path(folder) / "logs")) if (Path(folder) / "logs").is_dir() else ""
        table.append((label, whole, logs))
        figures[label], figures[f"{label}.logs"] = whole, logs
    return write_record(
        target, what, ("folder", "outputs", "logs"), table, figures=figures, command=command
    )


def timed(record: str | os.PathLike[str], what: str, command: Sequence[str]) -> int:
    """Run ``command`` and record its wall and CPU time (``figures``: ``wall``, ``cpu``).

    The figures read ``2 min 19 s`` (or ``8.7 s`` under a minute); the CPU time is that of
    the command and its children (user and system).

    Returns
    -------
    int
        The command's exit code; nothing is recorded unless it is 0.
    """
    import resource
    import subprocess
    import time

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    code = subprocess.call(list(command))
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if code == 0:
        write_record(
            record,
            what,
            figures={"wall": duration(wall), "cpu": duration(cpu)},
            command=" ".join(command),
        )
    return code


def duration(seconds: float) -> str:
    """``8.7 s`` under a minute, else ``2 min 19 s``."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, rest = divmod(round(seconds), 60)
    return f"{minutes} min {rest} s"


def main(argv: Sequence[str] | None = None) -> int:
    """Write a record: ``python -m lfdassist._records ACTION ...``.

    ``evaluation SRC DST``, ``sets DIR DST``, ``suite SRC DST [--only PREFIX...]``,
    ``sizes DST WHAT --row LABEL FOLDER...`` or ``time RECORD WHAT CMD...``; returns the
    exit code (2: bad input). The records made of studies are
    :mod:`lfdassist.study._study_records`'s.
    """
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m lfdassist._records", description="Write the records under docs/data."
    )
    sub = parser.add_subparsers(dest="action", required=True)
    keep = sub.add_parser("evaluation", help="keep the summary of an evaluation.json")
    keep.add_argument("source", help="evaluation.json of lfdassist evaluate run")
    keep.add_argument("target", help="the record to write")
    sizes = sub.add_parser("sets", help="record each labelled set's movements and rows")
    sizes.add_argument("folder", help="a folder of set folders (lfdassist evaluate sets --out)")
    sizes.add_argument("target", help="the record to write")
    suite = sub.add_parser("suite", help="record the figures of lfdassist bench --json FILE")
    suite.add_argument("source", help="the timing suite's JSON (lfdassist bench --json FILE)")
    suite.add_argument("target", help="the record to write")
    suite.add_argument("--only", nargs="+", default=[], help="keep figures with these prefixes")
    size = sub.add_parser("sizes", help="record the size of folders and of their logs/")
    size.add_argument("target", help="the record to write")
    size.add_argument("what", help="what the folders are, in words")
    size.add_argument(
        "--row", nargs=2, action="append", default=[], metavar=("LABEL", "FOLDER"),
        help="a row: its label and a folder",
    )  # fmt: skip
    run = sub.add_parser("time", help="run a command and record its wall and CPU time")
    run.add_argument("record", help="the record to write")
    run.add_argument("what", help="what the command does, in words")
    run.add_argument("command", nargs=argparse.REMAINDER, help="the command and its arguments")
    args = parser.parse_args(argv)
    given = list(sys.argv[1:] if argv is None else argv)
    command = "python -m lfdassist._records " + shlex.join(given)
    try:
        if args.action == "evaluation":
            keep_evaluation(args.source, args.target)
            return 0
        if args.action == "sets":
            set_sizes(args.folder, args.target, command)
            return 0
        if args.action == "suite":
            suite_record(args.source, args.target, args.only, command)
            return 0
        if args.action == "sizes":
            sizes_record(args.target, args.what, [(n, f) for n, f in args.row], command)
            return 0
        if not args.command:
            raise InvalidInputError("time: expected a command after RECORD WHAT")
        return timed(args.record, args.what, args.command)
    except InvalidInputError as exc:
        print(f"lfdassist: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
