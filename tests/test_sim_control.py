"""Cartesian velocity control: twist tracking, limits, stop on a missing command, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from lfdassist.errors import InvalidInputError
from lfdassist.sim import (
    DT,
    JOINT_LOWER,
    JOINT_SPEED_LIMITS,
    JOINT_UPPER,
    DifferentialIK,
    KinematicWorld,
    MujocoWorld,
    Observation,
    World,
    pose_velocity,
)


@pytest.fixture(scope="module")
def mujoco_world() -> MujocoWorld:
    return MujocoWorld()


def _mean_velocity(trace: list[Observation]) -> np.ndarray:
    return pose_velocity(trace[0].ee_pose, trace[-1].ee_pose, trace[-1].t - trace[0].t)


TEST_MOTIONS = [
    np.array([0.06, 0.0, 0.0, 0.0, 0.0, 0.0]),
    np.array([0.0, 0.05, -0.06, 0.0, 0.0, 0.0]),
    np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.25]),
    np.array([0.0, 0.0, 0.0, 0.25, 0.0, 0.0]),
    np.array([0.03, -0.03, -0.03, 0.0, -0.1, 0.1]),
]
"""Test motions from home, 1.2 s each, slow enough that no joint reaches its speed limit
(a saturated joint scales the whole twist down, by design)."""


@pytest.mark.parametrize("twist", TEST_MOTIONS, ids=lambda t: np.array2string(t, precision=2))
def test_mujoco_tracks_the_commanded_twist_within_5_percent(mujoco_world, twist) -> None:  # type: ignore[no-untyped-def]
    world = mujoco_world
    world.reset()
    trace = [world.step(twist) for _ in range(120)]
    steady = trace[20:]  # after the servo's 0.2 s transient
    achieved = _mean_velocity(steady)
    for part in (slice(0, 3), slice(3, 6)):
        want = twist[part]
        if np.linalg.norm(want) == 0.0:
            assert np.linalg.norm(achieved[part]) < 0.05 * np.linalg.norm(twist)
        else:
            assert np.linalg.norm(achieved[part] - want) < 0.05 * np.linalg.norm(want)
    # per step, too (the finite-difference twist of each control period)
    per_step = np.array([o.ee_velocity for o in steady])
    err = np.linalg.norm(per_step - twist, axis=1) / np.linalg.norm(twist)
    assert np.percentile(err, 95) < 0.05
    joints = np.array([o.joints for o in steady])
    assert np.all(joints > JOINT_LOWER + 0.1) and np.all(joints < JOINT_UPPER - 0.1)
    joint_speed = np.abs(np.diff(joints, axis=0)) / DT
    assert np.all(joint_speed < 0.95 * JOINT_SPEED_LIMITS)


def test_mujoco_joint_speeds_stay_within_the_limits(mujoco_world) -> None:  # type: ignore[no-untyped-def]
    world = mujoco_world
    world.reset()
    trace = [world.step(np.array([0.2, 0.2, -0.2, 0.4, 0.4, 0.4])) for _ in range(100)]
    joints = np.array([o.joints for o in trace])
    joint_speed = np.abs(np.diff(joints, axis=0)) / DT
    assert np.all(joint_speed < 1.03 * JOINT_SPEED_LIMITS)
    assert np.max(joint_speed / JOINT_SPEED_LIMITS) > 0.9  # the limit was reached


def test_kinematic_backend_integrates_the_twist_exactly() -> None:
    world = KinematicWorld()
    twist = TEST_MOTIONS[-1]
    trace = [world.step(twist) for _ in range(50)]
    np.testing.assert_allclose(_mean_velocity(trace), twist, atol=1e-9)


@pytest.mark.parametrize("backend", ["mujoco", "kinematic"])
def test_a_command_that_does_not_arrive_stops_the_arm(backend, mujoco_world) -> None:  # type: ignore[no-untyped-def]
    world: World = mujoco_world if backend == "mujoco" else KinematicWorld()
    world.reset()
    for _ in range(50):
        world.step(np.array([0.1, 0.05, -0.05, 0.0, 0.0, 0.2]), 0.5)
    moving = world.step(None)
    trace = [world.step(None) for _ in range(60)]
    settled = trace[20:]
    drift = np.linalg.norm(settled[-1].ee_pose.position - settled[0].ee_pose.position)
    assert drift < 2e-4
    assert np.linalg.norm(settled[-1].ee_velocity) < 1e-3
    # the fingers hold too
    assert settled[-1].gripper == pytest.approx(moving.gripper)
    # and the arm stopped within 0.2 s (the servo's braking distance is small)
    assert np.linalg.norm(trace[-1].ee_pose.position - moving.ee_pose.position) < 0.01


@pytest.mark.parametrize(
    ("twist", "gripper"),
    [
        (np.array([np.nan, 0, 0, 0, 0, 0]), 0.0),
        (np.array([0, 0, 0, 0, np.inf, 0]), 0.0),
        (np.zeros(5), 0.0),
        ("fast", 0.0),
        (np.zeros(6), float("nan")),
        (np.zeros(6), 1.5),
    ],
)
def test_bad_commands_are_refused(twist, gripper, mujoco_world) -> None:  # type: ignore[no-untyped-def]
    for world in (mujoco_world, KinematicWorld()):
        world.reset()
        with pytest.raises(InvalidInputError):
            world.step(twist, gripper)


def test_bad_layout_is_refused() -> None:
    with pytest.raises(InvalidInputError):
        KinematicWorld().reset(layout="paper")  # type: ignore[arg-type]


def test_ik_respects_speed_limits_and_keeps_direction() -> None:
    rng = np.random.default_rng(0)
    ik = DifferentialIK()
    jac = rng.normal(size=(6, 6))
    twist = np.array([2.0, -1.0, 0.5, 3.0, 0.0, 1.0])
    qd = ik.joint_velocities(jac, twist, np.full(6, 3.0), DT)
    assert np.all(np.abs(qd) <= JOINT_SPEED_LIMITS + 1e-12)
    achieved = jac @ qd
    cos = achieved @ twist / (np.linalg.norm(achieved) * np.linalg.norm(twist))
    assert cos > 0.999


def test_ik_freezes_a_joint_at_its_limit() -> None:
    ik = DifferentialIK()
    jac = np.eye(6)
    q = np.full(6, 3.0)
    q[1] = JOINT_UPPER[1] - 0.01  # inside the margin
    qd = ik.joint_velocities(jac, np.array([0, 0.3, 0, 0, 0, 0.2]), q, DT)
    assert qd[1] == 0.0
    assert qd[5] == pytest.approx(0.2)
    # moving away from the limit is allowed
    qd = ik.joint_velocities(jac, np.array([0, -0.3, 0, 0, 0, 0]), q, DT)
    assert qd[1] == pytest.approx(-0.3)


def test_ik_is_damped_at_a_singularity() -> None:
    jac = np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 0.0])
    qd = DifferentialIK().joint_velocities(jac, np.array([0, 0, 0, 0, 0, 1.0]), np.full(6, 3.0), DT)
    assert np.all(np.isfinite(qd))
    assert np.allclose(qd, 0.0)
