"""The ROS 2 test cases, each run in a fresh interpreter by tests/test_robot_ros2.py.

A process speaks ROS 1 or ROS 2 (their Python message packages share names), and the
ROS 1 tests run inside pytest's process; so each case here runs as
``python tests/ros2_cases.py CASE FOLDER`` and prints one JSON line of what it measured.
The fake twist controller (``lfdassist robot fake-driver ros2``) runs in its own process.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from robot_helpers import (
    Pacer,
    child_env,
    frozen_stops,
    lfdassist,
    read_record,
    stop,
    wait_for,
)

POSE_TOPIC = "/lfdassist_fake/ee_pose"


def _driver(folder: Path, target: str, name: str) -> tuple[Any, Path]:
    record = folder / f"{name}.csv"
    proc = lfdassist(
        *("robot", "fake-driver", "ros2", "--target", target, "--record", str(record)),
        env=child_env(),
        log=folder / f"{name}.log",
    )
    return proc, record


def _backend(target: str) -> Any:
    from lfdassist.robot import Ros2Backend, target_of

    b = Ros2Backend(target_of(target), pose_topic=POSE_TOPIC, discovery=20.0)
    wait_for(lambda: b.state().pose is not None, 30.0, "the fake driver's pose")
    return b


def reach(folder: Path) -> dict[str, Any]:
    from lfdassist.robot import RobotWorld
    from lfdassist.sim import home_pose
    from lfdassist.teleop import InputState, TeleopLoop
    from test_teleop import FakeDevice, controllers, reach_and_grasp

    out: dict[str, Any] = {}
    for method in ("direct", "dmp", "hindsight"):
        proc, record = _driver(folder, "kortex", f"reach-{method}")
        try:
            world = RobotWorld(_backend("kortex"))
            device = FakeDevice()
            loop = TeleopLoop(world, device, controllers(method))  # type: ignore[arg-type]
            start_error = float(np.linalg.norm(loop.obs.ee_pose.position - home_pose().position))
            pacer = Pacer()
            stopped = 0
            for axes, button in reach_and_grasp(loop, rotate=method == "direct", limit=3000):
                device.state = InputState(axes, button, False, True)
                stopped += loop.step().stopped
                pacer.tick()
                if loop.obs.done[0]:
                    break
            device.state = InputState(np.zeros(3), False, False, True)
            loop.step()
            world.close()
            times, twists = read_record(record)
            out[method] = {
                "done": bool(loop.obs.done[0]),
                "grasped": bool(loop.obs.grasped),
                "subtask": loop.obs.subtask.name,
                "t": loop.obs.t,
                "start_error": start_error,
                "stopped": stopped,
                "received": len(times),
                "last_zero": bool(not np.any(twists[-1])),
            }
        finally:
            stop(proc)
    return out


def rate(folder: Path) -> dict[str, Any]:
    from lfdassist.robot import RobotWorld
    from lfdassist.teleop import InputState, TeleopLoop
    from test_teleop import FakeDevice, controllers

    proc, record = _driver(folder, "kortex", "rate")
    try:
        world = RobotWorld(_backend("kortex"))
        device = FakeDevice()
        device.state = InputState(np.array([0.0, 0.0, 0.3]), False, False, True)
        loop = TeleopLoop(world, device, controllers("direct"))  # type: ignore[arg-type]
        loop.run(1.0, realtime=True, until_success=False)  # compiles the kernels first
        t0 = time.monotonic()
        loop.run(10.0, realtime=True, until_success=False)
        t1 = time.monotonic()
        # NaN and Inf: zero is published instead, and counted.
        world.step(np.array([np.nan, 0.0, 0.0, 0.0, 0.0, 0.0]))
        t_nan = time.monotonic()
        world.step(np.array([0.0, np.inf, 0.0, 0.0, 0.0, 0.0]))
        nonfinite = world.nonfinite
        nan_zero = not np.any(world.last_twist)
        world.close()
        time.sleep(0.3)
    finally:
        stop(proc)
    times, twists = read_record(record)
    inside = (times >= t0) & (times <= t1 + 0.05)
    after = twists[times >= t_nan - 0.005]
    return {
        "count": int(inside.sum()),
        "seconds": t1 - t0,
        "median_interval": float(np.median(np.diff(times[inside]))),
        "median_vz": float(np.median(twists[inside][:, 2])),
        "nonfinite": nonfinite,
        "nan_zero": bool(nan_zero),
        "after_nan_all_zero": bool(len(after) > 0 and not np.any(after)),
        "all_finite": bool(np.all(np.isfinite(twists))),
        "last_zero": bool(not np.any(twists[-1])),
    }


def state(folder: Path) -> dict[str, Any]:
    """The fake controller's pose topic frozen (SIGUSR1) four times while it takes twists."""
    from lfdassist.robot import RobotWorld

    proc, record = _driver(folder, "kortex", "state")
    try:
        world = RobotWorld(_backend("kortex"))
        world.reset()
        pacer = Pacer()
        for run in range(4):  # 0.3 s moving, 0.3 s frozen, 0.2 s thawed
            twist = np.array([0.02 * (-1) ** run, 0.0, 0.0, 0.0, 0.0, 0.0])
            for k in range(80):
                if k == 30:
                    proc.send_signal(signal.SIGUSR1)
                elif k == 60:
                    proc.send_signal(signal.SIGUSR2)
                world.step(twist)
                pacer.tick()
        world.close()
        time.sleep(0.2)
    finally:
        stop(proc)
    return {"stops": frozen_stops(record)}


def joy(folder: Path) -> dict[str, Any]:
    """``lfdassist teleop --robot ros2:servo --input joy --bag``: dead input, SIGTERM, bag."""
    from lfdassist.robot import ros2

    r = ros2()
    node = r.rclpy.create_node("test_joy")
    pub = node.create_publisher(r.sensor_msgs.Joy, "/joy", 10)
    proc_d, record = _driver(folder, "servo", "joy-driver")
    bag = folder / "session"
    proc = lfdassist(
        *("teleop", "--robot", "ros2:servo", "--input", "joy", "--method", "direct"),
        *("--pose-topic", POSE_TOPIC, "--bag", str(bag)),
        env=child_env(),
        log=folder / "teleop.log",
    )

    def send(axes: list[float]) -> float:
        msg = r.sensor_msgs.Joy()
        msg.axes = axes
        msg.buttons = [0, 0]
        t = time.monotonic()
        pub.publish(msg)
        return t

    try:
        wait_for(lambda: pub.get_subscription_count() > 0, 60.0, "the teleop node's /joy")
        start = time.monotonic()
        wait_for(lambda: (read_record(record)[0] > start).any(), 60.0, "twists")
        pacer = Pacer(0.02)
        for _ in range(50):
            last = send([-0.5, 0.0, 0.0])
            pacer.tick()
        time.sleep(0.5)
        times, twists = read_record(record)
        live = (times > last - 0.5) & (times <= last)
        later = times > last
        first_zero = float(times[later][np.flatnonzero(~np.any(twists[later], axis=1))[0]])
        live_vx = twists[live][:, 0].tolist()
        pacer = Pacer(0.02)
        resumed = time.monotonic()
        for _ in range(25):
            send([-0.5, 0.0, 0.0])
            pacer.tick()
        killed = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        pacer = Pacer(0.02)
        for _ in range(10):
            send([-0.5, 0.0, 0.0])
            pacer.tick()
        code = proc.wait(30)
        exited = time.monotonic()
        time.sleep(0.5)
    finally:
        stop(proc)
        stop(proc_d)
    times, twists = read_record(record)
    moving = (times > killed - 0.2) & (times < killed)
    after = (times > resumed) & (twists[:, 0] > 0.05)
    log = (folder / "teleop.log").read_text()
    return {
        "code": code,
        "log": log[-2000:],
        "live_vx": live_vx,
        "dead_after": first_zero - last,
        "moving_vx_min": float(twists[moving][:, 0].min()) if moving.any() else None,
        "resumed_after": float(times[after][0] - resumed) if after.any() else None,
        "last_zero": bool(not np.any(twists[-1])),
        "last_before_exit": bool(times[-1] <= exited),
        "steps": int(log.split(" steps,")[0].rsplit(" ", 1)[1]),
        "bag": str(bag),
    }


CASES = {"reach": reach, "rate": rate, "state": state, "joy": joy}

if __name__ == "__main__":
    case, folder = sys.argv[1], Path(sys.argv[2])
    result = CASES[case](folder)
    print("RESULT " + json.dumps(result), flush=True)
