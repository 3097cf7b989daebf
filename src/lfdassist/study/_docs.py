"""Docs that stay true: the results in markdown files, generated from recorded runs.

A markdown file marks each generated part with a pair of HTML comments (invisible in the
rendered page)::

    <!-- generated: NAME ARG... -->
    ...
    <!-- end generated -->

A block (the markers on lines of their own) holds a table; an inline part (both markers
on one line) holds a number or a range of numbers within a sentence. :func:`render_docs`
rewrites what lies between the markers from recorded runs: a study folder's stable outputs
(``study.json`` and ``summary.csv``, never ``report.md``) and the record files under a
data folder (``docs/data/``: :mod:`lfdassist._records`, and the summaries of ``lfdassist
evaluate run``). ``python -m lfdassist.study._docs STUDY FILE... --data DIR`` (``make
docs``) writes the files, atomically, and redraws the images made from a record
(``--images DIR``); ``--check`` only compares and names each part that is stale (exit 1).

The study's parts (``METHOD``: a study method such as ``dmp``; ``POPULATION``: a
population; ``COLUMN``: a column of ``summary.csv``):

- ``results``: per population and method, the time, the time of the successful trials,
  the success (and liquid-lost) rate, the inputs and the mode switches of the successful
  trials and the angle (:data:`RESULTS`: the users' means, as Table I);
- ``brief``: one row per method, a column per population: time and success;
- ``settings``: the study in words (backend, seed, number of trials);
- ``range COLUMN METHOD``: the lowest and highest value over the populations, ``a-b``;
- ``value COLUMN METHOD POPULATION``: one value (``COLUMN`` may be a sum of columns
  with one rounding rule, ``check_s+look_s+pause_s``);
- ``ratio COLUMN A B``: ``A``'s value over ``B``'s (the users' means), the lowest and
  highest over the populations, two decimals (``ratio time direct dmp``: the speed-up);
- ``less COLUMN A B``: by how many percent ``A``'s value is below ``B``'s, ``100 (1 -
  A / B)``, the lowest and highest over the populations, no decimals;
- ``failed METHOD POPULATION``: the method's failed trials, ``4 of 30``;
- ``stat POPULATION TEST p|w|min-p``: the Friedman p-value (as the report prints it: two
  significant digits, or ``< 0.001``), Kendall's W (two decimals) or the smallest
  p-value the test can reach of a test of
  ``stats.json`` (``time``, ``inputs``, ``angle``, ``time_success``; ``order``: the
  order effect);
- ``stat POPULATION TEST conover A B``, ``diff A B``, ``diff-ci A B``: for the pair of
  methods, the Conover p-value, the mean paired difference ``A - B`` and its 95 %
  interval ``[low, high]`` (by the measure's rule).

A ``COLUMN`` is a measure's name (``time``, ``inputs_success``, ...: the users' means
that Table I of ``report.md`` and the console show) or a column of ``summary.csv`` with
a rounding rule. Every figure is rounded as :func:`lfdassist.study._measures.shown`
rounds it, inline and in tables alike, so the docs show the report's figures; rates and
shares print as percentages without the sign.

Each of these takes another study than the default where its name is followed by
``@FOLDER``, a study folder of the data folder (``study.json``, ``summary.csv`` and
``stats.json``): ``value@study-variants/clear time dmp people``.

The records' parts (``FILE``: a path relative to the data folder):

- ``table FILE [NAME]``: a record's table (or its table ``NAME``), as recorded;
- ``cell FILE NAME ROW COLUMN``: one cell of a record's table ``NAME`` (``-``: its
  ``table``): ``ROW`` is the text of the row's first cell (or ``#N``, the ``N``-th row),
  ``COLUMN`` a header's text (or ``#N``); an argument with spaces is quoted (``"a b"``);
- ``figure FILE KEY``: one of a record's figures;
- ``about FILE``: where a record's figures come from: for a run, its command and its
  ``measured`` (date, machine, load), else its ``source``;
- ``measured FILE``: a record's ``measured`` alone (a page that names the command itself);
- ``evaluation FILE``: the summary table of an evaluation (``evaluation.json`` of
  ``lfdassist evaluate run``, or the part of it that ``record-evaluation`` keeps), as
  ``evaluation.md`` shows it;
- ``eval-range FILE METRIC PREDICTOR SETS DECIMALS``: the lowest and highest ``METRIC``
  of ``PREDICTOR`` over the sets matching the pattern ``SETS`` (``fnmatch``: ``sim-*``),
  ``a-b`` with ``DECIMALS`` decimals;
- ``eval-below FILE METRIC A B SETS``: on how many of those sets ``A``'s ``METRIC`` is
  below ``B``'s, ``n of the m``;
- ``eval-sets FILE SETS``: how many sets match.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import math
import os
import re
import shlex
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from lfdassist._atomic import atomic_write
from lfdassist._records import Record, read_record
from lfdassist.errors import InvalidInputError, LfdassistError
from lfdassist.io import write_text_atomic
from lfdassist.study._measures import DECIMALS, MEASURES, PERCENT, method_label, shown

__all__ = [
    "PARTS",
    "Sources",
    "StudyNumbers",
    "main",
    "render_docs",
    "render_images",
    "stale_parts",
    "study_cell",
]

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
    stats : dict
        ``stats.json`` (empty where the folder has none): per population the tests, the
        verdicts and the order effect.
    """

    folder: Path
    settings: dict[str, object]
    summary: pd.DataFrame
    stats: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def read(cls, folder: str | os.PathLike[str]) -> StudyNumbers:
        """Read a finished study folder (``make study``'s ``study-results``).

        ``stats.json`` is read where it is there (the ``stat`` parts need it).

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
        stats_path = base / "stats.json"
        stats = json.loads(stats_path.read_text(encoding="utf-8")) if stats_path.is_file() else {}
        if not isinstance(stats, dict):
            raise InvalidInputError(f"{stats_path}: expected an object of populations")
        return cls(base, settings, summary, stats)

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


def _line(cells: Sequence[str]) -> str:
    """A markdown table's line: ``| a | b |``, an empty cell as ``| |``."""
    return "|" + "|".join(f" {c} " if c else " " for c in cells) + "|"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = [_line(header), _line(["---"] * len(header))]
    lines += [_line(r) for r in rows]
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
    columns = [_column(numbers, c, where) for c in args[0].split("+")]
    rules = {_number(1.0 / 3.0, c) for c in columns}
    if len(rules) > 1:
        raise InvalidInputError(
            f"{where}: {args[0]!r}: a sum of columns with different rounding rules"
        )
    row = numbers.row(args[1], args[2], where)
    return _number(sum(float(row[c]) for c in columns), columns[0])


def _less(numbers: StudyNumbers, args: list[str], where: str) -> str:
    _arity(args, 3, "less COLUMN A B", where)
    shares = [100.0 * (1.0 - r) for r in _ratios(numbers, args, where)]
    return _span(shares, 0)


def _span(values: list[float], decimals: int) -> str:
    """``low-high`` of ``values`` at ``decimals``; one figure where both print the same.

    :data:`MISSING` for no values.
    """
    if not values:
        return MISSING
    low, high = (f"{v:.{decimals}f}" for v in (min(values), max(values)))
    return low if low == high else f"{low}-{high}"


def _failed(numbers: StudyNumbers, args: list[str], where: str) -> str:
    _arity(args, 2, "failed METHOD POPULATION", where)
    row = numbers.row(args[0], args[1], where)
    trials, successes = int(row["n_trials"]), int(row["n_success"])
    return f"{trials - successes} of {trials}"


FIELD = re.compile(r"\{(?P<method>[^{}:]+):(?P<column>[^{}:]+)(?::(?P<decimals>\d))?\}")
"""A field of a cell template: ``{METHOD:COLUMN}`` or ``{METHOD:COLUMN:DECIMALS}``."""


def study_cell(numbers: StudyNumbers, template: str, population: str, where: str) -> str:
    """A table cell of a study's figures: ``template`` with each ``{METHOD:COLUMN}`` filled.

    ``COLUMN`` is a measure's name or a column of ``summary.csv`` with a rounding rule (as
    the parts take them), or ``success`` (the success rate with its sign and the share of
    liquid lost, as the ``results`` table shows it); each is rounded as the report
    rounds it, or to ``DECIMALS`` decimals (a share in %: ``{dmp:away_share:1}``, 3.3).
    ``{population}`` is the population's name.

    Parameters
    ----------
    numbers : StudyNumbers
    template : str
        ``{dmp:time} s, {dmp:success}``.
    population : str
    where : str
        Where the template comes from, for the errors.

    Returns
    -------
    str
        The cell; empty where the study did not run a method the template names.

    Raises
    ------
    InvalidInputError
        An unknown column, or a population the study did not run.
    """
    if population not in numbers.order("populations", "population"):
        raise InvalidInputError(
            f"{where}: the study in {numbers.folder} has no population {population!r}"
        )
    methods = numbers.order("methods", "method")
    template = template.replace("{population}", population)
    fields = list(FIELD.finditer(template))
    if any(f.group("method") not in methods for f in fields):
        return ""

    def fill(match: re.Match[str]) -> str:
        row = numbers.row(match.group("method"), population, where)
        if match.group("column") == "success":
            return _success(row)
        column = _column(numbers, match.group("column"), where)
        value = float(row[column])
        if match.group("decimals") is None or not math.isfinite(value):
            return _number(value, column)
        scale = 100.0 if column in PERCENT else 1.0
        return f"{scale * value:.{int(match.group('decimals'))}f}"

    return FIELD.sub(fill, template)


STAT_TESTS = {"time": "time", "inputs": "inputs_success", "angle": "angle"}
"""The tests of ``stats.json`` by name, and the measure whose rule rounds their
differences (``time_success`` and ``order``, the order effect, are times too)."""


def _p(value: float) -> str:
    """A p-value as the report prints it: two significant digits, or ``< 0.001``."""
    from lfdassist.study._report import _p as report_p

    return report_p(value)


def _pair(result: dict[str, Any], field_: str, a: str, b: str, where: str) -> tuple[Any, bool]:
    """``result[field_]`` of the pair ``a vs b`` and whether it is stored as ``b vs a``."""
    pairs = result.get(field_) or {}
    if f"{a} vs {b}" in pairs:
        return pairs[f"{a} vs {b}"], False
    if f"{b} vs {a}" in pairs:
        return pairs[f"{b} vs {a}"], True
    raise InvalidInputError(
        f"{where}: no pair {a} vs {b} in {field_}; the test has {', '.join(pairs) or 'none'}"
    )


def _stat(numbers: StudyNumbers, args: list[str], where: str) -> str:
    usage = "stat POPULATION TEST p|w|min-p|conover A B|diff A B|diff-ci A B"
    if len(args) not in (3, 5):
        raise InvalidInputError(f"{where}: expected <!-- generated: {usage} -->")
    population, test, what = args[0], args[1], args[2]
    if not numbers.stats:
        raise InvalidInputError(f"{where}: the study in {numbers.folder} has no stats.json")
    if population not in numbers.stats:
        raise InvalidInputError(
            f"{where}: stats.json has no population {population!r}; it has "
            f"{', '.join(numbers.stats)}"
        )
    block = numbers.stats[population]
    result = (
        block.get("order_effect") if test == "order" else (block.get("statistics") or {}).get(test)
    )
    if not isinstance(result, dict):
        known = ", ".join([*(block.get("statistics") or {}), "order"])
        raise InvalidInputError(f"{where}: no test {test!r} for {population!r}; expected {known}")
    pair = what in ("conover", "diff", "diff-ci")
    kinds = ("p", "w", "min-p", "conover", "diff", "diff-ci")
    if len(args) != (5 if pair else 3) or what not in kinds:
        raise InvalidInputError(f"{where}: expected <!-- generated: {usage} -->")
    if what == "p":
        return _p(float(result["friedman_p"]))
    if what == "w":
        return f"{float(result['kendall_w']):.2f}"
    if what == "min-p":
        return _p(float(result["friedman_min_p"]))
    if what == "conover":
        value, _ = _pair(result, "conover_p", args[3], args[4], where)
        return _p(float(value))
    (mean, low, high), flipped = _pair(result, "mean_difference", args[3], args[4], where)
    if flipped:
        mean, low, high = -mean, -high, -low
    measure = STAT_TESTS.get(test, "time")
    if what == "diff":
        return _number(float(mean), measure)
    return f"[{_number(float(low), measure)}, {_number(float(high), measure)}]"


def _ratio(numbers: StudyNumbers, args: list[str], where: str) -> str:
    _arity(args, 3, "ratio COLUMN A B", where)
    return _span(_ratios(numbers, args, where), 2)


def _ratios(numbers: StudyNumbers, args: list[str], where: str) -> list[float]:
    """``A / B`` of the column ``args[0]`` in each population, where both are finite, B not 0."""
    column = _column(numbers, args[0], where)
    ratios = []
    for population in numbers.order("populations", "population"):
        a = float(numbers.row(args[1], population, where)[column])
        b = float(numbers.row(args[2], population, where)[column])
        if math.isfinite(a) and math.isfinite(b) and b != 0:
            ratios.append(a / b)
    return ratios


def _arity(args: list[str], n: int, usage: str, where: str) -> None:
    if len(args) != n:
        raise InvalidInputError(f"{where}: expected <!-- generated: {usage} -->")


@dataclass(frozen=True)
class Sources:
    """What the generated parts are made of: a study and a folder of records.

    Attributes
    ----------
    study : StudyNumbers or None
        The study of the study's parts (None: a page that has none).
    data : pathlib.Path or None
        The folder the records' ``FILE`` arguments are relative to (``docs/data``).
    """

    study: StudyNumbers | None = None
    data: Path | None = None
    _cache: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def numbers(self, where: str) -> StudyNumbers:
        """The study, or an error naming the part that needs one."""
        if self.study is None:
            raise InvalidInputError(f"{where}: a study's part, but no study was given")
        return self.study

    def path(self, name: str, where: str) -> Path:
        """A record's path, checked to lie in the data folder."""
        if self.data is None:
            raise InvalidInputError(f"{where}: a record's part, but no data folder was given")
        path = self.data / name
        if Path(name).is_absolute() or ".." in Path(name).parts:
            raise InvalidInputError(f"{where}: record {name!r}: expected a path inside {self.data}")
        return path

    def other_study(self, name: str, where: str) -> Sources:
        """Sources whose study is the study folder ``name`` of the data folder."""
        key = f"study:{name}"
        if key not in self._cache:
            path = self.path(name, where)
            try:
                self._cache[key] = Sources(StudyNumbers.read(path), self.data)
            except InvalidInputError as exc:
                raise InvalidInputError(f"{where}: {exc}") from None
        other: Sources = self._cache[key]
        return other

    def record(self, name: str, where: str) -> Record:
        """The record file ``name`` (read once)."""
        key = f"record:{name}"
        if key not in self._cache:
            path = self.path(name, where)
            try:
                self._cache[key] = read_record(path)
            except InvalidInputError as exc:
                raise InvalidInputError(f"{where}: {exc}") from None
        record: Record = self._cache[key]
        return record

    def evaluation(self, name: str, where: str) -> pd.DataFrame:
        """The summary rows of an evaluation file (``evaluation.json``'s ``summary``)."""
        key = f"evaluation:{name}"
        if key not in self._cache:
            path = self.path(name, where)
            if not path.is_file():
                raise InvalidInputError(f"{where}: {path}: no such evaluation")
            data = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(data, dict) or data.get("format") != "lfdassist.evaluation":
                raise InvalidInputError(
                    f"{where}: {path}: expected an evaluation (format 'lfdassist.evaluation')"
                )
            rows = [
                {k: (math.nan if v is None else v) for k, v in r.items()} for r in data["summary"]
            ]
            self._cache[key] = pd.DataFrame(rows)
        frame: pd.DataFrame = self._cache[key]
        return frame


def _of_study(
    part: Callable[[StudyNumbers, list[str], str], str],
) -> Callable[[Sources, list[str], str], str]:
    def run(sources: Sources, args: list[str], where: str) -> str:
        return part(sources.numbers(where), args, where)

    return run


STUDY_PARTS = ("results", "brief", "settings", "range", "value", "ratio", "less", "failed", "stat")
"""The study's parts; ``PART@FOLDER`` takes another study's (a folder of the data)."""


def _record_table(sources: Sources, args: list[str], where: str) -> str:
    if len(args) not in (1, 2):
        raise InvalidInputError(f"{where}: expected <!-- generated: table FILE [NAME] -->")
    record = sources.record(args[0], where)
    table = record.table(args[1] if len(args) == 2 else "")
    if table is None:
        which = f"no table {args[1]!r}" if len(args) == 2 else "no table"
        raise InvalidInputError(f"{where}: record {args[0]!r} has {which}")
    return _table(*table)


def _index(key: str, names: Sequence[str], what: str, where: str) -> int:
    """The 0-based index of ``key`` (a name of ``names``, or ``#N``) in ``names``."""
    if re.fullmatch(r"#\d+", key):
        n = int(key[1:])
        if not 1 <= n <= len(names):
            raise InvalidInputError(f"{where}: {what} {key}: the table has {len(names)} {what}s")
        return n - 1
    found = [i for i, name in enumerate(names) if name == key]
    if len(found) != 1:
        which = "no" if not found else f"{len(found)} (use #N)"
        raise InvalidInputError(f"{where}: {which} {what} {key!r}")
    return found[0]


def _record_cell(sources: Sources, args: list[str], where: str) -> str:
    _arity(args, 4, "cell FILE NAME ROW COLUMN", where)
    record = sources.record(args[0], where)
    table = record.table("" if args[1] == "-" else args[1])
    if table is None:
        raise InvalidInputError(f"{where}: record {args[0]!r} has no table {args[1]!r}")
    header, rows = table
    row = rows[_index(args[2], [r[0] if r else "" for r in rows], "row", where)]
    return row[_index(args[3], header, "column", where)]


def _record_figure(sources: Sources, args: list[str], where: str) -> str:
    _arity(args, 2, "figure FILE KEY", where)
    record = sources.record(args[0], where)
    if args[1] not in record.figures:
        known = ", ".join(record.figures) or "none"
        raise InvalidInputError(
            f"{where}: record {args[0]!r} has no figure {args[1]!r}; it has {known}"
        )
    return record.figures[args[1]]


def _record_about(sources: Sources, args: list[str], where: str) -> str:
    _arity(args, 1, "about FILE", where)
    record = sources.record(args[0], where)
    if record.source != "run":
        return record.source
    return f"`{record.command}`, {record.measured}"


def _record_measured(sources: Sources, args: list[str], where: str) -> str:
    _arity(args, 1, "measured FILE", where)
    return sources.record(args[0], where).measured


def _evaluation(sources: Sources, args: list[str], where: str) -> str:
    from lfdassist.evaluate import summary_table

    _arity(args, 1, "evaluation FILE", where)
    return summary_table(sources.evaluation(args[0], where))


def _eval_metric(frame: pd.DataFrame, metric: str, where: str) -> None:
    if metric not in frame.columns or metric in ("set", "predictor"):
        known = ", ".join(c for c in frame.columns if c not in ("set", "predictor"))
        raise InvalidInputError(f"{where}: unknown metric {metric!r}; expected one of {known}")


def _eval_rows(frame: pd.DataFrame, predictor: str, sets: str, where: str) -> pd.DataFrame:
    matches = frame["set"].astype(str).map(lambda n: fnmatch.fnmatchcase(n, sets))
    chosen = frame[(frame["predictor"] == predictor) & matches.astype(bool)]
    if chosen.empty:
        raise InvalidInputError(
            f"{where}: the evaluation has no {predictor!r} rows on sets matching {sets!r}"
        )
    return chosen


def _eval_range(sources: Sources, args: list[str], where: str) -> str:
    _arity(args, 5, "eval-range FILE METRIC PREDICTOR SETS DECIMALS", where)
    frame = sources.evaluation(args[0], where)
    _eval_metric(frame, args[1], where)
    if not args[4].isdigit():
        raise InvalidInputError(f"{where}: DECIMALS {args[4]!r}: expected a whole number")
    values = [float(v) for v in _eval_rows(frame, args[2], args[3], where)[args[1]]]
    return _span([v for v in values if math.isfinite(v)], int(args[4]))


def _eval_below(sources: Sources, args: list[str], where: str) -> str:
    _arity(args, 5, "eval-below FILE METRIC A B SETS", where)
    frame = sources.evaluation(args[0], where)
    _eval_metric(frame, args[1], where)
    a = _eval_rows(frame, args[2], args[4], where).set_index("set")[args[1]]
    b = _eval_rows(frame, args[3], args[4], where).set_index("set")[args[1]]
    common = a.index.intersection(b.index)
    below = int((a[common].astype(float) < b[common].astype(float)).sum())
    return f"{below} of the {len(common)}"


def _eval_sets(sources: Sources, args: list[str], where: str) -> str:
    _arity(args, 2, "eval-sets FILE SETS", where)
    frame = sources.evaluation(args[0], where)
    names = {str(n) for n in frame["set"] if fnmatch.fnmatchcase(str(n), args[1])}
    return str(len(names))


PARTS: dict[str, Callable[[Sources, list[str], str], str]] = {
    "results": _of_study(_results),
    "brief": _of_study(_brief),
    "settings": _of_study(_settings),
    "range": _of_study(_range),
    "value": _of_study(_value),
    "ratio": _of_study(_ratio),
    "less": _of_study(_less),
    "failed": _of_study(_failed),
    "stat": _of_study(_stat),
    "table": _record_table,
    "cell": _record_cell,
    "about": _record_about,
    "measured": _record_measured,
    "figure": _record_figure,
    "evaluation": _evaluation,
    "eval-range": _eval_range,
    "eval-below": _eval_below,
    "eval-sets": _eval_sets,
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


def _sources(numbers: StudyNumbers | Sources) -> Sources:
    return numbers if isinstance(numbers, Sources) else Sources(numbers)


def _render(part: _Part, numbers: Sources, name: str) -> str:
    where = f"{name}:{part.line}"
    try:
        words = shlex.split(part.spec)
    except ValueError as exc:
        raise InvalidInputError(f"{where}: {part.spec!r}: {exc}") from None
    kind, _, folder = words[0].partition("@") if words else ("", "", "")
    if kind not in PARTS or (folder and kind not in STUDY_PARTS):
        raise InvalidInputError(
            f"{where}: unknown generated part {part.spec!r}; expected one of {', '.join(PARTS)}"
            f" (a study's part may name another study: {STUDY_PARTS[0]}@FOLDER)"
        )
    sources = numbers.other_study(folder, where) if folder else numbers
    content = PARTS[kind](sources, words[1:], where)
    return f"\n{content}\n" if part.block else content


def render_docs(text: str, numbers: StudyNumbers | Sources, name: str = "<text>") -> str:
    """``text`` with every generated part rewritten from ``numbers``.

    Parameters
    ----------
    text : str
        A markdown file's content.
    numbers : StudyNumbers or Sources
        The study (and the records) the parts are made of.
    name : str, optional
        The file's name, for the errors.

    Raises
    ------
    InvalidInputError
        A marker without its end, an unknown part, or a part the study cannot fill
        (named with the file and line).
    """
    sources = _sources(numbers)
    out, pos = [], 0
    for part in _parts(text, name):
        out += [text[pos : part.start], _render(part, sources, name)]
        pos = part.end
    out.append(text[pos:])
    return "".join(out)


def stale_parts(text: str, numbers: StudyNumbers | Sources, name: str = "<text>") -> list[str]:
    """``FILE:LINE: NAME`` of each generated part of ``text`` that differs from ``numbers``."""
    sources = _sources(numbers)
    stale = []
    for part in _parts(text, name):
        if text[part.start : part.end] != _render(part, sources, name):
            stale.append(f"{name}:{part.line}: {part.spec}")
    return stale


IMAGES = ("time_budget.png",)
"""The images :func:`render_images` draws from the study: its report's time budget."""


def render_images(sources: Sources, folder: str | os.PathLike[str]) -> dict[str, bytes]:
    """The images made from a record, by file name in ``folder``, as PNG bytes.

    ``time_budget.png``: the study's time budget as its report draws it
    (:func:`lfdassist.study._report.draw_budget`, from ``summary.csv``).

    Parameters
    ----------
    sources : Sources
        With the study.
    folder : path-like
        Where the images go (``docs/images``); only used to name them.

    Returns
    -------
    dict of str to bytes
        Each image's path (``folder/name``) and content.
    """
    import tempfile

    from lfdassist.study._report import draw_budget

    numbers = sources.numbers(str(folder))
    out: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / IMAGES[0]
        if draw_budget(numbers.summary, numbers.order("methods", "method"), path):
            out[str(Path(folder) / IMAGES[0])] = path.read_bytes()
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m lfdassist.study._docs STUDY FILE... [--data DIR] [--images DIR] [--check]``.

    Returns the exit code: 0 done (or fresh), 1 stale (``--check``), 2 bad input.
    """
    parser = argparse.ArgumentParser(
        prog="python -m lfdassist.study._docs",
        description="Rewrite the generated results in markdown files from recorded runs.",
    )
    parser.add_argument("study", help="a finished study folder (make docs: docs/data/study)")
    parser.add_argument("files", nargs="+", help="markdown files with generated parts")
    parser.add_argument(
        "--data", type=Path, default=None, help="the records' folder (make docs: docs/data)"
    )
    parser.add_argument(
        "--images",
        type=Path,
        default=None,
        help="also draw the images made from the study into this folder (docs/images)",
    )
    parser.add_argument(
        "--check", action="store_true", help="write nothing; exit 1 if a part is stale"
    )
    args = parser.parse_args(argv)
    try:
        sources = Sources(StudyNumbers.read(args.study), args.data)
        stale: list[str] = []
        for name in args.files:
            path = Path(name)
            if not path.is_file():
                raise InvalidInputError(f"{path}: no such markdown file")
            text = path.read_text(encoding="utf-8")
            if args.check:
                stale += stale_parts(text, sources, name)
                continue
            new = render_docs(text, sources, name)
            if new != text:
                write_text_atomic(path, new)
                print(f"{name}: generated parts rewritten from {args.study}")
        if args.images is not None:
            for name, content in render_images(sources, args.images).items():
                path = Path(name)
                old = path.read_bytes() if path.is_file() else None
                if old == content:
                    continue
                if args.check:
                    stale.append(f"{name}: image")
                else:
                    with atomic_write(path) as tmp:
                        tmp.write_bytes(content)
                    print(f"{name}: drawn from {args.study}")
    except LfdassistError as exc:
        print(f"lfdassist: error: {exc}", file=sys.stderr)
        return 2
    for line in stale:
        print(f"{line}: stale; run `make docs`", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
