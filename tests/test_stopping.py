"""A test run stops cleanly: SIGTERM or Ctrl-C ends it within seconds, leaving no process.

Each case starts a small pytest run of tests that start processes (a Ray cluster and its
workers, roscore and the fake ROS 1 driver, the session server and Chromium) in a
subprocess, waits until those processes run, signals it as ``make`` (SIGTERM to pytest
alone) or a terminal's Ctrl-C (SIGINT to its whole process group) would, and checks that
it ends within ``STOP_WITHIN`` and that none of the processes it started is left. The
``xdist`` cases run as ``make test`` does, on two pytest-xdist workers (``-n 2 --dist
loadfile --no-loadscope-reorder``), a Ray test on one and a browser test on the other.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from robot_helpers import child_env, default_signals

ROOT = Path(__file__).resolve().parents[1]
# A quick test after the case's: it must not run (the run stops; it does not go on).
AFTER = "tests/test_docs_examples.py::test_docs_stand_alone"
STOP_WITHIN = 30.0  # s, from the signal to the end of the run (Ray's shutdown included)
START_WITHIN = 300.0  # s, until the test's processes run (pytest's start-up, imports)

XDIST = ["-n", "2", "--dist", "loadfile", "--no-loadscope-reorder"]  # make test's (Makefile)

# name -> (test ids, what must run below pytest before the signal, what skips the case,
# pytest's options)
CASES: dict[str, tuple[list[str], list[str], str | None, list[str]]] = {
    "ray": (
        ["tests/test_sweep_ray.py::test_a_ray_sweep_gives_the_same_numbers_as_the_local_executor"],
        ["raylet", "gcs_server", "ray::lfdassist_trial"],
        None,
        [],
    ),
    "ros1": (
        ["tests/test_robot_ros1.py::test_reach_and_grasp_over_the_fake_driver"],
        ["rosmaster", "fake-driver"],
        None if shutil.which("roscore") else "ROS 1 is not installed: no roscore on PATH",
        [],
    ),
    "browser": (
        ["tests/test_session_browser.py::test_a_whole_study_in_chromium"],
        ["chromium", "session serve"],
        None if Path("/usr/bin/chromium").exists() else "needs Debian's chromium",
        [],
    ),
    # AFTER's file is the third: loadfile queues it behind another, on its worker.
    "xdist": (
        [
            "tests/test_sweep_ray.py::test_a_ray_sweep_gives_the_same_numbers_as_the_local_executor",
            "tests/test_session_browser.py::test_a_whole_study_in_chromium",
        ],
        ["raylet", "gcs_server", "ray::lfdassist_trial", "chromium", "session serve"],
        None if Path("/usr/bin/chromium").exists() else "needs Debian's chromium",
        XDIST,
    ),
}


def _below(root: psutil.Process) -> dict[tuple[int, float], str]:
    """Every live process below ``root``: ``(pid, start time) -> command line``."""
    found = {}
    for proc in root.children(recursive=True):
        try:
            found[(proc.pid, proc.create_time())] = " ".join(proc.cmdline()) or proc.name()
        except psutil.Error:
            continue
    return found


def _alive(pid: int, started: float) -> bool:
    """Whether process ``pid`` started at ``started`` still runs (not a zombie)."""
    try:
        proc = psutil.Process(pid)
        return proc.create_time() == started and proc.status() != psutil.STATUS_ZOMBIE
    except psutil.Error:
        return False


@pytest.mark.slow
@pytest.mark.realtime
@pytest.mark.parametrize(
    ("case", "how"),
    [
        ("ray", "SIGTERM"),
        ("ros1", "Ctrl-C"),
        ("browser", "SIGTERM"),
        ("xdist", "SIGTERM"),
        ("xdist", "Ctrl-C"),
    ],
    ids=["ray-sigterm", "ros1-ctrl-c", "browser-sigterm", "xdist-sigterm", "xdist-ctrl-c"],
)
def test_a_stopped_test_run_ends_leaving_no_process(case: str, how: str, tmp_path: Path) -> None:
    tests, needed, skip, options = CASES[case]
    if skip is not None:
        pytest.skip(skip)
    command = [sys.executable, "-m", "pytest", "-q", "-rA", "-p", "no:cacheprovider", *options]
    command += [*tests, AFTER]
    log = tmp_path / "pytest.log"
    with log.open("wb") as out:
        run = subprocess.Popen(
            command,
            cwd=ROOT,
            env=child_env(PYTEST_ADDOPTS=f"--basetemp={tmp_path / 'base'}"),
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # its own process group, as a terminal's job
            # Ctrl-C and SIGTERM at their defaults: a background job (``make test &``)
            # inherits SIGINT ignored, and an ignored signal stays ignored across exec.
            preexec_fn=default_signals,
        )
    root = psutil.Process(run.pid)
    seen: dict[tuple[int, float], str] = {}
    try:
        deadline = time.monotonic() + START_WITHIN
        while run.poll() is None and time.monotonic() < deadline:
            seen.update(_below(root))
            if all(any(n in line for line in seen.values()) for n in needed):
                break
            time.sleep(0.2)
        assert run.poll() is None, f"the run ended first:\n{log.read_text()}"
        missing = [n for n in needed if not any(n in line for line in seen.values())]
        assert not missing, f"{missing} never ran:\n{log.read_text()}"
        time.sleep(1.0)  # in the middle of the test
        seen.update(_below(root))
        signalled = time.monotonic()
        if how == "SIGTERM":
            run.send_signal(signal.SIGTERM)  # pytest alone, as make and CI send it
        else:
            os.killpg(run.pid, signal.SIGINT)  # the whole job, as a terminal's Ctrl-C
        try:
            run.wait(STOP_WITHIN)
        except subprocess.TimeoutExpired:
            pytest.fail(f"still running {STOP_WITHIN} s after {how}:\n{log.read_text()}")
        took = time.monotonic() - signalled
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGKILL)
            run.wait()
    said = log.read_text()
    # Interrupted (exit status 2; 1 where pytest fails to print the traceback of a frame
    # in generated code, as genpy's), not run on to the end.
    assert run.returncode in (pytest.ExitCode.INTERRUPTED, 1), said
    assert "KeyboardInterrupt" in said and AFTER.rsplit("::", 1)[1] not in said, said
    # What pytest started is gone with it (waiting a moment for the last exits to land).
    deadline = time.monotonic() + 2.0
    while any(_alive(*key) for key in seen) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = [f"{pid} {seen[(pid, t)]}" for pid, t in seen if _alive(pid, t)]
    for pid, t in seen:
        if _alive(pid, t):
            os.kill(pid, signal.SIGKILL)
    assert left == [], f"left running after {how} ({took:.1f} s):\n{said}"
    assert took < STOP_WITHIN
