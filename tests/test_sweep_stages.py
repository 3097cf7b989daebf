"""``lfdassist sweep`` says what it is doing at each stage, with its duration.

Without the stage lines a sweep was silent while its first cell loaded (the first time:
compiled) the study loop, and for the 22 s its 20 cells' reports took after the last trial.
"""

from __future__ import annotations

import re
import types
from pathlib import Path

import numpy as np
import pytest

from lfdassist.study import LocalExecutor
from lfdassist.sweep import grid_from_dict, run_sweep

pytestmark = pytest.mark.slow

GRID = {
    "study": {
        "users": 1,
        "trials": 1,
        "methods": ["dmp", "direct"],
        "population": "demo-like",
        "max_time": 20,
    },
    "grid": {"dmp.p_max": [0.8, 0.95]},
}


def _stages(err: str) -> list[str]:
    """The stage lines of stderr (the progress bar's and the reports' 4 s ticks left out)."""
    return [
        line
        for line in err.splitlines()
        if line and "━" not in line and "cells' reports (" not in line
    ]


def test_a_sweep_prints_its_stages_in_order_with_durations(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grid = grid_from_dict(GRID, "g.yaml")
    run_sweep(grid, tmp_path / "out", LocalExecutor(1), progress=True)
    lines = _stages(capsys.readouterr().err)
    expected = [
        r"loading the simulation's compiled loop \(.*",
        r"  the simulation's loop is ready \(\d+\.\d s\)",
        r"loading the controllers' kernels: .*",
        r"  the controllers are ready \(\d+\.\d s\)",
        r"  2 cells ready \(\d+\.\d s\)",
        r"running 4 of 4 trials of 2 cells",
        r"  trials done \(\d+\.\d s\); writing the cells' reports and the sweep's table and "
        r"figures",
        r"  reports written \(\d+\.\d s\)",
    ]
    assert len(lines) == len(expected), lines
    for line, pattern in zip(lines, expected, strict=True):
        assert re.fullmatch(pattern, line), (line, pattern)


def test_a_sweep_without_progress_prints_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grid = grid_from_dict(GRID, "g.yaml")
    run_sweep(grid, tmp_path / "out", LocalExecutor(1), progress=False)
    captured = capsys.readouterr()
    assert (captured.out, captured.err) == ("", "")


def test_the_reports_stage_ticks_every_4_s(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # 72 cells' reports took 77 s of one line; a tick every 4 s says how many are written.
    clock = iter(np.arange(0.0, 1000.0, 5.0))  # 5 s between any two readings
    fake = types.SimpleNamespace(perf_counter=lambda: float(next(clock)))
    monkeypatch.setattr("lfdassist.sweep._sweep.time", fake)
    grid = grid_from_dict({**GRID, "grid": {"dmp.p_max": [0.7, 0.8, 0.95]}}, "g.yaml")
    run_sweep(grid, tmp_path / "out", LocalExecutor(1), progress=True)
    ticks = [line for line in capsys.readouterr().err.splitlines() if "cells' reports (" in line]
    # Readings: the tick's start, then one per cell written; none after the last cell.
    assert [t.split(" (")[0] for t in ticks] == [
        "  1 of 3 cells' reports",
        "  2 of 3 cells' reports",
    ]
    assert all(re.fullmatch(r"  \d of 3 cells' reports \(\d+\.\d s\)", t) for t in ticks)
