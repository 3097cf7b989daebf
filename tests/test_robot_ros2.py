"""The robot world against a real ROS 2 graph: rclpy from the wheels, the fake controller.

Each case runs in a fresh interpreter (tests/ros2_cases.py: a process speaks ROS 1 or
ROS 2, and the ROS 1 tests use pytest's) on its own DDS domain, discovery on localhost
only. Skips only where rclpy cannot be imported (install lfdassist[ros2]).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from lfdassist.robot import STATE_LEAD, SafetyLimits
from lfdassist.teleop import STALE_AFTER, STOP_LEAD
from robot_helpers import bag_counts, child_env, require_ros2

HERE = Path(__file__).resolve().parent

require_ros2()

pytestmark = pytest.mark.slow


def run_case(case: str, folder: Path) -> dict[str, Any]:
    domain = str(1 + (os.getpid() + sum(map(ord, case))) % 100)
    env = child_env(ROS_DOMAIN_ID=domain, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env["PYTHONPATH"] = os.pathsep.join([str(HERE), env["PYTHONPATH"]])
    done = subprocess.run(
        [sys.executable, str(HERE / "ros2_cases.py"), case, str(folder)],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("RESULT ")]
    assert done.returncode == 0 and lines, f"{case} failed:\n{done.stdout}\n{done.stderr}"
    return json.loads(lines[-1][len("RESULT ") :])  # type: ignore[no-any-return]


def test_reach_and_grasp_over_the_fake_twist_controller(tmp_path: Path) -> None:
    result = run_case("reach", tmp_path)
    for method in ("direct", "dmp", "hindsight"):
        r = result[method]
        assert r["start_error"] < 1e-3, "the world starts at the driver's pose"
        assert r["done"] and r["grasped"], f"{method}: not grasped by t = {r['t']:.2f} s"
        assert r["subtask"] == "pour"
        assert r["stopped"] == 0, "the fake controller's pose never went stale"
        assert r["received"] > 100 and r["last_zero"]


@pytest.mark.realtime
def test_twists_arrive_at_100_hz_and_nan_becomes_zero(tmp_path: Path) -> None:
    r = run_case("rate", tmp_path)
    # One message per 10 ms control step: 10 s of steps give 1000 (the loop's own count,
    # whatever the machine's load); their spacing is the control period.
    assert 950 <= r["count"] <= 1010, r  # 95 % arrive; and up to the exit's five zeros
    assert r["median_interval"] == pytest.approx(0.01, rel=0.1), r
    assert r["median_vz"] == pytest.approx(0.06, abs=1e-6)
    assert r["nonfinite"] == 2 and r["nan_zero"] and r["after_nan_all_zero"]
    assert r["all_finite"] and r["last_zero"]


@pytest.mark.realtime
def test_joy_teleop_process_dead_input_kill_and_bag(tmp_path: Path) -> None:
    r = run_case("joy", tmp_path)
    assert r["code"] == 0, r["log"]
    assert r["live_vx"] and all(abs(v - 0.1) < 1e-6 for v in r["live_vx"])
    # The first zero twist reaches the controller at most 100 ms after the last report
    # was published (the loop stops from STOP_LEAD before the limit).
    assert STALE_AFTER - STOP_LEAD <= r["dead_after"] <= STALE_AFTER, r["dead_after"]
    # Moving again when SIGTERM comes (None: no twist in the 0.2 s before it; resumed_after
    # says when the arm first moved after the input came back, s).
    assert r["moving_vx_min"] is not None and r["moving_vx_min"] > 0.09, r["resumed_after"]
    assert r["last_zero"] and r["last_before_exit"]
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    bag = Path(r["bag"])
    with Reader(bag) as reader:
        found = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
    steps = r["steps"]
    assert found["/servo_node/delta_twist_cmds"] == ("geometry_msgs/msg/TwistStamped", steps)
    assert found["/lfdassist_fake/ee_pose"] == ("geometry_msgs/msg/PoseStamped", steps)
    assert found["/lfdassist/gripper_opening"] == ("std_msgs/msg/Float64", steps)
    assert found["/joy"][0] == "sensor_msgs/msg/Joy" and found["/joy"][1] >= 25
    (mcap_file,) = bag.glob("*.mcap")
    counts: dict[str, int] = {}
    with open(mcap_file, "rb") as f:
        for _, channel, _ in make_reader(f).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert counts == {t: n for t, (_, n) in found.items()}
    assert bag_counts(r["log"]) == counts, "the session wrote what the readers find"


@pytest.mark.realtime
def test_a_frozen_pose_topic_stops_the_arm_within_the_limit(tmp_path: Path) -> None:
    stops = run_case("state", tmp_path)["stops"]
    assert len(stops) == 4 and all(moved for _, moved in stops), stops
    limit = SafetyLimits().state_stale
    for after, _ in stops:
        # Stopped by the rule (not before STATE_LEAD ahead of it), within the limit of the
        # last pose the controller published.
        assert limit - STATE_LEAD <= after <= limit, stops
