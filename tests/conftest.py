"""Shared fixtures (synthetic demonstrations, the demo scene) and how a test run ends.

A test run ends cleanly however it is stopped: SIGTERM (``make test`` stopped by its
caller, CI's time limit) ends it as Ctrl-C does, by ``KeyboardInterrupt`` in the test that
runs, so that the test's ``finally`` blocks and every fixture's teardown run (Ray clusters,
roscore, servers, browsers). Whatever process is still below pytest when it ends
(a test's child that outlived its test) is terminated, then killed. A SIGTERM or SIGINT
handler that a test (or a fixture) installs in this process is replaced by the run's own
before and after each test.

Under pytest-xdist (``make test`` runs ``-n 2``) the controller runs no test: it passes a
SIGTERM on to its workers at once, and each ends its test as above (pytest-xdist's own
shutdown waits 5 s before it interrupts a busy worker and kills it at 10 s, cutting its
fixtures' teardown short: a run with a Ray test ended 10 s after the SIGTERM instead of
4.4-5.3 s); a Ctrl-C reaches the workers with it (one process group).

Under pytest-xdist the controller also loads (the first time on a machine: compiles) the
study's compiled kernels once, in a process of its own that starts with the workers, so
that the workers find them in the disk cache instead of each compiling them (a cold
cache: 2.5 min). A worker waits for it before each test, except a test marked
``own_cache`` (it compiles into an empty cache of its own), which runs meanwhile: on a
fresh clone the test of a cold compile and the controller's compile share the two cores.

The workers take the test files heaviest first (``FILE_SECONDS``; ``make test`` passes
``--no-loadscope-reorder``, so that pytest-xdist hands the files out in the collection's
order rather than by their number of tests), so that the two end together: in the number
order the heaviest files, a Ray cluster's and Chromium's, came last.

Hypothesis's tests run without its per-example deadline (200 ms by default): that is a
wall-clock bound, which only ``realtime`` tests may assert, and the first example of a
test pays for loading its compiled kernels (a second on a loaded machine; a compile on
a cold cache), which Hypothesis then reports as a flaky failure.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

import numpy as np
import psutil
import pytest
from hypothesis import settings

from lfdassist.demo import demo_scene, learn_demo_skill
from lfdassist.dmp import Skill

settings.register_profile("lfdassist", deadline=None)
settings.load_profile("lfdassist")

_before_run: dict[int, object] = {}  # the handlers before the run, put back at its end
_run_handlers: dict[int, object] = {}  # the run's own


_controller: list[bool] = []  # [True] in pytest-xdist's controller


def _interrupt(signum: int, frame: FrameType | None) -> None:
    """SIGTERM ends the run as Ctrl-C does; pytest-xdist's controller first passes it on
    to its workers (its children), so that each ends its test so."""
    if _controller:
        for worker in psutil.Process().children():
            with contextlib.suppress(psutil.Error):
                worker.send_signal(signal.SIGTERM)
    raise KeyboardInterrupt(f"signal {signal.Signals(signum).name}")


def _is_xdist_controller(config: pytest.Config) -> bool:
    """Whether this process hands the tests to pytest-xdist's workers (``-n N``)."""
    return config.pluginmanager.has_plugin("dsession")


# The kernels of a kinematic study: the compiled loop and each method's controller (what a
# study loads before it forks), loaded (the first time on a machine: compiled) by the
# controller's warm-up process.
_WARM_UP = """
from lfdassist.engine import warm_up
from lfdassist.study import StudyConfig, study_plan
from lfdassist.study._trial import warm_methods

warm_up()
config = StudyConfig(users=1, trials=1)
warm_methods(study_plan(config), config)
"""
_WARM_KEY = "lfdassist_warm_up"  # the workers' input: where the warm-up's status lands
_warm_up: list[Path] = []  # [the warm-up's folder] in the controller
_warm_done: list[bool] = []  # [True] in a worker once the warm-up ended well


def start_warm_up(folder: Path, code: str = _WARM_UP) -> Path:
    """Start the warm-up process (Python ``code``) with its output in ``folder``; the file
    that will hold its exit status and output.

    A thread waits for it and writes the status file atomically (exit status on the
    first line, then its output's end), so that a worker never reads half of it.
    """
    status = folder / "status"
    log = folder / "log"
    with log.open("wb") as out:
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=out, stderr=subprocess.STDOUT)

    def wait() -> None:
        code = proc.wait()
        tail = log.read_text(errors="replace")[-3000:]
        partial = folder / "status.tmp"
        partial.write_text(f"{code}\n{tail}", encoding="utf-8")
        os.replace(partial, status)

    threading.Thread(target=wait, name="lfdassist-warm-up", daemon=True).start()
    return status


def wait_for_warm_up(status: Path, poll: float = 0.1) -> None:
    """Return once the controller's warm-up has ended well; stop the run if it failed."""
    while not status.exists():
        time.sleep(poll)
    code, _, said = status.read_text(encoding="utf-8").partition("\n")
    if code != "0":
        pytest.exit(
            f"conftest: the kernels' warm-up failed (exit status {code}):\n{said}", returncode=3
        )


# Seconds that each test file took, setup and teardown included, summed over its tests:
# `pytest -n 2 --dist loadfile -m "not realtime"` on the 2-core development machine
# beside other jobs (load average 4-12), 2026-12-22. Only their order matters: under
# pytest-xdist the workers take the files in this order, then every other file in the
# collection's order (tests/test_conftest.py checks that each names a test file).
FILE_SECONDS: dict[str, float] = {
    "tests/test_engine.py": 542,
    "tests/test_sweep_ray.py": 243,
    "tests/test_signals.py": 180,
    "tests/test_cli_corpus_surfaces.py": 147,
    "tests/test_session_browser.py": 139,
    "tests/test_layering.py": 133,
    "tests/test_docs_examples.py": 129,
    "tests/test_study_faults.py": 109,
    "tests/test_study_command.py": 83,
    "tests/test_sweep.py": 82,
    "tests/test_robot_ros1.py": 71,
    "tests/test_users_world.py": 65,
    "tests/test_example_scripts.py": 61,
    "tests/test_fast_paths.py": 61,
    "tests/test_cli_startup.py": 48,
    "tests/test_session_robot.py": 40,
    "tests/test_study_docs.py": 35,
    "tests/test_study_runner.py": 34,
    "tests/test_bench.py": 34,
    "tests/test_loop.py": 34,
    "tests/test_robot_ros2.py": 32,
    "tests/test_cli_corpus.py": 31,
    "tests/test_sweep_stages.py": 27,
    "tests/test_session.py": 27,
}


def schedule_order(nodeids: list[str], own_cache: set[str]) -> list[int]:
    """The order in which pytest-xdist's workers should take the tests: indexes into ``nodeids``.

    Files by ``FILE_SECONDS``, heaviest first, then the others in their order; inside a
    file, the tests in ``own_cache`` (they need no warm cache) first, the others in their
    order. ``nodeids`` are pytest's ids, ``"tests/test_x.py::test_y[param]"``.
    """
    files: dict[str, int] = {}
    for nodeid in nodeids:
        files.setdefault(nodeid.split("::", 1)[0], len(files))

    def key(index: int) -> tuple[float, int, bool, int]:
        file = nodeids[index].split("::", 1)[0]
        return (-FILE_SECONDS.get(file, 0.0), files[file], nodeids[index] not in own_cache, index)

    return sorted(range(len(nodeids)), key=key)


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node: object) -> None:
    """pytest-xdist's controller, before it starts a worker: where the warm-up's status lands."""
    if _warm_up:
        node.workerinput[_WARM_KEY] = str(_warm_up[0] / "status")  # type: ignore[attr-defined]


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session: pytest.Session) -> None:
    if _is_xdist_controller(session.config):
        _controller.append(True)
        # Before pytest-xdist starts its workers (its own hook runs last).
        _warm_up.append(Path(tempfile.mkdtemp(prefix="lfdassist-warm-up-")))
        start_warm_up(_warm_up[0])


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """In a pytest-xdist worker: the tests in ``schedule_order`` (each worker collects the
    same order, which ``--no-loadscope-reorder`` makes the order of the hand-out)."""
    if not hasattr(config, "workerinput"):
        return
    own = {item.nodeid for item in items if item.get_closest_marker("own_cache")}
    order = schedule_order([item.nodeid for item in items], own)
    items[:] = [items[i] for i in order]


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    """In a pytest-xdist worker: wait for the controller's warm-up, unless the test is
    marked ``own_cache``."""
    status = getattr(item.config, "workerinput", {}).get(_WARM_KEY)
    if status is None or _warm_done or item.get_closest_marker("own_cache"):
        return
    wait_for_warm_up(Path(status))
    _warm_done.append(True)


def pytest_configure(config: pytest.Config) -> None:
    _before_run[signal.SIGTERM] = signal.signal(signal.SIGTERM, _interrupt)
    _run_handlers[signal.SIGTERM] = _interrupt
    _run_handlers[signal.SIGINT] = signal.getsignal(signal.SIGINT)


def _restore_run_handlers() -> None:
    for signum, handler in _run_handlers.items():
        if signal.getsignal(signum) is not handler:
            signal.signal(signum, handler)  # type: ignore[arg-type]


def _end_descendants(timeout: float = 5.0) -> list[str]:
    """Terminate, then kill, every process below this one; what was still running."""
    if "ray" in sys.modules:
        import ray

        if ray.is_initialized():
            ray.shutdown()
    children = psutil.Process().children(recursive=True)
    left = []
    for child in children:
        try:
            left.append(f"{child.pid} {child.name()}")
            child.terminate()
        except psutil.Error:
            pass
    _, alive = psutil.wait_procs(children, timeout=timeout)
    for child in alive:
        with contextlib.suppress(psutil.Error):
            child.kill()
    return left


def pytest_unconfigure(config: pytest.Config) -> None:
    left = _end_descendants()
    if left:
        sys.stderr.write(f"conftest: ended processes left by the tests: {', '.join(left)}\n")
    for folder in _warm_up:
        shutil.rmtree(folder, ignore_errors=True)
    for signum, handler in _before_run.items():
        signal.signal(signum, handler)  # type: ignore[arg-type]


@pytest.fixture(autouse=True)
def _signal_handlers() -> Iterator[None]:
    """The run's SIGTERM and SIGINT handlers, before and after each test (a test, or a
    fixture of a wider scope, may set its own)."""
    _restore_run_handlers()
    yield
    _restore_run_handlers()


@pytest.fixture(scope="session")
def ros1_master(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """One private ROS master for the whole run (each pytest-xdist worker: its own); its URI.

    A process joins ROS 1 once: rospy's node stays with the master it was started on, and
    a second master started later for another test file would never see this process's
    publishers and subscribers (``tests/test_session_robot.py`` waited forever for its
    ``/joy`` after ``tests/test_robot_ros1.py``). So every test file whose own process
    joins ROS 1 takes this master (``ROS_MASTER_URI`` is set to it for the run).
    """
    from robot_helpers import free_port, roscore

    folder = tmp_path_factory.mktemp("roscore")
    previous = os.environ.get("ROS_MASTER_URI")
    with roscore(free_port(), folder / "roscore.log") as uri:
        os.environ["ROS_MASTER_URI"] = uri
        try:
            yield uri
        finally:
            if previous is None:
                os.environ.pop("ROS_MASTER_URI", None)
            else:
                os.environ["ROS_MASTER_URI"] = previous


@pytest.fixture(scope="session")
def reach_skill() -> Skill:
    """The 6-DoF reach skill of the built-in demo (learned from 4 synthetic demos)."""
    return learn_demo_skill()


@pytest.fixture(scope="session")
def scene():  # type: ignore[no-untyped-def]
    return demo_scene()


def lift_move_lower(
    start: np.ndarray, goal: np.ndarray, lift: float = 0.1, n: int = 301, duration: float = 3.0
) -> tuple[np.ndarray, np.ndarray]:
    """Position-only min-jerk reach with a vertical bump, shape (n,), (n, 3)."""
    t = np.linspace(0.0, duration, n)
    s = t / duration
    s = 10 * s**3 - 15 * s**4 + 6 * s**5
    y = start + s[:, None] * (goal - start)
    y[:, 2] += lift * np.sin(np.pi * s)
    return t, y
