"""The DMP controller's closed-loop assistive motion (pursuit) and the blend's axes.

The paper's assistive motion is each goal's DMP stepped from the robot's pose at the
estimated phase: open loop in the demonstration's timing. A user slower than the
demonstration, or beside its path, gets a command that points wherever the demonstration
was going at that phase. The pursuit heads for the goal's rollout ahead of the robot,
from wherever the robot is. These tests hold each mechanism to numbers, and each fails
with the option that it replaces.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import lift_move_lower
from lfdassist.assist import DMPAssistConfig, DMPController, Goal
from lfdassist.dmp import Skill, fit_skill
from lfdassist.io import Trajectory
from lfdassist.spatial import Pose

DT = 0.01
START = np.array([0.45, 0.0, 0.30])
GOAL = np.array([0.45, 0.30, 0.10])
OTHER = np.array([0.15, 0.10, 0.10])


@pytest.fixture(scope="module")
def arc_skill() -> Skill:
    """A position skill from one lift-move-lower demonstration of 3 s (3 cm lift)."""
    t, y = lift_move_lower(START, GOAL, lift=0.03, duration=3.0)
    return fit_skill([Trajectory(t, y)], targets=[Pose(GOAL)], n_basis=30)


def _worst_angle(skill: Skill, motion: str, slowdown: float, offset: float) -> float:
    """Largest angle (deg) between the true goal's assistive translation and the goal.

    The robot is moved along the demonstration's path ``slowdown`` times slower than the
    demonstration and ``offset`` m to its side (horizontal, across the start-goal line);
    the user commands along that path. Steps within 5 cm of the goal, and steps whose
    assistive speed is under 1 cm/s (nothing to execute), are left out.
    """
    goals = [Goal("goal", Pose(GOAL)), Goal("other", Pose(OTHER))]
    controller = DMPController(skill, DMPAssistConfig(motion=motion))  # type: ignore[arg-type]
    controller.reset(goals, Pose(START))
    _, path = lift_move_lower(START, GOAL, lift=0.03, n=3001, duration=3.0)
    side = np.cross([0.0, 0.0, 1.0], GOAL - START)
    side /= np.linalg.norm(side)
    worst = 0.0
    steps = int(3.0 * slowdown / DT)
    for k in range(steps):
        s = k * DT / slowdown
        i = min(round(s / 3.0 * 3000), 2999)
        position = path[i] + offset * side
        tangent = path[i + 1] - path[i]
        command = 0.5 * tangent / max(np.linalg.norm(tangent), 1e-12)
        controller.step(Pose(position), command, DT)
        assist = controller.assistive[0]
        to_goal = GOAL - position
        if np.linalg.norm(to_goal) < 0.05 or np.linalg.norm(assist) * 0.2 < 0.01:
            continue
        cos = assist @ to_goal / (np.linalg.norm(assist) * np.linalg.norm(to_goal))
        worst = max(worst, float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))))
    return worst


@pytest.mark.parametrize(("slowdown", "offset"), [(2.0, 0.0), (1.0, 0.05)])
def test_pursuit_heads_for_the_goal_when_the_user_lags_or_is_beside_the_path(
    arc_skill: Skill, slowdown: float, offset: float
) -> None:
    assert _worst_angle(arc_skill, "pursuit", slowdown, offset) < 45.0


def test_the_open_loop_rollout_does_not_beside_the_path(arc_skill: Skill) -> None:
    """The paper's motion in the same run points across, as the demonstration did there.

    (Held at half the demonstration's speed on its path, the open-loop velocity keeps
    within 45 degrees too with this skill: a phase that leads the robot gives the
    direction of the path further on, which here still heads for the goal.)
    """
    assert _worst_angle(arc_skill, "rollout", 1.0, 0.05) > 75.0
    assert _worst_angle(arc_skill, "rollout", 1.0, -0.05) > 75.0


@pytest.mark.parametrize("axes", ["hybrid", "active", "all"])
def test_the_blend_axes(axes: str, reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    """``hybrid`` turns the wrist towards the goal while the user translates, as the
    paper's 6-D blend does, and, unlike it, never executes a rotation command as a
    translation; ``active`` does neither."""
    from lfdassist.command import CommandScale
    from lfdassist.spatial import integrate_twist, quat_angle

    start, goals = scene
    scale = CommandScale()
    config = DMPAssistConfig(blend_axes=axes, speed_weight=False)  # type: ignore[arg-type]
    controller = DMPController(reach_skill, config)
    controller.reset(goals[:1], start)
    goal = controller.goal_poses[0]
    pose = start
    turned = []
    for _ in range(150):
        direction = goal.position - pose.position
        command = np.zeros(6)
        command[:3] = 0.5 * direction / np.linalg.norm(direction)
        out = controller.step(pose, command, DT)
        turned.append(np.linalg.norm(out.executed[3:]))
        pose = integrate_twist(pose, scale.to_twist(out.executed), DT)
    rotate = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.5])
    out = controller.step(pose, rotate, DT)
    moved = float(np.linalg.norm(out.executed[:3]))
    closer = quat_angle(pose.quaternion, goal.quaternion) < quat_angle(
        start.quaternion, goal.quaternion
    )
    if axes == "active":
        assert max(turned) == 0.0 and not closer and moved == 0.0
    elif axes == "hybrid":
        assert max(turned) > 0.05 and closer and moved == 0.0
    else:
        assert max(turned) > 0.05 and closer and moved > 0.05


def test_only_the_predicted_goal_is_pursued_and_the_others_on_request(
    reach_skill: Skill,
    scene,  # type: ignore[no-untyped-def]
) -> None:
    """With the trajectory predictor the step pursues the goal it executes alone; every
    goal's u_a, read from ``assistive``, is what pursuing all of them in the step gives
    (the cosine predictor does, for it compares them all), and reading it changes no step."""
    start, goals = scene
    u = np.array([0.4, 0.6, -0.1, 0.0, 0.0, 0.0])
    a, b = DMPController(reach_skill), DMPController(reach_skill)
    everyone = DMPController(reach_skill, DMPAssistConfig(predictor="cosine"))
    for c in (a, b, everyone):
        c.reset(goals, start)
    pose = start
    for _ in range(40):
        out_a, out_b = a.step(pose, u, 0.01), b.step(pose, u, 0.01)
        everyone.step(pose, u, 0.01)
        seen = b.assistive  # read every step
        np.testing.assert_array_equal(out_a.executed, out_b.executed)
        assert out_a.alpha == out_b.alpha and out_a.goal == out_b.goal
        # The same pursuit per goal as the controller that computes all in its step.
        np.testing.assert_array_equal(seen, everyone.assistive)
        pose = Pose(pose.position + 0.002 * u[:3], pose.quaternion)
    assert a.kernel_arrays().state[0]["pursued_top"]
    assert not everyone.kernel_arrays().state[0]["pursued_top"]
    np.testing.assert_array_equal(a.assistive, b.assistive)
    assert np.count_nonzero(np.linalg.norm(a.assistive, axis=1)) == len(goals)
