"""``lfdassist session serve --robot ros2:servo``: a session practice over a real ROS 2 graph.

The fake MoveIt Servo controller (``lfdassist robot fake-driver ros2 --target servo``), a
``/joy`` publisher and the session server each run in their own interpreter with rclpy,
on their own DDS domain with discovery on localhost only (this process speaks no ROS 2:
the ROS 1 tests share it). A practice block drives the fake arm within teleop's limits;
its row, log and bag are stored, and the last twist the arm got is zero.
"""

from __future__ import annotations

import os
import re
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from lfdassist.robot import SafetyLimits
from robot_helpers import child_env, free_port, lfdassist, read_record, require_ros2, stop, wait_for
from test_session_http import Client, _token

require_ros2()
pytest.importorskip("rosbags", reason="the ros2 extra (rosbags) is not installed")

pytestmark = pytest.mark.slow

POSE_TOPIC = "/lfdassist_fake/ee_pose"
COMMAND_TOPIC = "/servo_node/delta_twist_cmds"

JOY = """
import sys, time
from lfdassist.robot import ros2
r = ros2()
node = r.rclpy.create_node("test_session_joy")
pub = node.create_publisher(r.sensor_msgs.Joy, "/joy", 10)
print("publishing", flush=True)
while True:
    msg = r.sensor_msgs.Joy()
    msg.axes = [-0.6, 0.8, -0.9]
    msg.buttons = [0, 0]
    pub.publish(msg)
    time.sleep(0.02)
"""
"""``/joy`` at 50 Hz, pushed right, forward and down: (0.12, 0.16, -0.18) m/s by direct
control, 0.27 m/s, over the 0.20 m/s limit."""


def _rows(db: Path) -> list[tuple[Any, ...]]:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
        return c.execute("SELECT kind, idx, attempt, valid, log_path FROM trial").fetchall()


def test_a_session_practice_drives_the_fake_servo_arm_and_stores_its_bag(tmp_path: Path) -> None:
    env = child_env(
        ROS_DOMAIN_ID=str(1 + (os.getpid() + 57) % 100), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"
    )
    record = tmp_path / "driver.csv"
    driver = lfdassist(
        *("robot", "fake-driver", "ros2", "--target", "servo", "--record", str(record)),
        env=env,
        log=tmp_path / "driver.log",
    )
    joy_log = tmp_path / "joy.log"
    with joy_log.open("wb") as out:
        joy = subprocess.Popen(
            [sys.executable, "-c", JOY], env=env, stdout=out, stderr=subprocess.STDOUT
        )
    port, db, log = free_port(), tmp_path / "s.sqlite", tmp_path / "server.log"
    server = lfdassist(
        *("session", "serve", "--db", str(db), "--port", str(port)),
        *("--robot", "ros2:servo", "--input", "joy", "--pose-topic", POSE_TOPIC, "--bags"),
        env=env,
        log=log,
    )
    client = Client(f"http://127.0.0.1:{port}")
    try:
        client.wait_until_up(server, log)
        csrf = _token(client.request("/")[1])
        study = {"name": "ros2", "methods": "direct,dmp", "trials": "1", "csrf": csrf}
        study |= {"practice_time": "3", "max_time": "20", "participants": "2"}
        assert client.own("/study", study | {"backend": "kinematic"})[0] == 303
        assert client.own("/enrol", {"code": "P01", "csrf": csrf})[0] == 303
        assert (
            "Trials run on the robot ros2:servo, input joy, a bag per trial."
            in (client.request("/")[1])
        )
        page = client.request("/p/P01")[1]
        assert client.own("/p/P01/consent", {"agree": "yes", "csrf": _token(page)})[0] == 303
        wait_for(lambda: b"publishing" in joy_log.read_bytes(), 60.0, "the /joy publisher")
        page = client.request("/p/P01")[1]
        form = dict(re.findall(r'name="(\w+)" value="([^"]*)"', page))
        started = time.monotonic()
        assert client.own("/p/P01/run", form)[0] == 303
        wait_for(lambda: len(_rows(db)) == 1, 120.0, "the practice's row")
        ended = time.monotonic()
        time.sleep(0.3)
    finally:
        stop(server)
        stop(joy)
        stop(driver)
    text = log.read_text()
    ((kind, idx, attempt, valid, log_path),) = _rows(db)
    assert (kind, idx, attempt, valid) == ("practice", 0, 0, 1), text
    steps = pd.read_parquet(db.parent / log_path)
    assert len(steps) == 300  # 3 s of 100 Hz steps
    # The world's pose is the driver's: it moved in the direction of the push, clipped.
    p = steps[["x", "y", "z"]].to_numpy()
    moved = p[-1] - p[0]
    want = np.array([0.12, 0.16, -0.18]) / np.linalg.norm([0.12, 0.16, -0.18])
    assert np.linalg.norm(moved) > 0.2, moved  # 0.20 m/s for 1 s or more of the 3 s
    assert float(moved @ want) / float(np.linalg.norm(moved)) > 0.99, moved
    times, twists = read_record(record)
    during = twists[(times > started) & (times < ended + 0.3)]
    limits = SafetyLimits()
    speed = np.linalg.norm(during[:, :3], axis=1)
    assert len(during) >= 200 and speed.max() <= limits.linear + 1e-9
    # A full push arrives clipped to 0.20 m/s, its direction kept, until the arm reaches
    # the workspace box's floor (z = 0.02 m; when the joystick is found early enough):
    # there vz shrinks to what reaches the floor and then to zero, vx and vy kept.
    moving = during[speed > 0]
    full = limits.linear * want
    np.testing.assert_allclose(moving[:50, :3], np.tile(full, (50, 1)), atol=1e-6)
    np.testing.assert_allclose(moving[:, :2], np.tile(full[:2], (len(moving), 1)), atol=1e-6)
    assert np.all((moving[:, 2] >= full[2] - 1e-6) & (moving[:, 2] <= 0.0))
    assert steps["z"].min() >= limits.lower[2] - 1e-3
    assert not np.any(twists[-1]), "the last command the driver got stopped the arm"
    # The bag beside the log: one command and one state per step, the /joy messages.
    from rosbags.rosbag2 import Reader

    with Reader((db.parent / log_path).with_suffix(".bag")) as reader:
        found = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
    assert found[COMMAND_TOPIC] == ("geometry_msgs/msg/TwistStamped", len(steps))
    assert found[POSE_TOPIC] == ("geometry_msgs/msg/PoseStamped", len(steps))
    assert found["/joy"][0] == "sensor_msgs/msg/Joy" and found["/joy"][1] >= 100
