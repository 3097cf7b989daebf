"""Simulated users, populations and the demonstrator (ideal-integrator world)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from lfdassist.assist import Controller, DMPController, make_controller
from lfdassist.command import CommandScale
from lfdassist.dmp import Skill
from lfdassist.errors import InvalidInputError
from lfdassist.joystick import KinovaJoystick
from lfdassist.spatial import Pose, integrate_twist, quat_angle
from lfdassist.users import (
    Demonstrator,
    SimulatedUser,
    UserParams,
    UserTask,
    population,
)

DT = 0.01


@dataclass
class Run:
    t: float
    pose: Pose
    commands: np.ndarray
    states: list[str]
    switches: int
    elapsed: list[float]


def drive(
    user, controller: Controller, goals, start: Pose, task: UserTask, tmax: float = 60.0
) -> Run:  # type: ignore[no-untyped-def]
    """Ideal twist integration of the executed command; fingers close at 1/s."""
    joystick, scale = KinovaJoystick(), CommandScale()
    controller.reset(goals, start)
    user.start(task, start, 0.0)
    pose, grip = start, 0.0
    commands, states, elapsed, switches = [], [], [], 0
    t = 0.0
    for k in range(int(tmax / DT)):
        t = k * DT
        action = user.act(t, pose, grip, joystick.mode, DT)
        reading = joystick.read(action.axes, action.button)
        switches += reading.switched
        out = controller.step(pose, reading.command, DT)
        twist = scale.to_twist(out.executed)
        pose = integrate_twist(pose, twist, DT)
        grip = float(np.clip(grip + DT * reading.gripper, 0.0, 1.0))
        commands.append(reading.command)
        states.append(action.state)
        if isinstance(controller, DMPController):
            elapsed.append(controller.elapsed)
        if action.state == "done":
            break
    return Run(t, pose, np.array(commands), states, switches, elapsed)


@pytest.fixture(scope="module")
def reach(reach_skill: Skill, scene):  # type: ignore[no-untyped-def]
    start, goals = scene
    return start, goals, UserTask(reach_skill.goal_for(goals[0].pose), "close", "bottle")


@pytest.mark.parametrize("style", ["lift", "straight"])
def test_user_reaches_the_goal_under_direct_control(reach, style: str) -> None:  # type: ignore[no-untyped-def]
    start, goals, task = reach
    user = SimulatedUser(UserParams(style=style), seed=3)  # type: ignore[arg-type]
    run = drive(user, make_controller("direct"), goals, start, task)
    assert run.states[-1] == "done"
    assert np.linalg.norm(run.pose.position - task.target.position) < 0.015
    assert quat_angle(run.pose.quaternion, task.target.orientation) < 0.15
    assert run.switches >= 2  # translation -> rotation -> gripper
    assert 5.0 < run.t < 40.0


def test_input_is_confined_to_one_mode_at_a_time(reach) -> None:  # type: ignore[no-untyped-def]
    start, goals, task = reach
    run = drive(SimulatedUser(UserParams(), seed=5), make_controller("direct"), goals, start, task)
    translating = np.any(run.commands[:, :3] != 0, axis=1)
    rotating = np.any(run.commands[:, 3:] != 0, axis=1)
    assert translating.any() and rotating.any()
    assert not np.any(translating & rotating)


def test_the_same_seed_gives_the_same_run(reach, reach_skill: Skill) -> None:  # type: ignore[no-untyped-def]
    start, goals, task = reach
    params = population("mixed", 2, seed=11)[1]
    a = drive(
        SimulatedUser(params, seed=7), make_controller("dmp", reach_skill), goals, start, task
    )
    b = drive(
        SimulatedUser(params, seed=7), make_controller("dmp", reach_skill), goals, start, task
    )
    c = drive(
        SimulatedUser(params, seed=8), make_controller("dmp", reach_skill), goals, start, task
    )
    assert np.array_equal(a.commands, b.commands)
    assert a.t == b.t
    assert not (a.commands.shape == c.commands.shape and np.array_equal(a.commands, c.commands))


def test_pauses_trigger_the_controllers_pause_reset(reach, reach_skill: Skill) -> None:  # type: ignore[no-untyped-def]
    start, goals, task = reach
    params = UserParams(pause_rate=40.0, pause_mean=1.0)
    run = drive(
        SimulatedUser(params, seed=2), make_controller("dmp", reach_skill), goals, start, task
    )
    pausing = np.array(run.states) == "pausing"
    change = np.diff(pausing.astype(int))
    begins = np.flatnonzero(change == 1) + 1
    ends = np.array([e for e in np.flatnonzero(change == -1) if e >= begins[0]])
    elapsed = np.array(run.elapsed)
    long_pauses = short_pauses = 0
    for b, e in zip(begins, ends, strict=False):
        length = (e + 1 - b) * DT
        if length > 1.03:  # the controller restarted the movement: no active time left
            long_pauses += 1
            assert elapsed[e] == 0.0
        elif length < 0.98:
            short_pauses += 1
            assert elapsed[e] > 0.0
    assert long_pauses >= 1 and short_pauses >= 1
    assert run.states[-1] == "done"


def test_assistance_saves_input_for_demo_like_users(reach, reach_skill: Skill) -> None:  # type: ignore[no-untyped-def]
    start, goals, task = reach
    totals = {}
    for method in ("direct", "dmp"):
        inputs = []
        for i, params in enumerate(population("demo-like", 4, seed=1)):
            run = drive(
                SimulatedUser(params, seed=i),
                make_controller(method, reach_skill),
                goals,
                start,
                task,
            )
            assert run.states[-1] == "done"
            inputs.append(np.sum(np.linalg.norm(run.commands, axis=1)))
        totals[method] = np.mean(inputs)
    assert totals["dmp"] < totals["direct"]


def test_populations_are_reproducible_and_have_their_styles() -> None:
    assert population("mixed", 6, seed=4) == population("mixed", 6, seed=4)
    assert population("mixed", 6, seed=4) != population("mixed", 6, seed=5)
    assert {u.style for u in population("demo-like", 6)} == {"lift"}
    assert {u.style for u in population("direct", 6)} == {"straight"}
    mixed = population("mixed", 8)
    assert sum(u.style == "lift" for u in mixed) == 4
    experts, novices = population("expert", 20), population("novice", 20)
    assert np.mean([u.speed for u in experts]) > np.mean([u.speed for u in novices])
    assert np.mean([u.switch_dwell for u in experts]) < np.mean([u.switch_dwell for u in novices])
    with pytest.raises(InvalidInputError, match="population"):
        population("aliens", 3)
    with pytest.raises(InvalidInputError, match="speed"):
        UserParams(speed=1.5)


def test_demonstrator_records_a_smooth_reach(reach) -> None:  # type: ignore[no-untyped-def]
    start, goals, task = reach
    run = drive(Demonstrator(), make_controller("direct"), goals, start, task)
    assert run.states[-1] == "done"
    assert np.linalg.norm(run.pose.position - task.target.position) < 0.006
    assert quat_angle(run.pose.quaternion, task.target.orientation) < 0.04
    assert "pausing" not in run.states
    # One mode at a time, first the position, then the orientation, then the fingers.
    moving = np.flatnonzero(np.any(run.commands[:, :3] != 0, axis=1))
    turning = np.flatnonzero(np.any(run.commands[:, 3:] != 0, axis=1))
    assert moving.max() < turning.min()


def test_transit_lift_grows_with_the_horizontal_distance() -> None:
    from lfdassist.users import transit_lift

    start = np.array([0.4, 0.0, 0.3])
    # A final approach straight down (5 cm back, 10 cm down) gets no lift.
    assert transit_lift(start, start + [0.05, 0.0, -0.1], 0.08) == 0.0
    assert transit_lift(start, start + [0.0, 0.125, 0.0], 0.08) == pytest.approx(0.04)
    assert transit_lift(start, start + [0.3, 0.0, 0.0], 0.08) == pytest.approx(0.08)
