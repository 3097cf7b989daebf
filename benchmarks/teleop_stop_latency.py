"""The teleop safety stop: time from the last report to the first zero command.

The runs of ``tests/test_teleop_safety.py``, with the figures printed: 24 runs in
simulated time (the loop's clock is the world's time, a stamped report at a random moment
of each period) and 24 in real time (``TeleopLoop.run`` at 100 Hz; a thread feeds the
device every 1-4 ms for 50-165 ms and goes silent; every command reaching the world is
stamped with :func:`time.monotonic`). Real-time runs in which the machine woke a step more
than ``STOP_LEAD`` late are listed apart, with that lateness.

Run: ``.venv/bin/python benchmarks/teleop_stop_latency.py``; ``--record FILE`` also writes
the figures as a record (``docs/data/README.md``: ``docs/data/teleop/stop-latency.json`` is
docs/teleop.md's).
"""

from __future__ import annotations

import argparse
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from lfdassist._records import write_record
from lfdassist.assist import make_controller
from lfdassist.sim import DT, Observation, make_world
from lfdassist.skills import shipped_skills
from lfdassist.teleop import STALE_AFTER, InputState, TeleopLoop

RUNS = 24
SKILLS = shipped_skills()


class Device:
    """An input device fed from elsewhere: ``last_input`` is its last report's time."""

    def __init__(self) -> None:
        self.last_input: float | None = None

    def poll(self) -> InputState:
        return InputState(np.array([0.0, 0.7, 0.0]), False, False, True)

    def close(self) -> None:
        pass


class Stamped:
    """A world that stamps each command it receives (``True``: the zero command)."""

    def __init__(self, world: Any, clock: Any) -> None:
        self._world, self._clock = world, clock
        self.commands: list[tuple[float, bool]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self._world, name)

    def step(self, twist: Any = None, gripper: float = 0.0) -> Observation:
        self.commands.append((self._clock(), twist is None))
        return self._world.step(twist, gripper)  # type: ignore[no-any-return]


class SimClock:
    """The simulated time of a loop (set after the loop exists), s."""

    def __init__(self) -> None:
        self.loop: TeleopLoop | None = None

    def __call__(self) -> float:
        return 0.0 if self.loop is None else self.loop.count * DT


def controllers(name: str) -> Any:
    return make_controller("direct", SKILLS[name])


def feed(device: Device, span: float, rng: np.random.Generator, last: list[float]) -> None:
    """Report every 1-4 ms for ``span`` s, then go silent; ``last[0]`` is the last report."""
    end = time.monotonic() + span
    while (now := time.monotonic()) < end:
        device.last_input = last[0] = now
        time.sleep(float(rng.uniform(0.001, 0.004)))


def first_stop(commands: list[tuple[float, bool]], last: float) -> float:
    return next(t for t, zero in commands if zero and t >= last) - last


def simulated(rng: np.random.Generator) -> list[float]:
    out = []
    for run in range(RUNS):
        device = Device()
        clock = SimClock()
        world = Stamped(make_world("kinematic"), clock)
        loop = TeleopLoop(world, device, controllers, clock=clock)  # type: ignore[arg-type]
        clock.loop = loop
        for _ in range(5 + run):
            device.last_input = clock() - float(rng.uniform(0.0, DT))
            loop.step()
        assert device.last_input is not None
        last = device.last_input
        for _ in range(20):
            loop.step()
        out.append(first_stop(world.commands, last))
    return out


def real() -> tuple[list[float], list[tuple[float, float]]]:
    good, disturbed = [], []
    for run in range(RUNS):
        device = Device()
        world = Stamped(make_world("kinematic"), time.monotonic)
        loop = TeleopLoop(world, device, controllers)  # type: ignore[arg-type]
        device.last_input = time.monotonic()
        span = 0.05 + 0.005 * run
        rng = np.random.default_rng(run)
        last = [time.monotonic()]

        feeder = threading.Thread(target=feed, args=(device, span, rng, last), daemon=True)
        feeder.start()
        loop.run(duration=0.1 + 0.005 * run + 2 * STALE_AFTER, realtime=True)
        feeder.join()
        latency = first_stop(world.commands, last[0])
        if loop.late_wakeups:
            disturbed.append((latency, loop.worst_lateness))
        else:
            good.append(latency)
    return good, disturbed


def main(record: Path | None = None) -> None:
    sim = np.array(simulated(np.random.default_rng(14))) * 1e3
    good, disturbed = real()
    rt = np.array(good) * 1e3
    print(f"simulated time: max {sim.max():.2f} ms, median {np.median(sim):.2f} ms, "
          f"min {sim.min():.2f} ms over {sim.size} runs")  # fmt: skip
    print(f"real time: max {rt.max():.2f} ms, median {np.median(rt):.2f} ms, "
          f"min {rt.min():.2f} ms over {rt.size} runs")  # fmt: skip
    shown = ", ".join(f"{a * 1e3:.1f} ms (woken {b * 1e3:.1f} ms late)" for a, b in disturbed)
    print(f"disturbed real-time runs: {len(disturbed)}{': ' + shown if shown else ''}")
    if record is not None:  # docs/teleop.md's figures (docs/data/README.md)
        write_record(
            record,
            "teleop safety stop: last report to the first zero command, ms",
            ("clock", "runs", "max", "median", "min"),
            [
                (name, str(v.size), *(f"{f(v):.1f}" for f in (np.max, np.median, np.min)))
                for name, v in (("simulated", sim), ("real", rt))
            ],
            figures={"runs": str(RUNS), "disturbed": str(len(disturbed))},
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--record", type=Path, help="also write the figures as a record (JSON)")
    main(parser.parse_args().record)
