"""Time of ``DMPController.reset`` and ``restart`` with the shipped skills.

Each shipped skill (``reach``, ``pour``, ``return``) gets a controller with the default
configuration (the trajectory predictor and the pursuit: each reset rolls the skill out to
every goal) and the demonstration scene's three candidate objects; ``reset`` and
``restart`` are timed from the scene's start pose, the fastest of ``--runs`` runs of
``--calls`` calls each kept (the figures of a machine shared with other jobs move far less
than the mean). ``reset`` computes its plan (the kept plans are forgotten before each
call, as for a subtask that starts from a new pose); ``kept`` is a reset that finds the
plan of the same pose and goals kept (a study trial's first subtask).

Run: ``taskset -c 1 .venv/bin/python benchmarks/dmp_reset.py`` (``--calls 200 --runs 5``).
"""

from __future__ import annotations

import argparse
import time

from threadpoolctl import threadpool_limits

from lfdassist.assist import DMPController, _dmp
from lfdassist.demo import demo_scene
from lfdassist.skills import shipped_skills


def time_calls(call: object, calls: int, runs: int) -> float:
    """The fastest mean time (s) of ``calls`` calls of ``call`` over ``runs`` runs."""
    assert callable(call)
    best = float("inf")
    for _ in range(runs):
        begin = time.perf_counter()
        for _ in range(calls):
            call()
        best = min(best, (time.perf_counter() - begin) / calls)
    return best


def main() -> None:
    """Print the time of one reset and one restart per shipped skill, in ms."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=200, help="calls per run")
    parser.add_argument("--runs", type=int, default=5, help="runs (the fastest is kept)")
    args = parser.parse_args()
    start, goals = demo_scene()
    for name, skill in shipped_skills().items():
        controller = DMPController(skill)
        controller.reset(goals, start)  # kernels loaded

        def computed(c: DMPController = controller) -> None:
            _dmp._PLANS.clear()
            c.reset(goals, start)

        reset = time_calls(computed, args.calls, args.runs)
        kept = time_calls(lambda c=controller: c.reset(goals, start), args.calls, args.runs)
        restart = time_calls(lambda c=controller: c.restart(start), args.calls, args.runs)
        print(
            f"{name:<8} reset {1e3 * reset:7.3f} ms  kept {1e3 * kept:7.3f} ms  "
            f"restart {1e3 * restart:7.3f} ms"
        )


if __name__ == "__main__":
    with threadpool_limits(limits=1):  # one BLAS thread
        main()
