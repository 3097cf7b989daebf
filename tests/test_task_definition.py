"""Tasks as data: the pour definition, the reader's checks, the kernels' condition codes."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose
from lfdassist.tasks import (
    CONDITIONS,
    FAILURES,
    LAYOUTS,
    POUR,
    REACH,
    SUBTASKS,
    TaskConfig,
    TaskState,
    candidate_goals,
    grasp_pose,
    layout_named,
    load_task,
    paper_layout,
    parse_task,
    place_pose,
    pour_task,
)
from lfdassist.tasks import kernels as tk
from lfdassist.users import LIFT_HEIGHT, subtask_plan

POUR_FILE = Path(POUR.source)
POUR_TEXT = POUR_FILE.read_text(encoding="utf-8")


def _objects(layout):  # type: ignore[no-untyped-def]
    return {"bottle": layout.bottle.pose, "cup": layout.cup.pose, "bowl": layout.bowl.pose}


def _edit(old: str, new: str, text: str = POUR_TEXT) -> str:
    """The pour file with the one occurrence of ``old`` replaced."""
    assert text.count(old) == 1, old
    return text.replace(old, new)


def _refused(text: str, key: str, what: str) -> str:
    """The one-line message of a refused definition, checked to be ``FILE: KEY: ...``."""
    with pytest.raises(InvalidInputError) as info:
        parse_task(text, "bad.toml")
    message = str(info.value)
    assert "\n" not in message
    assert re.match(rf"bad\.toml: {key}: ", message), message
    assert re.search(what, message), message
    return message


# --- the pouring task ---------------------------------------------------------------------


def test_the_pour_file_is_package_data_and_the_default() -> None:
    assert POUR_FILE.name == "pour.toml" and POUR_FILE.parent.name == "data"
    assert load_task("pour") == POUR == pour_task()
    assert load_task(POUR_FILE) == POUR
    assert [(s.index, s.name, s.intended) for s in SUBTASKS] == [
        (0, "reach", "bottle"),
        (1, "pour", "bowl"),
        (2, "return", "bottle_spot"),
    ]
    assert [s.success for s in SUBTASKS] == ["grasped", "poured_into", "placed_on"]
    assert [s.failures for s in SUBTASKS] == [(), ("lost",), ()]
    assert list(LAYOUTS) == ["paper", "clear"] == list(POUR.layout_names)


def test_the_pour_definition_gives_the_paper_scene() -> None:
    layout = paper_layout()
    np.testing.assert_array_equal(layout.bottle.xy, [0.52, 0.12])
    np.testing.assert_array_equal(layout.cup.xy, [0.56, -0.08])
    np.testing.assert_array_equal(layout.bowl.xy, [0.44, -0.28])
    assert (layout.bottle.radius, layout.bottle.height, layout.bottle.liquid) == (0.033, 0.2, 250)
    assert (layout.bowl.radius, layout.bowl.height) == (0.085, 0.065)
    np.testing.assert_array_equal(layout_named("clear").cup.xy, [0.275, -0.476])
    np.testing.assert_array_equal(layout_named("clear").bowl.xy, layout.bowl.xy)


def test_candidates_expand_the_roles_in_scene_order_then_the_spots() -> None:
    layout = paper_layout()
    names = [[g.name for g in candidate_goals(s, _objects(layout), layout)] for s in SUBTASKS]
    assert names == [
        ["bottle", "cup", "bowl"],
        ["cup", "bowl"],
        ["bottle_spot", "free_spot_1", "free_spot_2"],
    ]
    # a definition choosing other roles gets other candidates, nothing else changes
    text = _edit('candidates = ["object"]', 'candidates = ["bottle", "container"]')
    reach = parse_task(text).subtasks[0]
    assert [g.name for g in candidate_goals(reach, _objects(layout), layout)] == [
        "bottle",
        "cup",
        "bowl",
    ]
    text = _edit('candidates = ["object"]', 'candidates = ["bowl", "bottle"]')
    reach = parse_task(text).subtasks[0]
    assert reach.candidates == ("bowl", "bottle") and not reach.spots


def test_the_plans_are_the_files_steps() -> None:
    layout = paper_layout()
    grasp = grasp_pose(layout, layout.bottle.xy)
    hib = grasp.relative_to(layout.bottle.pose)
    hand = Pose([0.3, 0.0, 0.1])
    reach = subtask_plan("reach", "bottle", layout.bottle.pose, hand, layout)
    assert [(t.gripper, t.position_tolerance, t.angle_tolerance) for t in reach] == [
        (None, 0.04, math.pi),
        ("close", 0.008, 0.15),
    ]
    np.testing.assert_allclose(reach[1].target.position, [0.52, 0.12, 0.10])
    pour = subtask_plan(SUBTASKS[1], "bowl", layout.bowl.pose, hand, layout, hib)
    np.testing.assert_allclose(pour[0].target.position, [0.3, 0.0, LIFT_HEIGHT])
    assert LIFT_HEIGHT == 0.25
    assert [t.upright_axis is not None for t in pour] == [True, True, False]
    spot = layout.spot_poses()["bottle_spot"]
    back = subtask_plan("return", "bottle_spot", spot, hand, layout, hib)
    np.testing.assert_array_equal(back[0].target.position, hand.position)
    np.testing.assert_allclose(back[2].target.position, place_pose(spot, hib, 0.003).position)
    assert back[2].gripper == "open"
    # the step's parameters are read from the file: another lift height, another plan
    text = _edit("height = 0.25", "height = 0.31")
    other = parse_task(text).subtask("pour")
    lifted = subtask_plan(other, "bowl", layout.bowl.pose, hand, layout, hib)[0]
    np.testing.assert_allclose(lifted.target.position, [0.3, 0.0, 0.31])


def test_plans_refuse_what_they_cannot_do() -> None:
    layout = paper_layout()
    hand = Pose([0.3, 0.0, 0.1])
    with pytest.raises(InvalidInputError, match="needs the grasp"):
        subtask_plan("pour", "bowl", layout.bowl.pose, hand, layout)
    hib = grasp_pose(layout, layout.bottle.xy).relative_to(layout.bottle.pose)
    with pytest.raises(InvalidInputError, match="cannot pour into 'bottle'"):
        subtask_plan("pour", "bottle", layout.bottle.pose, hand, layout, hib)
    with pytest.raises(InvalidInputError, match="unknown subtask 'scoop'"):
        subtask_plan("scoop", "bowl", layout.bowl.pose, hand, layout, hib)


# --- refused definitions ------------------------------------------------------------------


def test_an_unknown_role_is_refused() -> None:
    _refused(
        _edit('candidates = ["container"]', 'candidates = ["container", "plate"]'),
        r"subtasks\[1\]\.candidates\[1\]",
        "unknown role 'plate'; expected one of bottle, object, cup, container, bowl, spots",
    )


def test_a_subtask_with_no_goal_is_refused() -> None:
    _refused(
        _edit('goal = "bowl"\n', ""),
        r"subtasks\[1\]\.goal",
        "expected the name of the intended goal, missing",
    )
    _refused(
        _edit('goal = "bowl"\n', 'goal = "bottle"\n'),
        r"subtasks\[1\]\.goal",
        r"expected one of its candidates \(cup, bowl\), got 'bottle'",
    )


def test_a_goal_outside_the_workspace_is_refused() -> None:
    message = _refused(
        _edit(
            "bowl = [0.44, -0.28]\nfree_spots = [[0.40, 0.32], [0.61, 0.02]]\n\n# clear",
            "bowl = [0.44, -0.78]\nfree_spots = [[0.40, 0.32], [0.61, 0.02]]\n\n# clear",
        ),
        r"layouts\.paper\.bowl",
        "within the arm's reach",
    )
    assert "(0.44, -0.78) at 0.896 m" in message and f"{REACH:g} m" in message
    _refused(
        _edit("radius = [0.50, 0.60]", "radius = [0.50, 0.75]"),
        r"random_layout\.radius",
        "within the arm's reach",
    )


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("cup = [0.56, -0.08]", "cup = [nan, -0.08]", r"layouts\.paper\.cup\[0\]"),
        (
            "[0.61, 0.02]]\n\n# clear",
            "[0.61, inf]]\n\n# clear",
            r"layouts\.paper\.free_spots\[1\]\[1\]",
        ),
        ("radius = 0.085", "radius = nan", r"scene\.bowl\.radius"),
        ("liquid = 250.0", "liquid = -inf", r"scene\.bottle\.liquid"),
        ("height = 0.25", "height = nan", r"subtasks\[1\]\.via\[0\]\.height"),
        (
            "position_tolerance = 0.008",
            "position_tolerance = inf",
            r"subtasks\[0\]\.position_tolerance",
        ),
    ],
)
def test_non_finite_poses_and_sizes_are_refused(old: str, new: str, key: str) -> None:
    _refused(_edit(old, new), key, "expected a finite number, got (nan|inf|-inf)")


@pytest.mark.parametrize(
    ("old", "new", "key", "what"),
    [
        (
            'success = "grasped"',
            'success = "touched"',
            r"subtasks\[0\]\.success",
            "expected one of grasped, poured_into, placed_on, got 'touched'",
        ),
        (
            'failures = ["lost"]',
            'failures = ["dropped"]',
            r"subtasks\[1\]\.failures\[0\]",
            "expected one of lost, spill, got 'dropped'",
        ),
        (
            'pose = "pour"\n',
            'pose = "tip"\n',
            r"subtasks\[1\]\.pose",
            "expected one of pregrasp, grasp, over_container, pour, place, got 'tip'",
        ),
        ('pose = "lift"', 'pose = "hover"', r"subtasks\[1\]\.via\[0\]\.pose", "got 'hover'"),
        (
            'grip = "close"',
            'grip = "squeeze"',
            r"subtasks\[0\]\.grip",
            "expected one of close, open",
        ),
        (
            'kind = "bottle"',
            'kind = "jug"',
            r"scene\.bottle\.kind",
            "expected one of bottle, container",
        ),
        (
            'success = "placed_on"',
            'success = "grasped"',
            r"subtasks\[2\]\.goal",
            "expected 'bottle': the 'grasped' condition checks it",
        ),
        (
            'failures = ["lost"]',
            'failures = ["spill", "spill"]',
            r"subtasks\[1\]\.failures",
            "expected distinct names",
        ),
        (
            'name = "return"',
            'name = "reach"',
            r"subtasks\[2\]\.name",
            "expected a name not used before",
        ),
        ("spill_limit = 0.0", "spill_limt = 0.0", "spill_limt", "unknown key"),
        ("lift = 0.003", "height = 0.003", r"subtasks\[2\]\.height", "the 'place' pose takes lift"),
        ("format = 1", "format = 2", "format", "expected 1, got 2"),
        (
            '[scene.cup]\nkind = "container"',
            '[scene.mug]\nkind = "container"',
            "scene",
            r"expected the objects the simulation worlds model, bottle \(bottle\), cup",
        ),
        (
            'roles = ["object"]',
            'roles = ["object", "object"]',
            r"scene\.bottle\.roles",
            "expected distinct roles",
        ),
        ('roles = ["object"]', 'roles = ["cup"]', r"scene\.bottle\.roles", "is an object's name"),
        (
            "cup = [0.56, -0.08]",
            "cup = [0.52, 0.13]",
            r"layouts\.paper",
            "the bottle and cup overlap",
        ),
    ],
)
def test_unknown_names_and_inconsistent_keys_are_refused(
    old: str, new: str, key: str, what: str
) -> None:
    _refused(_edit(old, new), key, what)


def test_poses_that_cannot_be_reached_from_their_candidates_or_order_are_refused() -> None:
    _refused(
        _edit('candidates = ["container"]', 'candidates = ["object"]'),
        r"subtasks\[1\]\.via\[1\]\.pose",
        "the 'over_container' pose needs containers as the candidates, got 'bottle'",
    )
    # the pour first: its steps hold a bottle not grasped yet
    reach_at = POUR_TEXT.index('[[subtasks]]\nname = "reach"')
    pour_at = POUR_TEXT.index("# Asked to pour")
    return_at = POUR_TEXT.index("# Asked to put it back")
    swapped = (
        POUR_TEXT[:reach_at]
        + POUR_TEXT[pour_at:return_at]
        + POUR_TEXT[reach_at:pour_at]
        + POUR_TEXT[return_at:]
    )
    _refused(
        swapped,
        r"subtasks\[0\]\.via\[0\]\.pose",
        "the 'lift' step holds the bottle: expected a subtask with the 'grasped' condition",
    )


def test_duplicate_names_and_bad_files_are_refused() -> None:
    # a table named twice (an object, a layout) is refused by the TOML reader itself
    with pytest.raises(InvalidInputError, match=r"^bad\.toml: not valid TOML: .*line"):
        parse_task(POUR_TEXT + "\n[layouts.paper]\nbottle = [0.5, 0.1]\n", "bad.toml")
    with pytest.raises(InvalidInputError, match=r"^bad\.toml: not valid TOML"):
        parse_task(POUR_TEXT + '\n[scene.cup]\nkind = "container"\n', "bad.toml")
    with pytest.raises(
        InvalidInputError, match=r"^/no/such\.toml: cannot read .*shipped tasks: pour"
    ):
        load_task("/no/such.toml")
    too_many = (
        POUR_TEXT + '\n[[subtasks]]\nname = "again"\ngoal = "bottle"\ncandidates = ["object"]\n'
    )
    too_many += 'success = "grasped"\npose = "grasp"\n'
    _refused(too_many, "subtasks", "expected at most 3 subtasks")


def test_a_layout_name_not_defined_is_refused_with_the_names() -> None:
    with pytest.raises(
        InvalidInputError, match="layout: expected one of paper, clear, got 'empty'"
    ):
        layout_named("empty")


# --- hypothesis: what the file says is what the model holds --------------------------------

_coordinate = st.floats(-0.45, 0.45, allow_nan=False).map(lambda v: round(v, 4))


@settings(max_examples=40, deadline=None)
@given(
    radius=st.floats(0.01, 0.2, allow_nan=False),
    height=st.floats(0.01, 0.5, allow_nan=False),
    tolerance=st.floats(1e-4, 0.1, allow_nan=False),
    lift=st.floats(0.0, 0.2, allow_nan=False),
    spot=st.tuples(_coordinate, _coordinate),
)
def test_numbers_round_trip_through_the_file(
    radius: float, height: float, tolerance: float, lift: float, spot: tuple[float, float]
) -> None:
    text = _edit("radius = 0.085", f"radius = {radius!r}")
    text = _edit("height = 0.065", f"height = {height!r}", text)
    text = _edit("position_tolerance = 0.006", f"position_tolerance = {tolerance!r}", text)
    text = _edit("lift = 0.003", f"lift = {lift!r}", text)
    text = _edit("[0.61, 0.02]]\n\n# clear", f"[{spot[0]!r}, {spot[1]!r}]]\n\n# clear", text)
    try:
        task = parse_task(text, "gen.toml")
    except InvalidInputError as exc:
        # only the scene's own checks may refuse a drawn number: a spot or a bowl overlapping
        assert str(exc).startswith("gen.toml: layouts.")
        assert "overlap" in str(exc)
        return
    bowl = task.object("bowl")
    assert (bowl.radius, bowl.height) == (radius, height)
    goal = task.subtask("return").goal_step
    assert (goal.position_tolerance, goal.lift) == (tolerance, lift)
    assert task.layouts[0].free_spots[1] == spot
    assert task.layout("paper").bowl.radius == radius
    # everything else is the pour task's
    assert task.subtasks[:2] == POUR.subtasks[:2] and task.random == POUR.random


# --- the kernels run the definition's conditions -------------------------------------------


def test_the_kernels_codes_are_the_vocabularies_order() -> None:
    assert [CONDITIONS.index(c) for c in ("grasped", "poured_into", "placed_on")] == [
        tk.COND_GRASPED,
        tk.COND_POURED_INTO,
        tk.COND_PLACED_ON,
    ]
    assert [1 << FAILURES.index(f) for f in ("lost", "spill")] == [tk.FAIL_LOST, tk.FAIL_SPILL]
    params = TaskState(paper_layout()).params[0]
    assert params["n_subtasks"] == 3
    assert params["conditions"].tolist() == [0, 1, 2]
    assert params["failures"].tolist() == [0, tk.FAIL_LOST, 0]


REACH_AND_POUR = """
# A task of two subtasks, defined here alone: grasp the bottle, pour it into the bowl.
format = 1
name = "reach_and_pour"
[scene.bottle]
kind = "bottle"
radius = 0.033
height = 0.20
liquid = 200.0
[scene.cup]
kind = "container"
radius = 0.04
height = 0.10
roles = ["vessel"]
[scene.bowl]
kind = "container"
radius = 0.10
height = 0.06
roles = ["vessel"]
[layouts.near]
bottle = [0.50, 0.20]
cup = [0.58, 0.0]
bowl = [0.50, -0.22]
free_spots = [[0.35, 0.40], [0.62, 0.14]]
[random_layout]
radius = [0.50, 0.60]
angle = [-0.6, 0.6]
separation = 0.30
between_offset = 0.02
spot_angle = [-0.8, 0.8]
spot_draws = 30
spot_clearance = 0.05
yaw = [-3.0, 3.0]
attempts = 200
[[subtasks]]
name = "reach"
goal = "bottle"
candidates = ["bottle", "vessel"]
success = "grasped"
pose = "grasp"
grip = "close"
position_tolerance = 0.008
angle_tolerance = 0.15
[[subtasks.via]]
pose = "pregrasp"
back = 0.06
up = 0.08
position_tolerance = 0.04
angle_tolerance = "any"
[[subtasks]]
name = "pour"
goal = "bowl"
candidates = ["vessel"]
success = "poured_into"
failures = ["lost"]
pose = "pour"
position_tolerance = 0.01
[[subtasks.via]]
pose = "lift"
height = 0.28
position_tolerance = 0.04
angle_tolerance = 0.5
upright = true
[[subtasks.via]]
pose = "over_container"
position_tolerance = 0.04
angle_tolerance = 0.5
upright = true
"""


def test_a_two_subtask_task_advances_by_its_own_conditions() -> None:
    task = parse_task(REACH_AND_POUR, "reach_and_pour.toml")
    layout = task.layout()
    state = TaskState(layout, TaskConfig(task=task))
    assert state.done == [False, False] and state.subtask.name == "reach"
    assert state.state[0]["done"].tolist() == [0, 0, 1]  # the unused slot counts as done
    assert state.params[0]["liquid"] == 200.0
    bottle = layout.bottle.pose
    state.state[0]["grasped"] = True
    state.advance(bottle, 0.01)
    assert state.done == [True, False] and state.subtask.name == "pour"
    state.state[0]["liquid"][:] = [39.0, 161.0, 159.0, 0.0, 2.0]
    state.advance(bottle, 0.01)
    assert not state.success and not state.lost  # 159 ml < 0.8 x 200 ml; 198 ml still there
    state.state[0]["liquid"][:] = [0.0, 200.0, 159.0, 0.0, 41.0]
    assert state.lost
    state.state[0]["liquid"][:] = [0.0, 200.0, 160.0, 0.0, 40.0]
    state.advance(bottle, 0.01)
    assert state.done == [True, True] and state.success
    # the pour task's second subtask is the pour: grasped then advanced, it is not done
    pour = TaskState(layout)
    pour.state[0]["grasped"] = True
    pour.advance(bottle, 0.01)
    pour.state[0]["grasped"] = False
    pour.advance(bottle, 0.01)
    assert pour.done == [True, False, False] and pour.subtask.name == "pour"


@pytest.mark.slow
@pytest.mark.parametrize("method", ["direct", "dmp"])
def test_a_task_from_a_file_alone_runs_as_a_trial(tmp_path: Path, method: str) -> None:
    from lfdassist.assist import make_controller
    from lfdassist.engine import run_compiled_episode
    from lfdassist.sim import KinematicWorld
    from lfdassist.study._trial import load_skills
    from lfdassist.users import SimulatedUser, population

    path = tmp_path / "reach_and_pour.toml"
    path.write_text(REACH_AND_POUR, encoding="utf-8")
    task = load_task(path)
    layout = task.layout("near")
    world = KinematicWorld(layout, TaskConfig(task=task))
    world.reset(layout)
    user = SimulatedUser(population("people", 1, seed=0)[0], seed=1)
    skills = load_skills(None)
    episode = run_compiled_episode(
        world, layout, user, lambda sub: make_controller(method, skills[sub]), 150.0
    )
    final = episode.final
    assert episode.outcome == "success", (episode.outcome, final.t, final.done)
    assert final.done == (True, True) and len(episode.subtask_starts) == 2
    assert final.in_bowl >= 0.8 * 200.0 - 1e-9
    assert sorted(set(episode.log["subtask"])) == [0, 1]


def test_the_spill_failure_ends_a_subtask_that_declares_it() -> None:
    layout = paper_layout()
    lost_only = TaskState(layout)
    text = _edit('failures = ["lost"]', 'failures = ["spill"]')
    text = _edit("spill_limit = 0.0", "spill_limit = 5.0", text)
    spill = TaskState(layout, TaskConfig(task=parse_task(text)))
    for state in (lost_only, spill):
        state.state[0]["subtask"] = 1
        state.state[0]["liquid"][:] = [240.0, 10.0, 0.0, 0.0, 10.0]  # 10 ml on the table
    assert not lost_only.lost  # 240 ml left in the bottle: the pour can still succeed
    assert spill.lost  # 10 ml > the 5 ml limit
    spill.state[0]["liquid"][4] = 4.0
    assert not spill.lost
    lost_only.state[0]["liquid"][:] = [150.0, 100.0, 0.0, 0.0, 100.0]
    assert lost_only.lost  # 150 ml < 0.8 x 250 ml


def test_the_docs_worked_example_is_the_shipped_file() -> None:
    docs = Path(__file__).resolve().parents[1] / "docs" / "tasks.md"
    text = docs.read_text(encoding="utf-8")
    example = text.split("## Worked example", 1)[1].split("```toml\n", 1)[1].split("```", 1)[0]
    assert example == POUR_TEXT


@pytest.mark.parametrize(
    ("condition", "replans"), [("grasped", True), ("poured_into", False), ("placed_on", True)]
)
def test_an_operator_done_early_plans_again_except_in_a_pour(condition: str, replans: bool) -> None:
    # The operator does not start a pour again when done early (the stream goes on after
    # the hand is in place). run_episode found the pour by its name ("pour"), the compiled
    # loop by its index (1): a task naming or placing it otherwise made the two disagree.
    # Both now pass the subtask's success condition to the one rule.
    from lfdassist.loop._step import LOOP_STATE, replan_due

    loop = np.zeros(1, LOOP_STATE)
    code = CONDITIONS.index(condition)
    assert not replan_due(loop, 0.0, True, code, 1.5)  # done from t = 0
    assert not replan_due(loop, 1.0, True, code, 1.5)
    assert replan_due(loop, 2.0, True, code, 1.5) is replans


@pytest.mark.slow
def test_both_loops_agree_on_a_task_whose_pour_has_another_name() -> None:
    # The whole trial of a task whose pour is called "tip", in both loops, with
    # replan_after = 0 (any step of being done early outside a pour plans again).
    from lfdassist.assist import make_controller
    from lfdassist.engine import run_compiled_episode
    from lfdassist.episode import run_episode
    from lfdassist.sim import KinematicWorld
    from lfdassist.users import SimulatedUser, population

    text = REACH_AND_POUR.replace('name = "pour"', 'name = "tip"')
    task = parse_task(text, "reach_and_tip.toml")
    assert task.subtasks[1].name == "tip"
    layout = task.layout("near")
    episodes = []
    for run in (run_episode, run_compiled_episode):
        world = KinematicWorld(layout, TaskConfig(task=task))
        world.reset(layout)
        user = SimulatedUser(population("people", 1, seed=0)[0], seed=1)
        episodes.append(
            run(world, layout, user, lambda _: make_controller("direct"), 150.0, replan_after=0.0)
        )
    python, compiled = episodes
    assert python.outcome == compiled.outcome == "success"
    assert python.subtask_starts == compiled.subtask_starts
    pd.testing.assert_frame_equal(python.log, compiled.log)
