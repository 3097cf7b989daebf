"""``lfdassist evaluate run`` says what it is doing, with durations, and ticks in long sets.

Without these lines the command was silent for its first 7 s, for up to 13 s inside one
large set (a line came only when a set was done) and for the 19 s its report's figures took.
"""

from __future__ import annotations

import re
import types
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.cli import main
from lfdassist.evaluate import REPORT_FILES
from lfdassist.goals import Goal
from lfdassist.io import write_goals, write_table
from lfdassist.spatial import Pose


def _inputs(tmp_path: Path) -> list[str]:
    """A log of two labelled movements (to ``a``, then to ``b``) and its goals file."""
    goals = tmp_path / "goals.json"
    write_goals([Goal("a", Pose([0.3, 0.0])), Goal("b", Pose([0.0, 0.3]))], goals)
    t = np.arange(20) * 0.01
    x = np.linspace(0.0, 0.1, 20)
    frame = pd.DataFrame({"t": t, "x": x, "y": 0.0 * x, "vx": 0.1 + 0 * x, "vy": 0.0 * x})
    frame["intended"] = ["a"] * 10 + ["b"] * 10
    log = tmp_path / "log.csv"
    write_table(frame, log)
    return ["evaluate", "run", "--log", str(log), "--goals", str(goals)]


def test_evaluate_run_prints_its_stages_with_durations(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [*_inputs(tmp_path), "--predictor", "distance", "--out", str(tmp_path / "r")]
    assert main(args) == 0
    err = capsys.readouterr().err.splitlines()
    expected = [
        r"scoring 1 predictor\(s\) on 2 movements of 1 set\(s\)",
        r"  logs / distance: 2 of 2 movements \(2/2\)",
        r"  done \(\d+\.\d s\); writing the report and its figures",
        *[rf"  {re.escape(name)} \({k} of {len(REPORT_FILES)}, \d+\.\d s\)"
          for k, name in enumerate(REPORT_FILES, start=1)],
        r"  report written \(\d+\.\d s\)",
    ]  # fmt: skip
    assert len(err) == len(expected), err
    for line, pattern in zip(err, expected, strict=True):
        assert re.fullmatch(pattern, line), (line, pattern)


def test_evaluate_run_ticks_within_a_set_every_4_s(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    clock = iter(np.arange(0.0, 1000.0, 5.0))  # 5 s between any two readings
    fake = types.SimpleNamespace(perf_counter=lambda: float(next(clock)))
    monkeypatch.setattr("lfdassist.cli.time", fake)
    args = [*_inputs(tmp_path), "--predictor", "distance", "--out", str(tmp_path / "r")]
    assert main(args) == 0
    err = capsys.readouterr().err.splitlines()
    ticks = [line for line in err if "movements (" in line]
    assert ticks == [
        "  logs / distance: 1 of 2 movements (1/2)",
        "  logs / distance: 2 of 2 movements (2/2)",
    ]


def test_evaluate_sets_ticks_while_it_writes_the_sets(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Writing the 16 sets of 6 users x 2 trials took 9 s after its one line: now a line
    # comes every WRITE_TICK s (here every set but the last, whose "done" follows).
    from lfdassist.evaluate._sets import build_sets

    monkeypatch.setattr("lfdassist.evaluate._sets.WRITE_TICK", 0.0)
    said: list[str] = []
    build_sets(
        tmp_path / "sets", ("sim", "demos"), users=1, populations=("direct",), say=said.append
    )
    start = said.index(f"writing 3 set(s) to {tmp_path / 'sets'}")
    written = said[start + 1 :]
    assert [re.sub(r" \(\d+\.\d s\)$", "", line) for line in written] == [
        "  1 of 3 sets written",
        "  2 of 3 sets written",
        "  done",
    ], said
    assert all(re.search(r"\(\d+\.\d s\)$", line) for line in written)


def test_write_evaluation_says_each_file_as_it_is_written(tmp_path: Path) -> None:
    # The report of 9 predictors on 16 sets took 15 s after its one line; write_evaluation
    # now says each of its files (for the command to pass its stage lines' printer).
    from lfdassist.command import CommandScale
    from lfdassist.evaluate import (
        REPORT_FILES,
        EvalSet,
        evaluate,
        movements_from_log,
        parse_predictor,
        write_evaluation,
    )

    _inputs(tmp_path)
    found = tuple(movements_from_log(tmp_path / "log.csv", tmp_path / "goals.json", None, None))
    logs = [EvalSet("logs", found, CommandScale(), "1 log file(s)")]
    specs = [parse_predictor("distance")]
    said: list[str] = []
    paths = write_evaluation(evaluate(logs, specs), tmp_path / "r", specs, logs, say=said.append)
    assert [p.name for p in paths] == list(REPORT_FILES)
    assert [re.sub(r", \d+\.\d s\)$", ")", line) for line in said] == [
        f"  {name} ({k} of {len(REPORT_FILES)})" for k, name in enumerate(REPORT_FILES, start=1)
    ]
    assert all(re.search(r", \d+\.\d s\)$", line) for line in said)
