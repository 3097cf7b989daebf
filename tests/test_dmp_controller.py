"""DMP goal prediction, arbitration, blending and the DMP controller (Algorithm 1)."""

from __future__ import annotations

import numpy as np
import pytest

from lfdassist.assist import (
    DMP_PRESETS,
    DMPAssistConfig,
    DMPController,
    Goal,
    LinearArbitration,
    SigmoidArbitration,
    blend,
)
from lfdassist.command import CommandScale
from lfdassist.dmp import Skill
from lfdassist.errors import InvalidInputError
from lfdassist.predict import DMPCosinePredictor, LogBelief, angle_costs
from lfdassist.spatial import Pose, integrate_twist

DT = 0.01

PAPER = DMP_PRESETS["paper"]
"""Algorithm 1's arbitration: the tests of its mechanisms (full assistance) use it."""

SCRIPTED = 1.0 / 3.9125
"""``path_lookahead`` of the tests whose scripted user never corrects: the share of the
demo skill's 3.9 s that is the 1 s that they were written for. (The default, 0.05, was
chosen on the offline sets, docs/prediction.md; a user who reacts corrects the
assistance that a short look-ahead lets lead.)"""


def test_angle_costs_known_cases() -> None:
    u = np.array([1.0, 0.0, 0.0])
    a = np.array([[2.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 0.0]])
    costs = angle_costs(u, a)
    assert costs == pytest.approx([0.0, np.pi, np.pi / 2, np.pi / 2])
    masked = angle_costs(
        np.array([1.0, 0, 0, 0, 0, 0]), np.array([[1.0, 0, 0, 0, 0, 5.0]]), np.repeat([1, 0], 3) > 0
    )
    assert masked == pytest.approx([0.0])


@pytest.mark.slow
def test_predictor_log_space_does_not_underflow() -> None:
    predictor = DMPCosinePredictor(3)
    u = np.array([1.0, 0.0])
    a = np.array([[1.0, 0.1], [0.0, 1.0], [-1.0, 0.0]])
    for _ in range(100_000):
        predictor.update(u, a)
    p = predictor.probabilities
    assert np.all(np.isfinite(p))
    assert p[0] == pytest.approx(1.0)
    # The paper's product form would have underflowed to 0/0 long ago.
    assert np.exp(-100_000 * angle_costs(u, a)[1] ** 2) == 0.0


def test_belief_floor_option_bounds_ratios() -> None:
    belief = LogBelief(2, floor=5.0)
    belief.update([0.0, -100.0])
    assert belief.log[1] - belief.log[0] == pytest.approx(-5.0)


def test_linear_and_sigmoid_arbitration() -> None:
    lin = LinearArbitration()
    assert [lin(p) for p in (0.1, 0.2, 0.55, 0.9, 1.0)] == pytest.approx([0, 0, 0.5, 1, 1])
    sig = SigmoidArbitration()
    values = [sig(p) for p in np.linspace(0, 1, 11)]
    assert np.all(np.diff(values) > 0)
    assert sig(0.55) == pytest.approx(0.5)
    with pytest.raises(InvalidInputError):
        LinearArbitration(0.9, 0.2)


def test_blend_preserves_the_user_norm_and_weights_directions() -> None:
    u = np.array([0.6, 0.0, 0.0])
    a = np.array([0.0, 0.05, 0.0])
    assert np.allclose(blend(u, a, 0.0), u)
    full = blend(u, a, 1.0)
    assert np.allclose(full, [0.0, 0.6, 0.0])
    half = blend(u, a, 0.5)
    assert np.linalg.norm(half) == pytest.approx(0.6)
    assert np.degrees(np.arctan2(half[1], half[0])) == pytest.approx(45.0)
    literal = blend(u, a, 0.5, "literal")  # small u_a barely turns the command
    assert np.linalg.norm(literal) == pytest.approx(0.6)
    assert np.degrees(np.arctan2(literal[1], literal[0])) < 10.0
    assert np.array_equal(blend(np.zeros(3), a, 1.0), np.zeros(3))
    # Rescaling never pushes an axis past full deflection.
    corner = blend(np.array([1.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]), 1.0)
    assert np.max(np.abs(corner)) <= 1.0


def _drive(
    controller: DMPController,
    pose: Pose,
    target: Pose,
    seconds: float,
    deflection: float = 0.6,
) -> tuple[Pose, list]:  # type: ignore[type-arg]
    """Push straight at ``target`` (translation mode) and integrate the executed twist."""
    scale = CommandScale()
    outputs = []
    for _ in range(round(seconds / DT)):
        delta = target.position - pose.position
        command = np.zeros(6)
        command[:3] = deflection * delta / max(np.linalg.norm(delta), 1e-9)
        out = controller.step(pose, command, DT)
        twist = scale.to_twist(out.executed)
        pose = integrate_twist(pose, twist, DT)
        outputs.append(out)
    return pose, outputs


def _follow(
    controller: DMPController,
    skill: Skill,
    pose: Pose,
    target: Pose,
    seconds: float,
    deflection: float = 0.6,
) -> tuple[Pose, list]:  # type: ignore[type-arg]
    """A demonstration-like user: pure pursuit of the skill's own path to ``target``.

    The user pushes (translation mode) towards the point of the open-loop rollout from the
    current pose to ``target`` that lies 0.3 s ahead of the closest one.
    """
    scale = CommandScale()
    path = skill.dmp.rollout(pose, target, dt=DT).position
    outputs = []
    for _ in range(round(seconds / DT)):
        nearest = int(np.argmin(np.linalg.norm(path - pose.position, axis=1)))
        aim = path[min(nearest + 30, path.shape[0] - 1)]
        if np.linalg.norm(target.position - pose.position) < 0.03:
            aim = target.position
        delta = aim - pose.position
        command = np.zeros(6)
        command[:3] = deflection * delta / max(np.linalg.norm(delta), 1e-9)
        out = controller.step(pose, command, DT)
        twist = scale.to_twist(out.executed)
        pose = integrate_twist(pose, twist, DT)
        outputs.append(out)
    return pose, outputs


@pytest.mark.parametrize("intended", [0, 1, 2])
def test_belief_converges_to_the_goal_a_demo_like_user_drives_to(
    reach_skill: Skill,
    scene,  # type: ignore[no-untyped-def]
    intended: int,
) -> None:
    start, goals = scene
    controller = DMPController(reach_skill, DMPAssistConfig(**PAPER, path_lookahead=SCRIPTED))
    controller.reset(goals, start)
    target = controller.goal_poses[intended]
    _, outputs = _follow(controller, reach_skill, start, target, 3.0)
    final = outputs[-1]
    assert final.goal == intended
    assert final.goal_name == goals[intended].name
    assert final.belief[intended] > 0.99
    assert final.alpha == pytest.approx(1.0)
    assert _stable_from(outputs, intended) < 1.5


def _stable_from(outputs: list, goal: int) -> float:  # type: ignore[type-arg]
    """Time (s) from which the prediction stays on ``goal`` to the end."""
    top = np.array([o.goal for o in outputs])
    return next(k for k in range(top.size) if np.all(top[k:] == goal)) * DT


@pytest.mark.parametrize("predictor", ["cosine", "trajectory"])
@pytest.mark.parametrize("intended", [0, 1, 2])
def test_belief_converges_for_a_user_going_straight_at_the_goal(
    reach_skill: Skill,
    scene,  # type: ignore[no-untyped-def]
    intended: int,
    predictor: str,
) -> None:
    """The path does not resemble the lifting demonstrations, but the belief gets there."""
    start, goals = scene
    config = DMPAssistConfig(predictor=predictor, **PAPER, path_lookahead=SCRIPTED)  # type: ignore[arg-type]
    controller = DMPController(reach_skill, config)
    controller.reset(goals, start)
    _, outputs = _drive(controller, start, controller.goal_poses[intended], 4.0)
    assert outputs[-1].goal == intended
    assert outputs[-1].belief[intended] > 0.99
    straight = _stable_from(outputs, intended)
    assert straight < 3.0
    if predictor != "cosine":
        return
    # The paper's premise: a user whose path resembles the demonstrations is read sooner
    # (by the cosine; the trajectory predictor reads a straight path early too, as soon
    # as it leaves the lifting rollouts).
    controller.reset(goals, start)
    _, followed = _follow(controller, reach_skill, start, controller.goal_poses[intended], 4.0)
    assert _stable_from(followed, intended) <= straight


@pytest.mark.parametrize(("predictor", "within"), [("cosine", 2.0), ("trajectory", 5.0)])
def test_belief_switches_when_the_user_changes_goal(
    reach_skill: Skill,
    scene,  # type: ignore[no-untyped-def]
    predictor: str,
    within: float,
) -> None:
    """A change of goal in mid-movement, without a pause, under full assistance.

    The cosine reads it at once (it compares directions from the current pose); the
    trajectory predictor, which weighs the whole path since the movement's start, takes
    seconds (docs/prediction.md): the price of its stability.
    """
    start, goals = scene
    config = DMPAssistConfig(predictor=predictor, **PAPER, path_lookahead=SCRIPTED)  # type: ignore[arg-type]
    controller = DMPController(reach_skill, config)
    controller.reset(goals, start)
    pose, first = _follow(controller, reach_skill, start, controller.goal_poses[1], 1.5)
    assert first[-1].goal == 1
    _, second = _follow(controller, reach_skill, pose, controller.goal_poses[2], 6.0)
    switched = [k for k, o in enumerate(second) if o.goal == 2]
    assert switched, "belief never moved to the new goal"
    assert switched[0] * DT < within
    assert second[-1].goal == 2
    assert second[-1].belief[2] > 0.99


def test_zero_input_gives_zero_output_and_keeps_belief(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    controller = DMPController(reach_skill)
    controller.reset(goals, start)
    pose, outputs = _drive(controller, start, controller.goal_poses[0], 0.5)
    before = outputs[-1].belief
    for _ in range(50):
        out = controller.step(pose, np.zeros(6), DT)
        assert np.array_equal(out.executed, np.zeros(6))
        assert np.allclose(out.belief, before)


def test_executed_command_keeps_the_user_magnitude(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    controller = DMPController(reach_skill, DMPAssistConfig(**PAPER))
    controller.reset(goals, start)
    _, outputs = _drive(controller, start, controller.goal_poses[0], 2.0, deflection=0.4)
    norms = np.array([np.linalg.norm(o.executed) for o in outputs])
    assert norms == pytest.approx(0.4)
    # With full assistance the robot also rotates, although the user only translates.
    assert np.linalg.norm(outputs[-1].executed[3:]) > 0.01


def test_pause_over_one_second_restarts_phase_from_current_pose(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    controller = DMPController(reach_skill)
    controller.reset(goals, start)
    pose, _ = _drive(controller, start, controller.goal_poses[0], 2.0)
    phase_before = controller.phases
    assert np.all(phase_before < 0.5)
    belief_before = controller.belief
    for _ in range(90):  # 0.9 s: no restart
        controller.step(pose, np.zeros(6), DT)
    _drive(controller, pose, controller.goal_poses[0], DT)
    assert np.all(controller.phases < 0.5)
    for _ in range(110):  # 1.1 s: restart
        controller.step(pose, np.zeros(6), DT)
    _drive(controller, pose, controller.goal_poses[0], DT)
    # The input after the pause restarts the movement here, at phase 0 (x = 1).
    assert controller.restarts == 1
    assert controller.phases == pytest.approx(1.0, abs=1e-9)
    assert np.allclose(controller.belief, belief_before, atol=5e-3) or controller.belief[0] > 0.99


def test_pause_can_reset_the_belief_when_asked(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    config = DMPAssistConfig(keep_belief_on_pause=False, path_lookahead=SCRIPTED)
    controller = DMPController(reach_skill, config)
    controller.reset(goals, start)
    pose, _ = _follow(controller, reach_skill, start, controller.goal_poses[0], 1.5)
    assert controller.belief[0] > 0.9
    for _ in range(110):
        controller.step(pose, np.zeros(6), DT)
    assert controller.belief[0] > 0.9  # the pause ends with the next input
    controller.step(pose, np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0]), DT)
    assert controller.restarts == 1
    assert controller.belief == pytest.approx(np.full(3, 1 / 3), abs=0.02)


def test_at_goal_and_goal_tolerance(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    controller = DMPController(reach_skill)
    controller.reset(goals, start)
    assert not controller.at_goal(start)
    _, outputs = _drive(controller, start, controller.goal_poses[0], 3.0)
    assert outputs[-1].goal == 0
    goal = controller.goal_poses[0]
    assert controller.at_goal(goal)
    assert controller.at_goal(Pose(goal.position + [0.015, 0.0, 0.0], goal.orientation))
    assert not controller.at_goal(Pose(goal.position + [0.025, 0.0, 0.0], goal.orientation))


def test_position_only_2d_problem() -> None:
    """LASA-like planar skill: goals and commands without orientation."""
    from lfdassist.dmp import fit_skill
    from lfdassist.io import Trajectory

    t = np.linspace(0.0, 2.0, 201)
    s = t / 2.0
    demo = Trajectory(t, np.stack([0.3 * s, 0.1 * np.sin(np.pi * s)], axis=1))
    skill = fit_skill([demo], n_basis=20)
    goals = [Goal("a", Pose([0.3, 0.0])), Goal("b", Pose([0.0, 0.3])), Goal("c", Pose([-0.3, 0.0]))]
    controller = DMPController(skill, DMPAssistConfig(path_lookahead=0.5))  # 1 s of 2 s
    controller.reset(goals, Pose([0.0, 0.0]))
    pose = Pose([0.0, 0.0])
    for _ in range(200):
        out = controller.step(pose, np.array([0.0, 0.5]), DT)
        pose = Pose(pose.position + DT * 0.2 * out.executed)
    assert out.goal_name == "b"
    assert out.executed.shape == (2,)


def test_bad_step_inputs_are_refused(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    controller = DMPController(reach_skill)
    with pytest.raises(InvalidInputError, match="reset"):
        controller.step(start, np.zeros(6), DT)
    controller.reset(goals, start)
    with pytest.raises(InvalidInputError, match="NaN"):
        controller.step(start, np.array([np.nan, 0, 0, 0, 0, 0]), DT)
    with pytest.raises(InvalidInputError, match="shape"):
        controller.step(start, np.zeros(3), DT)
    with pytest.raises(InvalidInputError, match=r"\[-1, 1\]"):
        controller.step(start, np.array([2.0, 0, 0, 0, 0, 0]), DT)
    with pytest.raises(InvalidInputError, match="dt"):
        controller.step(start, np.zeros(6), float("inf"))
    with pytest.raises(InvalidInputError, match="orientation"):
        controller.step(Pose(start.position), np.zeros(6), DT)
    with pytest.raises(InvalidInputError, match="at least one"):
        controller.reset([], start)


def _same_outputs(a, b) -> bool:  # type: ignore[no-untyped-def]
    """Whether two ControlOutputs are equal, bit for bit."""
    return bool(
        np.array_equal(a.executed, b.executed)
        and np.array_equal(a.assistive, b.assistive)
        and np.array_equal(a.belief, b.belief)
        and (a.alpha, a.goal, a.goal_name) == (b.alpha, b.goal, b.goal_name)
    )


@pytest.mark.parametrize("arbitration", [LinearArbitration(), lambda p: min(1.0, 2.0 * p)])
def test_a_refused_step_changes_nothing(reach_skill: Skill, scene, arbitration) -> None:  # type: ignore[no-untyped-def]
    """Refused inputs leave the controller as it was: its next steps are a twin's."""
    start, goals = scene
    config = DMPAssistConfig(arbitration=arbitration)
    plain, refused = DMPController(reach_skill, config), DMPController(reach_skill, config)
    plain.reset(goals, start)
    refused.reset(goals, start)
    target = plain.goal_poses[1].position
    pose, scale = start, CommandScale()
    bad = [
        (Pose(start.position), np.zeros(6), DT, "orientation"),
        (Pose([0.0, 0.0]), np.zeros(6), DT, "3-D position"),
        (start, np.array([0.2, np.nan, 0, 0, 0, 0]), DT, "NaN or Inf"),
        (start, np.array([0.2, 0, 0, 0, 0, -1.5]), DT, r"\[-1, 1\]"),
        (start, np.zeros(7), DT, "shape"),
        (start, np.zeros((1, 6)), DT, "shape"),
        (start, [0.1, 0.0, 0.0, 0.0, 0.0, np.inf], DT, "NaN or Inf"),
        (start, np.full(6, 0.1), 0.0, "dt"),
        (start, np.full(6, 0.1), float("nan"), "dt"),
        (Pose([0.0, 0.0]), np.array([np.nan] * 6), DT, "3-D position"),  # the pose first
    ]
    for k in range(300):
        # Input, then a pause of 1.2 s (a restart at the next input), then input again.
        delta = target - pose.position
        command = 0.5 * np.concatenate([delta / np.linalg.norm(delta), np.zeros(3)])
        if 100 <= k < 220:
            command = np.zeros(6)
        if k % 7 == 0:
            for bad_pose, bad_command, dt, match in bad:
                with pytest.raises(InvalidInputError, match=match):
                    refused.step(bad_pose, bad_command, dt)
        out = plain.step(pose, command, DT)
        assert _same_outputs(refused.step(pose, command, DT), out)
        pose = integrate_twist(pose, scale.to_twist(out.executed), DT)
    assert plain.restarts == refused.restarts == 1
    assert np.array_equal(plain.phases, refused.phases)
    assert np.array_equal(plain.assistive, refused.assistive)
    assert plain.elapsed == refused.elapsed > 0.5


def test_any_float_command_gives_the_same_step(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    """A list, a strided or read-only view, float32 or big-endian: the same as float64."""
    start, goals = scene
    kinds = [
        lambda u: u,
        lambda u: u.tolist(),
        lambda u: np.repeat(u, 2)[::2],  # strided
        lambda u: np.asarray(u, dtype=np.float32),  # the values are float32's
        lambda u: u.astype(">f8"),
        lambda u: np.lib.stride_tricks.as_strided(u, writeable=False),
        # Integers where the command is whole numbers (a third of the steps).
        lambda u: u.astype(np.int64) if np.array_equal(u, np.round(u)) else u[::-1][::-1],
    ]
    controllers = [DMPController(reach_skill) for _ in kinds]
    for controller in controllers:
        controller.reset(goals, start)
    rng = np.random.default_rng(3)
    for _ in range(60):
        u = np.asarray(rng.uniform(-0.7, 0.7, 6), dtype=np.float32).astype(float)
        if rng.uniform() < 0.3:
            u = np.round(u)
        outs = [c.step(start, kind(u), DT) for c, kind in zip(controllers, kinds, strict=True)]
        for out in outs[1:]:
            assert _same_outputs(out, outs[0])
    assert float(np.linalg.norm(outs[0].executed)) > 0.0


def test_the_output_is_the_callers_own(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    """Changing a step's output changes nothing in the controller, nor it the output."""
    start, goals = scene
    plain, changed = DMPController(reach_skill), DMPController(reach_skill)
    plain.reset(goals, start)
    changed.reset(goals, start)
    command = np.array([0.4, -0.2, 0.1, 0.0, 0.0, 0.0])
    kept = []
    for _ in range(40):
        out = plain.step(start, command, DT)
        mine = changed.step(start, command, DT)
        assert _same_outputs(mine, out)
        assert out.executed.flags.writeable and out.belief.flags.writeable
        assert out.assistive.shape == (6,) and out.belief.shape == (3,)
        kept.append((out, out.executed.copy(), out.assistive.copy(), out.belief.copy()))
        for array in (mine.executed, mine.assistive, mine.belief):
            array[:] = 7.0
        assert np.array_equal(changed.belief, plain.belief)
        assert np.array_equal(changed.assistive, plain.assistive)
        assert np.array_equal(changed.assistive[out.goal], out.assistive)
    # Later steps did not change earlier outputs.
    for out, executed, assistive, belief in kept:
        assert np.array_equal(out.executed, executed)
        assert np.array_equal(out.assistive, assistive)
        assert np.array_equal(out.belief, belief)
    assert not np.array_equal(kept[0][3], kept[-1][3])  # the belief moved meanwhile
    with pytest.raises(AttributeError):
        out.alpha = 0.0  # type: ignore[misc]


class _UnknownLinear(LinearArbitration):
    """The linear ramp under a type that the step kernel does not know: the controller
    steps it in parts (the advance, the restart, the pose copy, the update and the blend,
    called one by one from Python, each input checked by ``goals.validate_step``)."""


def _error(controller: DMPController, pose: Pose, command: object, dt: float) -> str:
    """The message of the error that ``controller.step`` raises for these inputs."""
    with pytest.raises(InvalidInputError) as caught:
        controller.step(pose, command, dt)  # type: ignore[arg-type]
    return str(caught.value)


@pytest.mark.parametrize("keep_belief", [True, False])
def test_the_one_call_step_is_the_step_in_parts(reach_skill: Skill, scene, keep_belief) -> None:  # type: ignore[no-untyped-def]
    """The kernel's one call gives the outputs, errors and restarts of the steps in parts.

    Every output bit for bit, each refused input's message word for word (a pose of
    another kind, a command of another size, a NaN, an axis beyond 1, a bad period), and
    the restart after a pause at the same step, with the belief kept or started again.
    """
    start, goals = scene
    one = DMPController(reach_skill, DMPAssistConfig(keep_belief_on_pause=keep_belief))
    parts = DMPController(
        reach_skill, DMPAssistConfig(arbitration=_UnknownLinear(), keep_belief_on_pause=keep_belief)
    )
    one.reset(goals, start)
    parts.reset(goals, start)
    bad = [
        (Pose(start.position), np.zeros(6), DT),  # no orientation
        (Pose([0.1, 0.2]), np.zeros(6), DT),  # 2-D
        (start, np.zeros(5), DT),
        (start, np.array([0.3, 0.0, np.nan, 0.0, 0.0, 0.0]), DT),
        (start, np.array([0.3, 0.0, 0.0, 0.0, -np.inf, 0.0]), DT),
        (start, np.array([0.3, 0.0, 0.0, 1.0 + 1e-8, 0.0, 0.0]), DT),
        (start, np.full(6, 0.1), -DT),
        (start, np.full(6, 0.1), np.inf),
    ]
    target = one.goal_poses[2].position
    pose, scale, restarted_at = start, CommandScale(), []
    for k in range(260):
        delta = target - pose.position
        command = np.concatenate([0.6 * delta / np.linalg.norm(delta), [0.0, 0.1, 0.0]])
        if 80 <= k < 200:  # a pause of 1.2 s: the movement restarts at the next input
            command = np.zeros(6)
        if k in (0, 79, 200, 259):
            for bad_pose, bad_command, dt in bad:
                assert _error(one, bad_pose, bad_command, dt) == _error(
                    parts, bad_pose, bad_command, dt
                )
        out = one.step(pose, command, DT)
        assert _same_outputs(out, parts.step(pose, command, DT))
        if one.restarts > len(restarted_at):
            restarted_at.append(k)
        assert one.restarts == parts.restarts
        pose = integrate_twist(pose, scale.to_twist(out.executed), DT)
    assert restarted_at == [200]
    # The active time since the restart: the 59 steps after the restart's own.
    assert one.elapsed == parts.elapsed == pytest.approx(59 * DT)
    assert np.array_equal(one.assistive, parts.assistive)
    assert np.array_equal(one.phases, parts.phases)
    assert out.alpha > 0.0


def test_the_step_kernels_codes_come_before_any_change(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    """``control_step``'s codes: a refused pose or command, and the pause's restart, come
    back before any of the controller's arrays changes (the pose is not copied in)."""
    from lfdassist.assist import _dmp_step as k

    start, goals = scene
    controller = DMPController(reach_skill)
    controller.reset(goals, start)
    n, m = len(goals), 6
    executed, assistive, belief = np.zeros(m), np.zeros(m), np.zeros(n)
    moved = Pose(start.position + 0.05, start.orientation)

    def call(pose: Pose, u: np.ndarray, dt: float, advance: bool = True) -> float:
        orientation = np.zeros(0) if pose.orientation is None else pose.orientation
        bundle = controller.kernel_arrays()
        alpha: float = k.control_step(
            bundle, pose.position, orientation, u, dt, advance, executed, assistive, belief
        )
        return alpha

    def arrays() -> list[bytes]:
        bundle = controller.kernel_arrays()
        out: list[bytes] = []
        stack: list[object] = [bundle, executed, assistive, belief]
        while stack:
            item = stack.pop()
            if isinstance(item, np.ndarray):
                out.append(item.tobytes())
            else:
                stack.extend(item)  # type: ignore[call-overload]
        return out

    u = np.array([0.5, 0.1, 0.0, 0.0, 0.0, 0.0])
    assert 0.0 <= call(start, u, DT) <= 1.0
    for pose, command, dt, code in [
        (Pose(start.position), u, DT, k.BAD_POSE),
        (Pose([0.1, 0.2]), u, DT, k.BAD_POSE),
        (start, np.zeros(7), DT, k.BAD_COMMAND),
        (start, np.array([0.5, np.nan, 0.0, 0.0, 0.0, 0.0]), DT, k.BAD_COMMAND),
        (start, np.array([0.5, 0.0, 0.0, 0.0, 0.0, -1.01]), DT, k.BAD_COMMAND),
        (start, u, 0.0, k.BAD_COMMAND),
        (start, u, np.nan, k.BAD_COMMAND),
    ]:
        before = arrays()
        assert call(pose, command, dt) == code
        assert arrays() == before
    for _ in range(120):  # 1.2 s without input: longer than the pause limit
        assert 0.0 <= call(start, np.zeros(m), DT) <= 1.0
    position = controller.kernel_arrays().pose.position.copy()
    assert call(moved, u, DT) == k.RESTART
    assert np.array_equal(controller.kernel_arrays().pose.position, position)
    controller.restart(moved)
    assert 0.0 <= call(moved, u, DT, advance=False) <= 1.0
    assert np.array_equal(controller.kernel_arrays().pose.position, moved.position)
    assert controller.restarts == 1


def test_velocity_state_robot_steps_from_the_measured_twist(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    scale = CommandScale()
    twist = np.array([0.05, -0.03, 0.02, 0.0, 0.0, 0.1])
    assists = {}
    for state in ("dmp", "robot"):
        config = DMPAssistConfig(velocity_state=state, motion="rollout")
        controller = DMPController(reach_skill, config)
        controller.reset(goals, start)
        pose = start
        for _ in range(5):
            out = controller.step(pose, np.array([0.5, 0, 0, 0, 0, 0]), DT)
            pose = integrate_twist(pose, twist, DT)
        assists[state] = scale.to_twist(out.assistive)
    # Seeded with the robot's twist, one DMP step changes it by dt * acceleration only.
    assert np.linalg.norm(assists["robot"] - twist) < 0.02
    # Its own state starts at rest: after five steps it is far from the robot's twist.
    assert np.linalg.norm(assists["dmp"] - twist) > 0.05
    with pytest.raises(InvalidInputError, match="velocity_state"):
        DMPAssistConfig(velocity_state="measured")  # type: ignore[arg-type]


@pytest.mark.parametrize("handover", [True, False])
def test_handover_at_the_goal_executes_the_user_command(
    reach_skill: Skill,
    scene,  # type: ignore[no-untyped-def]
    handover: bool,
) -> None:
    start, goals = scene
    config = DMPAssistConfig(handover_at_goal=handover, motion="rollout")
    controller = DMPController(reach_skill, config)
    controller.reset(goals, start)
    _drive(controller, start, controller.goal_poses[0], 2.0)
    assert controller.belief[0] > 0.9
    goal = controller.goal_poses[0]
    near = Pose(goal.position + [0.01, 0.0, 0.0], goal.orientation)  # within 2 cm
    before = controller.belief
    command = np.array([0.0, 0.3, 0.0, 0.0, 0.0, 0.0])  # sideways, not towards the goal
    out = controller.step(near, command, DT)
    if handover:
        assert np.array_equal(out.executed, command) and out.alpha == 0.0
        assert np.array_equal(out.belief, before)
    else:
        assert out.alpha == 1.0
        # The DMP's residual velocity at its goal, scaled up to the user's speed.
        assert np.linalg.norm(out.executed) == pytest.approx(0.3)
        assert abs(out.executed[1]) < 0.25
    far = Pose(goal.position + [0.05, 0.0, 0.0], goal.orientation)
    assert controller.step(far, command, DT).alpha > 0.9


def test_a_mode_switch_is_not_a_pause(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    phases = {}
    for noticed in (False, True):
        controller = DMPController(reach_skill)
        controller.reset(goals, start)
        pose, _ = _drive(controller, start, controller.goal_poses[0], 2.0)
        for k in range(130):  # 1.3 s without deflection, a button press at 0.6 s
            if noticed and k == 60:
                controller.notice_input()
            controller.step(pose, np.zeros(6), DT)
        _drive(controller, pose, controller.goal_poses[0], DT)
        phases[noticed] = controller.phases
    assert np.all(phases[False] > 0.98)  # restarted: phase back at its start (one step in)
    assert np.all(phases[True] < 0.5)  # the movement goes on


def test_blend_axes_active_keeps_a_rotation_command_a_rotation(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    rotate = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.4])
    executed = {}
    for axes in ("all", "active"):
        config = DMPAssistConfig(predictor="cosine", **{**PAPER, "blend_axes": axes})
        controller = DMPController(reach_skill, config)
        controller.reset(goals, start)
        pose, _ = _drive(controller, start, controller.goal_poses[0], 1.0)
        assert controller.step(pose, rotate, DT).alpha == 1.0
        executed[axes] = controller.step(pose, rotate, DT).executed
    # The paper's 6-DoF blend turns much of the rotation command into translation.
    assert np.linalg.norm(executed["all"][:3]) > 0.2
    assert np.array_equal(executed["active"][:3], np.zeros(3))
    assert np.linalg.norm(executed["active"]) == pytest.approx(0.4)
    with pytest.raises(InvalidInputError, match="blend_axes"):
        DMPAssistConfig(blend_axes="some")  # type: ignore[arg-type]


def test_without_restart_on_pause_a_long_pause_keeps_the_phase(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    config = DMPAssistConfig(restart_on_pause=False)
    controller = DMPController(reach_skill, config)
    controller.reset(goals, start)
    pose, _ = _drive(controller, start, controller.goal_poses[0], 2.0)
    elapsed, phases = controller.elapsed, controller.phases
    assert elapsed == pytest.approx(2.0, abs=1e-6)
    for _ in range(300):  # 3 s without input: well over the 1 s pause limit
        controller.step(pose, np.zeros(6), DT)
    assert controller.elapsed == pytest.approx(elapsed, abs=1e-9)  # the clock is kept
    _drive(controller, pose, controller.goal_poses[0], DT)
    assert controller.elapsed == pytest.approx(elapsed + DT, abs=1e-9)
    # The movement goes on from where it was: the phase does not jump back to the start
    # (1) nor on towards the goal as if no time had been active.
    assert np.all(np.abs(controller.phases - phases) < 0.05)


def test_speed_weight_and_alpha_max_limit_how_much_the_dmp_steers(
    reach_skill: Skill, scene
) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    push = np.array([1.0, -1.0, 0.0, 0.0, 0.0, 0.0])  # |u| = 1.41: faster than the DMP
    outputs = {}
    for name, options in {
        "paper": {},
        "capped": {"alpha_max": 0.7},
        "weighted": {"speed_weight": True},
    }.items():
        config = DMPAssistConfig(predictor="cosine", **{**PAPER, **options})
        controller = DMPController(reach_skill, config)
        controller.reset(goals, start)
        pose, _ = _drive(controller, start, controller.goal_poses[0], 1.0)
        outputs[name] = controller.step(pose, push, DT)
    paper, capped, weighted = outputs["paper"], outputs["capped"], outputs["weighted"]
    assert paper.alpha == 1.0
    assert capped.alpha == pytest.approx(0.7)
    # The DMP's speed relative to the user's, over all six components (blend_axes "all").
    ratio = np.linalg.norm(weighted.assistive) / np.linalg.norm(push)
    assert weighted.alpha == pytest.approx(min(1.0, ratio))
    assert weighted.alpha < 1.0

    # Less steering keeps more of the user's direction.
    def agreement(out) -> float:  # type: ignore[no-untyped-def]
        return float(out.executed @ push / np.linalg.norm(out.executed) / np.linalg.norm(push))

    assert agreement(weighted) > agreement(paper)
    assert agreement(capped) > agreement(paper)
    for bad in ({"alpha_max": 0.0}, {"alpha_max": 1.5}, {"speed_weight": "yes"}):
        with pytest.raises(InvalidInputError, match=next(iter(bad))):
            DMPAssistConfig(**bad)  # type: ignore[arg-type]


def test_dmp_presets_set_the_arbitration_and_yield_to_explicit_values() -> None:
    from lfdassist.assist import DMP_PRESETS
    from lfdassist.assist._factory import dmp_config_from_params

    scale = CommandScale()
    paper = dmp_config_from_params({"preset": "paper"}, scale)
    assert (paper.blend_axes, paper.speed_weight, paper.alpha_max, paper.pause_limit) == (
        "all", False, 1.0, 1.0
    )  # fmt: skip
    sound = dmp_config_from_params({"preset": "sound", "pause_limit": 2.5}, scale)
    assert sound.pause_limit == 2.5
    assert sound.blend_axes == DMP_PRESETS["sound"]["blend_axes"]
    assert sound.speed_weight == DMP_PRESETS["sound"]["speed_weight"]
    with pytest.raises(InvalidInputError, match=r"preset.*paper, sound"):
        dmp_config_from_params({"preset": "best"}, scale)


def _go_along(controller: DMPController, start: Pose, seconds: float) -> float:
    """A user who goes along: pushes (0.6) along the top goal's assistive command in the
    mode where that command is larger; the distance to that goal's pose at the end, m."""
    scale = CommandScale()
    pose, command = start, np.zeros(6)
    command[0] = 1e-3
    for _ in range(round(seconds / DT)):
        out = controller.step(pose, command, DT)
        u = out.assistive
        command = np.zeros(6)
        part = slice(0, 3) if np.linalg.norm(u[:3]) >= np.linalg.norm(u[3:]) else slice(3, 6)
        norm = np.linalg.norm(u[part])
        if norm > 1e-9:
            command[part] = 0.6 * u[part] / norm
        pose = integrate_twist(pose, scale.to_twist(out.executed), DT)
    target = controller.goal_poses[out.goal]
    return float(np.linalg.norm(pose.position - target.position))


def test_a_user_who_goes_along_with_the_shipped_return_skill_reaches_its_goal() -> None:
    """The paper's phase estimate ends at progress 1, where the return skill's forcing
    still holds the DMP's equilibrium centimetres from the goal; the leading phase goes
    on decaying after T of input, so the DMP converges."""
    from lfdassist.study import load_skills
    from lfdassist.tasks import paper_layout

    skill = load_skills(None)["return"]
    goals = list(paper_layout().spot_goals)[:1]
    left = {}
    for phase in ("leading", "progress"):
        config = DMPAssistConfig(phase=phase, motion="rollout")  # type: ignore[arg-type]
        controller = DMPController(skill, config)
        controller.reset(goals, skill.demo_start)
        left[phase] = _go_along(controller, skill.demo_start, 40.0)
    assert left["leading"] < 0.02  # the DMP's goal tolerance
    assert left["progress"] > 0.1
    # The pursuit of the rollout ends at the goal too, whatever the phase estimate.
    for phase in ("leading", "progress"):
        config = DMPAssistConfig(phase=phase)  # type: ignore[arg-type]
        controller = DMPController(skill, config)
        controller.reset(goals, skill.demo_start)
        assert _go_along(controller, skill.demo_start, 40.0) < 0.02
