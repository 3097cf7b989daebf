"""The whole task in both backends: a scripted run (no learning) completes all subtasks."""

from __future__ import annotations

import numpy as np
import pytest

from lfdassist.sim import (
    KinematicWorld,
    MujocoWorld,
    Observation,
    ScriptedOperator,
    run_scripted_trial,
)
from lfdassist.spatial import quat_rotate
from lfdassist.tasks import SUBTASKS, bottle_tilt, paper_layout, random_layout


@pytest.fixture(
    scope="module", params=[pytest.param("mujoco", marks=pytest.mark.slow), "kinematic"]
)
def trial(request) -> tuple[str, list[Observation]]:  # type: ignore[no-untyped-def]
    return request.param, run_scripted_trial(request.param)


def test_scripted_run_completes_all_three_subtasks(trial) -> None:  # type: ignore[no-untyped-def]
    backend, trace = trial
    last = trace[-1]
    assert last.done == (True, True, True), backend
    assert last.success
    # the subtasks finished in order
    finished = [next(o.t for o in trace if o.done[k]) for k in range(3)]
    assert finished == sorted(finished)
    assert last.t < 40.0


def test_liquid_is_measured_into_the_bowl(trial) -> None:  # type: ignore[no-untyped-def]
    backend, trace = trial
    liquid = trace[-1].liquid
    initial = paper_layout().bottle.liquid
    assert liquid.in_bowl >= 0.8 * initial
    assert liquid.in_bowl > 150.0
    assert liquid.spilled >= 0.0 and liquid.in_cup >= 0.0
    assert liquid.spilled < 0.05 * initial, backend
    assert liquid.poured == pytest.approx(liquid.in_bowl + liquid.in_cup + liquid.spilled)
    assert liquid.in_bottle + liquid.poured == pytest.approx(initial)
    # liquid only left the bottle while the pour subtask was on (or just after, dripping)
    first = next(o for o in trace if o.liquid.poured > 0)
    assert first.subtask.name == "pour"


def test_observations_show_subtask_candidates_and_intended_goal(trial) -> None:  # type: ignore[no-untyped-def]
    _, trace = trial
    names = {}
    for obs in trace:
        names.setdefault(obs.subtask.name, {g.name for g in obs.candidates})
        assert obs.intended in {g.name for g in obs.candidates}
        assert obs.intended == SUBTASKS[obs.subtask.index].intended
    assert names == {
        "reach": {"bottle", "cup", "bowl"},
        "pour": {"cup", "bowl"},
        "return": {"bottle_spot", "free_spot_1", "free_spot_2"},
    }
    spot = next(o for o in trace if o.subtask.name == "return").candidates[0]
    np.testing.assert_allclose(spot.pose.position, [*paper_layout().bottle.xy, 0.0])


def test_bottle_moves_with_the_hand_once_grasped(trial) -> None:  # type: ignore[no-untyped-def]
    _, trace = trial
    held = [o for o in trace if o.grasped]
    assert len(held) > 100
    rel = [o.objects["bottle"].relative_to(o.ee_pose).position for o in held]
    assert np.max(np.linalg.norm(np.array(rel) - rel[0], axis=1)) < 0.005
    # it ends back on its spot, upright, and the fingers are open
    last = trace[-1]
    assert not last.grasped
    assert last.gripper > 2 * paper_layout().bottle.radius + 0.01
    np.testing.assert_allclose(
        last.objects["bottle"].position[:2], paper_layout().bottle.xy, atol=0.03
    )


@pytest.mark.slow
def test_kinematic_backend_completes_random_layouts() -> None:
    for seed in range(3):
        trace = run_scripted_trial("kinematic", random_layout(seed))
        assert trace[-1].success, seed
        assert trace[-1].liquid.in_bowl > 150.0


def test_closing_in_the_air_grasps_nothing() -> None:
    world = KinematicWorld()
    obs = world.reset()
    for _ in range(200):
        obs = world.step(np.zeros(6), 1.0)
    assert not obs.grasped
    assert obs.subtask.name == "reach"
    assert obs.gripper < 0.03


def test_a_dropped_tilted_bottle_topples_and_does_not_count() -> None:
    world = KinematicWorld()
    obs = world.reset()
    operator = ScriptedOperator(world.layout)
    while operator.phase != "carry":
        obs = world.step(*operator.act(obs))
    approach = quat_rotate(obs.ee_pose.quaternion, [0.0, 0.0, 1.0])
    for _ in range(150):  # roll 34 degrees, past the toppling angle (18 degrees)
        obs = world.step(np.concatenate([np.zeros(3), 0.4 * approach]))
    obs = world.step(np.zeros(6), -1.0)
    while obs.grasped:
        obs = world.step(np.zeros(6), -1.0)
    bottle = obs.objects["bottle"]
    assert bottle_tilt(bottle) == pytest.approx(np.pi / 2)
    assert bottle.position[2] == pytest.approx(world.layout.bottle.radius)
    assert obs.done == (True, False, False)


def test_reset_restores_the_scene() -> None:
    world = MujocoWorld()
    start = world.reset()
    for _ in range(30):
        world.step(np.array([0.1, 0, 0, 0, 0, 0.2]), 1.0)
    again = world.reset()
    np.testing.assert_allclose(again.ee_pose.position, start.ee_pose.position, atol=1e-9)
    np.testing.assert_allclose(again.joints, start.joints)
    assert again.t == 0.0 and again.gripper == start.gripper
    layout = random_layout(5)
    moved = world.reset(layout)
    np.testing.assert_allclose(moved.objects["bottle"].position[:2], layout.bottle.xy, atol=1e-6)
    assert world.reset(seed=5).objects["cup"].position[0] == pytest.approx(layout.cup.xy[0])
