"""Hindsight optimization's target sets per goal, and the distractor on and off the path."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.assist import TARGET_FORMS, HindsightController, hindsight_targets, make_controller
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.skills import shipped_skills
from lfdassist.spatial import Pose, quat_exp, quat_multiply, quat_rotate
from lfdassist.study import StudyConfig, check_config, run_study
from lfdassist.tasks import (
    SUBTASKS,
    TaskTolerances,
    candidate_goals,
    clear_layout,
    grasp_fits,
    grasp_pose,
    layout_named,
    paper_layout,
)

SKILLS = shipped_skills()
LAYOUT = paper_layout()
HOME = Pose([0.45, 0.0, 0.40], [0.5, 0.5, 0.5, 0.5])


def _objects(layout=LAYOUT):  # type: ignore[no-untyped-def]
    return {"bottle": layout.bottle.pose, "cup": layout.cup.pose, "bowl": layout.bowl.pose}


def _controller(subtask: int, pose: Pose, **params: object) -> HindsightController:
    st = SUBTASKS[subtask]
    c = make_controller("hindsight", SKILLS[st.name], params)
    assert isinstance(c, HindsightController)
    c.reset(candidate_goals(st, _objects(), LAYOUT), pose)
    return c


def _targets(subtask: int, goal: str, form: str = "set", oriented: bool = False) -> list[Pose]:
    st = SUBTASKS[subtask]
    fn = hindsight_targets(SKILLS[st.name], form, grasp_orientation=oriented)
    assert fn is not None
    (g,) = [g for g in candidate_goals(st, _objects(), LAYOUT) if g.name == goal]
    return list(fn(g))


def test_the_published_grasp_set_has_thirty_oriented_targets_per_object() -> None:
    model = _controller(0, HOME, grasp_orientation=True).predictor.model
    assert model is not None
    assert model.n_goals == 3
    # Every goal (bottle, cup, bowl) has 30 oriented targets; the pose form has one.
    assert model._valid.sum(axis=1).tolist() == [30, 30, 30]
    assert model._oriented.all()
    one = _controller(0, HOME, targets="pose").predictor.model
    assert one is not None and one._valid.shape == (3, 1) and one._oriented.all()
    assert len(_targets(0, "bottle", "set", oriented=True)) == 30
    assert len(_targets(0, "bottle", "pose")) == 1


def test_the_default_grasp_set_is_the_grasp_position_without_orientation() -> None:
    model = _controller(0, HOME).predictor.model
    assert model is not None
    # The 30 grasps share their position (on each object's axis): one target, unoriented.
    assert model._valid.sum(axis=1).tolist() == [1, 1, 1] and not model._oriented.any()
    (t,) = _targets(0, "bottle")
    assert not t.has_orientation
    assert np.linalg.norm(t.position[:2] - LAYOUT.bottle.xy) < 1e-3
    assert t.position[2] == pytest.approx(0.5 * LAYOUT.bottle.height, abs=2e-3)


def test_every_grasp_of_the_set_grasps_the_bottle_from_around_it() -> None:
    bottle = LAYOUT.bottle
    axis_xy = bottle.xy
    approaches = []
    for t in _targets(0, "bottle", oriented=True):
        # On the bottle's axis at its grasp height, the gripper horizontal ...
        assert np.linalg.norm(t.position[:2] - axis_xy) < 1e-3
        assert t.position[2] == pytest.approx(0.5 * bottle.height, abs=2e-3)
        z = quat_rotate(t.quaternion, np.array([0.0, 0.0, 1.0]))
        x = quat_rotate(t.quaternion, np.array([1.0, 0.0, 0.0]))
        assert abs(z[2]) < 0.02 and abs(x[2]) < 0.02
        # ... so closing the fingers there closes them on the bottle (the task's own test).
        assert grasp_fits(t, bottle.pose, bottle, TaskTolerances())
        approaches.append(np.arctan2(z[1], z[0]))
    # The approach directions go once round the bottle, 12 deg apart.
    steps = np.diff(np.sort(approaches))
    assert np.allclose(steps, 2 * np.pi / 30, atol=1e-3)
    # The grasp the users plan (from the side facing the robot) is one of them.
    planned = quat_rotate(grasp_pose(LAYOUT, axis_xy).quaternion, np.array([0.0, 0.0, 1.0]))
    aim = np.arctan2(planned[1], planned[0])
    gaps = np.abs(np.angle(np.exp(1j * (np.array(approaches) - aim))))
    assert gaps.min() < 0.01  # the learned grasp, within 0.6 deg


def test_pour_and_return_targets_leave_the_orientation_to_the_user() -> None:
    ring = _targets(1, "bowl")
    assert len(ring) == 30 and not any(t.has_orientation for t in ring)
    # A circle about the bowl's axis at the pouring height, the skill's radius (0.125 m).
    radial = [np.linalg.norm(t.position[:2] - LAYOUT.bowl.xy) for t in ring]
    assert np.allclose(radial, radial[0], atol=1e-6) and 0.10 < radial[0] < 0.15
    assert len({round(t.position[2], 6) for t in ring}) == 1
    assert ring[0].position[2] > LAYOUT.bowl.height + 0.1
    spot = _targets(2, "bottle_spot")
    assert len(spot) == 1 and not spot[0].has_orientation
    assert np.linalg.norm(spot[0].position[:2] - LAYOUT.bottle.xy) < 1e-3


def _rotation_share(c: HindsightController, pose: Pose, u: np.ndarray, steps: int) -> float:
    for _ in range(steps):
        out = c.step(pose, u, 0.01)
    e = out.executed
    return float(np.linalg.norm(e[3:]) / np.linalg.norm(e))


def test_a_translation_towards_the_bowl_stays_a_translation() -> None:
    # The pour approach: the bottle held upright above its spot, the user pushes
    # towards the bowl at the deflection of the trace (0.63 command units).
    g = grasp_pose(LAYOUT, LAYOUT.bottle.xy)
    start = Pose(g.position + [0.0, 0.0, 0.15], g.quaternion)
    d = np.array([*LAYOUT.bowl.xy, 0.30]) - start.position
    u = np.r_[0.63 * d / np.linalg.norm(d), 0.0, 0.0, 0.0]
    # Aimed at the tilted pouring pose, the fixed-magnitude rescale turns ~97 % of the
    # command's norm into rotation (the 97.7 %).
    assert _rotation_share(_controller(1, start, targets="pose"), start, u, 50) > 0.9
    # Position targets (the default set, and `position`): no rotation at all.
    assert _rotation_share(_controller(1, start), start, u, 50) == 0.0
    assert _rotation_share(_controller(1, start, targets="position"), start, u, 50) == 0.0
    # And the translation assistance still points the hand at a pouring position.
    out = _controller(1, start).step(start, u, 0.01)
    assert np.linalg.norm(out.assistive[:3]) > 0.1


def test_oriented_grasp_samples_turn_a_hand_back_against_the_user() -> None:
    # The hand at the bottle, 6 deg short of the grasp the user plans (a sample of the
    # set) and 6 deg past the next sample; the user turns it towards the planned grasp.
    g = grasp_pose(LAYOUT, LAYOUT.bottle.xy)
    short = quat_multiply(quat_exp(np.array([0.0, 0.0, 0.5 * np.deg2rad(-6.0)])), g.quaternion)
    pose = Pose(g.position, short)
    u = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.2])

    def turn(**params: object) -> float:
        c = _controller(0, pose, **params)
        for _ in range(20):
            out = c.step(pose, u, 0.01)
        return float(out.executed[5])

    # With the published oriented samples, the fixed-magnitude rotation assistance of the
    # nearer sample reverses the turn (the trap of the measured studies) ...
    assert turn(grasp_orientation=True) < -0.15
    # ... the pose target (the planned grasp itself) and the default set let it through.
    assert turn(targets="pose") > 0.15
    assert turn() == pytest.approx(0.2, abs=0.01)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"targets": "tsr"}, "hindsight targets: expected one of set, pose, position"),
        ({"n_targets": 0.0}, "hindsight n_targets: expected a whole number >= 1"),
        ({"n_targets": 2.5}, "hindsight n_targets: expected a whole number >= 1"),
        ({"n_targets": "many"}, "hindsight n_targets: expected a whole number >= 1"),
        ({"grasp_orientation": "yes"}, "hindsight grasp_orientation: expected true or false"),
    ],
)
def test_bad_target_settings_are_refused(params: dict[str, object], message: str) -> None:
    with pytest.raises(InvalidInputError, match=message):
        make_controller("hindsight", SKILLS["reach"], params)


def test_n_targets_sets_the_size_of_the_set_and_without_a_skill_the_goal_is_the_target() -> None:
    assert TARGET_FORMS == ("set", "pose", "position")
    fn = hindsight_targets(SKILLS["reach"], "set", 12, grasp_orientation=True)
    assert fn is not None
    assert len(fn(Goal("bottle", LAYOUT.bottle.pose))) == 12
    ring = hindsight_targets(SKILLS["pour"], "set", 12)
    assert ring is not None and len(ring(Goal("bowl", LAYOUT.bowl.pose))) == 12
    assert hindsight_targets(None, "set") is None
    # A skill that is not one of the task's has no target set: its pose is the target.
    other = replace(SKILLS["reach"], name="wave")
    fn = hindsight_targets(other, "set")
    assert fn is not None
    (only,) = fn(Goal("bottle", LAYOUT.bottle.pose))
    assert only.has_orientation
    assert np.allclose(only.position, other.goal_for(LAYOUT.bottle.pose).position)


# --- the distractor on and off the carry path -------------------------------------------------


def _distance_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    s = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + s * (b - a))))


def test_the_clear_layout_moves_the_cup_off_every_path() -> None:
    home = HOME.position[:2]
    paths = [
        (home, LAYOUT.bottle.xy),  # reach
        (LAYOUT.bottle.xy, LAYOUT.bowl.xy),  # carry
        (LAYOUT.bowl.xy, LAYOUT.bottle.xy),  # return
    ]
    paper, clear = layout_named("paper"), layout_named("clear")
    # The paper layout's cup stands within 10 cm of the carry path ...
    assert _distance_to_segment(paper.cup.xy, *paths[1]) < 0.10
    # ... the clear one's more than 20 cm from every path (and everything else as it was).
    assert min(_distance_to_segment(clear.cup.xy, a, b) for a, b in paths) > 0.20
    assert np.array_equal(clear.bottle.xy, paper.bottle.xy)
    assert np.array_equal(clear.bowl.xy, paper.bowl.xy)
    assert clear.cup.radius == paper.cup.radius and clear.cup.height == paper.cup.height
    assert np.array_equal(clear_layout().cup.xy, clear.cup.xy)
    with pytest.raises(InvalidInputError, match="layout: expected one of paper, clear"):
        layout_named("empty")
    with pytest.raises(InvalidInputError, match="--layout: expected one of paper, clear"):
        check_config(StudyConfig(layout="empty"))


@pytest.mark.slow
def test_the_study_runs_in_the_layout_it_records(tmp_path: Path) -> None:
    p_cup = {}
    for name in ("paper", "clear"):
        out = tmp_path / name
        config = StudyConfig(
            users=1,
            trials=1,
            methods=("hindsight",),
            populations=("direct",),
            max_time=0.5,
            layout=name,
        )
        result = run_study(config, out, progress=False)
        assert json.loads((out / "study.json").read_text())["layout"] == name
        assert f"{name} (the distractor" in (out / "report.md").read_text()
        (key,) = result.trials["key"]
        log = pd.read_parquet(out / "logs" / f"{key}.parquet")
        p_cup[name] = float(log["p_cup"].iloc[-1])
    # Half a second into the reach, hindsight's belief sees the cup where the layout put
    # it: beside the way in the paper scene (0.29), far off in the clear one (0.13).
    assert p_cup["paper"] > 1.5 * p_cup["clear"]


def test_a_sweep_grid_runs_the_distractor_on_and_off_the_path() -> None:
    from lfdassist.sweep import grid_from_dict

    grid = grid_from_dict(
        {"study": {"methods": ["hindsight", "direct"]}, "grid": {"layout": ["paper", "clear"]}}
    )
    assert grid.parameters == ("layout",)
    assert [c.config.layout for c in grid.cells] == ["paper", "clear"]
    assert [c.name for c in grid.cells] == ["000_layout=paper", "001_layout=clear"]
    with pytest.raises(InvalidInputError, match=r"layout=aside: --layout: expected one of"):
        grid_from_dict({"grid": {"layout": ["aside"]}})
