"""Hindsight-optimization predictor and controller (Javdani et al.)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from lfdassist.assist import Controller
from lfdassist.assist._hindsight import HindsightController
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.predict._hindsight import HindsightModel, HindsightParams, HindsightPredictor
from lfdassist.spatial import Pose, quat_angle, quat_exp, quat_multiply
from oracles import clip_top_belief, huber_value

PITCH_30 = Rotation.from_euler("y", 30, degrees=True).as_quat()
IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def reference_goals() -> list[Goal]:
    return [
        Goal(name, Pose([0.40, y, 0.0], PITCH_30))
        for name, y in (("left", 0.25), ("middle", 0.0), ("right", -0.25))
    ]


# --- the published implementation's reference scene -------------------------------------


def test_reference_beliefs_of_the_published_implementation() -> None:
    """User pushes at goal 0 at 0.2 m/s, 40 Hz, additive constants, no assistance applied."""
    predictor = HindsightPredictor(HindsightParams.preset("additive"))
    x = np.zeros(3)
    predictor.reset(reference_goals(), Pose(x, IDENTITY))
    direction = np.array([0.40, 0.25, 0.0]) / np.linalg.norm([0.40, 0.25, 0.0])
    command = np.concatenate([direction, np.zeros(3)])  # full deflection = 0.2 m/s
    dt = 1.0 / 40.0
    beliefs = {}
    for k in range(81):
        beliefs[k] = predictor.update(Pose(x, IDENTITY), command, dt)
        x = x + dt * 0.2 * direction  # the pose moves by the user's twist alone
    np.testing.assert_allclose(beliefs[0], [0.3374, 0.3347, 0.3279], atol=1e-3)
    np.testing.assert_allclose(beliefs[40], [0.5644, 0.3186, 0.1170], atol=1e-3)
    np.testing.assert_allclose(beliefs[80], [0.8938, 0.0896, 0.0166], atol=1e-3)


# --- value, cost, presets -----------------------------------------------------------------


def test_huber_value_is_continuous_with_its_slope_at_the_switch() -> None:
    """The model's value of a distance, and its cost ``dt_user * H'(d)`` (zero twist)."""
    params = HindsightParams.preset("additive")
    L, delta, c = params.translation_linear, params.translation_delta, params.translation_constant
    model = HindsightModel([Goal("g", Pose([0.0, 0.0, 0.0]))], Pose([0.0, 0.0, 0.0]), params)

    def value_and_slope(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ev = [model.evaluate(Pose([x, 0.0, 0.0]), np.zeros(3)) for x in d]
        value = np.array([e.value[0] for e in ev])
        return value, (np.array([e.qvalue[0] for e in ev]) - value) / params.dt_user

    eps = 1e-9
    (below, above), _ = value_and_slope(np.array([delta - eps, delta + eps]))
    assert above - below == pytest.approx(2 * eps * (L + c), abs=1e-12)
    d = np.linspace(0.0, 0.3, 301)
    value, slope = value_and_slope(d)
    np.testing.assert_allclose(np.gradient(value, d)[1:-1], slope[1:-1], atol=0.02)
    np.testing.assert_allclose(slope[d > delta], L + c, rtol=1e-12)
    np.testing.assert_allclose(value, huber_value(d, L, delta, c), rtol=1e-12, atol=1e-15)
    assert value[0] == 0.0


def test_presets_hold_the_published_constants() -> None:
    add = HindsightParams.preset("additive")
    assert (add.translation_linear, add.translation_delta, add.translation_constant) == (
        2.25,
        0.07,
        0.2,
    )
    assert add.rotation_delta == pytest.approx(np.pi / 32)
    assert (add.rotation_linear, add.rotation_constant, add.rotation_weight) == (0.2, 0.01, 0.07)
    assert (add.robot_translation_cost, add.robot_rotation_cost) == (40.0, 0.05)
    assert not add.fix_magnitude
    fix = HindsightParams.preset("fixed-magnitude")
    assert fix == HindsightParams()
    assert (fix.translation_linear, fix.translation_delta, fix.rotation_constant) == (
        1.55,
        0.11,
        0.3,
    )
    assert fix.rotation_delta == pytest.approx(np.pi / 72)
    assert (fix.rotation_weight, fix.robot_translation_cost) == (0.2, 14.0)
    assert fix.fix_magnitude
    for p in (add, fix):
        assert (p.dt_user, p.max_belief, p.blend_margin) == (0.1, 0.99, 0.4)


def test_replace_validates_names_and_values() -> None:
    p = HindsightParams().replace(translation_delta=0.05, fix_magnitude=False)
    assert p.translation_delta == 0.05 and not p.fix_magnitude
    with pytest.raises(InvalidInputError, match=r"valid names are .*translation_delta"):
        HindsightParams().replace(delta=0.05)
    with pytest.raises(InvalidInputError, match="translation_delta"):
        HindsightParams().replace(translation_delta=-1.0)
    with pytest.raises(InvalidInputError, match="max_belief"):
        HindsightParams(max_belief=1.5)
    with pytest.raises(InvalidInputError, match="preset"):
        HindsightParams.preset("nope")  # type: ignore[arg-type]


def test_clip_spreads_the_excess_evenly() -> None:
    """The oracle's clip on a known case (test_fast_paths holds the kernel to it)."""
    p = np.array([0.995, 0.004, 0.001])
    out = np.exp(clip_top_belief(np.log(p), 0.99))
    np.testing.assert_allclose(out, [0.99, 0.0065, 0.0035])
    np.testing.assert_allclose(clip_top_belief(np.log([0.5, 0.5]), 0.99), np.log([0.5, 0.5]))
    np.testing.assert_allclose(clip_top_belief([0.0], 0.99), [0.0])


# --- model properties ---------------------------------------------------------------------


def test_zero_input_near_a_goal_drifts_the_belief_to_it() -> None:
    """The distance cost's known property: standing still near a goal raises its belief."""
    predictor = HindsightPredictor(HindsightParams.preset("fixed-magnitude"))
    pose = Pose([0.40, 0.03, 0.0], PITCH_30)
    predictor.reset(reference_goals(), pose)
    previous = predictor.belief[1]
    for _ in range(200):
        b = predictor.update(pose, np.zeros(6), 0.025)
        assert b[1] >= previous - 1e-15
        previous = b[1]
    assert np.argmax(b) == 1
    assert b[1] == pytest.approx(0.99)  # the clip


def test_assistance_is_minus_the_value_gradient_at_the_lookahead_pose() -> None:
    params = HindsightParams.preset("additive")
    goal = Goal("g", Pose([0.4, 0.1, 0.05], PITCH_30))
    pose = Pose([0.05, -0.02, 0.1], IDENTITY)
    model = HindsightModel([goal], pose, params)
    twist = np.array([0.1, 0.05, -0.02, 0.1, -0.2, 0.05])
    a = model.evaluate(pose, twist).assistance[0]
    x_next = pose.position + params.dt_user * twist[:3]

    def v_trans(x: np.ndarray) -> float:
        d = np.linalg.norm(x - goal.pose.position)
        L, delta, c = (
            params.translation_linear,
            params.translation_delta,
            params.translation_constant,
        )
        return float(huber_value(d, L, delta, c))

    grad = np.array([(v_trans(x_next + h) - v_trans(x_next - h)) / 2e-7 for h in np.eye(3) * 1e-7])
    np.testing.assert_allclose(a[:3], -grad / params.robot_translation_cost, rtol=1e-6)
    # The angular assistance turns the look-ahead orientation towards the target's.
    q_next = quat_multiply(quat_exp(0.5 * params.dt_user * twist[3:]), pose.quaternion)
    q_step = quat_multiply(quat_exp(0.5 * 1e-3 * a[3:]), q_next)
    assert quat_angle(q_step, goal.pose.quaternion) < quat_angle(q_next, goal.pose.quaternion)


def test_assistance_is_finite_and_zero_at_the_target() -> None:
    """The published code returns NaN here (normalising a zero rotation axis)."""
    for params in (HindsightParams.preset("additive"), HindsightParams.preset("fixed-magnitude")):
        goal = Goal("g", Pose([0.4, 0.0, 0.0], PITCH_30))
        model = HindsightModel([goal], goal.pose, params)
        ev = model.evaluate(goal.pose, np.zeros(6))
        assert np.all(np.isfinite(ev.assistance))
        np.testing.assert_array_equal(ev.assistance, 0.0)
        # Orientation equal to the target's, position away: finite, no rotation.
        pose = Pose([0.3, 0.1, 0.0], PITCH_30)
        a = model.evaluate(pose, np.zeros(6)).assistance[0]
        assert np.all(np.isfinite(a)) and np.linalg.norm(a[:3]) > 0
        np.testing.assert_allclose(a[3:], 0.0, atol=1e-12)


def test_assistance_tapers_linearly_near_the_target() -> None:
    params = HindsightParams.preset("fixed-magnitude")
    goal = Goal("g", Pose([0.0, 0.0, 0.0]))
    model = HindsightModel([goal], goal.pose, params)
    norms = [
        np.linalg.norm(model.evaluate(Pose([d, 0.0, 0.0]), np.zeros(3)).assistance[0])
        for d in (0.005, 0.01)
    ]
    slope = params.translation_linear / params.translation_delta
    expected = [
        (slope * d + params.translation_constant) * d / 0.02 / params.robot_translation_cost
        for d in (0.005, 0.01)
    ]
    np.testing.assert_allclose(norms, expected)


def test_several_targets_use_the_one_of_smallest_value() -> None:
    near, far = Pose([0.3, 0.0, 0.0]), Pose([-0.5, 0.2, 0.0])
    goal = Goal("g", near)
    pose = Pose([0.1, 0.0, 0.0])
    twist = np.array([0.1, 0.0, 0.0])
    multi = HindsightModel([goal], pose, targets=lambda g: [far, near]).evaluate(pose, twist)
    single = HindsightModel([Goal("g", near)], pose).evaluate(pose, twist)
    assert multi.target[0] == 1
    np.testing.assert_allclose(multi.value, single.value)
    np.testing.assert_allclose(multi.qvalue, single.qvalue)
    np.testing.assert_allclose(multi.assistance, single.assistance)


def test_goals_with_different_numbers_of_targets() -> None:
    goals = [Goal("a", Pose([0.3, 0.0])), Goal("b", Pose([0.0, 0.3]))]

    def targets(g: Goal) -> list[Pose]:
        if g.name == "a":
            return [g.pose]
        return [g.pose, Pose([0.0, -0.25])]

    predictor = HindsightPredictor(targets=targets)
    predictor.reset(goals, Pose([0.0, 0.0]))
    b = predictor.update(Pose([0.0, 0.0]), np.array([0.0, -1.0]), 0.025)
    assert predictor.evaluation is not None
    assert predictor.evaluation.target.tolist() == [0, 1]  # b's nearer target counts
    assert b[1] > b[0]  # moving at it
    with pytest.raises(InvalidInputError, match="no target"):
        HindsightPredictor(targets=lambda g: []).reset(goals, Pose([0.0, 0.0]))


def test_position_only_problems_use_translation_terms() -> None:
    goals = [Goal("a", Pose([1.0, 0.0])), Goal("b", Pose([0.0, 1.0]))]
    predictor = HindsightPredictor(HindsightParams.preset("additive"))
    predictor.reset(goals, Pose([0.0, 0.0]))
    for _ in range(40):
        b = predictor.update(Pose([0.0, 0.0]), np.array([1.0, 0.0]), 0.025)
    assert b[0] > 0.8
    # Goals with orientations and a position-only robot pose: orientation ignored.
    oriented = [Goal("a", Pose([1.0, 0.0, 0.0], PITCH_30)), Goal("b", Pose([0.0, 1.0, 0.0]))]
    model = HindsightModel(oriented, Pose([0.0, 0.0, 0.0]))
    assert model.evaluate(Pose([0.0, 0.0, 0.0]), np.zeros(3)).assistance.shape == (2, 3)
    with pytest.raises(InvalidInputError, match="2-D"):
        HindsightModel(goals, Pose([0.0, 0.0, 0.0]))


def test_predictor_refuses_bad_use() -> None:
    predictor = HindsightPredictor()
    with pytest.raises(InvalidInputError, match="reset"):
        predictor.update(Pose([0.0, 0.0, 0.0]), np.zeros(3), 0.01)
    with pytest.raises(InvalidInputError, match="at least one"):
        predictor.reset([], Pose([0.0, 0.0, 0.0]))
    predictor.reset(reference_goals(), Pose([0.0, 0.0, 0.0], IDENTITY))
    with pytest.raises(InvalidInputError, match="orientation"):
        predictor.update(Pose([0.0, 0.0, 0.0]), np.zeros(3), 0.01)
    with pytest.raises(InvalidInputError, match="shape"):
        predictor.update(Pose([0.0, 0.0, 0.0], IDENTITY), np.zeros(3), 0.01)


# --- controller ---------------------------------------------------------------------------


def test_controller_implements_the_interface() -> None:
    assert isinstance(HindsightController(), Controller)
    with pytest.raises(InvalidInputError, match="policy"):
        HindsightController(policy="nope")  # type: ignore[arg-type]


def test_zero_input_gives_zero_executed_command() -> None:
    for preset in ("additive", "fixed-magnitude"):
        for policy in ("hindsight", "blend"):
            ctrl = HindsightController(HindsightParams.preset(preset), policy=policy)
            pose = Pose([0.38, 0.02, 0.0], PITCH_30)
            ctrl.reset(reference_goals(), pose)
            for _ in range(100):
                out = ctrl.step(pose, np.zeros(6), 0.025)
                np.testing.assert_array_equal(out.executed, 0.0)
                assert out.alpha == 0.0


def test_fixed_magnitude_keeps_the_user_magnitude() -> None:
    ctrl = HindsightController(HindsightParams.preset("fixed-magnitude"))
    ctrl.reset(reference_goals(), Pose([0.0, 0.0, 0.0], IDENTITY))
    u = np.array([0.6, 0.3, 0.0, 0.0, 0.0, 0.0])
    out = ctrl.step(Pose([0.0, 0.0, 0.0], IDENTITY), u, 0.025)
    assert np.linalg.norm(out.executed) == pytest.approx(np.linalg.norm(u))
    expected = u + out.assistive
    np.testing.assert_allclose(
        out.executed, expected * np.linalg.norm(u) / np.linalg.norm(expected)
    )
    n_a = np.linalg.norm(out.assistive)
    assert out.alpha == pytest.approx(n_a / (np.linalg.norm(u) + n_a))
    np.testing.assert_allclose(out.belief.sum(), 1.0)


def test_net_assistance_is_belief_weighted() -> None:
    params = HindsightParams.preset("additive")
    ctrl = HindsightController(params)
    pose = Pose([0.1, 0.05, 0.02], IDENTITY)
    ctrl.reset(reference_goals(), pose)
    u = np.array([0.5, 0.2, 0.0, 0.0, 0.0, 0.0])
    out = ctrl.step(pose, u, 0.025)
    ev = ctrl.predictor.evaluation
    assert ev is not None
    expected = (out.belief @ ev.assistance) / ctrl.scale.vector(6)
    np.testing.assert_allclose(out.assistive, expected)
    np.testing.assert_allclose(out.executed, u + out.assistive)  # additive: no rescale


def test_blend_assists_only_when_the_top_goal_leads_by_the_margin() -> None:
    params = HindsightParams.preset("fixed-magnitude")
    ctrl = HindsightController(params, policy="blend")
    x = np.zeros(3)
    ctrl.reset(reference_goals(), Pose(x, IDENTITY))
    direction = np.array([0.40, 0.25, 0.0]) / np.linalg.norm([0.40, 0.25, 0.0])
    u = np.concatenate([direction, np.zeros(3)])
    seen_off = seen_on = False
    for _ in range(120):
        out = ctrl.step(Pose(x, IDENTITY), u, 0.025)
        lead = np.sort(out.belief)[-1] - np.sort(out.belief)[-2]
        if lead > 0.4:
            seen_on = True
            assert out.alpha > 0 and out.goal == 0 and out.goal_name == "left"
            ev = ctrl.predictor.evaluation
            assert ev is not None
            np.testing.assert_allclose(out.assistive, ev.assistance[0] / ctrl.scale.vector(6))
        else:
            seen_off = True
            np.testing.assert_array_equal(out.executed, u)
            assert out.alpha == 0.0
        x = x + 0.025 * ctrl.scale.to_twist(out.executed)[:3]
    assert seen_on and seen_off


def test_single_goal_blend_always_assists() -> None:
    ctrl = HindsightController(policy="blend")
    ctrl.reset([Goal("only", Pose([0.4, 0.0]))], Pose([0.0, 0.0]))
    out = ctrl.step(Pose([0.0, 0.0]), np.array([0.0, 1.0]), 0.025)
    assert out.alpha > 0 and out.executed[0] > 0


def test_assisted_user_reaches_the_goal() -> None:
    """Closed loop: a user pushing roughly at a goal gets there, pulled by the assistance."""
    ctrl = HindsightController()
    x, q = np.zeros(3), IDENTITY
    goals = reference_goals()
    ctrl.reset(goals, Pose(x, q))
    for _ in range(400):
        to_goal = goals[2].pose.position - x
        if np.linalg.norm(to_goal) < 0.01:
            break
        u = np.concatenate([to_goal / np.linalg.norm(to_goal), np.zeros(3)])
        out = ctrl.step(Pose(x, q), u, 0.025)
        twist = ctrl.scale.to_twist(out.executed)
        x = x + 0.025 * twist[:3]
        q = quat_multiply(quat_exp(0.5 * 0.025 * twist[3:]), q)
    assert out.goal == 2
    assert np.linalg.norm(goals[2].pose.position - x) < 0.02
    assert quat_angle(q, PITCH_30) < np.deg2rad(2)  # the assistance also turned the hand


# --- property-based: never NaN, NaN refused -----------------------------------------------

coord = st.floats(-2.0, 2.0, allow_nan=False)
axis = st.floats(-1.0, 1.0, allow_nan=False)
quats = st.tuples(axis, axis, axis, axis).filter(lambda q: np.linalg.norm(q) > 0.1)


@st.composite
def scenes(draw: st.DrawFn) -> tuple[list[Goal], Pose, list[np.ndarray], bool]:
    oriented = draw(st.booleans())
    n = draw(st.integers(1, 4))
    goals = []
    for i in range(n):
        position = draw(st.tuples(coord, coord, coord))
        q = draw(st.one_of(st.none(), quats)) if oriented else None
        goals.append(Goal(f"g{i}", Pose(position, q)))
    if draw(st.booleans()):  # exactly at a target (orientation too, where it has one)
        target = goals[draw(st.integers(0, n - 1))].pose
        pose = Pose(target.position, target.orientation if oriented else None)
        if oriented and pose.orientation is None:
            pose = Pose(target.position, draw(quats))
    else:
        pose = Pose(draw(st.tuples(coord, coord, coord)), draw(quats) if oriented else None)
    m = 6 if oriented else 3
    zero = np.zeros(m)
    commands = [zero] + [
        np.array(draw(st.lists(axis, min_size=m, max_size=m)))
        for _ in range(draw(st.integers(0, 3)))
    ]
    return goals, pose, commands, oriented


@settings(max_examples=150, deadline=None)
@given(
    scene=scenes(),
    preset=st.sampled_from(["additive", "fixed-magnitude"]),
    policy=st.sampled_from(["hindsight", "blend"]),
)
def test_controller_never_returns_nan(
    scene: tuple[list[Goal], Pose, list[np.ndarray], bool], preset: str, policy: str
) -> None:
    goals, pose, commands, _ = scene
    ctrl = HindsightController(HindsightParams.preset(preset), policy=policy)  # type: ignore[arg-type]
    ctrl.reset(goals, pose)
    for _ in range(3):
        for u in commands:
            out = ctrl.step(pose, u, 0.025)
            for arr in (out.executed, out.assistive, out.belief):
                assert np.all(np.isfinite(arr))
            assert np.all(np.abs(out.executed) <= 1.0 + 1e-12)
            assert 0.0 <= out.alpha <= 1.0
            assert out.belief.sum() == pytest.approx(1.0)
            assert out.belief.max() <= 0.99 + 1e-12 or len(goals) == 1
            if not np.any(u):
                np.testing.assert_array_equal(out.executed, 0.0)


@settings(max_examples=50, deadline=None)
@given(scene=scenes(), bad=st.sampled_from([np.nan, np.inf, -np.inf]), where=st.integers(0, 5))
def test_nan_and_inf_input_is_refused(
    scene: tuple[list[Goal], Pose, list[np.ndarray], bool], bad: float, where: int
) -> None:
    goals, pose, commands, _ = scene
    ctrl = HindsightController()
    ctrl.reset(goals, pose)
    u = commands[-1].copy()
    u[where % u.size] = bad
    with pytest.raises(InvalidInputError):
        ctrl.step(pose, u, 0.025)
    with pytest.raises(InvalidInputError):
        ctrl.step(pose, commands[0], bad)
    with pytest.raises(InvalidInputError):
        Pose(np.array([bad, 0.0, 0.0]))
    predictor = HindsightPredictor()
    predictor.reset(goals, pose)
    with pytest.raises(InvalidInputError):
        predictor.update(pose, u, 0.025)


def test_the_predictor_gives_the_controller_its_checked_command_and_scale() -> None:
    """What the controller needs from the predictor, through public names."""
    predictor = HindsightPredictor(HindsightParams.preset("fixed-magnitude"))
    with pytest.raises(InvalidInputError, match="reset"):
        _ = predictor.scale_vector
    pose = Pose([0.0, 0.0, 0.0], IDENTITY)
    predictor.reset(reference_goals(), pose)
    np.testing.assert_array_equal(predictor.scale_vector, [0.2, 0.2, 0.2, 0.4, 0.4, 0.4])
    other = HindsightPredictor(HindsightParams.preset("fixed-magnitude"))
    other.reset(reference_goals(), pose)
    command = [0.5, 0.3, 0, 0, 0, 0]  # a list: checked into floats
    u, belief = predictor.update_checked(pose, command, 0.025)  # type: ignore[arg-type]
    assert u.dtype == np.float64 and u.tolist() == command
    np.testing.assert_array_equal(belief, other.update(pose, np.array(command, float), 0.025))
    assert belief[0] > belief[1] > belief[2]  # driving towards the left goal (y = 0.25)
    with pytest.raises(InvalidInputError, match="NaN or Inf"):
        predictor.update_checked(pose, np.array([np.nan, 0, 0, 0, 0, 0]), 0.025)
