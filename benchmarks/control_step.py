"""Time of one control step of the DMP controller, against a 100 Hz control period.

The skill is the built-in 6-DoF reach (``lfdassist.demo.learn_demo_skill``: position and
quaternion DMP, 30 bases) and the scene has three candidate goals (bottle, cup, bowl), or
100 (those three, then objects spread over the table, as the timing suite places them). A
scripted user pushes the joystick towards the bottle with 60 % deflection and direction
noise (``lfdassist.demo.scripted_command``), and the pose is integrated from the executed
command, so every timed step sees a fresh state: with the default configuration each
goal's phase, its pursuit (the nearest point of its rollout path and the target ahead),
the trajectory predictor's belief, arbitration and the blend. The pose integration and
the user model are outside the timed region; the reach starts over every 400 steps (the
reset is not timed).

Also timed: a step with zero input (no goal is stepped; only the pause clock runs) and
``PoseDMP.step`` alone (one goal's position and orientation DMP).

Run: ``.venv/bin/python benchmarks/control_step.py`` (pinned to one core: ``taskset -c 0
...``); ``--runs 3`` times every call three times, ``--record FILE`` also writes the
medians and 99th percentiles of each run as a record (``docs/data/README.md``:
``docs/data/benchmarks/control-step.json`` is the docs' table). The timing suite
(``lfdassist bench``, ``benchmarks/suite.py``) measures this and more, with targets.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from lfdassist._records import write_record
from lfdassist.assist import DMPController
from lfdassist.command import CommandScale
from lfdassist.demo import demo_scene, learn_demo_skill, scripted_command
from lfdassist.spatial import integrate_twist
from suite import table_goals

DT = 0.01
"""Control period, s (100 Hz)."""

WARMUP = 200
STEPS = 2000
EPISODE = 400
"""Steps after which the reach starts over from the start pose."""


def report(label: str, samples: np.ndarray) -> None:
    """Print statistics of per-call times ``samples`` (s)."""
    us = 1e6 * samples
    print(
        f"{label:<34} {us.mean():8.1f} {np.median(us):8.1f} {np.percentile(us, 99):8.1f} "
        f"{us.max():8.1f} {100 * us.mean() / (1e6 * DT):8.2f} "
        f"{100 * np.percentile(us, 99) / (1e6 * DT):8.2f}"
    )


def time_controller(zero_input: bool, n_goals: int = 3) -> np.ndarray:
    """Per-step times (s) of ``DMPController.step`` over scripted reaches."""
    rng = np.random.default_rng(0)
    skill = learn_demo_skill()
    start, _ = demo_scene()
    goals = table_goals(n_goals)
    controller = DMPController(skill)
    controller.reset(goals, start)
    target = controller.goal_poses[0]
    scale = CommandScale()
    pose = start
    times = np.empty(WARMUP + STEPS)
    for k in range(WARMUP + STEPS):
        if k % EPISODE == 0:
            pose = start
            controller.reset(goals, pose)
        command = (
            np.zeros(6) if zero_input else scripted_command(rng, pose.position, target.position)
        )
        begin = time.perf_counter()
        out = controller.step(pose, command, DT)
        times[k] = time.perf_counter() - begin
        twist = scale.to_twist(out.executed)
        pose = integrate_twist(pose, twist, DT)
    return times[WARMUP:]


def time_pose_dmp_step() -> np.ndarray:
    """Per-call times (s) of ``PoseDMP.step`` for one goal, following its own output."""
    skill = learn_demo_skill()
    start, goals = demo_scene()
    goal = skill.goal_for(goals[0].pose)
    dmp = skill.dmp
    pose, velocity = start, np.zeros(dmp.velocity_size)
    alpha_x = dmp.position.gains.alpha_x
    times = np.empty(WARMUP + STEPS)
    n = WARMUP + STEPS
    for k in range(n):
        phase = float(np.exp(-alpha_x * k / n))
        begin = time.perf_counter()
        pose, velocity = dmp.step(pose, velocity, phase, DT, start, goal)
        times[k] = time.perf_counter() - begin
    return times[WARMUP:]


def record_rows(medians: dict[str, list[float]], p99s: dict[str, list[float]]) -> list[list[str]]:
    """The record's rows: per call, its median and p99 (µs) of each run, comma-separated.

    Parameters
    ----------
    medians, p99s : dict of str to list of float
        Per case label (``"DMPController.step, 3 goals"``), the median and the 99th
        percentile of each run, µs.

    Returns
    -------
    list of list of str
        ``["`DMPController.step`, 3 goals", "24.0, 23.7", "95, 57"]`` (the docs' row names).
    """
    rows = []
    for label, values in medians.items():
        call, _, case = label.partition(", ")
        rows.append(
            [
                f"`{call}`, {case}",
                ", ".join(f"{v:.1f}" for v in values),
                ", ".join(f"{v:.0f}" for v in p99s[label]),
            ]
        )
    return rows


def main(record: Path | None = None, runs: int = 1) -> None:
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}; "
        f"{STEPS} timed calls after {WARMUP} warm-up calls; period {1e3 * DT:.0f} ms"
    )
    header = (
        f"{'':<34} {'mean us':>8} {'median':>8} {'p99':>8} {'max':>8} {'mean %':>8} {'p99 %':>8}"
    )
    cases: list[tuple[str, Callable[[], np.ndarray]]] = [
        ("DMPController.step, 3 goals", lambda: time_controller(zero_input=False)),
        ("DMPController.step, 100 goals", lambda: time_controller(False, n_goals=100)),
        ("DMPController.step, zero input", lambda: time_controller(zero_input=True)),
        ("PoseDMP.step, 1 goal (6-DoF)", time_pose_dmp_step),
    ]
    medians: dict[str, list[float]] = {label: [] for label, _ in cases}
    p99s: dict[str, list[float]] = {label: [] for label, _ in cases}
    for run_index in range(runs):
        if runs > 1:
            print(f"run {run_index + 1} of {runs}")
        print(header)
        print("-" * len(header))
        for label, run in cases:
            samples = run()
            report(label, samples)
            median, p99 = 1e6 * np.percentile(samples, [50, 99])
            medians[label].append(float(median))
            p99s[label].append(float(p99))
    print("% = share of the 10 ms control period")
    if record is not None:  # the docs' table (docs/data/README.md)
        what = "control-step time, µs" + (f", {runs} runs" if runs > 1 else "")
        write_record(record, what, ("call", "median", "p99"), record_rows(medians, p99s))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--record", type=Path, help="also write the table as a record (JSON)")
    parser.add_argument(
        "--runs", type=int, default=1, help="time every call this many times (a figure per run)"
    )
    args = parser.parse_args()
    if args.runs < 1:
        parser.error(f"--runs {args.runs}: expected 1 or more")
    with threadpool_limits(limits=1):  # one BLAS thread: the cores are not oversubscribed
        main(args.record, args.runs)
