"""What the ROS tests share: free ports, a private roscore, driver records, pacing."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

SRC = Path(__file__).resolve().parents[1] / "src"


def require_ros1() -> Any:
    """``lfdassist.robot.ros1()``; at a test module's top, skip it where ROS 1 is missing.

    Missing: rospy and the message packages do not import, or there is no ``roscore``.
    """
    import shutil

    from lfdassist.robot import RosUnavailableError, ros1

    try:
        modules = ros1()
    except RosUnavailableError as exc:  # pragma: no cover - only where ROS 1 is missing
        pytest.skip(f"ROS 1 is not installed: {exc}", allow_module_level=True)
    if shutil.which("roscore") is None:  # pragma: no cover
        pytest.skip("ROS 1 is not installed: no roscore on PATH", allow_module_level=True)
    return modules


def require_ros2() -> None:
    """At a test module's top, skip it where rclpy and its messages do not import in a child."""
    probe = subprocess.run(
        [sys.executable, "-c", "import rclpy, geometry_msgs.msg, sensor_msgs.msg"],
        capture_output=True,
        text=True,
        env=child_env(),
    )
    if probe.returncode != 0:  # pragma: no cover - only where the wheels are missing
        pytest.skip(
            f"ROS 2 (rclpy) is not installed: {probe.stderr.strip().splitlines()[-1:]}",
            allow_module_level=True,
        )


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def child_env(**extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.update(extra)
    return env


def default_signals() -> None:
    """In a child (``preexec_fn``): SIGINT and SIGTERM at their defaults.

    A shell starts a background job (``make test &``) with SIGINT ignored, and an ignored
    signal stays ignored across ``exec``: Python then installs no Ctrl-C handler, and the
    command under test would never see the signal a test sends.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def lfdassist(*args: str, env: dict[str, str], log: Path) -> subprocess.Popen[bytes]:
    """``python -m lfdassist ARGS`` in the background, output to ``log``."""
    out = open(log, "wb")  # noqa: SIM115
    return subprocess.Popen(
        [sys.executable, "-m", "lfdassist", *args], env=env, stdout=out, stderr=subprocess.STDOUT
    )


def stop(proc: subprocess.Popen[bytes], timeout: float = 10.0) -> int:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return int(proc.returncode)


@contextlib.contextmanager
def roscore(port: int, log: Path) -> Iterator[str]:
    """A private ROS master on ``port``; yields its URI."""
    uri = f"http://127.0.0.1:{port}"
    env = child_env(ROS_MASTER_URI=uri)
    out = open(log, "wb")  # noqa: SIM115
    proc = subprocess.Popen(
        ["roscore", "-p", str(port)], env=env, stdout=out, stderr=subprocess.STDOUT
    )
    try:
        deadline = time.monotonic() + 30.0
        while True:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"roscore did not start: {log.read_text()}")
            time.sleep(0.1)
        time.sleep(1.0)  # the master answers before /rosout is up
        yield uri
    finally:
        stop(proc)


def read_record(path: Path, kind: str = "twist") -> tuple[np.ndarray, np.ndarray]:
    """``(t, values)`` of a fake driver's record lines of ``kind``."""
    times, values = [], []
    if path.exists():
        for line in path.read_text().splitlines():
            parts = line.split(",")
            if parts[0] == kind and len(parts) > 2:
                times.append(float(parts[1]))
                values.append([float(v) for v in parts[2:]])
    width = 6 if kind == "twist" else 3
    return np.array(times), np.array(values).reshape(-1, width)


def wait_for(condition: object, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():  # type: ignore[operator]
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


class Pacer:
    """Holds a loop to 100 Hz of wall-clock time, as TeleopLoop.run does."""

    def __init__(self, dt: float = 0.01) -> None:
        self.dt = dt
        self.next = time.monotonic()

    def tick(self) -> None:
        self.next += self.dt
        delay = self.next - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        elif delay < -0.5:
            self.next = time.monotonic()


def bag_counts(log: str) -> dict[str, int]:
    """The per-topic counts of the ``bag: TOPIC N, ... -> DIR`` line a session prints."""
    (line,) = [ln for ln in log.splitlines() if ln.startswith("bag: ")]
    counts = line[len("bag: ") :].rsplit(" -> ", 1)[0]
    return {t: int(n) for t, n in (item.rsplit(" ", 1) for item in counts.split(", "))}


def frozen_stops(path: Path) -> list[tuple[float, bool]]:
    """For each freeze of a fake driver's state (its ``frozen,t`` lines): the time from the
    last state it published to the first zero twist it received after, s, and whether the
    twists of the 100 ms before that last state all moved the arm."""
    if not path.exists():
        return []
    frozen = [
        float(ln.split(",")[1]) for ln in path.read_text().splitlines() if ln[:7] == "frozen,"
    ]
    times, twists = read_record(path)
    out = []
    for t in frozen:
        before = twists[(times > t - 0.1) & (times <= t)]
        zeros = times[(times > t) & ~np.any(twists, axis=1)]
        moved = bool(len(before) > 0 and np.all(np.any(before, axis=1)))
        out.append((float(zeros[0] - t) if len(zeros) else float("inf"), moved))
    return out


@contextlib.contextmanager
def ros_graph(ros: str, folder: Path) -> Iterator[None]:
    """This process's middleware for ``ros`` (``ros1``: a private roscore; ``ros2``: its own
    domain, localhost discovery), as the benchmarks' processes inherit it."""
    if ros == "ros1":
        with roscore(free_port(), folder / "roscore.log") as uri:
            os.environ["ROS_MASTER_URI"] = uri
            yield
    else:
        os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        yield


def fake_session(
    ros: str, folder: Path
) -> tuple[subprocess.Popen[bytes], subprocess.Popen[bytes], Path]:
    """Start ``robot fake-driver`` and ``teleop --robot ... --input joy --method direct``.

    Over ROS 1 the kinova-ros driver ``m1n6s200``, over ROS 2 the ``kortex`` twist
    controller. Returns the driver, the teleop process and the driver's record.
    """
    env = child_env()
    record = folder / "driver.csv"
    driver_args = ["robot", "fake-driver", ros, "--record", str(record)]
    teleop_args = ["teleop", "--input", "joy", "--method", "direct"]
    if ros == "ros1":
        teleop_args += ["--robot", "ros1:m1n6s200"]
    else:
        driver_args += ["--target", "kortex"]
        teleop_args += ["--robot", "ros2:kortex", "--pose-topic", "/lfdassist_fake/ee_pose"]
    driver = lfdassist(*driver_args, env=env, log=folder / "driver.log")
    teleop = lfdassist(*teleop_args, env=env, log=folder / "teleop.log")
    return driver, teleop, record
