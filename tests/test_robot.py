"""The robot package's parts that need no ROS: limits, names, joy mapping, goals, imports."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from lfdassist.cli import main
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.robot import (
    DryRun,
    RobotError,
    RobotState,
    RobotWorld,
    SafetyLimits,
    layout_from_goals,
    parse_robot,
)
from lfdassist.robot import safe_twist as safe
from lfdassist.sim import DT
from lfdassist.spatial import Pose
from lfdassist.teleop._joy import JoyInput, parse_joy_axes, parse_joy_buttons
from robot_helpers import child_env

INSIDE = np.array([0.4, 0.0, 0.3])


def test_safe_twist_clips_speeds_keeping_the_direction() -> None:
    limits = SafetyLimits(linear=0.2, angular=0.6)
    v, bad = safe([0.3, 0.4, 0.0, 0.0, 0.0, 1.2], INSIDE, limits, DT)
    assert not bad
    np.testing.assert_allclose(v[:3], [0.12, 0.16, 0.0])
    np.testing.assert_allclose(v[3:], [0.0, 0.0, 0.6])
    v, _ = safe([0.05, 0.0, 0.0, 0.1, 0.0, 0.0], INSIDE, limits, DT)
    np.testing.assert_allclose(v, [0.05, 0.0, 0.0, 0.1, 0.0, 0.0])


@pytest.mark.parametrize(
    "twist",
    [[np.nan, 0, 0, 0, 0, 0], [0, 0, np.inf, 0, 0, 0], [0, 0, 0, 0, 0, -np.inf], "x", [1, 2]],
)
def test_safe_twist_replaces_what_is_not_six_finite_numbers_by_zero(twist: object) -> None:
    v, bad = safe(twist, INSIDE, SafetyLimits(), DT)  # type: ignore[arg-type]
    assert bad and v.shape == (6,) and not np.any(v)


def test_safe_twist_stops_motion_at_the_workspace_box() -> None:
    limits = SafetyLimits(linear=1.0, lower=(-0.5, -0.5, 0.1), upper=(0.5, 0.5, 0.5))
    # 2 mm below the top face at 0.2 m/s up: only 0.2 m/s * 10 ms = 2 mm is allowed.
    v, _ = safe([0.0, 0.0, 0.2, 0, 0, 0], [0.0, 0.0, 0.498], limits, DT)
    assert v[2] == pytest.approx(0.2)
    v, _ = safe([0.0, 0.0, 0.2, 0, 0, 0], [0.0, 0.0, 0.499], limits, DT)
    assert v[2] == pytest.approx(0.1)
    # On the face (or out of the box): outward is stopped, inward is kept.
    v, _ = safe([0.1, 0.0, 0.2, 0, 0, 0], [0.0, 0.0, 0.5], limits, DT)
    np.testing.assert_allclose(v[:3], [0.1, 0.0, 0.0])
    v, _ = safe([0.1, 0.0, -0.2, 0, 0, 0], [0.0, 0.0, 0.6], limits, DT)
    np.testing.assert_allclose(v[:3], [0.1, 0.0, -0.2])
    v, _ = safe([-0.1, 0.0, 0.0, 0, 0, 0], [-0.6, 0.0, 0.3], limits, DT)
    assert v[0] == 0.0
    # No finite position: nothing moves.
    v, bad = safe([0.1, 0, 0, 0, 0, 0], [np.nan, 0.0, 0.3], limits, DT)
    assert not bad and not np.any(v)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"linear": 0.0}, "linear"),
        ({"angular": float("nan")}, "angular"),
        ({"state_stale": -1.0}, "state_stale"),
        ({"lower": (0.0, 0.0, 1.0), "upper": (1.0, 1.0, 0.5)}, "lower corner"),
        ({"lower": (0.0, 0.0)}, "workspace box"),
    ],
)
def test_safety_limits_reject_bad_values(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        SafetyLimits(**kwargs)  # type: ignore[arg-type]


def test_robot_names() -> None:
    assert parse_robot("ros1:m1n6s200") == ("ros1", "m1n6s200")
    assert parse_robot("ros1:j2n6s300") == ("ros1", "j2n6s300")
    assert parse_robot("ros2:kortex") == ("ros2", "kortex")
    assert parse_robot("ros2:servo") == ("ros2", "servo")
    for bad in ("ros1:", "ros2:gen3", "ros3:kortex", "m1n6s200", "ros1:M1N6"):
        with pytest.raises(InvalidInputError, match=r"--robot: expected one of .* got"):
            parse_robot(bad)


def test_layout_from_goals_places_the_objects() -> None:
    goals = [
        Goal("bottle", Pose([0.5, 0.2, 0.0])),
        Goal("cup", Pose([0.55, -0.05, 0.0])),
        Goal("bowl", Pose([0.40, -0.30, 0.0])),
        Goal("free_spot_1", Pose([0.35, 0.35, 0.0])),
        Goal("free_spot_2", Pose([0.65, 0.05, 0.0])),
    ]
    layout = layout_from_goals(goals)
    np.testing.assert_allclose(layout.bottle.xy, [0.5, 0.2])
    np.testing.assert_allclose(layout.cup.xy, [0.55, -0.05])
    np.testing.assert_allclose(layout.bowl.xy, [0.40, -0.30])
    np.testing.assert_allclose(layout.free_spots[1], [0.65, 0.05])
    with pytest.raises(InvalidInputError, match=r"goals: missing cup, bowl \(found bottle\)"):
        layout_from_goals([goals[0]])


class Source:
    def __init__(self) -> None:
        self.msg: tuple[tuple[float, ...], tuple[int, ...], float] | None = None
        self.closed = False

    def latest(self) -> tuple[tuple[float, ...], tuple[int, ...], float] | None:
        return self.msg

    def close(self) -> None:
        self.closed = True


def test_joy_maps_axes_and_buttons_to_the_kinova_handle() -> None:
    axes, invert = parse_joy_axes("-0,1,3")
    assert axes == (0, 1, 3) and invert == (True, False, False)
    assert parse_joy_buttons("2,5") == (2, 5)
    source = Source()
    joy = JoyInput(source, axes, invert, *parse_joy_buttons("2,5"))
    assert not joy.poll().alive and joy.last_input is None
    source.msg = ((0.5, 0.8, 0.9, -0.05), (0, 0, 1, 0, 0, 0), 12.5)
    state = joy.poll()
    assert state.alive and state.button_mode and not state.button_reset
    np.testing.assert_allclose(state.axes, [-0.5, 0.8, 0.0])  # inverted; dead zone on 3
    assert joy.last_input == 12.5
    source.msg = ((0.5,), (0,), 13.0)  # too short for the mapping: not alive
    assert not joy.poll().alive
    joy.close()
    assert source.closed
    for bad in ("0,1", "a,b,c", "--0,1,2"):
        with pytest.raises(InvalidInputError, match="--joy-axes"):
            parse_joy_axes(bad)
    with pytest.raises(InvalidInputError, match="--joy-buttons"):
        parse_joy_buttons("0")


class Backend:
    name = "test"
    command_topic = "/arm/cmd"

    def state(self) -> RobotState:
        return RobotState(None, None, None)

    def object_poses(self, names: object) -> dict[str, Pose]:
        return {}

    def close(self) -> None:
        self.closed = True


def test_a_cancel_ends_the_wait_for_the_first_pose() -> None:
    # A backend that never sees a pose, a 60 s wait: the cancel (a session's stop while
    # the trial connects) ends it with its own error instead of the timeout's.
    cancel = threading.Event()
    world = RobotWorld(Backend(), wait=60.0, cancel=cancel)  # type: ignore[arg-type]
    threading.Timer(0.1, cancel.set).start()
    with pytest.raises(RobotError, match=r"^test: stopped while waiting for the pose$"):
        world.reset()
    without = RobotWorld(Backend(), wait=0.05)  # type: ignore[arg-type]
    with pytest.raises(RobotError, match=r"no end-effector pose within 0\.05 s"):
        without.reset()


class LaggingArm(Backend):
    """A backend whose pose is one period behind the twists it was sent (a fake servo)."""

    def __init__(self, z: float) -> None:
        self.z, self.reported, self.sent = z, z, []

    def state(self) -> RobotState:
        now = time.monotonic()
        return RobotState(
            Pose(np.array([0.4, 0.0, self.reported]), np.array([0, 0, 0, 1.0])), now, None
        )

    def publish(self, twist: np.ndarray) -> None:
        self.reported = self.z  # the pose read next: before this twist moved the arm
        self.z += float(twist[2]) * DT
        self.sent.append(np.array(twist))

    def set_fingers(self, opening: float) -> None:
        pass


def test_the_box_cut_counts_the_twist_still_in_flight() -> None:
    # The pose a step reads is one period old. Cut from it, a downward push passed the
    # floor (z = 0.02 m) by one step's motion: 1.3 mm in the ROS 2 session test.
    arm = LaggingArm(0.03)
    world = RobotWorld(arm, wait=1.0)  # type: ignore[arg-type]
    world.reset()
    for _ in range(30):
        world.step(np.array([0.0, 0.0, -0.2, 0.0, 0.0, 0.0]))
    floor = SafetyLimits().lower[2]
    assert arm.z >= floor - 1e-12, arm.z
    assert arm.z <= floor + 0.2 * DT  # stopped within one step of the face
    assert abs(arm.sent[-1][2]) < 1e-12  # and then not pushed on

    out = io.StringIO()
    dry = DryRun(Backend(), out=out, every=10)  # type: ignore[arg-type]
    for k in range(25):
        dry.publish(np.array([0.1 if k < 20 else 0.0, 0, 0, 0, 0, 0]))
    dry.set_fingers(0.05)
    lines = out.getvalue().splitlines()
    # Steps 0 and 10 by the count, 20 for the change to zero; then the finger goal.
    assert len(lines) == 4
    assert (
        lines[0] == "dry run: /arm/cmd <- twist [+0.1000 +0.0000 +0.0000 +0.0000 +0.0000 +0.0000]"
    )
    assert "+0.0000 +0.0000 +0.0000 +0.0000 +0.0000 +0.0000" in lines[2]
    assert lines[3] == "dry run: fingers -> opening 0.0500 m"


@pytest.mark.slow
def test_importing_lfdassist_and_the_robot_package_needs_no_ros() -> None:
    code = (
        "import sys, lfdassist, lfdassist.robot, lfdassist.cli; "
        "from lfdassist.robot import SafetyLimits, RobotWorld; "
        "bad = [m for m in ('rospy', 'rclpy', 'genpy', 'geometry_msgs') if m in sys.modules]; "
        "print(bad)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=child_env()
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_teleop_robot_options_are_checked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["teleop", "--input", "joy"]) == 2
    assert "--input joy: needs --robot" in capsys.readouterr().err
    assert main(["teleop", "--robot", "ros3:x"]) == 2
    assert "--robot: expected one of" in capsys.readouterr().err
    goals = tmp_path / "goals.json"
    goals.write_text(json.dumps({"goals": [{"name": "bottle", "position": [0.5, 0.1, 0.0]}]}))
    assert main(["teleop", "--robot", "ros1:m1n6s200", "--goals", str(goals)]) == 2
    assert "goals: missing cup, bowl" in capsys.readouterr().err
    assert main(["teleop", "--robot", "ros2:kortex", "--joy-axes", "0,1"]) == 2
    assert "--joy-axes" in capsys.readouterr().err
    assert main(["teleop", "--robot", "ros1:m1n6s200", "--tf-frames", "a,b"]) == 2
    assert "only for ros2 robots" in capsys.readouterr().err
    assert main(["teleop", "--robot", "ros2:kortex", "--tf-frames", "base_link"]) == 2
    assert "--tf-frames: expected BASE,EE" in capsys.readouterr().err
    assert main(["robot", "fake-driver", "ros3"]) == 2
    assert "fake-driver: expected ros1 or ros2" in capsys.readouterr().err
