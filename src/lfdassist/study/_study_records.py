"""Records made of studies: tables of finished studies' figures, the users' calibration.

The docs' records (:mod:`lfdassist._records`, ``docs/data/README.md``) that run or read
studies are written here, in the study's layer: ``python -m
lfdassist.study._study_records studies FILE WHAT LABEL --column HEADER TEMPLATE...
--row LABEL STUDY POPULATION...`` (:func:`studies_record`: a table, a row per study and
population, each cell a template filled from the study's ``summary.csv``) and ``python
-m lfdassist.study._study_records calibration FILE [--seeds S...] [--users N]``
(:func:`calibration_record`: ``lfdassist users calibrate`` per seed).
"""

from __future__ import annotations

import os
import shlex
import sys
from collections.abc import Sequence

from lfdassist._records import Record, write_record
from lfdassist.errors import InvalidInputError
from lfdassist.study._calibrate import CALIBRATION_TARGETS, calibrate_users
from lfdassist.study._docs import StudyNumbers, study_cell

__all__ = ["calibration_record", "main", "studies_record"]


def calibration_record(
    target: str | os.PathLike[str],
    seeds: Sequence[int] = (0, 1, 2),
    users: int = 24,
    population: str = "people",
    command: str | None = None,
) -> Record:
    """Run ``lfdassist users calibrate`` at each seed and record its fit as a table.

    One row per target (its label, the people's value, per seed the simulated mean and
    its 95 % interval, rounded as the command prints them) and a row of the trials that
    finished; one column per seed (``seed 0``, ...). At the first seed, the figure
    ``inputs_short`` is how far the inputs' mean falls short of the people's, in % of
    theirs (``30 %``), and ``inputs_longer`` how much longer the users' paths would have
    to be to give the people's inputs, in % (``43 %``).

    Parameters
    ----------
    target : path-like
        The record to write (``docs/data/users/calibration.json``).
    seeds : sequence of int, optional
    users : int, optional
        Users drawn per seed, one direct-control trial each (the command's default, 24).
    population : str, optional
    command : str, optional
        The command to record (default: this process's).

    Raises
    ------
    InvalidInputError
        No seed, or settings ``lfdassist users calibrate`` refuses.
    """
    if not seeds:
        raise InvalidInputError("calibration: expected at least one seed")
    results = [calibrate_users(population, users, 1, seed) for seed in seeds]

    def shown(value: float, measure: str) -> str:
        if measure == "switching_share":
            return f"{100 * value:.1f}"
        return f"{value:.0f}" if measure == "inputs" else f"{value:.1f}"

    rows: list[list[str]] = []
    for i, t in enumerate(CALIBRATION_TARGETS):
        share = t.measure == "switching_share"
        people = f"{100 * t.value:g} %" if share else f"{t.value:g}"
        cells = [t.label, people]
        for result in results:
            r = result.rows[i]
            mean = shown(r.mean, t.measure) + (" %" if share else "")
            cells.append(f"{mean} [{shown(r.low, t.measure)}, {shown(r.high, t.measure)}]")
        rows.append(cells)
    finished = [f"{round(r.success * r.users)} of {r.users}" for r in results]
    rows.append(["trials finished", "all", *finished])
    inputs = next(r for r in results[0].rows if r.target.measure == "inputs")
    short = f"{100 * (1 - inputs.mean / inputs.target.value):.0f} %"
    longer = f"{100 * (inputs.target.value / inputs.mean - 1):.0f} %"
    return write_record(
        target,
        f"lfdassist users calibrate --population {population} --users {users}: the fit to "
        "people's direct control, mean [95 % CI] per seed",
        ("target", "people", *(f"seed {s}" for s in seeds)),
        rows,
        figures={"inputs_short": short, "inputs_longer": longer},
        command=command,
    )


def studies_record(
    target: str | os.PathLike[str],
    what: str,
    label: str,
    columns: Sequence[tuple[str, str]],
    rows: Sequence[tuple[str, str | os.PathLike[str], str]],
    command: str | None = None,
) -> Record:
    """Record a table of figures of finished studies: a row per study (and population).

    Parameters
    ----------
    target : path-like
        The record to write.
    what : str
        What the table shows.
    label : str
        The header of the first column, which holds each row's label.
    columns : sequence of (header, template)
        The other columns: each cell is the template filled from the row's study
        (:func:`lfdassist.study._docs.study_cell`: ``{dmp:time} s, {dmp:success}``).
    rows : sequence of (label, folder, population)
        Each row: its label, a finished study folder, the population.
    command : str, optional
        The command to record (default: this process's).

    Raises
    ------
    InvalidInputError
        A folder that is not a finished study, a population it did not run, an unknown
        column in a template, or no row.
    """
    if not rows or not columns:
        raise InvalidInputError(f"{target}: expected at least one row and one column")
    table = []
    for name, folder, population in rows:
        numbers = StudyNumbers.read(folder)
        where = f"{folder} ({name})"
        table.append([name, *(study_cell(numbers, t, population, where) for _, t in columns)])
    return write_record(target, what, (label, *(h for h, _ in columns)), table, command=command)


def main(argv: Sequence[str] | None = None) -> int:
    """Write a record: ``python -m lfdassist.study._study_records ACTION ...``.

    ``studies DST WHAT LABEL --column HEADER TEMPLATE... --row LABEL STUDY POPULATION...``
    or ``calibration DST [--seeds S...] [--users N] [--population P]``; returns the exit
    code (2: bad input).
    """
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m lfdassist.study._study_records",
        description="Write the records under docs/data that are made of studies.",
    )
    sub = parser.add_subparsers(dest="action", required=True)
    cal = sub.add_parser("calibration", help="run lfdassist users calibrate per seed")
    cal.add_argument("target", help="the record to write")
    cal.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="the seeds")
    cal.add_argument("--users", type=int, default=24, help="users per seed")
    cal.add_argument("--population", default="people", help="the population")
    studies = sub.add_parser("studies", help="record a table of finished studies' figures")
    studies.add_argument("target", help="the record to write")
    studies.add_argument("what", help="what the table shows, in words")
    studies.add_argument("label", help="the header of the rows' label column")
    studies.add_argument(
        "--column",
        nargs=2,
        action="append",
        default=[],
        metavar=("HEADER", "TEMPLATE"),
        help="a column: its header and its cells' template ({dmp:time} s, {dmp:success})",
    )
    studies.add_argument(
        "--row",
        nargs=3,
        action="append",
        default=[],
        metavar=("LABEL", "STUDY", "POPULATION"),
        help="a row: its label, a finished study folder, the population",
    )
    args = parser.parse_args(argv)
    given = list(sys.argv[1:] if argv is None else argv)
    command = "python -m lfdassist.study._study_records " + shlex.join(given)
    try:
        if args.action == "calibration":
            calibration_record(args.target, args.seeds, args.users, args.population, command)
            return 0
        columns = [(h, t) for h, t in args.column]
        rows = [(n, f, p) for n, f, p in args.row]
        studies_record(args.target, args.what, args.label, columns, rows, command)
        return 0
    except InvalidInputError as exc:
        print(f"lfdassist: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
