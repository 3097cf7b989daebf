"""The fixed cost of Ray on this machine: starting a local cluster and a worker's first trial.

Run from a source checkout with the ``ray`` extra installed::

    .venv/bin/python benchmarks/ray_overhead.py

Prints the time ``ray.init(num_cpus=2)`` takes, and the time of each of two workers'
first task, which imports the study and loads the compiled loop (what a worker does
before its first trial; the loop must be compiled once before, e.g. by a study).
"""

from __future__ import annotations

import logging
import time

import ray


@ray.remote(num_cpus=1)
def first_task() -> float:
    start = time.perf_counter()
    from lfdassist.engine import warm_up

    warm_up()
    return time.perf_counter() - start


def main() -> None:
    start = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    started = time.perf_counter()
    firsts = ray.get([first_task.remote(), first_task.remote()])
    both = time.perf_counter()
    ray.shutdown()
    ended = time.perf_counter()
    print(f"ray.init(num_cpus=2): {started - start:.1f} s")
    print(f"first task of each worker (import, compiled loop): {firsts[0]:.1f}, {firsts[1]:.1f} s")
    print(f"until both returned: {both - started:.1f} s; shutdown {ended - both:.1f} s")


if __name__ == "__main__":
    main()
