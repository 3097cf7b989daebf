"""``lfdassist session serve --robot``: session trials on an arm over a real ROS 1 graph.

A private roscore, the fake kinova-ros driver (``lfdassist robot fake-driver ros1``) and
the session server, each in its own process; this process publishes the participant's
``/joy`` and reads the driver's ``tool_pose``. A practice block moves the fake arm towards
the bottle within the safety limits and is stored with its log and bag; in a trial a
silent joystick and a frozen state topic stop the arm and the experimenter's page says
so, and the experimenter's stop ends the trial with a zero twist, stored invalid; a bag
that cannot be opened stores nothing and sends only zero twists; SIGTERM during a trial
stores it stopped and the server leaves the graph; a dry run publishes nothing and prints
the limited twists.
"""

from __future__ import annotations

import contextlib
import html
import re
import signal
import sqlite3
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from lfdassist.robot import SafetyLimits, init_ros1_node
from lfdassist.sim import home_pose
from lfdassist.tasks import paper_layout
from robot_helpers import child_env, free_port, lfdassist, read_record, require_ros1, stop, wait_for
from test_session_http import Client, _token

R = require_ros1()  # skips the module where ROS 1 or roscore is missing

pytestmark = pytest.mark.slow

AXES = [-0.6, 0.8, -0.9]
"""The joystick pushed right, forward and down (``--joy-axes -0,1,2``): (0.12, 0.16,
-0.18) m/s by direct control, 0.27 m/s, over the 0.20 m/s limit; towards the bottle."""


class Joystick:
    """``/joy`` at 50 Hz from a thread of this node while :attr:`on` is set."""

    def __init__(self) -> None:
        init_ros1_node("lfdassist_session_test")
        self.pub = R.rospy.Publisher("/joy", R.sensor_msgs.Joy, queue_size=10, tcp_nodelay=True)
        self.on = threading.Event()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        while not self._done.is_set():
            if self.on.is_set():
                msg = R.sensor_msgs.Joy()
                msg.header.stamp = R.rospy.Time.now()
                msg.axes = AXES
                msg.buttons = [0, 0]
                self.pub.publish(msg)
            time.sleep(0.02)

    def close(self) -> None:
        self._done.set()
        self._thread.join(5.0)
        self.pub.unregister()


class ToolPose:
    """The newest ``tool_pose`` of the fake driver, read in this process."""

    def __init__(self) -> None:
        self.position: np.ndarray | None = None
        self.sub = R.rospy.Subscriber(
            "/m1n6s200_driver/out/tool_pose", R.geometry_msgs.PoseStamped, self._on
        )

    def _on(self, msg: Any) -> None:
        p = msg.pose.position
        self.position = np.array([p.x, p.y, p.z])


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory, ros1_master: str) -> Iterator[dict[str, Any]]:
    """The run's ROS master, the fake driver, this process's ``/joy`` and ``tool_pose``."""
    folder = tmp_path_factory.mktemp("session-robot")
    record = folder / "driver.csv"
    env = child_env(ROS_MASTER_URI=ros1_master)
    driver = lfdassist(
        *("robot", "fake-driver", "ros1", "--record", str(record)),
        env=env,
        log=folder / "driver.log",
    )
    joystick = None
    try:
        joystick = Joystick()
        yield {
            "folder": folder,
            "env": env,
            "record": record,
            "driver": driver,
            "joystick": joystick,
            "pose": ToolPose(),
        }
    finally:
        if joystick is not None:
            joystick.close()
        stop(driver)


@contextlib.contextmanager
def _serve(graph: dict[str, Any], name: str, *args: str) -> Iterator[dict[str, Any]]:
    """``session serve --robot ros1:m1n6s200 --input joy ARGS`` on the graph, answering."""
    port = free_port()
    db = graph["folder"] / f"{name}.sqlite"
    log = graph["folder"] / f"{name}.log"
    server = lfdassist(
        *("session", "serve", "--db", str(db), "--port", str(port)),
        *("--robot", "ros1:m1n6s200", "--input", "joy", *args),
        env=graph["env"],
        log=log,
    )
    client = Client(f"http://127.0.0.1:{port}")
    try:
        client.wait_until_up(server, log)
        yield {"client": client, "db": db, "server": server, "log": log}
    finally:
        stop(server)


@pytest.fixture(scope="module")
def served(graph: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """The graph and ``session serve ... --home --bags`` on it."""
    with _serve(graph, "s", "--home", "--bags") as server:
        yield graph | server


def _rows(db: Path) -> list[tuple[Any, ...]]:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
        return c.execute(
            "SELECT kind, idx, attempt, valid, invalid_reason, log_path, metrics FROM trial "
            "ORDER BY id"
        ).fetchall()


def _start(client: Client, code: str) -> None:
    page = client.request(f"/p/{code}")[1]
    form = dict(re.findall(r'name="(\w+)" value="([^"]*)"', page))
    assert "what" in form, page
    assert client.own(f"/p/{code}/run", form)[0] == 303


def _until_stored(db: Path, n: int, timeout: float = 60.0) -> None:
    wait_for(lambda: len(_rows(db)) >= n, timeout, f"trial row {n}")


def _next(page: str, code: str = "P01") -> str:
    match = re.search(rf'id="next-{code}">(.*?)</td>', page)
    assert match is not None, page
    return match.group(1)


def _study(client: Client) -> str:
    """Create the study (direct first for P01; practice 1.5 s), enrol P01 with consent."""
    csrf = _token(client.request("/")[1])
    study = {
        "name": "robot",
        "methods": "direct,dmp",
        "trials": "1",
        "practice_time": "1.5",
        "max_time": "20",
        "participants": "2",
        "backend": "kinematic",
        "csrf": csrf,
    }
    assert client.own("/study", study)[0] == 303
    assert client.own("/enrol", {"code": "P01", "csrf": csrf})[0] == 303
    home = client.request("/")[1]
    page = client.request("/p/P01")[1]
    assert client.own("/p/P01/consent", {"agree": "yes", "csrf": _token(page)})[0] == 303
    return home


def test_a_session_practice_moves_the_fake_arm_within_the_limits(served: dict[str, Any]) -> None:
    client: Client = served["client"]
    db: Path = served["db"]
    page = _study(client)
    assert "Trials run on the robot ros1:m1n6s200, input joy, a bag per trial." in page

    joystick: Joystick = served["joystick"]
    joystick.on.set()
    started = time.monotonic()
    _start(client, "P01")  # method 1 of the first participant: direct
    _until_stored(db, 1)
    joystick.on.clear()
    ended = time.monotonic()

    ((kind, idx, attempt, valid, reason, log_path, _),) = _rows(db)
    assert (kind, idx, attempt, valid, reason) == ("practice", 0, 0, 1, None)
    log = pd.read_parquet(db.parent / log_path)
    assert len(log) == 150  # 1.5 s of 100 Hz steps
    # The world's pose is the robot's: it starts at home (--home) and ends where the
    # driver has the arm, 0.16 m closer to the bottle (grasp height: the table top).
    p = log[["x", "y", "z"]].to_numpy()
    np.testing.assert_allclose(p[0], home_pose().position, atol=2e-3)
    bottle = np.r_[paper_layout().bottle.xy, 0.0]
    before, after = np.linalg.norm(p[0] - bottle), np.linalg.norm(p[-1] - bottle)
    assert after < before - 0.15, (before, after)
    tool = served["pose"].position
    assert tool is not None and np.linalg.norm(tool - p[-1]) < 0.01
    # Every twist the driver got in the practice is within the limits, those of a full
    # push clipped to 0.20 m/s (the direction kept), and the last one stopped the arm.
    times, twists = read_record(served["record"])
    during = twists[(times > started) & (times < ended + 0.5)]
    limits = SafetyLimits()
    speed = np.linalg.norm(during[:, :3], axis=1)
    assert len(during) >= 140
    assert speed.max() <= limits.linear + 1e-9
    assert np.linalg.norm(during[:, 3:], axis=1).max() <= limits.angular + 1e-9
    moving = during[speed > 0.0]
    assert len(moving) > 100
    np.testing.assert_allclose(np.linalg.norm(moving[-50:, :3], axis=1), limits.linear, rtol=1e-6)
    want = np.array([0.12, 0.16, -0.18]) / np.linalg.norm([0.12, 0.16, -0.18])
    np.testing.assert_allclose(moving[-50:, :3] / limits.linear, np.tile(want, (50, 1)), atol=1e-6)
    assert not np.any(during[-1])
    # The trial's bag, beside its log: one command and one state per step, the commands
    # those the driver got, in order; the joystick's messages.
    bag = (db.parent / log_path).with_suffix(".bag")
    commands, poses, joys = _read_bag(bag)
    assert len(commands) == len(poses) == len(log)
    assert joys >= 100  # 50 Hz over 1.5 s and the connecting
    _assert_received_in_order(commands, during)
    np.testing.assert_allclose(poses[0], p[0], atol=1e-9)
    assert not list(bag.parent.glob(".*"))  # no hidden bag or log write left


def _read_bag(bag: Path) -> tuple[np.ndarray, np.ndarray, int]:
    """A trial's bag read back with rosbags: its twists, its positions (m), its /joy count."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from lfdassist.robot._ros1env import MSG_DIR

    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(
        get_types_from_msg(
            (MSG_DIR / "PoseVelocity.msg").read_text(), "kinova_msgs/msg/PoseVelocity"
        )
    )
    commands, poses, joys = [], [], 0
    with Reader(bag) as reader:
        for connection, _, raw in reader.messages():
            msg = store.deserialize_cdr(raw, connection.msgtype)
            if connection.topic == "/m1n6s200_driver/in/cartesian_velocity":
                commands.append(
                    [
                        msg.twist_linear_x,
                        msg.twist_linear_y,
                        msg.twist_linear_z,
                        msg.twist_angular_x,
                        msg.twist_angular_y,
                        msg.twist_angular_z,
                    ]
                )
            elif connection.topic == "/m1n6s200_driver/out/tool_pose":
                q = msg.pose.position
                poses.append([q.x, q.y, q.z])
            elif connection.topic == "/joy":
                joys += 1
    return np.array(commands), np.array(poses), joys


def _assert_received_in_order(commands: np.ndarray, received: np.ndarray) -> None:
    """The driver's twists (``received``, (m, 6), its stop's zero twists at the end left
    out) are the bag's ``commands`` (n, 6) in their order, a few left out at most: a
    ``queue_size=1`` publisher drops a twist its thread did not send before the next."""
    moving = np.flatnonzero(np.any(received != 0.0, axis=1))
    got = received[: moving[-1] + 1] if len(moving) else received[:0]
    k = 0
    for twist in got:
        while k < len(commands) and not np.allclose(commands[k], twist, atol=1e-6):
            k += 1
        assert k < len(commands), f"a twist the driver got is not in the bag in order: {twist}"
        k += 1
    assert len(got) >= 0.9 * len(commands), (len(got), len(commands))


def test_a_dead_input_and_a_lost_state_stop_the_arm_and_the_experimenter_stops_it(
    served: dict[str, Any],
) -> None:
    client: Client = served["client"]
    db: Path = served["db"]
    joystick: Joystick = served["joystick"]
    if len(_rows(db)) != 1:
        pytest.skip("needs the practice of the test before")
    joystick.on.set()
    _start(client, "P01")  # trial 1 of method 1
    wait_for(lambda: "t = " in _next(client.request("/")[1]), 30.0, "the trial running")
    time.sleep(0.5)
    # The joystick goes silent: the arm stops, and the experimenter's page says why.
    joystick.on.clear()
    wait_for(
        lambda: "arm stopped: no input (stale)" in _next(client.request("/")[1]),
        10.0,
        "the page saying the input stopped the arm",
    )
    joystick.on.set()
    wait_for(lambda: "arm stopped" not in _next(client.request("/")[1]), 10.0, "moving again")
    # The driver's state freezes: the arm stops, the page says the robot's state is lost.
    served["driver"].send_signal(signal.SIGUSR1)
    try:
        wait_for(
            lambda: "arm stopped: no robot state" in _next(client.request("/")[1]),
            10.0,
            "the page saying the robot's state is lost",
        )
    finally:
        served["driver"].send_signal(signal.SIGUSR2)
    wait_for(lambda: "arm stopped" not in _next(client.request("/")[1]), 10.0, "moving again")
    # The experimenter stops the trial while the arm moves.
    home = client.request("/")[1]
    assert 'id="stop"' in home
    pressed = time.monotonic()
    assert client.own("/stop", {"csrf": _token(home)})[0] == 303
    _until_stored(db, 2)
    joystick.on.clear()
    time.sleep(0.3)
    kind, idx, attempt, valid, reason, log_path, _ = _rows(db)[1]
    assert (kind, idx, attempt, valid) == ("trial", 0, 0, 0)
    assert reason.startswith("stopped by the experimenter at t = ")
    assert (db.parent / log_path).is_file()
    times, twists = read_record(served["record"])
    assert np.any(twists[(times > pressed - 0.5) & (times < pressed)]), "moving when stopped"
    assert not np.any(twists[-1]), "the last command the driver got stopped the arm"
    page = client.request("/")[1]
    (note,) = re.findall(r'<div class="errors" id="notes"><ul><li>(.*?)</li>', page)
    assert note.startswith("trial P01/m1_trial00_a0 (method 1: trial 1): stopped by the")
    assert "a dead or silent input stopped the arm 1 time(s)" in note
    assert "a lost robot state stopped the arm 1 time(s)" in note
    assert "the arm was stopped; stored invalid, so it is run again" in note
    assert _next(page) == "method 1: trial 1"  # offered again (attempt 2)
    text = served["log"].read_text()
    assert "ERROR lfdassist.robot: ros1:m1n6s200: no robot state for" in text
    assert "WARNING lfdassist.session: session: P01: the experimenter stopped the trial" in text


def test_a_bag_that_cannot_be_opened_stops_the_arm_and_stores_nothing(
    served: dict[str, Any],
) -> None:
    client: Client = served["client"]
    db: Path = served["db"]
    if len(_rows(db)) != 2:
        pytest.skip("needs the trials of the tests before")
    home = client.request("/")[1]
    assert client.own("/enrol", {"code": "P02", "csrf": _token(home)})[0] == 303
    page = client.request("/p/P02")[1]
    assert client.own("/p/P02/consent", {"agree": "yes", "csrf": _token(page)})[0] == 303
    folder = db.with_name(db.name + ".logs") / "P02"
    folder.write_text("a file where the participant's folder goes")
    joystick: Joystick = served["joystick"]
    joystick.on.set()
    started = time.monotonic()
    _start(client, "P02")
    wait_for(lambda: 'id="failures"' in client.request("/")[1], 30.0, "the failure's line")
    joystick.on.clear()
    page = client.request("/")[1]
    (line,) = re.findall(r'id="failures"><p>Trials that could not run:</p><ul><li>(.*?)</li>', page)
    assert line.startswith(
        "trial P02/m1_practice00_a0 (method 1: practice): opening the bag failed: "
        "NotADirectoryError: "
    ), line
    logged = [ln for ln in served["log"].read_text().splitlines() if " ERROR " in ln]
    assert logged[-1].endswith(" ERROR lfdassist.session: " + html.unescape(line))
    assert len(_rows(db)) == 2 and folder.is_file()  # no row, nothing written
    # The arm did not move, and the bridge stopped it (zero twists) before it let go.
    times, twists = read_record(served["record"])
    after = twists[times > started]
    assert len(after) >= 1 and not np.any(after), after
    assert _next(page, "P02") == "method 1: practice"
    # Where the folder can be made, the same practice runs and is stored with its bag.
    folder.unlink()
    joystick.on.set()
    _start(client, "P02")
    _until_stored(db, 3)
    joystick.on.clear()
    kind, idx, attempt, valid, _, log_path, _ = _rows(db)[2]
    assert (kind, idx, attempt, valid) == ("practice", 0, 0, 1)
    commands, _, _ = _read_bag((db.parent / log_path).with_suffix(".bag"))
    assert len(commands) == len(pd.read_parquet(db.parent / log_path)) == 150


def test_sigterm_stops_the_running_trial_stores_it_and_the_server_ends(
    served: dict[str, Any],
) -> None:
    """Last: the server ends. A trial runs when it gets SIGTERM (as from ``kill``)."""
    client: Client = served["client"]
    db: Path = served["db"]
    server = served["server"]
    joystick: Joystick = served["joystick"]
    if len(_rows(db)) != 3:
        pytest.skip("needs the trials of the tests before")
    joystick.on.set()
    _start(client, "P01")  # method 1, trial 1 again (attempt 1)
    wait_for(lambda: "t = " in _next(client.request("/")[1]), 30.0, "the trial running")
    time.sleep(0.5)
    sent = time.monotonic()
    server.send_signal(signal.SIGTERM)
    rc = server.wait(30.0)
    took = time.monotonic() - sent
    joystick.on.clear()
    print(f"session serve --robot: exited {took:.2f} s after SIGTERM (target 2 s), rc {rc}")
    # 0, or SIGTERM's own status: uvicorn raises the signal again after its shutdown.
    assert rc in (0, -signal.SIGTERM), served["log"].read_text()
    kind, idx, attempt, valid, reason, log_path, _ = _rows(db)[3]
    assert (kind, idx, attempt, valid) == ("trial", 0, 1, 0)
    assert reason.startswith("stopped by the server's shutdown at t = "), reason
    steps = len(pd.read_parquet(db.parent / log_path))
    assert float(reason.split("t = ")[1].split(" s")[0]) == pytest.approx(steps * 0.01, abs=0.011)
    commands, _, _ = _read_bag((db.parent / log_path).with_suffix(".bag"))
    assert len(commands) == steps and np.any(commands[-1])  # moving until the signal
    times, twists = read_record(served["record"])
    assert np.any(twists[(times > sent - 0.5) & (times < sent)]), "moving when signalled"
    assert not np.any(twists[-1]), "the last command the driver got stopped the arm"
    # Nothing of the server is left on the graph: its publisher and /joy subscriber went.
    master = R.rospy.get_master()
    _, _, state = master.getSystemState()
    publishers, subscribers, _ = state
    cmd = dict(publishers).get("/m1n6s200_driver/in/cartesian_velocity", [])
    assert cmd == [], cmd
    assert dict(subscribers).get("/joy", []) == []
    text = served["log"].read_text()
    assert "WARNING lfdassist.session: session: the server is stopping" in text


def test_a_dry_run_reads_the_arm_and_publishes_nothing(graph: dict[str, Any]) -> None:
    """``--dry-run``: teleop's dry run; the twists it prints are within teleop's limits."""
    joystick: Joystick = graph["joystick"]
    with _serve(graph, "dry", "--home", "--dry-run") as dry:
        client: Client = dry["client"]
        page = _study(client)
        assert (
            "Trials run on the robot ros1:m1n6s200 (dry run: nothing is published), input joy."
        ) in page
        held = graph["pose"].position
        joystick.on.set()
        started = time.monotonic()
        _start(client, "P01")
        wait_for(lambda: "t = " in _next(client.request("/")[1]), 30.0, "the trial running")
        # While it runs, nothing of the server publishes on the arm's command topic.
        _, _, (publishers, _, _) = R.rospy.get_master().getSystemState()
        assert dict(publishers).get("/m1n6s200_driver/in/cartesian_velocity", []) == []
        _until_stored(dry["db"], 1)
        joystick.on.clear()
        ended = time.monotonic()
        printed = dry["log"].read_text()
    times, _ = read_record(graph["record"])
    assert not np.any((times > started) & (times < ended + 0.5)), "a twist reached the arm"
    ((kind, _, _, valid, _, log_path, _),) = _rows(dry["db"])
    assert (kind, valid) == ("practice", 1)
    log = pd.read_parquet(dry["db"].parent / log_path)
    assert len(log) == 150
    p = log[["x", "y", "z"]].to_numpy()  # the arm's own pose, which did not move
    np.testing.assert_allclose(p, np.tile(held, (len(p), 1)), atol=1e-6)
    assert "dry run: home the arm" in printed
    # The twists it would have sent: the push clipped to 0.20 m/s, its direction kept.
    lines = re.findall(
        r"dry run: /m1n6s200_driver/in/cartesian_velocity <- twist \[(.*?)\]", printed
    )
    twists = np.array([[float(v) for v in line.split()] for line in lines])
    moving = twists[np.linalg.norm(twists[:, :3], axis=1) > 0.0]
    assert len(moving) >= 10  # one line in ten steps, and each change to or from zero
    limit = SafetyLimits().linear
    np.testing.assert_allclose(np.linalg.norm(moving[-5:, :3], axis=1), limit, atol=2e-4)
    want = np.array([0.12, 0.16, -0.18]) / np.linalg.norm([0.12, 0.16, -0.18])
    np.testing.assert_allclose(moving[-5:, :3] / limit, np.tile(want, (5, 1)), atol=1e-3)
