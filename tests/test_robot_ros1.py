"""The robot world against a real ROS 1 graph: a private roscore, the fake kinova-ros driver.

The driver is ``lfdassist robot fake-driver ros1`` in its own process (a real node with
kinova-ros's topics, action and service); this process is the lfdassist node. Skips only
where ROS 1 cannot be imported (Debian's python3-rospy & co., see .ci/run) or roscore is
missing.
"""

from __future__ import annotations

import json
import logging
import signal
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lfdassist.io import read_trajectory
from lfdassist.robot import (
    STATE_LEAD,
    RobotError,
    RobotWorld,
    Ros1KinovaBackend,
    SafetyLimits,
    init_ros1_node,
    kinova_msgs,
    opening_of_turns,
    turns_of_opening,
)
from lfdassist.sim import home_pose
from lfdassist.teleop import STALE_AFTER, STOP_LEAD, InputState, TeleopLoop
from robot_helpers import (
    Pacer,
    bag_counts,
    child_env,
    frozen_stops,
    lfdassist,
    read_record,
    require_ros1,
    stop,
    wait_for,
)
from test_teleop import FakeDevice, controllers, reach_and_grasp

R = require_ros1()  # skips the module where ROS 1 or roscore is missing

pytestmark = pytest.mark.slow


def test_kinova_msgs_are_generated_with_kinova_ros_md5_sums() -> None:
    k = kinova_msgs()
    assert k.PoseVelocity._md5sum == "37cb696ff239fbcc6aa4a04f7318d9da"
    assert k.PoseVelocity._type == "kinova_msgs/PoseVelocity"
    assert [s for s in k.PoseVelocity.__slots__] == [
        "twist_linear_x",
        "twist_linear_y",
        "twist_linear_z",
        "twist_angular_x",
        "twist_angular_y",
        "twist_angular_z",
    ]
    for part in ("Goal", "Result", "Feedback", "ActionGoal", "ActionResult", "ActionFeedback"):
        cls = getattr(k, f"SetFingersPosition{part}")
        assert cls._type == f"kinova_msgs/SetFingersPosition{part}"
    assert k.SetFingersPositionActionGoal.__slots__ == ["header", "goal_id", "goal"]
    assert k.HomeArmResponse.__slots__ == ["homearm_result"]
    # A message round-trips through its wire format.
    import io

    buf = io.BytesIO()
    k.PoseVelocity(0.1, -0.2, 0.3, 0.0, 0.5, -0.6).serialize(buf)
    back = k.PoseVelocity().deserialize(buf.getvalue())
    assert back.twist_linear_y == pytest.approx(-0.2) and back.twist_angular_z == pytest.approx(
        -0.6
    )


def test_finger_turns_and_openings_invert() -> None:
    for turns in (0.0, 1700.0, 3400.0, 6000.0):
        assert turns_of_opening(opening_of_turns(turns)) == pytest.approx(turns, abs=2.0)
    assert opening_of_turns(0.0) > opening_of_turns(6800.0)


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory, ros1_master: str) -> Iterator[dict[str, Any]]:
    """The run's ROS master and the fake m1n6s200 driver (recording what it receives)."""
    folder = tmp_path_factory.mktemp("ros1")
    uri = ros1_master
    env = child_env(ROS_MASTER_URI=uri)
    record = folder / "driver.csv"
    goals = folder / "objects.json"
    goals.write_text(
        json.dumps(
            {
                "goals": [
                    {"name": "bottle", "position": [0.50, 0.15, 0.0]},
                    {"name": "cup", "position": [0.56, -0.08, 0.0]},
                    {"name": "bowl", "position": [0.44, -0.28, 0.0]},
                ]
            }
        )
    )
    driver = lfdassist(
        *("robot", "fake-driver", "ros1", "--record", str(record), "--objects", str(goals)),
        env=env,
        log=folder / "driver.log",
    )
    try:
        yield {"uri": uri, "env": env, "record": record, "folder": folder}
    finally:
        stop(driver)


@pytest.fixture(scope="module")
def backend(graph: dict[str, Any]) -> Iterator[Ros1KinovaBackend]:
    b = Ros1KinovaBackend("m1n6s200")
    try:
        wait_for(lambda: b.state().pose is not None, 20.0, "the fake driver's tool_pose")
        yield b
    finally:
        b.close()  # the run's master outlives the module: leave nothing of it on the graph


def _world(backend: Ros1KinovaBackend, **kwargs: Any) -> RobotWorld:
    """A world on the module's backend (never closed: the backend is shared)."""
    return RobotWorld(backend, home=True, **kwargs)


@pytest.mark.parametrize("method", ["direct", "dmp", "hindsight"])
def test_reach_and_grasp_over_the_fake_driver(
    graph: dict[str, Any], backend: Ros1KinovaBackend, method: str, tmp_path: Path
) -> None:
    world = _world(backend)
    device = FakeDevice()
    loop = TeleopLoop(world, device, controllers(method))  # type: ignore[arg-type]
    assert np.allclose(loop.obs.ee_pose.position, home_pose().position, atol=1e-3)
    _, before = read_record(graph["record"], "fingers")
    pacer = Pacer()
    for axes, button in reach_and_grasp(loop, rotate=method == "direct", limit=3000):
        device.state = InputState(axes, button, False, True)
        step = loop.step()
        assert not step.stopped, "the fake driver's state went stale"
        pacer.tick()
        if loop.obs.done[0]:
            break
    world.stop()
    assert loop.obs.done[0], f"{method}: bottle not grasped by t = {loop.obs.t:.2f} s"
    assert loop.obs.grasped
    # The driver moved the arm where the world says it is, and got finger goals to close.
    device.state = InputState(np.zeros(3), False, False, True)
    for _ in range(10):  # the fingers' last goal goes out once the model's fingers settle
        loop.step()
        pacer.tick()
    assert loop.obs.subtask.name == "pour"
    world.stop()
    # The driver's fingers close on the bottle: its last goal is the model's opening (a
    # goal starts once the one before has seen its preemption).
    want = turns_of_opening(world.gripper.opening)
    assert want > 3000.0

    def last_goal() -> float:
        _, goals = read_record(graph["record"], "fingers")
        return float(goals[-1][0]) if len(goals) > len(before) else -1.0

    wait_for(lambda: abs(last_goal() - want) < 1.0, 10.0, "the last finger goal")
    wait_for(lambda: abs(backend.state().opening - world.gripper.opening) < 1e-4, 10.0, "fingers")
    # Recording works as in simulation: a reach table that `learn` reads.
    (path,) = loop.save(tmp_path)
    demo = read_trajectory(path)
    assert path.name == "reach_01.parquet" and len(demo.t) > 50
    assert demo.target is not None
    np.testing.assert_allclose(demo.target.position[:2], world.layout.bottle.xy, atol=1e-9)


@pytest.mark.realtime
def test_pose_velocity_arrives_at_100_hz(graph: dict[str, Any], backend: Ros1KinovaBackend) -> None:
    world = _world(backend)
    device = FakeDevice()
    device.state = InputState(np.array([0.0, 0.0, 0.3]), False, False, True)
    loop = TeleopLoop(world, device, controllers("direct"))  # type: ignore[arg-type]
    loop.run(1.0, realtime=True, until_success=False)  # compiles the kernels first
    t0 = time.monotonic()
    loop.run(10.0, realtime=True, until_success=False)
    t1 = time.monotonic()
    world.stop(1)
    time.sleep(0.2)
    times, twists = read_record(graph["record"])
    inside = (times >= t0) & (times <= t1 + 0.05)
    # One message per 10 ms control step: 10 s of steps give 1000 (the loop's own count,
    # whatever the machine's load); their spacing is the control period.
    # (at least 95 % of them arrive; and up to the exit's five zero twists)
    assert 950 <= int(inside.sum()) <= 1010, f"{inside.sum()} messages in {t1 - t0:.2f} s"
    assert np.median(np.diff(times[inside])) == pytest.approx(0.01, rel=0.1)
    # z up at 0.3 of full deflection (0.2 m/s) while it lasted, then the final zero.
    assert np.median(twists[inside][:, 2]) == pytest.approx(0.06, abs=1e-6)
    assert not np.any(twists[-1])


def test_nan_twist_publishes_zero_and_logs(
    graph: dict[str, Any], backend: Ros1KinovaBackend, caplog: pytest.LogCaptureFixture
) -> None:
    world = _world(backend)
    world.reset()
    pacer = Pacer()  # the steps 10 ms apart, as a control loop sends them
    world.step(np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]))
    pacer.tick()
    with caplog.at_level(logging.ERROR, logger="lfdassist.robot"):
        t_nan = time.monotonic()
        world.step(np.array([np.nan, 0.0, 0.0, 0.0, 0.0, 0.0]))
        pacer.tick()
        world.step(np.array([np.inf, 0.0, 0.0, 0.0, 0.0, 0.0]), gripper=float("nan"))
    assert world.nonfinite == 3
    assert "not finite" in caplog.text
    assert not np.any(world.last_twist)
    time.sleep(0.2)
    times, twists = read_record(graph["record"])
    # The publisher keeps the newest twist only (queue_size=1): on a loaded machine one of
    # two twists 10 ms apart may be replaced before it is sent: a zero twist arrived after
    # the NaN and is the last, and none that arrived is not finite.
    after = twists[times >= t_nan]
    assert np.all(np.isfinite(twists))
    assert len(after) >= 1 and not np.any(after[-1])


def test_limits_clip_speed_and_stop_at_the_workspace_box(
    graph: dict[str, Any], backend: Ros1KinovaBackend
) -> None:
    home = home_pose().position
    limits = SafetyLimits(
        linear=0.1, lower=(-0.75, -0.75, 0.02), upper=(0.75, 0.75, home[2] + 0.02)
    )
    world = _world(backend, limits=limits)
    world.reset()
    pacer = Pacer()
    for _ in range(150):  # 1.5 s straight up at 0.2 m/s requested
        world.step(np.array([0.0, 0.0, 0.2, 0.0, 0.0, 0.0]))
        pacer.tick()
    world.stop(1)
    time.sleep(0.2)
    z = backend.state().pose.position[2]
    # Clipped to 0.1 m/s, and stopped at the box's top face (it would be 0.3 m higher).
    assert z == pytest.approx(home[2] + 0.02, abs=0.005)
    _, twists = read_record(graph["record"])
    assert twists[-150:, 2].max() == pytest.approx(0.1, abs=1e-6)


def test_robot_state_stale_stops_the_arm(graph: dict[str, Any], tmp_path: Path) -> None:
    record = tmp_path / "j2.csv"
    driver = lfdassist(
        *("robot", "fake-driver", "ros1", "--prefix", "j2n6s300", "--record", str(record)),
        env=graph["env"],
        log=tmp_path / "driver.log",
    )
    try:
        b = Ros1KinovaBackend("j2n6s300")
        wait_for(lambda: b.state().pose is not None, 20.0, "j2n6s300 tool_pose")
        world = RobotWorld(b)
        world.reset()
        world.step(np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]))
        assert not world.stale and world.last_twist[0] == pytest.approx(0.05)
    finally:
        stop(driver)
    time.sleep(0.3)  # more than the 200 ms limit without a tool_pose
    obs = world.step(np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert world.stale and not np.any(world.last_twist)
    assert np.all(np.isfinite(obs.ee_pose.position))
    world.close()


@pytest.mark.realtime
def test_a_frozen_state_topic_stops_the_arm_within_the_limit(
    graph: dict[str, Any], tmp_path: Path
) -> None:
    """The driver stops publishing tool_pose (SIGUSR1) while it takes commands: the first
    zero twist reaches it at most ``state_stale`` (200 ms) after its last pose."""
    record = tmp_path / "frozen.csv"
    driver = lfdassist(
        *("robot", "fake-driver", "ros1", "--prefix", "j2n6s300", "--record", str(record)),
        env=graph["env"],
        log=tmp_path / "driver.log",
    )
    try:
        b = Ros1KinovaBackend("j2n6s300")
        wait_for(lambda: b.state().pose is not None, 20.0, "j2n6s300 tool_pose")
        world = RobotWorld(b)
        world.reset()
        pacer = Pacer()
        for run in range(4):  # 0.3 s moving, 0.3 s frozen, 0.2 s thawed
            twist = np.array([0.02 * (-1) ** run, 0.0, 0.0, 0.0, 0.0, 0.0])
            for k in range(80):
                if k == 30:
                    driver.send_signal(signal.SIGUSR1)
                elif k == 60:
                    driver.send_signal(signal.SIGUSR2)
                world.step(twist)
                pacer.tick()
        world.close()
        time.sleep(0.2)
    finally:
        stop(driver)
    stops = frozen_stops(record)
    assert len(stops) == 4 and all(moved for _, moved in stops), stops
    limit = SafetyLimits().state_stale
    for after, _ in stops:
        # Stopped by the rule (not before STATE_LEAD ahead of it), within the limit.
        assert limit - STATE_LEAD <= after <= limit, stops


def test_no_driver_is_a_clear_error(graph: dict[str, Any]) -> None:
    b = Ros1KinovaBackend("m1n4s200", server_wait=0.1)
    world = RobotWorld(b, wait=0.5)
    with pytest.raises(RobotError, match=r"ros1:m1n4s200: no end-effector pose within 0.5 s"):
        world.reset()
    world.close()


def test_goals_from_tf_frames(graph: dict[str, Any], backend: Ros1KinovaBackend) -> None:
    world = _world(backend, tf_objects=True)
    obs = world.reset()
    np.testing.assert_allclose(world.layout.bottle.xy, [0.50, 0.15], atol=1e-9)
    np.testing.assert_allclose(obs.objects["bottle"].position[:2], [0.50, 0.15], atol=1e-9)
    bottle = next(g for g in obs.candidates if g.name == "bottle")
    np.testing.assert_allclose(bottle.pose.position[:2], [0.50, 0.15], atol=1e-9)


def _joy_publisher() -> Any:
    init_ros1_node("lfdassist_test")
    return R.rospy.Publisher("/joy", R.sensor_msgs.Joy, queue_size=10, tcp_nodelay=True)


def _joy(pub: Any, axes: list[float], buttons: list[int] | None = None) -> float:
    msg = R.sensor_msgs.Joy()
    msg.header.stamp = R.rospy.Time.now()
    msg.axes = axes
    msg.buttons = buttons or [0, 0]
    t = time.monotonic()
    pub.publish(msg)
    return t


@pytest.mark.realtime
def test_joy_teleop_process_dead_input_kill_and_bag(graph: dict[str, Any], tmp_path: Path) -> None:
    """``lfdassist teleop --robot ros1:m1n6s200 --input joy --bag``, killed with SIGTERM."""
    pub = _joy_publisher()
    bag = tmp_path / "session"
    proc = lfdassist(
        *("teleop", "--robot", "ros1:m1n6s200", "--input", "joy", "--method", "direct"),
        *("--bag", str(bag)),
        env=graph["env"],
        log=tmp_path / "teleop.log",
    )
    record: Path = graph["record"]
    try:
        wait_for(lambda: pub.get_num_connections() > 0, 30.0, "the teleop node's /joy")
        start = time.monotonic()
        wait_for(
            lambda: (read_record(record)[0] > start).any(), 30.0, "twists from the teleop node"
        )
        # Push the stick right (joy reads left as +) for 1 s at 50 Hz, then go silent.
        pacer = Pacer(0.02)
        for _ in range(50):
            last = _joy(pub, [-0.5, 0.0, 0.0])
            pacer.tick()
        time.sleep(0.5)
        times, twists = read_record(record)
        live = (times > last - 0.5) & (times <= last)
        assert np.all(twists[live][:, 0] == pytest.approx(0.1, abs=1e-6)), "0.5 x 0.2 m/s"
        later = times > last
        first_zero = times[later][np.flatnonzero(~np.any(twists[later], axis=1))[0]]
        # The loop's first zero goes out at most 100 ms after the last report arrived (from
        # STOP_LEAD before that in real time), and reaches the driver within 100 ms of it.
        assert first_zero - last <= STALE_AFTER
        assert first_zero - last >= STALE_AFTER - STOP_LEAD
        # Input again, then SIGTERM while the arm moves.
        pacer = Pacer(0.02)
        for _ in range(25):
            _joy(pub, [-0.5, 0.0, 0.0])
            pacer.tick()
        killed = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        pacer = Pacer(0.02)
        for _ in range(10):
            _joy(pub, [-0.5, 0.0, 0.0])
            pacer.tick()
        assert proc.wait(30) == 0, (tmp_path / "teleop.log").read_text()
        exited = time.monotonic()
        time.sleep(0.5)
    finally:
        stop(proc)
        pub.unregister()
    times, twists = read_record(record)
    moving = (times > killed - 0.2) & (times < killed)
    assert np.all(twists[moving][:, 0] > 0.09)
    assert not np.any(twists[-1]), "the last command the driver got is a zero twist"
    assert times[-1] <= exited, "no command after the process ended"
    # The bag reads back with rosbags and with mcap: the same topics, types and counts.
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    log = (tmp_path / "teleop.log").read_text()
    steps = int(log.split(" steps,")[0].rsplit(" ", 1)[1])
    with Reader(bag) as reader:
        found = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
    assert found["/m1n6s200_driver/in/cartesian_velocity"] == (
        "kinova_msgs/msg/PoseVelocity",
        steps,
    )
    assert found["/m1n6s200_driver/out/tool_pose"] == ("geometry_msgs/msg/PoseStamped", steps)
    assert found["/joy"][0] == "sensor_msgs/msg/Joy" and found["/joy"][1] >= 25
    (mcap_file,) = bag.glob("*.mcap")
    with open(mcap_file, "rb") as f:
        reader2 = make_reader(f)
        counts: dict[str, int] = {}
        schemas = {}
        for schema, channel, _ in reader2.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            schemas[channel.topic] = schema.name
    assert counts == {t: n for t, (_, n) in found.items()}
    assert bag_counts(log) == counts, "the session wrote what the readers find"
    assert schemas["/m1n6s200_driver/in/cartesian_velocity"] == "kinova_msgs/msg/PoseVelocity"


def test_dry_run_reads_the_robot_and_publishes_nothing(
    graph: dict[str, Any], tmp_path: Path
) -> None:
    pub = _joy_publisher()
    log = tmp_path / "dry.log"
    proc = lfdassist(
        *("teleop", "--robot", "ros1:m1n6s200", "--input", "joy", "--method", "direct"),
        *("--dry-run", "--duration", "3"),
        env=graph["env"],
        log=log,
    )
    record: Path = graph["record"]
    try:
        wait_for(lambda: pub.get_num_connections() > 0, 30.0, "the dry run's /joy")
        start = time.monotonic()
        pacer = Pacer(0.02)
        # The stick is held until the run's 3 s are over (on a loaded machine its clock
        # may start well after /joy connects), 60 s at most.
        while proc.poll() is None and time.monotonic() - start < 60.0:
            _joy(pub, [-0.5, 0.0, 0.0])
            pacer.tick()
        assert proc.wait(60) == 0, log.read_text()
    finally:
        stop(proc)
        pub.unregister()
    times, _ = read_record(record)
    assert not (times > start).any(), "a dry run sent the driver a command"
    text = log.read_text()
    moving = "dry run: /m1n6s200_driver/in/cartesian_velocity <- twist [+0.1000 +0.0000"
    assert moving in text
    assert "0 not finite" in text
    assert "would have published" in text and " twists published" not in text
