"""Simulated seconds per second of study trials, by wall and by CPU time, best of repeats.

The scenario of the timing suite's ``study.throughput.*`` figures (DMP trials of
``demo-like`` users with the shipped skills, 60 simulated s at most, after one untimed
trial), each trial run ``--repeats`` times and its fastest run kept. On a machine shared
with other jobs the CPU time (``time.process_time``) and the fastest of a few runs move
far less than the wall time of one run, so two versions can be compared in turns.

Run: ``taskset -c 0 .venv/bin/python benchmarks/study_throughput.py kinematic --trials 8
--repeats 3`` (or ``mujoco``).
"""

from __future__ import annotations

import argparse
import time

from threadpoolctl import threadpool_limits

from lfdassist.study import StudyConfig, run_study_trial, trial_plan


def main() -> None:
    """Print the rates of ``--trials`` trials of the chosen backend."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("backend", choices=["kinematic", "mujoco"])
    parser.add_argument("--trials", type=int, default=8, help="timed trials (at most 11)")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each trial")
    args = parser.parse_args()
    config = StudyConfig(backend=args.backend, max_time=60.0)
    plan = trial_plan(6, 2, ("dmp",), population="demo-like")
    run_study_trial(plan[0], config, "auto")  # kernels loaded, skills read
    simulated = wall = cpu = 0.0
    for spec in plan[1 : 1 + args.trials]:
        walls, cpus = [], []
        for _ in range(args.repeats):
            begin, begin_cpu = time.perf_counter(), time.process_time()
            result = run_study_trial(spec, config, "auto")
            walls.append(time.perf_counter() - begin)
            cpus.append(time.process_time() - begin_cpu)
        simulated += float(result.metrics["time"])
        wall += min(walls)
        cpu += min(cpus)
    print(
        f"{args.backend}: {args.trials} trials, {simulated:.0f} simulated s; fastest of "
        f"{args.repeats}: {simulated / wall:.0f} simulated s per wall s, "
        f"{simulated / cpu:.0f} per CPU s"
    )


if __name__ == "__main__":
    with threadpool_limits(limits=1):  # one BLAS thread: the cores are not oversubscribed
        main()
