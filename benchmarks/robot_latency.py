"""Input event -> published twist latency of ``lfdassist teleop --robot ... --input joy``.

Three processes on one machine: this one publishes ``sensor_msgs/Joy`` on ``/joy`` at
50 Hz and moves the stick between rest and half deflection (right, then left) every 0.3 s (an
event); the
teleop process (``--method direct``) turns it into twists at 100 Hz; the fake driver
records when each twist arrives. An event's latency is the time from its Joy publish to
the arrival at the driver of the first twist that shows it (both clocks are the machine's
monotonic clock). The 100 Hz loop alone adds up to one period (10 ms), 5 ms on average.

Run: ``python benchmarks/robot_latency.py ros1`` (starts a private roscore) or
``python benchmarks/robot_latency.py ros2`` (rclpy from lfdassist[ros2]); ``--events N``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from robot_helpers import (
    Pacer,
    fake_session,
    read_record,
    ros_graph,
    stop,
    wait_for,
)


def _publisher(ros: str) -> tuple[object, object]:
    if ros == "ros1":
        from lfdassist.robot import ros1
        from lfdassist.robot._ros1 import init_ros1_node

        r = ros1()
        rospy = init_ros1_node("latency_joy")
        pub = rospy.Publisher("/joy", r.sensor_msgs.Joy, queue_size=10, tcp_nodelay=True)
        return pub, r.sensor_msgs.Joy
    from lfdassist.robot import ros2

    r2 = ros2()
    node = r2.rclpy.create_node("latency_joy")
    return node.create_publisher(r2.sensor_msgs.Joy, "/joy", 10), r2.sensor_msgs.Joy


def measure(ros: str, events: int, folder: Path) -> dict[str, float]:
    driver, teleop, record = fake_session(ros, folder)
    pub, joy_type = _publisher(ros)
    count = (
        (lambda: pub.get_num_connections())  # type: ignore[attr-defined]
        if ros == "ros1"
        else (lambda: pub.get_subscription_count())  # type: ignore[attr-defined]
    )
    flips: list[tuple[float, bool]] = []
    try:
        wait_for(lambda: count() > 0, 60.0, "the teleop node's /joy")
        start = time.monotonic()
        wait_for(lambda: (read_record(record)[0] > start).any(), 60.0, "twists")
        pacer = Pacer(0.02)
        phase = 0  # rest, right, rest, left: the arm goes back and forth in the box
        moving = False
        for k in range(events * 15 + 15):
            flip = k % 15 == 0 and k > 0
            if flip:
                phase = (phase + 1) % 4
                moving = phase % 2 == 1
            msg = joy_type()
            msg.axes = [(-0.5 if phase == 1 else 0.5) if moving else 0.0, 0.0, 0.0]
            msg.buttons = [0, 0]
            t = time.monotonic()
            pub.publish(msg)  # type: ignore[attr-defined]
            if flip:
                flips.append((t, moving))
            pacer.tick()
        time.sleep(0.3)
    finally:
        stop(teleop)
        stop(driver)
    times, twists = read_record(record)
    latencies = []
    for t, on in flips:
        later = times > t
        shows = (np.abs(twists[later][:, 0]) > 0) == on
        if shows.any():
            latencies.append(float(times[later][np.flatnonzero(shows)[0]] - t))
    lat = np.array(latencies) * 1000.0
    return {
        "flips": len(flips),
        "last_flip_s": flips[-1][0] - flips[0][0],
        "record_s": float(times[-1] - flips[0][0]),
        "events": len(lat),
        "median_ms": float(np.median(lat)),
        "p99_ms": float(np.percentile(lat, 99)),
        "max_ms": float(lat.max()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ros", choices=["ros1", "ros2"])
    parser.add_argument("--events", type=int, default=60)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        with ros_graph(args.ros, folder):
            result = measure(args.ros, args.events, folder)
    print(json.dumps({"ros": args.ros, **result}))


if __name__ == "__main__":
    main()
