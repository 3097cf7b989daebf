"""Docs that stay true: the results in markdown files, generated from a finished study.

A markdown file marks each generated part with a pair of HTML comments (invisible in the
rendered page)::

    <!-- generated: NAME ARG... -->
    ...
    <!-- end generated -->

A block (the markers on lines of their own) holds a table; an inline part (both markers
on one line) holds a number or a range of numbers within a sentence. :func:`render_docs`
rewrites what lies between the markers from the study folder's stable outputs
(``study.json`` and ``summary.csv``, never ``report.md``), and ``python -m
lfdassist.study._docs STUDY FILE...`` (``make docs``) writes the files, atomically;
``--check`` only compares and names each part that is stale (exit 1).

The parts (``METHOD``: a study method such as ``dmp``; ``POPULATION``: a population;
``COLUMN``: a column of ``summary.csv``):

- ``results``: per population and method, the time, the time of the successful trials,
  the success (and liquid-lost) rate, the inputs and the mode switches of the successful
  trials and the angle (:data:`RESULTS`: the users' means, as Table I);
- ``brief``: one row per method, a column per population: time and success;
- ``settings``: the study in words (backend, seed, number of trials);
- ``range COLUMN METHOD``: the lowest and highest value over the populations, ``a-b``;
- ``value COLUMN METHOD POPULATION``: one value.

A ``COLUMN`` is a measure's name (``time``, ``inputs_success``, ...: the users' means
that Table I of ``report.md`` and the console show) or a column of ``summary.csv`` with
a rounding rule. Every figure is rounded as :func:`lfdassist.study._measures.shown`
rounds it, inline and in tables alike, so the docs show the report's figures; rates and
shares print as percentages without the sign.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from lfdassist.errors import InvalidInputError, LfdassistError
from lfdassist.io import write_text_atomic
from lfdassist.study._measures import DECIMALS, MEASURES, PERCENT, method_label, shown

__all__ = ["PARTS", "StudyNumbers", "main", "render_docs", "stale_parts"]

BEGIN = re.compile(r"<!-- generated: (?P<spec>[^>]*?) -->")
END = "<!-- end generated -->"

MISSING = "\u2013"
"""What the docs print for a value that does not exist (an en dash)."""

RESULTS = (
    "time",
    "time_success",
    "success_rate",
    "inputs_success",
    "angle",
    "mode_switches_success",
)
"""The measures of the ``results`` table (:data:`lfdassist.study._measures.MEASURES`)."""

REQUIRED = {"population", "method", "liquid_lost_rate", *(MEASURES[n].column for n in RESULTS)}
"""The columns of ``summary.csv`` the parts need."""


@dataclass(frozen=True)
class StudyNumbers:
    """What the generated parts are made of: a finished study's settings and summary.

    Attributes
    ----------
    folder : pathlib.Path
    settings : dict
        ``study.json``.
    summary : pandas.DataFrame
        ``summary.csv``: one row per population and method.
    """

    folder: Path
    settings: dict[str, object]
    summary: pd.DataFrame

    @classmethod
    def read(cls, folder: str | os.PathLike[str]) -> StudyNumbers:
        """Read a finished study folder (``make study``'s ``study-results``).

        Raises
        ------
        InvalidInputError
            If the folder has no ``study.json`` or ``summary.csv`` (not a finished
            study), or the summary lacks the columns the parts need.
        """
        base = Path(folder)
        paths = [base / "study.json", base / "summary.csv"]
        for path in paths:
            if not path.is_file():
                raise InvalidInputError(
                    f"{path}: missing; expected a finished study folder (run `make study`)"
                )
        settings = json.loads(paths[0].read_text(encoding="utf-8"))
        summary = pd.read_csv(paths[1])
        missing = REQUIRED - set(summary.columns)
        if missing:
            raise InvalidInputError(f"{paths[1]}: no column {', '.join(sorted(missing))}")
        return cls(base, settings, summary)

    def order(self, key: str, column: str) -> list[str]:
        """The study's methods or populations in its own order (``study.json``)."""
        listed = self.settings.get(key)
        present = list(dict.fromkeys(self.summary[column].astype(str)))
        if isinstance(listed, list):
            return [str(v) for v in listed if str(v) in present]
        return present

    def row(self, method: str, population: str, where: str) -> pd.Series:
        """The summary row of ``method`` in ``population``."""
        s = self.summary
        rows = s[(s["method"] == method) & (s["population"] == population)]
        if len(rows) != 1:
            raise InvalidInputError(
                f"{where}: the study in {self.folder} has no {method!r} row for population "
                f"{population!r}"
            )
        return rows.iloc[0]


def _number(value: float, column: str) -> str:
    """``value`` of ``column`` (or of a measure) as the docs print it (or :data:`MISSING`)."""
    if not math.isfinite(value):
        return MISSING
    return shown(value, column)


def _success(row: pd.Series) -> str:
    """``57 %``, ``57 % (7 % liquid lost)`` or ``0 % (liquid lost)``."""
    text = f"{_number(row['success_rate'], 'success_rate')} %"
    lost = float(row["liquid_lost_rate"])
    if math.isfinite(lost) and lost > 0:
        share = _number(lost, "liquid_lost_rate")
        text += " (liquid lost)" if lost >= 1 else f" ({share} % liquid lost)"
    return text


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def _results(numbers: StudyNumbers, args: list[str], where: str) -> str:
    _arity(args, 0, "results", where)
    header = ("population", "method", *(MEASURES[n].label for n in RESULTS))
    rows = []
    for population in numbers.order("populations", "population"):
        for method in numbers.order("methods", "method"):
            r = numbers.row(method, population, where)
            cells = [population, method_label(method)]
            for name in RESULTS:
                value = float(r[MEASURES[name].column])
                cells.append(_success(r) if name == "success_rate" else _number(value, name))
            rows.append(cells)
    return _table(header, rows)


def _brief(numbers: StudyNumbers, args: list[str], where: str) -> str:
    _arity(args, 0, "brief", where)
    populations = numbers.order("populations", "population")
    rows = []
    for method in numbers.order("methods", "method"):
        cells = [method_label(method)]
        for population in populations:
            r = numbers.row(method, population, where)
            cells.append(f"{_number(float(r[MEASURES['time'].column]), 'time')} s, {_success(r)}")
        rows.append(cells)
    return _table(["method", *(f"population {p}" for p in populations)], rows)


def _settings(numbers: StudyNumbers, args: list[str], where: str) -> str:
    _arity(args, 0, "settings", where)
    s = numbers.settings
    methods, populations = (
        numbers.order("methods", "method"),
        numbers.order("populations", "population"),
    )
    users, trials = int(str(s.get("users", 0))), int(str(s.get("trials", 0)))
    total = users * trials * len(methods) * len(populations)
    return (
        f"{s.get('backend', '?')} backend, seed {s.get('seed', '?')}, "
        f"{len(populations)} populations x {users} users x {trials} trials x "
        f"{len(methods)} methods = {total} trials"
    )


def _column(numbers: StudyNumbers, column: str, where: str) -> str:
    """The ``summary.csv`` column of a part's ``COLUMN`` (a measure's name or a column)."""
    name = MEASURES[column].column if column in MEASURES else column
    if name not in numbers.summary.columns or name not in (*DECIMALS, *PERCENT):
        raise InvalidInputError(f"{where}: unknown column {column!r} of summary.csv")
    return name


def _range(numbers: StudyNumbers, args: list[str], where: str) -> str:
    _arity(args, 2, "range COLUMN METHOD", where)
    column, method = _column(numbers, args[0], where), args[1]
    values = [
        float(numbers.row(method, p, where)[column])
        for p in numbers.order("populations", "population")
    ]
    finite = [v for v in values if math.isfinite(v)]
    if not finite:
        return MISSING
    low, high = (_number(v, column) for v in (min(finite), max(finite)))
    return low if low == high else f"{low}-{high}"


def _value(numbers: StudyNumbers, args: list[str], where: str) -> str:
    _arity(args, 3, "value COLUMN METHOD POPULATION", where)
    column = _column(numbers, args[0], where)
    return _number(float(numbers.row(args[1], args[2], where)[column]), column)


def _arity(args: list[str], n: int, usage: str, where: str) -> None:
    if len(args) != n:
        raise InvalidInputError(f"{where}: expected <!-- generated: {usage} -->")


PARTS: dict[str, Callable[[StudyNumbers, list[str], str], str]] = {
    "results": _results,
    "brief": _brief,
    "settings": _settings,
    "range": _range,
    "value": _value,
}
"""The generated parts by name (the first word of the marker)."""


@dataclass(frozen=True)
class _Part:
    spec: str
    line: int
    start: int  # index of the first character between the markers
    end: int  # index of the end marker
    block: bool


def _parts(text: str, name: str) -> list[_Part]:
    """The generated parts of a markdown text, checked: every begin has its end."""
    parts = []
    pos = 0
    while (m := BEGIN.search(text, pos)) is not None:
        line = text.count("\n", 0, m.start()) + 1
        end = text.find(END, m.end())
        nested = BEGIN.search(text, m.end())
        if end < 0 or (nested is not None and nested.start() < end):
            raise InvalidInputError(f"{name}:{line}: <!-- generated: ... --> without {END}")
        block = text[m.end() : m.end() + 1] == "\n"
        parts.append(_Part(m.group("spec").strip(), line, m.end(), end, block))
        pos = end + len(END)
    if text.find(END, pos) >= 0:
        line = text.count("\n", 0, text.find(END, pos)) + 1
        raise InvalidInputError(f"{name}:{line}: {END} without its <!-- generated: ... -->")
    return parts


def _render(part: _Part, numbers: StudyNumbers, name: str) -> str:
    where = f"{name}:{part.line}"
    words = part.spec.split()
    if not words or words[0] not in PARTS:
        raise InvalidInputError(
            f"{where}: unknown generated part {part.spec!r}; expected one of {', '.join(PARTS)}"
        )
    content = PARTS[words[0]](numbers, words[1:], where)
    return f"\n{content}\n" if part.block else content


def render_docs(text: str, numbers: StudyNumbers, name: str = "<text>") -> str:
    """``text`` with every generated part rewritten from ``numbers``.

    Parameters
    ----------
    text : str
        A markdown file's content.
    numbers : StudyNumbers
    name : str, optional
        The file's name, for the errors.

    Raises
    ------
    InvalidInputError
        A marker without its end, an unknown part, or a part the study cannot fill
        (named with the file and line).
    """
    out, pos = [], 0
    for part in _parts(text, name):
        out += [text[pos : part.start], _render(part, numbers, name)]
        pos = part.end
    out.append(text[pos:])
    return "".join(out)


def stale_parts(text: str, numbers: StudyNumbers, name: str = "<text>") -> list[str]:
    """``FILE:LINE: NAME`` of each generated part of ``text`` that differs from ``numbers``."""
    stale = []
    for part in _parts(text, name):
        if text[part.start : part.end] != _render(part, numbers, name):
            stale.append(f"{name}:{part.line}: {part.spec}")
    return stale


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m lfdassist.study._docs STUDY FILE... [--check]``; the exit code."""
    parser = argparse.ArgumentParser(
        prog="python -m lfdassist.study._docs",
        description="Rewrite the generated results in markdown files from a finished study.",
    )
    parser.add_argument("study", help="a finished study folder (make study: study-results)")
    parser.add_argument("files", nargs="+", help="markdown files with generated parts")
    parser.add_argument(
        "--check", action="store_true", help="write nothing; exit 1 if a part is stale"
    )
    args = parser.parse_args(argv)
    try:
        numbers = StudyNumbers.read(args.study)
        stale: list[str] = []
        for name in args.files:
            path = Path(name)
            if not path.is_file():
                raise InvalidInputError(f"{path}: no such markdown file")
            text = path.read_text(encoding="utf-8")
            if args.check:
                stale += stale_parts(text, numbers, name)
                continue
            new = render_docs(text, numbers, name)
            if new != text:
                write_text_atomic(path, new)
                print(f"{name}: generated parts rewritten from {args.study}")
    except LfdassistError as exc:
        print(f"lfdassist: error: {exc}", file=sys.stderr)
        return 2
    for line in stale:
        print(f"{line}: stale; run `make docs`", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
