"""Direct control and the nearest-goal (distance) predictor."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfdassist.assist import Controller
from lfdassist.assist._direct import DirectController, GoalPredictor
from lfdassist.assist._hindsight import HindsightController
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.predict._distance import DistancePredictor
from lfdassist.predict._hindsight import HindsightPredictor
from lfdassist.spatial import Pose

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
GOALS = [
    Goal("bottle", Pose([0.40, 0.25, 0.0], IDENTITY)),
    Goal("cup", Pose([0.40, 0.0, 0.0], IDENTITY)),
    Goal("bowl", Pose([0.40, -0.25, 0.0], IDENTITY)),
]


def test_direct_executes_the_user_command() -> None:
    ctrl = DirectController()
    assert isinstance(ctrl, Controller)
    pose = Pose([0.1, 0.0, 0.2], IDENTITY)
    ctrl.reset(GOALS, pose)
    u = np.array([0.3, -1.0, 0.0, 0.0, 0.5, 0.0])
    out = ctrl.step(pose, u, 0.01)
    np.testing.assert_array_equal(out.executed, u)
    np.testing.assert_array_equal(out.assistive, 0.0)
    np.testing.assert_allclose(out.belief, [1 / 3] * 3)
    assert out.alpha == 0.0
    assert (out.goal, out.goal_name) == (0, "bottle")


def test_direct_reports_an_optional_predictors_belief_but_ignores_it() -> None:
    predictor = DistancePredictor()
    assert isinstance(predictor, GoalPredictor)
    assert isinstance(HindsightPredictor(), GoalPredictor)
    ctrl = DirectController(predictor)
    pose = Pose([0.38, -0.24, 0.0], IDENTITY)
    ctrl.reset(GOALS, pose)
    u = np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    out = ctrl.step(pose, u, 0.01)
    assert out.goal_name == "bowl"
    np.testing.assert_array_equal(out.executed, u)


def test_direct_refuses_bad_input() -> None:
    ctrl = DirectController()
    with pytest.raises(InvalidInputError, match="reset"):
        ctrl.step(Pose([0.0, 0.0, 0.0]), np.zeros(3), 0.01)
    with pytest.raises(InvalidInputError, match="at least one"):
        ctrl.reset([], Pose([0.0, 0.0, 0.0]))
    ctrl.reset(GOALS, Pose([0.0, 0.0, 0.0], IDENTITY))
    with pytest.raises(InvalidInputError, match="shape"):
        ctrl.step(Pose([0.0, 0.0, 0.0], IDENTITY), np.zeros(3), 0.01)
    with pytest.raises(InvalidInputError, match="orientation"):
        ctrl.step(Pose([0.0, 0.0, 0.0]), np.zeros(3), 0.01)
    with pytest.raises(InvalidInputError, match=r"\[-1, 1\]"):
        ctrl.step(Pose([0.0, 0.0, 0.0], IDENTITY), np.array([2.0, 0, 0, 0, 0, 0]), 0.01)
    with pytest.raises(InvalidInputError, match="dt"):
        ctrl.step(Pose([0.0, 0.0, 0.0], IDENTITY), np.zeros(6), 0.0)


def test_controllers_swap_by_name() -> None:
    """The study's loop runs any controller by name, position-only and with orientation."""
    factories = {
        "direct": DirectController,
        "hindsight": HindsightController,
        "blend": lambda: HindsightController(policy="blend"),
    }
    for name, make in factories.items():
        for goals, pose, u in (
            (GOALS, Pose([0.0, 0.0, 0.0], IDENTITY), np.array([1.0, 0.6, 0, 0, 0, 0])),
            (
                [Goal("a", Pose([1.0, 0.0])), Goal("b", Pose([0.0, 1.0]))],
                Pose([0.0, 0.0]),
                np.array([1.0, 0.0]),
            ),
        ):
            ctrl: Controller = make()
            ctrl.reset(goals, pose)
            for _ in range(80):
                out = ctrl.step(pose, u, 0.025)
                pose = Pose(
                    pose.position + 0.025 * 0.2 * out.executed[: pose.dim], pose.orientation
                )
            assert out.goal_name == goals[0].name, name


# --- nearest-goal predictor ---------------------------------------------------------------


def test_distance_belief_is_a_softmax_of_negative_distance() -> None:
    predictor = DistancePredictor(temperature=0.1, rho=0.0)
    pose = Pose([0.1, 0.1, 0.0], IDENTITY)
    predictor.reset(GOALS, pose)
    d = np.array([np.linalg.norm(g.pose.position - pose.position) for g in GOALS])
    expected = np.exp(-d / 0.1) / np.exp(-d / 0.1).sum()
    np.testing.assert_allclose(predictor.belief, expected)
    np.testing.assert_allclose(predictor.update(pose, np.zeros(6), 0.01), expected)


def test_distance_belief_ignores_the_command_and_counts_rotation() -> None:
    tilted = Goal("tilted", Pose([0.3, 0.0, 0.0], [0.0, np.sin(0.5), 0.0, np.cos(0.5)]))
    level = Goal("level", Pose([0.3, 0.0, 0.0], IDENTITY))
    predictor = DistancePredictor(rho=0.1)
    pose = Pose([0.0, 0.0, 0.0], IDENTITY)
    predictor.reset([tilted, level], pose)
    a = predictor.update(pose, np.array([1.0, 0, 0, 0, 0, 0]), 0.01)
    b = predictor.update(pose, np.array([-1.0, 0, 0, 0, 0, 0]), 0.01)
    np.testing.assert_array_equal(a, b)
    assert a[1] > a[0]
    # Several targets: the nearest counts.
    predictor = DistancePredictor(targets=lambda g: [Pose([5.0, 0.0]), g.pose])
    predictor.reset([Goal("a", Pose([0.1, 0.0])), Goal("b", Pose([0.0, 1.0]))], Pose([0.0, 0.0]))
    assert np.argmax(predictor.belief) == 0


def test_distance_predictor_refuses_bad_input() -> None:
    with pytest.raises(InvalidInputError, match="temperature"):
        DistancePredictor(temperature=0.0)
    with pytest.raises(InvalidInputError, match="rho"):
        DistancePredictor(rho=-1.0)
    predictor = DistancePredictor()
    with pytest.raises(InvalidInputError, match="reset"):
        _ = predictor.belief
    with pytest.raises(InvalidInputError, match="is 2-D"):
        predictor.reset([Goal("a", Pose([0.1, 0.0]))], Pose([0.0, 0.0, 0.0]))


coord = st.floats(-1e3, 1e3, allow_nan=False)


@settings(max_examples=100, deadline=None)
@given(
    goals=st.lists(st.tuples(coord, coord, coord), min_size=1, max_size=4),
    position=st.tuples(coord, coord, coord),
    command=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    at_goal=st.booleans(),
)
def test_direct_and_distance_never_return_nan(
    goals: list[tuple[float, float, float]],
    position: tuple[float, float, float],
    command: list[float],
    at_goal: bool,
) -> None:
    candidates = [Goal(f"g{i}", Pose(p)) for i, p in enumerate(goals)]
    pose = Pose(goals[0] if at_goal else position)
    for ctrl in (DirectController(), DirectController(DistancePredictor())):
        ctrl.reset(candidates, pose)
        for u in (np.zeros(3), np.array(command)):
            out = ctrl.step(pose, u, 0.01)
            assert np.all(np.isfinite(out.belief)) and out.belief.sum() == pytest.approx(1.0)
            np.testing.assert_array_equal(out.executed, u)
        with pytest.raises(InvalidInputError):
            ctrl.step(pose, np.array([np.nan, 0.0, 0.0]), 0.01)
        with pytest.raises(InvalidInputError):
            ctrl.step(pose, np.zeros(3), np.inf)
