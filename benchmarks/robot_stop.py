"""The robot stop of ``lfdassist teleop --robot ... --input joy``: two faults, many runs.

Real processes on one machine: the fake driver (``lfdassist robot fake-driver``, which
records when each twist arrives), the teleop process (``--method direct``) and a joystick
process that publishes ``sensor_msgs/Joy`` at 50 Hz (the stick at half deflection, its
direction flipped every 0.5 s so the arm stays in the workspace box). Both clocks are the
machine's monotonic clock.

- ``input``: each run (after one not counted) starts a joystick process, lets it publish
  for 0.5-0.7 s and kills it with SIGKILL; the figure is the time from its last Joy
  message (the moment its publish was called) to the arrival at the driver of the first
  zero twist. The teleop loop stops the arm at most ``STALE_AFTER`` (100 ms) after the
  last report arrived.
- ``state``: one joystick process publishes throughout; each run freezes the driver's
  state topic (SIGUSR1: no pose, no fingers) for 0.5 s, then thaws it (SIGUSR2); the
  figure is the time from the last pose it published to the arrival of the first zero
  twist. The robot world stops the arm before the pose is ``SafetyLimits.state_stale``
  (200 ms) old.

Over ROS 2 the fake driver's arrival time is the middleware's reception time (its Python
callback may run later); over ROS 1 it is the callback's time.

Run: ``python benchmarks/robot_stop.py ros1`` (starts a private roscore) or
``python benchmarks/robot_stop.py ros2`` (rclpy from lfdassist[ros2], Fast DDS, its own
domain, localhost discovery); ``--runs N`` (default 20 per fault), ``--fault input|state``
for one of them. Prints one JSON line: per fault the median and max in ms, every run's
figure and the machine's load average; ``--record FILE`` also writes the medians and
maxima as a record (``docs/data/README.md``: ``docs/data/robot/stop-ros1.json`` and
``stop-ros2.json`` are the figures of docs/robot.md).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from lfdassist._records import write_record

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from robot_helpers import (
    Pacer,
    child_env,
    fake_session,
    frozen_stops,
    read_record,
    ros_graph,
    stop,
    wait_for,
)

FLIP = 25
"""Joy messages (at 50 Hz) between flips of the stick's direction."""


def joystick(ros: str, out: Path, sign: float) -> None:
    """Publish Joy at 50 Hz until killed; a line per message (when it was sent) in ``out``.

    The stick starts at ``sign`` times half deflection.
    """
    if ros == "ros1":
        from lfdassist.robot import ros1
        from lfdassist.robot._ros1 import init_ros1_node

        r = ros1()
        init_ros1_node("stop_joy")
        pub: Any = r.rospy.Publisher("/joy", r.sensor_msgs.Joy, queue_size=10, tcp_nodelay=True)
        joy_type = r.sensor_msgs.Joy
        connected = pub.get_num_connections
    else:
        from lfdassist.robot import ros2

        r2 = ros2()
        node = r2.rclpy.create_node("stop_joy")
        pub = node.create_publisher(r2.sensor_msgs.Joy, "/joy", 10)
        joy_type = r2.sensor_msgs.Joy
        connected = pub.get_subscription_count
    wait_for(lambda: connected() > 0, 60.0, "the teleop node's /joy")
    with open(out, "a") as f:
        pacer = Pacer(0.02)
        k = 0
        while True:
            msg = joy_type()
            msg.axes = [-0.5 * sign if (k // FLIP) % 2 else 0.5 * sign, 0.0, 0.0]
            msg.buttons = [0, 0]
            t = time.monotonic()
            pub.publish(msg)
            f.write(f"{t!r}\n")
            f.flush()
            k += 1
            pacer.tick()


def _start_joystick(ros: str, out: Path, folder: Path, sign: int) -> subprocess.Popen[bytes]:
    log = open(folder / f"{out.stem}.log", "wb")  # noqa: SIM115
    return subprocess.Popen(
        [sys.executable, __file__, ros, "--joystick", str(out), "--sign", str(sign)],
        env=child_env(),
        stdout=log,
        stderr=subprocess.STDOUT,
    )


def _lines(path: Path) -> list[float]:
    if not path.exists():
        return []
    return [float(x) for x in path.read_text().split()]


def _first_zero_after(record: Path, t: float) -> tuple[float, bool]:
    """Seconds from ``t`` to the first zero twist after it; whether the arm moved before."""
    deadline = time.monotonic() + 5.0
    while True:
        times, twists = read_record(record)
        before = twists[(times > t - 0.1) & (times <= t)]
        later = np.flatnonzero((times > t) & ~np.any(twists, axis=1))
        if len(later):
            break
        if time.monotonic() > deadline:
            raise AssertionError(f"no zero twist within 5 s after t = {t} ({record})")
        time.sleep(0.1)
    return float(times[later[0]] - t), bool(len(before) > 0 and np.all(np.any(before, axis=1)))


def _summary(figures: list[float], moved: list[bool]) -> dict[str, Any]:
    ms = np.array(figures) * 1000.0
    return {
        "runs": len(ms),
        "median_ms": round(float(np.median(ms)), 1),
        "max_ms": round(float(ms.max()), 1),
        "min_ms": round(float(ms.min()), 1),
        "moving_before": int(sum(moved)),
        "all_ms": [round(float(x), 1) for x in ms],
    }


def measure(ros: str, runs: int, faults: list[str], folder: Path) -> dict[str, Any]:
    driver, teleop, record = fake_session(ros, folder)
    out: dict[str, Any] = {}
    rng = random.Random(0)
    try:
        start = time.monotonic()
        wait_for(lambda: (read_record(record)[0] > start).any(), 120.0, "twists")
        if "input" in faults:
            figures, moved = [], []
            for k in range(-1, runs):  # run -1 warms the teleop process up, not counted
                sent = folder / f"joy-{k}.txt"
                joy = _start_joystick(ros, sent, folder, 1 - 2 * (k % 2))
                try:
                    wait_for(lambda sent=sent: len(_lines(sent)) > 0, 120.0, "the joystick")
                    time.sleep(0.5 + rng.uniform(0.0, 0.2))
                    joy.send_signal(signal.SIGKILL)
                    joy.wait(10)
                finally:
                    stop(joy)
                time.sleep(0.4)
                last = _lines(sent)[-1]
                figure, before = _first_zero_after(record, last)
                if k >= 0:
                    figures.append(figure)
                    moved.append(before)
            out["input"] = _summary(figures, moved)
        if "state" in faults:
            sent = folder / "joy-state.txt"
            joy = _start_joystick(ros, sent, folder, 1)
            try:
                wait_for(lambda: len(_lines(sent)) > 0, 120.0, "the joystick")
                time.sleep(0.5)
                for _ in range(runs):
                    time.sleep(rng.uniform(0.0, 0.02))
                    driver.send_signal(signal.SIGUSR1)
                    time.sleep(0.5)
                    driver.send_signal(signal.SIGUSR2)
                    time.sleep(0.5)
                time.sleep(0.2)
            finally:
                stop(joy)
            stops = frozen_stops(record)
            out["state"] = _summary([a for a, _ in stops], [m for _, m in stops])
    finally:
        stop(teleop)
        stop(driver)
    return out


def record_rows(result: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    """The record's rows: per fault measured, its runs, ``median / max`` (ms) and how many
    runs had the arm moving until the fault."""
    return [
        (
            fault,
            str(result[fault]["runs"]),
            f"{result[fault]['median_ms']:.1f} / {result[fault]['max_ms']:.1f}",
            str(result[fault]["moving_before"]),
        )
        for fault in ("input", "state")
        if fault in result
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ros", choices=["ros1", "ros2"])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--fault", choices=["input", "state", "both"], default="both")
    parser.add_argument("--keep", type=Path, help="keep the logs and records in this folder")
    parser.add_argument("--record", type=Path, help="also write the figures as a record (JSON)")
    parser.add_argument("--joystick", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--sign", type=float, default=1.0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.joystick is not None:
        joystick(args.ros, args.joystick, args.sign)
        return
    faults = ["input", "state"] if args.fault == "both" else [args.fault]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) if args.keep is None else args.keep
        folder.mkdir(parents=True, exist_ok=True)
        with ros_graph(args.ros, folder):
            result = measure(args.ros, args.runs, faults, folder)
    load = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps({"ros": args.ros, "load_1_5_15": load, **result}))
    if args.record is not None:  # docs/robot.md's figures (docs/data/README.md)
        write_record(
            args.record,
            f"stop of lfdassist teleop over {args.ros}: last input or pose to the first zero "
            "twist at the driver, ms",
            ("fault", "runs", "median / max", "moving until the fault"),
            record_rows(result),
        )


if __name__ == "__main__":
    main()
