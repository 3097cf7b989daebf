"""Simulated seconds per second of study trials, by wall and by CPU time, best of repeats.

The scenario of the timing suite's ``study.throughput.*`` figures (DMP trials of
``demo-like`` users with the shipped skills, 60 simulated s at most, after one untimed
trial), each trial run ``--repeats`` times and its fastest run kept. On a machine shared
with other jobs the CPU time (``time.process_time``) and the fastest of a few runs move
far less than the wall time of one run, so two versions can be compared in turns. Each
run of a trial finds the DMP controllers' kept reset plans (``assist._dmp._PLANS``) as a
study's worker has them: the first subtask's, not those the run before left (a run
again of the same trial would find all its resets planned).

``--breakdown`` also prints where a trial's CPU time goes: the compiled loop, the
subtasks' starts (and within them the controllers' construction and resets, the
observations, the user's plans), the restarts after pauses, the log's frame and the
trial's measures, in ms per trial over every run of every trial. The functions are
timed by wrapping them here, which adds about a microsecond per call (a few dozen calls
a trial).

Run: ``taskset -c 0 .venv/bin/python benchmarks/study_throughput.py kinematic --trials 8
--repeats 3`` (or ``mujoco``; ``--breakdown``).
"""

from __future__ import annotations

import argparse
import functools
import time
from collections import Counter, defaultdict
from collections.abc import Callable
from typing import Any

from threadpoolctl import threadpool_limits

from lfdassist.study import StudyConfig, run_study_trial, trial_plan

PARTS = (
    ("lfdassist.loop._trial", "advance", "compiled loop (advance)"),
    ("lfdassist.loop._compiled:_Loop", "start_subtask", "subtask starts, in all"),
    ("lfdassist.study._trial", "make_controller", "  make_controller"),
    ("lfdassist.assist._dmp:DMPController", "reset", "  DMPController.reset"),
    ("lfdassist.loop._compiled:_Loop", "observation", "  observations (and the last)"),
    ("lfdassist.loop._compiled:_Loop", "start_user", "  the user's plans (and replans)"),
    ("lfdassist.assist._dmp:DMPController", "restart", "DMPController.restart"),
    ("lfdassist.loop._log", "log_frame", "log_frame"),
    ("lfdassist.study._trial", "trial_metrics", "trial_metrics"),
    ("lfdassist.study._trial", "make_world", "make_world"),
)
"""What ``--breakdown`` times: (module[:class], function, label)."""


def _wrap(where: str, name: str, label: str, spent: dict[str, float], calls: Counter[str]) -> None:
    """Replace ``where.name`` by a wrapper that adds its CPU time to ``spent[label]``."""
    import importlib

    module, _, cls = where.partition(":")
    owner: Any = importlib.import_module(module)
    if cls:
        owner = getattr(owner, cls)
    function: Callable[..., Any] = getattr(owner, name)

    @functools.wraps(function)
    def timed(*args: Any, **kwargs: Any) -> Any:
        begin = time.process_time()
        try:
            return function(*args, **kwargs)
        finally:
            spent[label] += time.process_time() - begin
            calls[label] += 1

    setattr(owner, name, timed)


def _kept_plans() -> dict[tuple[object, ...], object]:
    """The DMP controllers' kept reset plans (``assist._dmp._PLANS``) now."""
    from lfdassist.assist import _dmp

    return dict(_dmp._PLANS)


def _keep_plans(plans: dict[tuple[object, ...], object]) -> None:
    """Make ``plans`` the kept reset plans again, forgetting any kept since."""
    from lfdassist.assist import _dmp

    _dmp._PLANS.clear()
    _dmp._PLANS.update(plans)


def main() -> None:
    """Print the rates of ``--trials`` trials of the chosen backend."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("backend", choices=["kinematic", "mujoco"])
    parser.add_argument("--trials", type=int, default=8, help="timed trials (at most 11)")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each trial")
    parser.add_argument("--breakdown", action="store_true", help="where the CPU time goes")
    args = parser.parse_args()
    spent: dict[str, float] = defaultdict(float)
    calls: Counter[str] = Counter()
    if args.breakdown:
        for where, name, label in PARTS:
            _wrap(where, name, label, spent, calls)
    config = StudyConfig(backend=args.backend, max_time=60.0)
    plan = trial_plan(6, 2, ("dmp",), population="demo-like")
    run_study_trial(plan[0], config, "auto")  # kernels loaded, skills read
    # Each run finds the DMP resets' plans a study's worker has kept by then: the first
    # subtask's (the same in every trial), not those of the run before (the same trial).
    kept = _kept_plans()
    spent.clear()
    calls.clear()
    simulated = wall = cpu = total_cpu = 0.0
    for spec in plan[1 : 1 + args.trials]:
        walls, cpus = [], []
        for _ in range(args.repeats):
            _keep_plans(kept)
            begin, begin_cpu = time.perf_counter(), time.process_time()
            result = run_study_trial(spec, config, "auto")
            walls.append(time.perf_counter() - begin)
            cpus.append(time.process_time() - begin_cpu)
        simulated += float(result.metrics["time"])
        wall += min(walls)
        cpu += min(cpus)
        total_cpu += sum(cpus)
    print(
        f"{args.backend}: {args.trials} trials, {simulated:.0f} simulated s; fastest of "
        f"{args.repeats}: {simulated / wall:.0f} simulated s per wall s, "
        f"{simulated / cpu:.0f} per CPU s"
    )
    if args.breakdown:
        runs = args.trials * args.repeats
        print(f"CPU time per trial, mean of {runs} runs: {1e3 * total_cpu / runs:.2f} ms")
        for _, _, label in PARTS:
            print(
                f"  {label:<34} {1e3 * spent[label] / runs:6.2f} ms  "
                f"{calls[label] / runs:4.1f} calls"
            )


if __name__ == "__main__":
    with threadpool_limits(limits=1):  # one BLAS thread: the cores are not oversubscribed
        main()
