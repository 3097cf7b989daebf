"""Timing benchmarks of the real-time loop, the worlds, the study and skill learning.

The suite is the list :data:`BENCHMARKS`: each :class:`Benchmark` has a name, a unit, a
description, an optional target (a median, in its unit) and a ``measure`` function that
returns one timing sample per call, in seconds. :func:`run` measures them in order, prints
a table and returns (and optionally writes as JSON) one entry per figure with its name,
unit, median and 99th percentile. Later figures (one simulated step of each backend, the
study's throughput) are further entries of :data:`BENCHMARKS`.

What is timed is always the call alone: the scripted user
(:func:`lfdassist.demo.scripted_command`), the pose integration and any
setup stay outside the timed region; the first calls of each loop are warm-up and are not
reported. Samples are wall-clock times of single calls (``time.perf_counter``) with the
garbage collector left on, so the 99th percentile includes what a control loop would see
of it. BLAS is held to one thread while the suite runs (with threadpoolctl, part of the
``bench`` extra), so every figure is that of one core. The reference implementation of
the ``bench`` extra (movement_primitives 0.9.1) is measured on the same demonstration in
the same run, and each of its figures is also reported as a ratio to lfdassist's (theirs
over ours: above 1 means lfdassist is faster); without the extra they are left out with
a note.

Run from a source checkout: ``lfdassist bench [--json FILE]`` or
``python benchmarks/suite.py [--json FILE] [--only PREFIX ...] [--quick]``.
"""

from __future__ import annotations

import contextlib
import gc
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from lfdassist.assist import DMPController, Goal, HindsightController
from lfdassist.command import CommandScale
from lfdassist.demo import (
    GRASP_IN_OBJECT,
    demo_scene,
    learn_demo_skill,
    scripted_command,
    synthetic_reach,
)
from lfdassist.dmp import PoseDMP, PositionDMP, Skill
from lfdassist.spatial import Pose, integrate_twist, quat_exp, quat_log

__all__ = [
    "BENCHMARKS",
    "Benchmark",
    "Settings",
    "machine_info",
    "print_results",
    "run",
]

DT = 0.01
"""Control period of the timed loops, s (100 Hz)."""

_UNIT_SCALE = {"s": 1.0, "ms": 1e3, "us": 1e6}


@dataclass(frozen=True)
class Settings:
    """How many calls each benchmark makes.

    Parameters
    ----------
    steps : int, optional
        Timed calls of a control step (after ``warmup`` untimed ones).
    warmup : int, optional
        Untimed calls before the timed ones.
    calls : int, optional
        Timed calls of a fit or a rollout (at most; see ``budget``).
    budget : float, optional
        Wall time after which a slow benchmark stops adding samples, s (at least 10
        samples are always taken).
    startup_runs : int, optional
        Fresh interpreters started for the start-up figures.
    """

    steps: int = 2000
    warmup: int = 200
    calls: int = 200
    budget: float = 3.0
    startup_runs: int = 3

    @classmethod
    def quick(cls) -> Settings:
        """A few samples of everything: for tests of the suite itself, not for figures."""
        return cls(steps=20, warmup=5, calls=5, budget=0.2, startup_runs=1)


@dataclass(frozen=True)
class Benchmark:
    """One figure of the suite.

    Parameters
    ----------
    name : str
        Dotted name, e.g. ``"dmp_controller.step.3_goals"``.
    unit : str
        Unit of the reported median and p99. For ``"s"``, ``"ms"`` and ``"us"`` the
        samples are wall times in seconds; any other unit (a rate such as the study's
        simulated seconds per wall second) takes the samples as they are.
    description : str
        What exactly is measured.
    measure : callable
        ``Settings -> numpy.ndarray`` of samples (per-call wall times, s, for a time).
    target : float, optional
        Target for the median, in ``unit``: a maximum, or a minimum for a rate.
    rate : bool, optional
        Higher is better (a throughput). Its ``p99`` is then the 1st percentile, the
        bound that 99 % of the samples exceed, and its target is a minimum.
    requires : str, optional
        A module that must be importable (an optional extra); without it the figure is
        skipped with a note.
    compare_to : str, optional
        For a reference implementation's figure: the name of lfdassist's figure it is
        compared with. The run then adds ``"<name>.ratio"`` (theirs over ours).
    """

    name: str
    unit: str
    description: str
    measure: Callable[[Settings], np.ndarray] = field(repr=False)
    target: float | None = None
    rate: bool = False
    requires: str | None = None
    compare_to: str | None = None


# --- scenarios -----------------------------------------------------------------------------


@cache
def _reach_skill() -> Skill:
    """The built-in 6-DoF reach skill (position and quaternion DMP, 30 bases)."""
    return learn_demo_skill()


def table_goals(n: int) -> list[Goal]:
    """``n`` candidate objects: the demo scene's three, then others spread over the table."""
    _, goals = demo_scene()
    rng = np.random.default_rng(7)
    while len(goals) < n:
        radius, azimuth = rng.uniform(0.35, 0.65), rng.uniform(-1.2, 1.2)
        yaw = quat_exp(np.array([0.0, 0.0, 0.5 * rng.uniform(-np.pi, np.pi)]))
        position = [radius * np.cos(azimuth), radius * np.sin(azimuth), 0.05]
        goals.append(Goal(f"object{len(goals)}", Pose(position, yaw)))
    return goals[:n]


def _drive(
    controller: DMPController | HindsightController,
    goals: list[Goal],
    target: np.ndarray,
    settings: Settings,
    episode: int = 400,
) -> np.ndarray:
    """Per-step times of ``controller.step`` while a scripted user drives to ``target``.

    The pose is integrated from the executed command, so every step sees a new state; every
    ``episode`` steps the reach starts over (the reset is not timed).
    """
    rng = np.random.default_rng(0)
    scale = CommandScale()
    start, _ = demo_scene()
    pose = start
    n = settings.warmup + settings.steps
    times = np.empty(n)
    for k in range(n):
        if k % episode == 0:
            pose = start
            controller.reset(goals, pose)
        command = scripted_command(rng, pose.position, target)
        begin = time.perf_counter()
        out = controller.step(pose, command, DT)
        times[k] = time.perf_counter() - begin
        twist = scale.to_twist(out.executed)
        pose = integrate_twist(pose, twist, DT)
    return times[settings.warmup :]


def _dmp_controller(n_goals: int) -> Callable[[Settings], np.ndarray]:
    def measure(settings: Settings) -> np.ndarray:
        controller = DMPController(_reach_skill())
        goals = table_goals(n_goals)
        controller.reset(goals, demo_scene()[0])
        return _drive(controller, goals, controller.goal_poses[0].position, settings)

    return measure


def _grasp_targets(n: int) -> Callable[[Goal], list[Pose]]:
    """``n`` grasp poses around each object: the demo grasp turned about the vertical."""
    relative = [_turned_grasp(2.0 * np.pi * k / n) for k in range(n)]

    def targets(goal: Goal) -> list[Pose]:
        return [goal.pose.compose(r) for r in relative]

    return targets


def _turned_grasp(yaw: float) -> Pose:
    """:data:`GRASP_IN_OBJECT` turned by ``yaw`` about the object's vertical axis."""
    turn = Pose(np.zeros(3), quat_exp(np.array([0.0, 0.0, 0.5 * yaw])))
    return turn.compose(GRASP_IN_OBJECT)


def _hindsight(n_targets: int) -> Callable[[Settings], np.ndarray]:
    def measure(settings: Settings) -> np.ndarray:
        targets = _grasp_targets(n_targets) if n_targets > 1 else None
        controller = HindsightController(targets=targets)
        goals = table_goals(3)
        first = targets(goals[0])[0] if targets is not None else goals[0].pose
        return _drive(controller, goals, first.position, settings)

    return measure


@cache
def _demonstration() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 500-sample 6-DoF reach at 100 Hz: ``t`` (500,), position (500, 3), quaternion (500, 4)."""
    start, goals = demo_scene()
    demo = synthetic_reach(start, goals[0].pose, duration=4.99)
    assert demo.orientation is not None
    return demo.t, demo.position, demo.orientation


def _plain_6d() -> tuple[np.ndarray, np.ndarray]:
    """The demonstration as 6 independent dimensions: position and rotation vector."""
    t, y, q = _demonstration()
    return t, np.concatenate([y, 2.0 * quat_log(q)], axis=1)


def _time_calls(call: Callable[[], object], settings: Settings, warmup: int = 3) -> np.ndarray:
    """Per-call times of ``call``: ``settings.calls`` at most, stopping after the budget."""
    for _ in range(warmup):
        call()
    times: list[float] = []
    deadline = time.perf_counter() + settings.budget
    while len(times) < settings.calls and (len(times) < 10 or time.perf_counter() < deadline):
        begin = time.perf_counter()
        call()
        times.append(time.perf_counter() - begin)
    return np.array(times)


def _fit_plain(settings: Settings) -> np.ndarray:
    t, y6 = _plain_6d()
    return _time_calls(lambda: PositionDMP.fit([(t, y6)], n_basis=50), settings)


def _fit_pose(settings: Settings) -> np.ndarray:
    t, y, q = _demonstration()
    return _time_calls(lambda: PoseDMP.fit([(t, y, q)], n_basis=50), settings)


def _rollout_pose(settings: Settings) -> np.ndarray:
    t, y, q = _demonstration()
    dmp = PoseDMP.fit([(t, y, q)], n_basis=50)
    start, goal = Pose(y[0], q[0]), Pose(y[-1], q[-1])
    dt = dmp.tau / 1000
    return _time_calls(lambda: dmp.rollout(start, goal, dt=dt), settings)


def _rollout_plain(settings: Settings) -> np.ndarray:
    t, y6 = _plain_6d()
    dmp = PositionDMP.fit([(t, y6)], n_basis=50)
    dt = dmp.tau / 1000
    return _time_calls(lambda: dmp.rollout(y6[0], y6[-1], dt=dt), settings)


def _phases(n: int, alpha_x: float) -> np.ndarray:
    return np.exp(-alpha_x * np.arange(n) / n)


def _step_plain(settings: Settings) -> np.ndarray:
    """``PositionDMP.step`` of the 6-D DMP along its own output."""
    t, y6 = _plain_6d()
    dmp = PositionDMP.fit([(t, y6)], n_basis=50)
    n = settings.warmup + settings.steps
    phases = _phases(n, dmp.gains.alpha_x)
    y, v = y6[0].copy(), np.zeros(6)
    times = np.empty(n)
    for k in range(n):
        begin = time.perf_counter()
        y, v = dmp.step(y, v, phases[k], DT, y6[0], y6[-1])
        times[k] = time.perf_counter() - begin
    return times[settings.warmup :]


def _step_pose(settings: Settings) -> np.ndarray:
    """``PoseDMP.step`` (position and quaternion, :class:`Pose` in and out) along its output."""
    t, y, q = _demonstration()
    dmp = PoseDMP.fit([(t, y, q)], n_basis=50)
    start, goal = Pose(y[0], q[0]), Pose(y[-1], q[-1])
    n = settings.warmup + settings.steps
    phases = _phases(n, dmp.position.gains.alpha_x)
    pose, v = start, np.zeros(6)
    times = np.empty(n)
    for k in range(n):
        begin = time.perf_counter()
        pose, v = dmp.step(pose, v, phases[k], DT, start, goal)
        times[k] = time.perf_counter() - begin
    return times[settings.warmup :]


# --- movement_primitives 0.9.1, the reference DMP implementation -----------------------------


def _wxyz(q: np.ndarray) -> np.ndarray:
    """Scalar-last quaternions to the scalar-first order of pytransform3d."""
    return np.concatenate([q[:, 3:], q[:, :3]], axis=1)


def _mp_fit_plain(settings: Settings) -> np.ndarray:
    from movement_primitives.dmp import DMP

    t, y6 = _plain_6d()

    def fit() -> None:
        DMP(n_dims=6, execution_time=t[-1], dt=DT, n_weights_per_dim=50).imitate(t, y6)

    return _time_calls(fit, settings)


def _mp_fit_cartesian(settings: Settings) -> np.ndarray:
    from movement_primitives.dmp import CartesianDMP

    t, y, q = _demonstration()
    y7 = np.concatenate([y, _wxyz(q)], axis=1)

    def fit() -> None:
        CartesianDMP(execution_time=t[-1], dt=DT, n_weights_per_dim=50).imitate(t, y7)

    return _time_calls(fit, settings)


def _mp_step(cartesian: bool) -> Callable[[Settings], np.ndarray]:
    def measure(settings: Settings) -> np.ndarray:
        from movement_primitives.dmp import DMP, CartesianDMP

        t, y, q = _demonstration()
        dmp: Any
        if cartesian:
            data = np.concatenate([y, _wxyz(q)], axis=1)
            dmp = CartesianDMP(execution_time=t[-1], dt=DT, n_weights_per_dim=50)
        else:
            data = _plain_6d()[1]
            dmp = DMP(n_dims=6, execution_time=t[-1], dt=DT, n_weights_per_dim=50)
        dmp.imitate(t, data)
        dmp.configure(start_y=data[0], goal_y=data[-1])
        n = settings.warmup + settings.steps
        state, velocity = data[0].copy(), np.zeros(6)
        times = np.empty(n)
        for k in range(n):
            if k % 400 == 0:
                dmp.reset()
                state, velocity = data[0].copy(), np.zeros(6)
            begin = time.perf_counter()
            state, velocity = dmp.step(state, velocity)
            times[k] = time.perf_counter() - begin
        return times[settings.warmup :]

    return measure


# --- start-up: import time and the cost of the first calls -----------------------------------

_FIRST_CALLS = """
import json, sys, time
t0 = time.perf_counter()
import lfdassist
t1 = time.perf_counter()
sys.path.insert(0, sys.argv[1])
from suite import _first_calls
print(json.dumps({"import": t1 - t0, "first_calls": _first_calls()}))
"""
"""Start-up in a fresh interpreter: argv the folder of this file."""


def _first_calls() -> float:
    """Wall time of the first fit, rollout and controller steps in this interpreter, s."""
    t, y, q = _demonstration()
    start, goals = demo_scene()
    command = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
    begin = time.perf_counter()
    dmp = PoseDMP.fit([(t, y, q)], n_basis=50)
    dmp.rollout(Pose(y[0], q[0]), Pose(y[-1], q[-1]))
    skill = Skill(dmp, None, start, Pose(y[-1], q[-1]))
    dmp_controller = DMPController(skill)
    dmp_controller.reset(goals, start)
    dmp_controller.step(start, command, DT)
    hindsight = HindsightController()
    hindsight.reset(goals, start)
    hindsight.step(start, command, DT)
    return time.perf_counter() - begin


def _startup(settings: Settings, cold: bool) -> list[dict[str, float]]:
    """Run :data:`_FIRST_CALLS` in fresh interpreters; ``cold``: with an empty kernel cache."""
    results = []
    for _ in range(1 if cold else settings.startup_runs):
        env = dict(os.environ)
        with tempfile.TemporaryDirectory() as tmp:
            if cold:
                env["NUMBA_CACHE_DIR"] = tmp
            out = subprocess.run(
                [sys.executable, "-c", _FIRST_CALLS, str(Path(__file__).resolve().parent)],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
        results.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return results


def _startup_import(settings: Settings) -> np.ndarray:
    return np.array([r["import"] for r in _startup(settings, cold=False)])


def _startup_cli(*args: str) -> Callable[[Settings], np.ndarray]:
    """Wall time of ``python -m lfdassist ARGS`` in fresh interpreters, s."""

    def measure(settings: Settings) -> np.ndarray:
        times = []
        for _ in range(settings.startup_runs):
            begin = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "lfdassist", *args], capture_output=True, check=True
            )
            times.append(time.perf_counter() - begin)
        return np.array(times)

    return measure


def _startup_first_cached(settings: Settings) -> np.ndarray:
    return np.array([r["first_calls"] for r in _startup(settings, cold=False)])


def _startup_first_cold(settings: Settings) -> np.ndarray:
    return np.array([r["first_calls"] for r in _startup(settings, cold=True)])


# --- the suite -------------------------------------------------------------------------------

_SKILL = "built-in reach skill (6-DoF, 30 bases)"
_DEMO = "500-sample 6-DoF demo (100 Hz), 50 bases"


def _world_step(backend: str) -> Callable[[Settings], np.ndarray]:
    """Per-step times of one 100 Hz step of a world (physics + IK for MuJoCo)."""

    def measure(settings: Settings) -> np.ndarray:
        from lfdassist.sim import make_world
        from lfdassist.tasks import paper_layout

        layout = paper_layout()
        world = make_world(backend, layout)
        world.reset(layout)
        twist = np.array([0.02, 0.01, -0.01, 0.0, 0.0, 0.05])
        times = np.empty(settings.warmup + settings.steps)
        for k in range(times.size):
            sign = 1.0 if (k // 200) % 2 == 0 else -1.0
            begin = time.perf_counter()
            world.step(sign * twist, 0.0)
            times[k] = time.perf_counter() - begin
        return times[settings.warmup :]

    return measure


_STUDY_TRIALS = """
import json, sys, time
from lfdassist.study import StudyConfig, run_study_trial, trial_plan
backend, engine, runs = sys.argv[1], sys.argv[2], int(sys.argv[3])
config = StudyConfig(backend=backend, max_time=60.0)
plan = trial_plan(6, 2, ("dmp",), population="demo-like")
run_study_trial(plan[0], config, engine)
rates = []
for spec in plan[1 : 1 + runs]:
    begin = time.perf_counter()
    result = run_study_trial(spec, config, engine)
    rates.append(float(result.metrics["time"]) / (time.perf_counter() - begin))
print(json.dumps(rates))
"""
"""Study trials in a fresh interpreter: argv backend, engine, number of timed trials."""


def _study_throughput(backend: str, engine: str = "auto") -> Callable[[Settings], np.ndarray]:
    """Simulated seconds per wall second of whole study trials (DMP method, one core).

    Each sample is one trial of the study (a simulated user, the DMP controller with the
    shipped skills, the whole task, the per-step log and the trial's metrics), capped at
    60 simulated seconds, after one untimed trial (kernels loaded, skills read). They run
    in a fresh interpreter, as in a study's worker process: in the suite's own process,
    the objects of the benchmarks before make every garbage collection slower (a third
    of the rate of compiled trials). ``engine`` as in
    :func:`lfdassist.study.run_study_trial`: ``auto`` runs kinematic trials in the
    compiled loop, ``python`` in ``run_episode``.
    """

    def measure(settings: Settings) -> np.ndarray:
        runs = max(2, min(11, settings.calls // 20))
        if engine == "python" or backend == "mujoco":
            runs = max(2, runs // 3)  # slow trials: fewer
        out = subprocess.run(
            [sys.executable, "-c", _STUDY_TRIALS, backend, engine, str(runs)],
            capture_output=True,
            text=True,
            check=True,
        )
        return np.array(json.loads(out.stdout.strip().splitlines()[-1]))

    return measure


BENCHMARKS: list[Benchmark] = [
    Benchmark(
        "dmp_controller.step.3_goals",
        "us",
        f"DMPController.step, 3 candidate goals, {_SKILL}, scripted user",
        _dmp_controller(3),
        target=15.0,
    ),
    Benchmark(
        "dmp_controller.step.10_goals",
        "us",
        f"DMPController.step, 10 candidate goals, {_SKILL}",
        _dmp_controller(10),
    ),
    Benchmark(
        "dmp_controller.step.100_goals",
        "us",
        f"DMPController.step, 100 candidate goals, {_SKILL}",
        _dmp_controller(100),
        target=80.0,
    ),
    Benchmark(
        "hindsight.step.3x1",
        "us",
        "HindsightController.step, 3 goals x 1 target pose, 6-DoF",
        _hindsight(1),
        target=20.0,
    ),
    Benchmark(
        "hindsight.step.3x30",
        "us",
        "HindsightController.step, 3 goals x 30 target poses (grasps around each object)",
        _hindsight(30),
        target=100.0,
    ),
    Benchmark(
        "sim.step.kinematic",
        "us",
        "KinematicWorld.step, one 100 Hz step of the task (twist integration, task conditions)",
        _world_step("kinematic"),
    ),
    Benchmark(
        "sim.step.mujoco",
        "us",
        "MujocoWorld.step, one 100 Hz step (physics substeps, differential IK, task conditions)",
        _world_step("mujoco"),
    ),
    Benchmark(
        "study.throughput.kinematic",
        "sim s/s",
        "study trials (DMP method, simulated user, shipped skills), kinematic backend, "
        "compiled loop",
        _study_throughput("kinematic"),
        target=2000.0,
        rate=True,
    ),
    Benchmark(
        "study.throughput.kinematic_python",
        "sim s/s",
        "the same trials in the Python loop (run_episode), for comparison",
        _study_throughput("kinematic", "python"),
        rate=True,
    ),
    Benchmark(
        "study.throughput.mujoco",
        "sim s/s",
        "study trials (DMP method, simulated user, shipped skills), MuJoCo backend",
        _study_throughput("mujoco"),
        target=60.0,
        rate=True,
    ),
    Benchmark(
        "dmp.fit.plain_6d",
        "ms",
        f"PositionDMP.fit, 6 independent dimensions (position, rotation vector), {_DEMO}",
        _fit_plain,
        target=1.0,
    ),
    Benchmark(
        "dmp.fit.pose",
        "ms",
        f"PoseDMP.fit, 3-D position and quaternion orientation, {_DEMO}",
        _fit_pose,
        target=2.0,
    ),
    Benchmark(
        "dmp.rollout.pose",
        "ms",
        "PoseDMP.rollout, 1000 steps, position and quaternion, of the pose fit",
        _rollout_pose,
        target=2.0,
    ),
    Benchmark(
        "dmp.rollout.plain_6d",
        "ms",
        "PositionDMP.rollout, 1000 steps, of the 6-D fit",
        _rollout_plain,
        target=2.0,
    ),
    Benchmark(
        "dmp.step.plain_6d",
        "us",
        "PositionDMP.step, one 6-D state, of the 6-D fit",
        _step_plain,
    ),
    Benchmark(
        "dmp.step.pose",
        "us",
        "PoseDMP.step, one pose (Pose in and out), of the pose fit",
        _step_pose,
    ),
    Benchmark(
        "movement_primitives.fit.plain_6d",
        "ms",
        "movement_primitives DMP(n_dims=6).imitate, same demo, 50 weights per dimension",
        _mp_fit_plain,
        requires="movement_primitives",
        compare_to="dmp.fit.plain_6d",
    ),
    Benchmark(
        "movement_primitives.fit.cartesian",
        "ms",
        "movement_primitives CartesianDMP.imitate, same demo, 50 weights per dimension",
        _mp_fit_cartesian,
        requires="movement_primitives",
        compare_to="dmp.fit.pose",
    ),
    Benchmark(
        "movement_primitives.step.plain_6d",
        "us",
        "movement_primitives DMP.step (6-D, rk4-cython), dt 10 ms",
        _mp_step(cartesian=False),
        requires="movement_primitives",
        compare_to="dmp.step.plain_6d",
    ),
    Benchmark(
        "movement_primitives.step.cartesian",
        "us",
        "movement_primitives CartesianDMP.step (Cython steps), dt 10 ms",
        _mp_step(cartesian=True),
        requires="movement_primitives",
        compare_to="dmp.step.pose",
    ),
    Benchmark(
        "startup.import",
        "ms",
        "import lfdassist in a fresh interpreter",
        _startup_import,
    ),
    Benchmark(
        "startup.cli.help",
        "ms",
        "lfdassist --help in a fresh interpreter (the process, start to exit)",
        _startup_cli("--help"),
        target=500.0,
    ),
    Benchmark(
        "startup.cli.version",
        "ms",
        "lfdassist --version in a fresh interpreter (the process, start to exit)",
        _startup_cli("--version"),
        target=500.0,
    ),
    Benchmark(
        "startup.first_calls.cached",
        "ms",
        "first pose fit, rollout, DMP and hindsight step in a fresh interpreter",
        _startup_first_cached,
    ),
    Benchmark(
        "startup.first_calls.compile",
        "s",
        "the same with an empty kernel cache (compiles every kernel)",
        _startup_first_cold,
    ),
]
"""The suite, in the order it runs."""


# --- running and reporting -------------------------------------------------------------------


def machine_info() -> dict[str, Any]:
    """Machine, interpreter and library versions, for the record of a run."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions: dict[str, str | None] = {
        "python": platform.python_version(),
        "numpy": np.__version__,
    }
    for module in ("scipy", "numba", "movement_primitives", "threadpoolctl"):
        try:
            versions[module] = __import__(module).__version__
        except ImportError:
            versions[module] = None
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "versions": versions,
    }


def _available(module: str | None) -> bool:
    if module is None:
        return True
    try:
        __import__(module)
    except ImportError:
        return False
    return True


def _entry(bench: Benchmark, samples: np.ndarray) -> dict[str, Any]:
    scale = _UNIT_SCALE.get(bench.unit, 1.0)
    return {
        "name": bench.name,
        "unit": bench.unit,
        "median": float(np.median(samples)) * scale,
        "p99": float(np.percentile(samples, 1 if bench.rate else 99)) * scale,
        "samples": int(samples.size),
        "target": bench.target,
        "rate": bench.rate,
        "description": bench.description,
    }


def _ratio(theirs: dict[str, Any], ours: dict[str, Any]) -> dict[str, Any]:
    factor = _UNIT_SCALE[ours["unit"]] / _UNIT_SCALE[theirs["unit"]]
    return {
        "name": f"{theirs['name']}.ratio",
        "unit": "x",
        "median": theirs["median"] / (ours["median"] * factor),
        "p99": theirs["p99"] / (ours["p99"] * factor),
        "samples": min(theirs["samples"], ours["samples"]),
        "target": None,
        "rate": True,
        "description": f"{theirs['name']} over {ours['name']} (above 1: lfdassist is faster)",
    }


def run(
    json_path: str | os.PathLike[str] | None = None,
    *,
    only: Sequence[str] | None = None,
    settings: Settings | None = None,
    show: bool = True,
) -> list[dict[str, Any]]:
    """Run the suite, print a table and return one entry per figure.

    Parameters
    ----------
    json_path : path-like, optional
        Also write ``{"machine": ..., "figures": [...]}`` to this file (atomically); that
        it can be written is checked before the first benchmark runs.
    only : sequence of str, optional
        Run only the benchmarks whose name starts with one of these prefixes.
    settings : Settings, optional
        Sample counts; default :class:`Settings()` (the published figures).
    show : bool, optional
        Print progress and the table with rich (default True).

    Returns
    -------
    list of dict
        Per figure: ``name``, ``unit`` (``s``, ``ms``, ``us``, ``x`` for a ratio, or a
        rate's own), ``median``, ``p99`` (for a rate the 1st percentile, the worse side;
        for a ratio the ratio of the two p99s), ``samples``, ``target`` (for the median,
        in ``unit``; ``None`` without one), ``rate`` (higher is better) and
        ``description``. Figures whose optional module is missing are left out (and
        named in the printed notes).
    """
    if json_path is not None:
        from lfdassist.io import check_writable

        check_writable(json_path)
    settings = Settings() if settings is None else settings
    selected = [b for b in BENCHMARKS if only is None or any(b.name.startswith(p) for p in only)]
    from rich.console import Console

    console = Console(stderr=True, quiet=not show)
    results: list[dict[str, Any]] = []
    by_name: dict[str, dict[str, Any]] = {}
    notes: list[str] = []
    with _one_blas_thread(notes):
        for bench in selected:
            _measure(bench, settings, console, notes, results, by_name)
    if json_path is not None:
        payload = {"machine": machine_info(), "figures": results}
        from lfdassist.io import write_text_atomic

        write_text_atomic(json_path, json.dumps(payload, indent=1) + "\n")
    if show:
        print_results(results, notes)
    return results


def _one_blas_thread(notes: list[str]) -> contextlib.AbstractContextManager[Any]:
    """Hold BLAS to one thread (one core, as the targets are stated) if threadpoolctl is here.

    On a shared 2-core machine a second BLAS thread waits for a busy core: the reference
    fit then took 7 ms instead of 3 with another job running.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        notes.append(
            "threadpoolctl is not installed, so BLAS may use several threads "
            "(pip install 'lfdassist[bench]')"
        )
        return contextlib.nullcontext()
    limits: contextlib.AbstractContextManager[Any] = threadpool_limits(limits=1)
    return limits


def _measure(
    bench: Benchmark,
    settings: Settings,
    console: Any,
    notes: list[str],
    results: list[dict[str, Any]],
    by_name: dict[str, dict[str, Any]],
) -> None:
    """Run one benchmark and append its figure (and its ratio) to ``results``."""
    if not _available(bench.requires):
        notes.append(
            f"{bench.name}: skipped, {bench.requires} is not installed "
            "(pip install 'lfdassist[bench]')"
        )
        return
    with console.status(f"{bench.name} ..."):
        gc.collect()
        entry = _entry(bench, bench.measure(settings))
    results.append(entry)
    by_name[bench.name] = entry
    if bench.compare_to is not None and bench.compare_to in by_name:
        results.append(_ratio(entry, by_name[bench.compare_to]))


def print_results(
    results: Sequence[dict[str, Any]], notes: Sequence[str] = (), console: Any = None
) -> None:
    """Print figures from :func:`run` as a table (with rich).

    Parameters
    ----------
    results : sequence of dict
        Entries as returned by :func:`run`.
    notes : sequence of str, optional
        Lines printed under the table (skipped figures).
    console : rich.console.Console, optional
        Where to print; default standard output.
    """
    from rich.console import Console
    from rich.table import Table

    console = Console() if console is None else console
    info = machine_info()
    table = Table(title=f"lfdassist bench: {info['cpu']}, {info['cores']} cores")
    for column in ("figure", "unit", "median", "p99", "target", ""):
        table.add_column(column, justify="left" if column == "figure" else "right")
    for r in results:
        target, rate = r.get("target"), r.get("rate", False)
        verdict = bound = ""
        if target is not None:
            met = r["median"] >= target if rate else r["median"] <= target
            verdict = "[green]met[/green]" if met else "[red]missed[/red]"
            bound = f"{'>=' if rate else '<='} {target:g}"
        table.add_row(r["name"], r["unit"], f"{r['median']:.4g}", f"{r['p99']:.4g}", bound, verdict)
    console.print(table)
    for note in notes:
        console.print(f"note: {note}", markup=False, soft_wrap=True)


def main(argv: Sequence[str] | None = None) -> None:
    """``python benchmarks/suite.py [--json FILE] [--only PREFIX ...] [--quick]``."""
    import argparse

    parser = argparse.ArgumentParser(prog="python benchmarks/suite.py", description=__doc__)
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")
    parser.add_argument("--only", nargs="*", default=None, help="name prefixes to run")
    parser.add_argument("--quick", action="store_true", help="few samples (checks the suite)")
    args = parser.parse_args(argv)
    run(args.json, only=args.only, settings=Settings.quick() if args.quick else None)


if __name__ == "__main__":
    main()
