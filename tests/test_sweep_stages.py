"""``lfdassist sweep`` says what it is doing at each stage, with its duration.

Without the stage lines a sweep was silent while its first cell loaded (the first time:
compiled) the study loop, and for the 22 s its 20 cells' reports took after the last trial.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from lfdassist.study import LocalExecutor, OpenStudy
from lfdassist.sweep import _sweep as sweep_module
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
    """The stage lines of stderr (the progress bar and the stages' 4 s ticks left out)."""
    return [
        line
        for line in err.splitlines()
        if line
        and "━" not in line
        and "cells' reports (" not in line
        and "the sweep's table and figures (" not in line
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
        r"  2 cells' reports written \(\d+\.\d s\); drawing the sweep's table and figures",
        r"  the sweep's table and figures drawn \(\d+\.\d s\)",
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


@pytest.mark.parametrize("workers", [1, 2])
def test_the_reports_stage_ticks_while_no_cell_ends(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, workers: int
) -> None:
    # The tick came only when a cell's report was written, so a 5 s report was a 5 s
    # silence. Each report here waits until a tick has said "0 of 3": without a tick of
    # its own clock the sweep would wait the full minute and the assertion fail.
    said: list[str] = []
    ticked = tmp_path / "ticked"

    def say(verbose: bool, text: str) -> None:
        if verbose:
            said.append(text)
            if text.startswith("  0 of 3 cells' reports"):
                ticked.touch()

    finish = OpenStudy.finish

    def slow_finish(self: OpenStudy, ran: list[str]) -> object:
        waited = 0.0
        while not ticked.exists() and waited < 60.0:  # forked or not: a file tells
            time.sleep(0.01)
            waited += 0.01
        return finish(self, ran)

    slow_finish.__name__ = "finish"  # the pool pickles the bound method by its name
    monkeypatch.setattr("lfdassist.sweep._sweep.TICK", 0.02)
    monkeypatch.setattr("lfdassist.sweep._sweep._say", say)
    monkeypatch.setattr("lfdassist.sweep._sweep.default_workers", lambda: workers)
    monkeypatch.setattr(OpenStudy, "finish", slow_finish)
    grid = grid_from_dict({**GRID, "grid": {"dmp.p_max": [0.7, 0.8, 0.95]}}, "g.yaml")
    run_sweep(grid, tmp_path / "out", LocalExecutor(1), progress=True)
    ticks = [line for line in said if "cells' reports (" in line]
    assert ticks[0].startswith("  0 of 3 cells' reports ("), ticks
    assert all(re.fullmatch(r"  \d of 3 cells' reports \(\d+\.\d s\)", t) for t in ticks)
    # The tick stops with the stage: nothing is said after the sweep returned.
    count = len(said)
    time.sleep(0.2)
    assert len(said) == count


def test_the_sweep_figures_stage_ticks(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # After the last cell's report the sweep's own table and figures took 8 s of a 20-cell
    # sweep with nothing said. The figures here wait until a tick of that stage has been
    # said: without the tick the sweep would wait the full minute and the assertion fail.
    said: list[str] = []
    figures = sweep_module._figures

    def say(verbose: bool, text: str) -> None:
        if verbose:
            said.append(text)

    def slow_figures(*args: object) -> list[str]:
        waited = 0.0
        while not any("the sweep's table and figures (" in s for s in said) and waited < 60.0:
            time.sleep(0.01)
            waited += 0.01
        return figures(*args)  # type: ignore[arg-type]

    monkeypatch.setattr("lfdassist.sweep._sweep.TICK", 0.02)
    monkeypatch.setattr("lfdassist.sweep._sweep._say", say)
    monkeypatch.setattr("lfdassist.sweep._sweep._figures", slow_figures)
    run_sweep(grid_from_dict(GRID, "g.yaml"), tmp_path / "out", LocalExecutor(1), progress=True)
    announced = [k for k, s in enumerate(said) if "; drawing the sweep's table and figures" in s]
    ticks = [k for k, s in enumerate(said) if "the sweep's table and figures (" in s]
    assert len(announced) == 1 and ticks, said
    assert all(announced[0] < k < len(said) - 1 for k in ticks), said
    assert all(
        re.fullmatch(r"  the sweep's table and figures \(\d+\.\d s\)", said[k]) for k in ticks
    )
    assert re.fullmatch(r"  the sweep's table and figures drawn \(\d+\.\d s\)", said[-1])
    assert (tmp_path / "out" / "sweep.md").is_file()
