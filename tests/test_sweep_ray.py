"""Sweeps on a real local Ray cluster (2 CPUs): the same numbers, and faults of its workers.

Ray is a test dependency (the ``dev`` extra pins it): these tests import it and run; they
are never skipped.
"""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest
import ray

from lfdassist.study import LocalExecutor, RayExecutor, study_plan
from lfdassist.sweep import SweepGrid, read_grid, run_sweep

GRID = """
study:
  users: {users}
  trials: {trials}
  methods: [dmp, direct]
  population: demo-like
  max_time: 40
grid:
  dmp.p_max: [0.8, 0.95]
  seed: [0, 1]
"""


@pytest.fixture(scope="module")
def cluster() -> Iterator[str]:
    """A local Ray cluster with 2 CPUs that this test process starts and ends; its address.

    ``ray.init`` would make SIGTERM a ``sys.exit`` in this process (one test's error, and
    the run going on) and Ray's core an abort (its failure signal handler): the run's own
    handler stays (tests/conftest.py), so that a SIGTERM ends the run and this fixture.
    """
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(ray._private.utils, "set_sigterm_handler", lambda handler: None)
        patch.setattr(ray._private.ray_constants, "RAY_DISABLE_FAILURE_SIGNAL_HANDLER", True)
        context = ray.init(
            num_cpus=2,
            include_dashboard=False,
            object_store_memory=100 * 2**20,
            logging_level=logging.WARNING,
            log_to_driver=False,
        )
    try:
        yield str(context.address_info["gcs_address"])
    finally:
        ray.shutdown()


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, SweepGrid, pd.DataFrame]:
    """The 8-trial grid of the fault tests and its sweep table on the local executor.

    8 trials (4 cells x 2 methods) on 2 workers: a worker killed once 2 are finished still
    dies mid-trial with trials left to resume.
    """
    folder = tmp_path_factory.mktemp("clean")
    path, grid = _grid(folder, users=1, trials=1)
    assert sum(len(study_plan(c.config)) for c in grid.cells) == TOTAL
    return path, grid, run_sweep(grid, folder / "out", LocalExecutor(2), progress=False).table


def _grid(folder: Path, users: int, trials: int) -> tuple[Path, SweepGrid]:
    path = folder / "grid.yaml"
    path.write_text(GRID.format(users=users, trials=trials), encoding="utf-8")
    return path, read_grid(path)


def _trials(out: Path, grid: SweepGrid) -> dict[str, pd.DataFrame]:
    return {c.name: pd.read_parquet(out / "cells" / c.name / "trials.parquet") for c in grid.cells}


@pytest.mark.slow
def test_a_ray_sweep_gives_the_same_numbers_as_the_local_executor(
    cluster: str, tmp_path: Path
) -> None:
    _, grid = _grid(tmp_path, users=1, trials=1)
    assert len(grid.cells) == 4
    # Ray's first: tests/test_stopping.py stops a run of this test once Ray runs a trial.
    shared = run_sweep(grid, tmp_path / "shared", RayExecutor(store="shared"), progress=False)
    head = run_sweep(grid, tmp_path / "head", RayExecutor(store="head"), progress=False)
    local = run_sweep(grid, tmp_path / "local", LocalExecutor(2), progress=False)
    assert local.ran == shared.ran == head.ran == 4 * 2
    assert local.table["time_s"].notna().all() and local.table["inputs"].gt(0).all()
    for other in (shared, head):
        pd.testing.assert_frame_equal(other.table, local.table, check_exact=True)
        theirs = _trials(other.out, grid)
        for name, mine in _trials(local.out, grid).items():
            pd.testing.assert_frame_equal(theirs[name], mine, check_exact=True)


def _descendants(root: int) -> set[int]:
    """Every process below ``root`` (children, their children, ...), from ``/proc``."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found: set[int] = set()
    frontier = {root}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _trial_workers() -> list[int]:
    """This test's Ray worker processes that are running a trial now."""
    busy = []
    for pid in sorted(_descendants(os.getpid())):
        try:
            title = (Path("/proc") / str(pid) / "cmdline").read_bytes().split(b"\0")[0]
        except OSError:
            continue
        if title == b"ray::lfdassist_trial":
            busy.append(pid)
    return busy


def _finished(out: Path, grid: SweepGrid) -> dict[tuple[str, str], tuple[int, int]]:
    """Each finished trial's file identity (inode, modification time in ns), by cell and key."""
    found = {}
    for cell in grid.cells:
        for path in (out / "cells" / cell.name / "trials").glob("*.parquet"):
            if not path.name.startswith("."):
                stat = path.stat()
                found[(cell.name, path.stem)] = (stat.st_ino, stat.st_mtime_ns)
    return found


TOTAL = 8  # trials of the fault tests' grid
FINISHED_BEFORE_KILL = 2  # trials finished before a worker is killed


def _kill_a_worker_mid_trial(sweep: subprocess.Popen[str], out: Path, grid: SweepGrid) -> int:
    """SIGKILL busy Ray workers, once some trials are finished, until the sweep ends.

    Returns how many were killed. A worker seen running a trial may finish it before the
    signal lands; then the next busy one is killed, until one dies mid-trial and the sweep
    (with no retries) stops.
    """
    killed = 0
    while sweep.poll() is None:
        busy = _trial_workers() if len(_finished(out, grid)) >= FINISHED_BEFORE_KILL else []
        if busy:
            os.kill(busy[0], signal.SIGKILL)
            killed += 1
            time.sleep(0.5)
        time.sleep(0.02)
    return killed


def _check_every_trial_once(out: Path, grid: SweepGrid) -> None:
    for cell in grid.cells:
        folder = out / "cells" / cell.name
        keys = sorted(s.key for s in study_plan(cell.config))
        assert sorted(p.stem for p in (folder / "trials").glob("*.parquet")) == keys
        assert sorted(p.stem for p in (folder / "logs").glob("*.parquet")) == keys
        assert not list(folder.rglob(".*.tmp.parquet"))  # no write left half done
        assert sorted(pd.read_parquet(folder / "trials.parquet")["key"]) == keys


@pytest.mark.slow
def test_a_killed_worker_loses_and_repeats_nothing_after_resume(
    cluster: str, clean: tuple[Path, SweepGrid, pd.DataFrame], tmp_path: Path
) -> None:
    path, grid, table = clean
    total = TOTAL
    out = tmp_path / "out"
    command = [sys.executable, "-m", "lfdassist", "sweep", str(path), "--out", str(out)]
    command += ["--executor", "ray", "--address", cluster, "--retries", "0", "--no-progress"]
    sweep = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    try:
        killed = _kill_a_worker_mid_trial(sweep, out, grid)
    finally:
        if sweep.poll() is None:
            sweep.kill()
        _, err = sweep.communicate()
    assert killed >= 1
    assert sweep.returncode == 2, err
    assert "its Ray task failed" in err and "--resume" in err
    before = _finished(out, grid)
    assert FINISHED_BEFORE_KILL <= len(before) < total
    outcome = run_sweep(grid, out, RayExecutor(), resume=True, progress=False)
    assert outcome.ran == total - len(before)  # nothing finished ran again
    after = _finished(out, grid)
    assert {k: after[k] for k in before} == before  # the finished trials' files are untouched
    _check_every_trial_once(out, grid)  # nothing is lost
    pd.testing.assert_frame_equal(outcome.table, table, check_exact=True)


@pytest.mark.slow
def test_with_retries_a_killed_worker_costs_only_its_trial(
    cluster: str, clean: tuple[Path, SweepGrid, pd.DataFrame], tmp_path: Path
) -> None:
    path, grid, clean_table = clean
    out = tmp_path / "out"
    command = [sys.executable, "-m", "lfdassist", "sweep", str(path), "--out", str(out)]
    command += ["--executor", "ray", "--address", cluster, "--no-progress"]
    sweep = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    snapshot: dict[tuple[str, str], tuple[int, int]] = {}
    try:
        while sweep.poll() is None and not snapshot:
            busy = _trial_workers() if len(_finished(out, grid)) >= FINISHED_BEFORE_KILL else []
            if busy:
                snapshot = _finished(out, grid)
                os.kill(busy[0], signal.SIGKILL)
            time.sleep(0.02)
    finally:
        _, err = sweep.communicate(timeout=600)
    assert snapshot, "no worker was seen running a trial"
    assert sweep.returncode == 0, err  # Ray ran the killed trial again; the sweep went on
    after = _finished(out, grid)
    assert {k: after[k] for k in snapshot} == snapshot
    _check_every_trial_once(out, grid)
    table = pd.read_parquet(out / "sweep.parquet")
    pd.testing.assert_frame_equal(table, clean_table, check_exact=True)
