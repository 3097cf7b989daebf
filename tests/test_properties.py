"""Property-based tests: finite in, finite out; NaN/Inf in, a clear error."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from lfdassist.assist import CONTROLLERS, Goal, make_controller
from lfdassist.dmp import Skill, estimate_phase
from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose

coords = st.floats(-1.5, 1.5, allow_nan=False, allow_infinity=False)
positions = arrays(np.float64, 3, elements=coords)
quaternions = arrays(np.float64, 4, elements=st.floats(-1, 1)).filter(
    lambda q: np.linalg.norm(q) > 1e-3
)
commands = st.one_of(
    st.just(np.zeros(6)),
    arrays(np.float64, 6, elements=st.floats(-1, 1)),
    arrays(np.float64, 6, elements=st.sampled_from([0.0, 1.0, -1.0, 1e-12])),
)
poses = st.builds(Pose, positions, quaternions)

SETTINGS = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _finite(out) -> None:  # type: ignore[no-untyped-def]
    for name in ("executed", "assistive", "belief"):
        value = getattr(out, name)
        assert np.all(np.isfinite(value)), f"{name} is not finite: {value}"
    assert np.isfinite(out.alpha) and 0.0 <= out.alpha <= 1.0
    assert out.belief.sum() == pytest.approx(1.0)
    assert np.max(np.abs(out.executed)) <= 1.0 + 1e-12


@pytest.mark.parametrize("method", sorted(CONTROLLERS))
@SETTINGS
@given(
    start=poses,
    goal_poses=st.lists(poses, min_size=1, max_size=4),
    steps=st.lists(st.tuples(commands, st.sampled_from([0.0, 0.3, 1.0])), min_size=1, max_size=6),
    at_target=st.booleans(),
)
def test_controllers_never_return_nan(
    reach_skill: Skill,
    method: str,
    start: Pose,
    goal_poses: list[Pose],
    steps,
    at_target: bool,  # type: ignore[no-untyped-def]
) -> None:
    goals = [Goal(f"g{i}", p) for i, p in enumerate(goal_poses)]
    controller = make_controller(method, reach_skill if method == "dmp" else None)
    # Start exactly at a goal (and at its end-effector target) as well as elsewhere.
    first = goal_poses[0]
    if at_target:
        first = reach_skill.goal_for(first) if method == "dmp" else first
    controller.reset(goals, first if at_target else start)
    pose = first if at_target else start
    for command, move in steps:
        out = controller.step(pose, command, 0.01)
        _finite(out)
        if not np.any(command):
            assert np.array_equal(out.executed, np.zeros(6))
        else:
            assert np.linalg.norm(out.executed) <= np.linalg.norm(command) + 1e-9
        if move:
            pose = Pose(pose.position + move * 0.002 * out.executed[:3], pose.orientation)


@given(
    start=positions,
    steps=st.lists(arrays(np.float64, 3, elements=st.floats(-1, 1)), min_size=1, max_size=5),
)
@SETTINGS
def test_zero_assist_velocity_skill_is_finite(start: np.ndarray, steps: list[np.ndarray]) -> None:
    """A skill whose DMP never moves (zero forcing, start = goal): u_a = 0 everywhere."""
    from lfdassist.dmp import fit_skill
    from lfdassist.io import Trajectory

    t = np.linspace(0, 1, 11)
    still = Trajectory(t, np.tile(start, (11, 1)))
    skill = fit_skill([still], n_basis=5)
    controller = make_controller("dmp", skill)
    controller.reset([Goal("here", Pose(start)), Goal("there", Pose(start + 0.1))], Pose(start))
    for command in steps:
        _finite(controller.step(Pose(start), command, 0.01))


@given(
    d=arrays(np.float64, 4, elements=st.floats(0, 10)),
    d0=arrays(np.float64, 4, elements=st.floats(0, 10)),
    elapsed=st.floats(0, 100),
)
def test_phase_estimate_is_finite_and_in_range(
    d: np.ndarray, d0: np.ndarray, elapsed: float
) -> None:
    x = estimate_phase(d, d0, elapsed, 2.0)
    assert np.all(np.isfinite(x))
    assert np.all((x <= 1.0) & (x >= np.exp(-np.log(100.0)) - 1e-12))


@pytest.mark.parametrize("method", sorted(CONTROLLERS))
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("where", range(6))
def test_nan_and_inf_commands_are_refused(
    reach_skill: Skill, scene, method: str, bad: float, where: int
) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    controller = make_controller(method, reach_skill if method == "dmp" else None)
    controller.reset(goals, start)
    command = np.zeros(6)
    command[where] = bad
    with pytest.raises(InvalidInputError, match="NaN or Inf"):
        controller.step(start, command, 0.01)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_nan_poses_are_refused(bad: float) -> None:
    with pytest.raises(InvalidInputError, match="NaN or Inf"):
        Pose([0.0, bad, 0.0])
    with pytest.raises(InvalidInputError, match="NaN or Inf"):
        Pose([0.0, 0.0, 0.0], [0.0, 0.0, bad, 1.0])
