"""Every long-running command ends when asked: SIGTERM or Ctrl-C (SIGINT), children too.

Each command runs as a real process (``python -m lfdassist ...``): the fake ROS drivers
against a real graph (a private roscore; rclpy), ``session serve`` answering HTTP,
``teleop`` on the keyboard of a pseudo-terminal, and a sweep with its worker processes.
Once it is working, the test sends the signal and checks that the process exits by itself
(a clean exit code, not the SIGKILL the helper falls back to) and that no process it
started is left. The time to exit is printed; the target is 2 s (README, "Stopping a long
command").
"""

from __future__ import annotations

import os
import pty
import shutil
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from robot_helpers import child_env, default_signals, free_port, roscore

SIGNALS = [pytest.param(signal.SIGTERM, id="sigterm"), pytest.param(signal.SIGINT, id="sigint")]

GRACE = 30.0
"""Seconds a process may take to exit before it counts as not ending (then it is killed)."""

# Each test starts a command in a fresh interpreter (and roscore, a server, a sweep's
# workers): 2-12 s each alone, up to 22 s beside other jobs.
pytestmark = pytest.mark.slow


def _children(pid: int) -> set[int]:
    """The processes whose ancestor is ``pid`` (from /proc)."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rpartition(")")[2].split()
            except OSError:
                continue
            parents[int(entry.name)] = int(fields[1])
    found: set[int] = set()
    frontier = {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


START_WITHIN = 300.0
"""Seconds a command may take to get going: on a fresh machine its first run compiles the
kernels (1.5-3 min on a loaded 2-core machine) before it starts a worker."""


def _wait_for(check: Callable[[], bool], proc: subprocess.Popen[bytes], log: Path) -> None:
    deadline = time.monotonic() + START_WITHIN
    while not check():
        assert proc.poll() is None, f"exited early:\n{log.read_text(errors='replace')}"
        assert time.monotonic() < deadline, f"never got going:\n{log.read_text(errors='replace')}"
        time.sleep(0.1)


def _ask_to_stop(proc: subprocess.Popen[bytes], signum: int, log: Path) -> float:
    """Send ``signum``; the seconds until the process exited (it must, within GRACE)."""
    children = _children(proc.pid)
    sent = time.monotonic()
    proc.send_signal(signum)
    try:
        proc.wait(GRACE)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        pytest.fail(f"did not exit on {signal.Signals(signum).name}:\n{log.read_text()}")
    took = time.monotonic() - sent
    print(f"exited {took:.2f} s after {signal.Signals(signum).name}")
    deadline = time.monotonic() + 5.0  # a child may take a moment to see its parent go
    while _alive(children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _alive(children) == set(), f"left behind: {sorted(_alive(children))}"
    # 0, 1, 128 + the signal (130, 143), or the signal's own status once shut down (uvicorn
    # raises it again after its graceful shutdown).
    assert proc.returncode in (0, 1, 128 + signum, -signum), (proc.returncode, log.read_text())
    return took


def _start(args: list[str], log: Path, env: dict[str, str], **kwargs: object) -> subprocess.Popen:
    out = log.open("wb")
    return subprocess.Popen(  # type: ignore[call-overload,no-any-return]
        [sys.executable, "-m", "lfdassist", *args],
        env=env,
        stdout=out,
        stderr=subprocess.STDOUT,
        preexec_fn=default_signals,
        **kwargs,
    )


@pytest.fixture
def ros1_master(tmp_path: Path) -> Iterator[str]:
    if shutil.which("roscore") is None:
        pytest.skip("ROS 1 is not installed: no roscore on PATH")
    with roscore(free_port(), tmp_path / "roscore.log") as uri:
        yield uri


@pytest.mark.parametrize("signum", SIGNALS)
def test_ros1_fake_driver_ends_when_asked(signum: int, ros1_master: str, tmp_path: Path) -> None:
    log, record = tmp_path / "driver.log", tmp_path / "record.csv"
    env = child_env(ROS_MASTER_URI=ros1_master)
    proc = _start(["robot", "fake-driver", "ros1", "--record", str(record)], log, env)
    _wait_for(lambda: b"driver running" in log.read_bytes(), proc, log)
    _ask_to_stop(proc, signum, log)


@pytest.mark.parametrize("signum", SIGNALS)
def test_ros2_fake_driver_ends_when_asked(signum: int, tmp_path: Path) -> None:
    pytest.importorskip("rclpy", reason="ROS 2 (the ros2 extra) is not installed")
    log = tmp_path / "driver.log"
    env = child_env(ROS_DOMAIN_ID=str(100 + os.getpid() % 100))
    proc = _start(["robot", "fake-driver", "ros2"], log, env)
    _wait_for(lambda: b"driver running" in log.read_bytes(), proc, log)
    _ask_to_stop(proc, signum, log)


@pytest.mark.parametrize("signum", SIGNALS)
def test_session_serve_ends_when_asked(signum: int, tmp_path: Path) -> None:
    pytest.importorskip("uvicorn", reason="the session extra is not installed")
    log, port = tmp_path / "serve.log", free_port()
    args = ["session", "serve", "--db", str(tmp_path / "s.sqlite"), "--port", str(port)]
    proc = _start([*args, "--simulated", "demo-like"], log, child_env())

    def answers() -> bool:
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2) as r:
                return bool(r.status == 200)
        except (urllib.error.URLError, ConnectionError):
            return False

    _wait_for(answers, proc, log)
    _ask_to_stop(proc, signum, log)
    assert (tmp_path / "s.sqlite").is_file()


@pytest.mark.parametrize("signum", SIGNALS)
def test_teleop_ends_when_asked(signum: int, tmp_path: Path) -> None:
    log = tmp_path / "teleop.log"
    master, slave = pty.openpty()
    args = ["teleop", "--method", "direct", "--input", "keyboard", "--backend", "kinematic"]
    try:
        proc = _start(args, log, child_env(DISPLAY=""), stdin=slave, start_new_session=True)
        # The status line shows once the loop runs.
        _wait_for(lambda: b"t = " in log.read_bytes() or b"mode" in log.read_bytes(), proc, log)
        time.sleep(0.5)
        _ask_to_stop(proc, signum, log)
        assert b"stopped at t = " in log.read_bytes(), log.read_text(errors="replace")
    finally:
        os.close(master)
        os.close(slave)


@pytest.mark.parametrize("signum", SIGNALS)
def test_sweep_ends_when_asked_and_its_workers_too(signum: int, tmp_path: Path) -> None:
    grid = tmp_path / "grid.yaml"
    grid.write_text(
        "study:\n  users: 2\n  trials: 2\n  methods: [dmp, direct]\n  max_time: 60\n"
        "grid:\n  dmp.p_max: [0.7, 0.8, 0.9, 0.95, 0.99]\n  population: [demo-like, axis]\n"
    )
    log, out = tmp_path / "sweep.log", tmp_path / "sweep"
    env = child_env(OPENBLAS_NUM_THREADS="1")
    proc = _start(["sweep", str(grid), "--out", str(out), "--workers", "2"], log, env)
    _wait_for(lambda: len(_children(proc.pid)) >= 2, proc, log)
    time.sleep(1.0)
    _ask_to_stop(proc, signum, log)
