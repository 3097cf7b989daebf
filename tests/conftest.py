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
4.4-5.3 s); a Ctrl-C reaches the workers with it (one process group). Before the workers
start, the controller loads (the first time on a machine: compiles) the study's compiled
kernels once, so that the workers find them in the disk cache instead of each compiling
them (a cold cache: 2.5 min).

Hypothesis's tests run without its per-example deadline (200 ms by default): that is a
wall-clock bound, which only ``realtime`` tests may assert, and the first example of a
test pays for loading its compiled kernels (a second on a loaded machine; a compile on
a cold cache), which Hypothesis then reports as a flaky failure.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Iterator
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


def _warm_kernels() -> None:
    """Load (the first time on a machine: compile) the kernels of a kinematic study:
    the compiled loop and each method's controller (what a study does before it forks)."""
    from lfdassist.engine import warm_up
    from lfdassist.study import StudyConfig, study_plan
    from lfdassist.study._trial import warm_methods

    warm_up()
    config = StudyConfig(users=1, trials=1)
    warm_methods(study_plan(config), config)


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session: pytest.Session) -> None:
    if _is_xdist_controller(session.config):
        _controller.append(True)
        _warm_kernels()  # before pytest-xdist starts its workers (its own hook runs last)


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
