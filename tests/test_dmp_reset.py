"""The DMP controller's reset: each goal's transforms once, the skill's forcing once.

The oracle is the reset's former form, computed here from the public pieces: every
rollout computes its transforms and its learned forcing ``features @ weights`` afresh.
The controller's arrays after a reset are those, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from lfdassist.assist import DMPAssistConfig, DMPController, _dmp
from lfdassist.demo import demo_scene, learn_demo_skill, synthetic_reach
from lfdassist.dmp import PoseDMP, Skill, _kernels, _orientation, _pose_dmp, fit_skill
from lfdassist.dmp._basis import rollout_phases, rollout_times
from lfdassist.dmp._generalisation import forcing_transform
from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose, normalize_quaternion, pose_distances

ROLLOUT_DT = 0.02
"""The controller's rollout period, s (``assist/_dmp.py``)."""


def _skill(mode: str) -> Skill:
    """The demo reach learned with generalisation ``mode``."""
    if mode == "planar":
        return learn_demo_skill()
    rng = np.random.default_rng(0)
    start, goals = demo_scene()
    demos = []
    for _ in range(4):
        offset = rng.uniform(-0.05, 0.05, 3) * [1, 1, 0]
        s = Pose(start.position + offset, start.quaternion)
        obj = Pose(goals[0].pose.position + rng.uniform(-0.05, 0.05, 3) * [1, 1, 0])
        demos.append(synthetic_reach(s, obj, duration=4.0 + rng.uniform(-0.5, 0.5)))
    return fit_skill(demos, n_basis=30, mode=mode, name="reach")


def _old_rollout(dmp: PoseDMP, start: Pose, goal: Pose) -> tuple[np.ndarray, np.ndarray]:
    """The former rollout: transforms and learned forcing computed afresh; (t, y, q)."""
    pos, ori = dmp.position, dmp.orientation
    assert ori is not None
    tau, t = rollout_times(None, pos.tau, ROLLOUT_DT, pos.basis.size)
    x_knots, x_mid = rollout_phases(t, tau, ROLLOUT_DT, pos.gains.alpha_x)
    x = np.concatenate([x_knots, x_mid])
    s_p, g_p = np.array(start.position), np.array(goal.position)
    forces = pos.forcing(x, s_p, g_p, pos.transform(s_p, g_p))
    k, gains = t.size, pos.gains
    ys, zs = np.empty((k, 3)), np.empty((k, 3))
    _kernels.position_rollout(
        s_p, np.zeros(3), g_p, forces[:k], forces[k:], tau, ROLLOUT_DT, gains.alpha_z,
        gains.beta_z, ys, zs,
    )  # fmt: skip
    q0, q1 = normalize_quaternion(start.quaternion), normalize_quaternion(goal.quaternion)
    forces_q = ori.forcing(x_knots, q0, q1, ori.transform(q0, q1))
    qs, etas = np.empty((k, 4)), np.empty((k, 3))
    _kernels.quaternion_rollout(
        q0, np.zeros(3), q1, forces_q, tau, ROLLOUT_DT, gains.alpha_z, gains.beta_z, qs, etas
    )
    s = t / t[-1]
    return s, np.concatenate([ys, qs], axis=1)


def _old_reset(
    controller: DMPController, skill: Skill, goals: list, pose: Pose
) -> dict[str, np.ndarray]:
    """The arrays a reset made before: forcing maps and sampled rollouts, from scratch."""
    dmp = skill.dmp
    targets = [skill.goal_for(g.pose) for g in goals]
    n = len(targets)
    start_p = np.tile(pose.position, (n, 1))
    goal_p = np.ascontiguousarray([g.position for g in targets], dtype=float)
    start_q = np.tile(pose.quaternion, (n, 1))
    goal_q = np.array([g.quaternion for g in targets])
    maps = dmp.forcing_maps(start_p, goal_p, start_q, goal_q)
    samples = controller.kernel_arrays().goals.predictor.reference_p.shape[1]
    progress = np.linspace(0.0, 1.0, samples)
    ref_p, ref_q = np.zeros((n, samples, 3)), np.zeros((n, samples, 4))
    for g, target in enumerate(targets):
        s, roll = _old_rollout(dmp, pose, target)
        for j in range(3):
            ref_p[g, :, j] = np.interp(progress, s, roll[:, j])
        nearest = np.clip(np.searchsorted(s, progress), 0, s.size - 1)
        ref_q[g] = roll[nearest, 3:]
    steps = pose_distances(
        ref_p[:, 1:], ref_p[:, :-1], ref_q[:, 1:], ref_q[:, :-1], controller.config.rho
    )
    length = np.zeros((n, samples))
    length[:, 1:] = np.cumsum(steps, axis=1)
    names = ("matrix_p", "offset_p", "matrix_q", "offset_q")
    return {
        **dict(zip(names, maps, strict=True)),
        "reference_p": ref_p,
        "reference_q": ref_q,
        "path_length": length,
    }


def _arrays(controller: DMPController) -> dict[str, np.ndarray]:
    bundle = controller.kernel_arrays()
    movement, predictor = bundle.movement, bundle.goals.predictor
    return {
        "matrix_p": movement.matrix_p,
        "offset_p": movement.offset_p,
        "matrix_q": movement.matrix_q,
        "offset_q": movement.offset_q,
        "reference_p": predictor.reference_p,
        "reference_q": predictor.reference_q,
        "path_length": predictor.path_length,
    }


@pytest.mark.parametrize("mode", ["planar", "similarity", "ijspeert", "hoffmann"])
def test_reset_gives_the_former_arrays_bit_for_bit(mode: str) -> None:
    skill = _skill(mode)
    start, goals = demo_scene()
    other = Pose(start.position + [0.04, -0.02, 0.03], [0.1, -0.2, 0.05, 0.97])
    controller = DMPController(skill)
    for pose in (start, other, start):  # the kept forcing serves the later resets
        controller.reset(goals, pose)
        got, want = _arrays(controller), _old_reset(controller, skill, goals, pose)
        for name, array in want.items():
            np.testing.assert_array_equal(got[name], array, err_msg=name)


def test_reset_computes_each_goals_transforms_once(monkeypatch: pytest.MonkeyPatch) -> None:
    skill = learn_demo_skill()
    start, goals = demo_scene()
    controller = DMPController(skill)
    controller.reset(goals, start)
    calls = {"position": 0, "orientation": 0}

    def counted(name: str, function):  # type: ignore[no-untyped-def]
        def wrapper(*args, **kwargs):  # type: ignore[no-untyped-def]
            calls[name] += 1
            return function(*args, **kwargs)

        return wrapper

    monkeypatch.setattr(
        "lfdassist.dmp._position.forcing_transform", counted("position", forcing_transform)
    )
    monkeypatch.setattr(_orientation, "_transform", counted("orientation", _orientation._transform))
    _dmp._PLANS.clear()  # the first reset's plan computed again
    controller.reset(goals, start)
    # One per goal, for the forcing maps and the rollouts together (twice before).
    assert calls == {"position": len(goals), "orientation": len(goals)}
    controller.restart(start)
    assert calls == {"position": 2 * len(goals), "orientation": 2 * len(goals)}


def test_the_skills_reference_rotation_is_computed_once() -> None:
    ori = learn_demo_skill().dmp.orientation
    assert ori is not None
    ref = ori._reference_error
    assert ori._reference_error is ref
    assert not ref.flags.writeable
    np.testing.assert_array_equal(ref, _orientation.orientation_error(ori.ref_goal, ori.ref_start))


def test_the_learned_forcing_is_kept_across_resets() -> None:
    skill = learn_demo_skill()
    start, goals = demo_scene()
    controller = DMPController(skill)
    _pose_dmp._FORCING.pop(skill.dmp, None)
    controller.reset(goals, start)
    kept = _pose_dmp._FORCING[skill.dmp]
    assert len(kept) == 1
    ((features, _, _, raw_p, raw_q),) = kept.values()
    assert raw_q is not None and not raw_p.flags.writeable and not raw_q.flags.writeable
    k = raw_q.shape[0]
    ori = skill.dmp.orientation
    assert ori is not None
    np.testing.assert_array_equal(raw_p, features @ skill.dmp.position.weights)
    np.testing.assert_array_equal(raw_q, features[:k] @ ori.weights)
    controller.reset(goals, Pose(start.position + 0.02, start.quaternion))
    ((_, _, _, again_p, again_q),) = _pose_dmp._FORCING[skill.dmp].values()
    assert again_p is raw_p and again_q is raw_q  # not computed again
    # Features computed afresh (the features' cache emptied) give a fresh forcing.
    _pose_dmp._FEATURES.clear()
    _dmp._PLANS.clear()  # not the first reset's plan: its rollouts again
    controller.reset(goals, start)
    ((_, _, _, fresh_p, _),) = _pose_dmp._FORCING[skill.dmp].values()
    assert fresh_p is not raw_p
    np.testing.assert_array_equal(fresh_p, raw_p)


def test_given_transforms_are_used_only_for_the_quaternions_they_were_made_for() -> None:
    skill = learn_demo_skill()
    dmp = skill.dmp
    start, goals = demo_scene()
    goal = skill.goal_for(goals[0].pose)
    t_p, t_q = dmp.transforms(start.position[None], goal.position[None],
                              start.quaternion[None], goal.quaternion[None])  # fmt: skip
    assert t_q is not None
    plain = dmp.rollout(start, goal, dt=ROLLOUT_DT)
    given = dmp.rollout(start, goal, dt=ROLLOUT_DT, transforms=(t_p[0], t_q[0]))
    for a, b in ((plain.position, given.position), (plain.orientation, given.orientation)):
        np.testing.assert_array_equal(a, b)
    # The given transforms are the ones used: wrong ones change the rollout...
    wrong = dmp.rollout(start, goal, dt=ROLLOUT_DT, transforms=(2 * t_p[0], 2 * t_q[0]))
    assert wrong.orientation is not None and plain.orientation is not None
    assert not np.array_equal(wrong.position, plain.position)
    assert not np.array_equal(wrong.orientation, plain.orientation)
    # ...except the orientation's where normalising the quaternion changes its bits: the
    # rollout's transform is that of the normalised quaternion, computed then.
    rng = np.random.default_rng(3)
    for _ in range(1000):
        pose = Pose(start.position, rng.normal(size=4))
        if not np.array_equal(normalize_quaternion(pose.quaternion), pose.quaternion):
            break
    else:
        pytest.fail("no quaternion whose normalisation changes it")
    t_p, t_q = dmp.transforms(pose.position[None], goal.position[None],
                              pose.quaternion[None], goal.quaternion[None])  # fmt: skip
    assert t_q is not None
    plain = dmp.rollout(pose, goal, dt=ROLLOUT_DT)
    wrong = dmp.rollout(pose, goal, dt=ROLLOUT_DT, transforms=(t_p[0], 2 * t_q[0]))
    np.testing.assert_array_equal(wrong.orientation, plain.orientation)


def test_a_position_only_rollout_is_the_position_dmps() -> None:
    pos = learn_demo_skill().dmp.position
    start, goal = np.array([0.25, -0.25, 0.3]), np.array([0.5, 0.05, 0.05])
    for dt in (0.01, 0.02):
        t, y, v = pos.rollout(start, goal, dt=dt)
        roll = PoseDMP(pos).rollout(Pose(start), Pose(goal), dt=dt)
        assert roll.orientation is None
        for a, b in ((t, roll.t), (y, roll.position), (v, roll.velocity)):
            np.testing.assert_array_equal(a, b)


def _old_vertical_rotation(reference: np.ndarray, new: np.ndarray) -> np.ndarray:
    """The former NumPy form of ``vertical_rotation``."""
    a, b = reference[:2], new[:2]
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    dim = reference.size
    if na < 1e-6 or nb < 1e-6:
        return np.eye(dim)
    angle = np.arctan2(a[0] * b[1] - a[1] * b[0], a @ b)
    c, s = np.cos(angle), np.sin(angle)
    rot = np.eye(dim)
    rot[:2, :2] = [[c, -s], [s, c]]
    return rot


def _old_planar(start: np.ndarray, goal: np.ndarray, r_start: np.ndarray, r_goal: np.ndarray):  # type: ignore[no-untyped-def]
    """The former NumPy form of ``forcing_transform("planar", ...)`` in 3-D."""
    new, ref = goal - start, r_goal - r_start
    ref_h = np.linalg.norm(ref[:2])
    scale_h = np.linalg.norm(new[:2]) / ref_h if ref_h > 1e-6 else 1.0
    transform = _old_vertical_rotation(ref, new)
    transform[:2, :2] *= scale_h
    ref_norm = np.linalg.norm(ref)
    if ref_norm > 1e-6:
        transform[2, 2] = min(1.0, np.linalg.norm(new) / (0.5 * ref_norm))
    return transform


def _old_alignment(reference: np.ndarray, new: np.ndarray) -> np.ndarray:
    """The former NumPy form of ``alignment_transform``."""
    nr, nn = np.linalg.norm(reference), np.linalg.norm(new)
    if nr < 1e-6:
        return np.eye(3)
    if nn < 1e-6:
        return np.zeros((3, 3))
    a, b = reference / nr, new / nn
    axis = np.cross(a, b)
    sin, cos = np.linalg.norm(axis), float(a @ b)
    if sin < 1e-6:
        if cos > 0:
            return (nn / nr) * np.eye(3)
        perp = np.cross(a, np.eye(3)[int(np.argmin(np.abs(a)))])
        perp /= np.linalg.norm(perp)
        return (nn / nr) * (2.0 * np.outer(perp, perp) - np.eye(3))
    k = axis / sin
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    rot = np.eye(3) + sin * kx + (1.0 - cos) * kx @ kx
    return (nn / nr) * rot


def test_the_transforms_in_floats_are_the_former_numpy_ones_bit_for_bit() -> None:
    from lfdassist.dmp._generalisation import alignment_transform, vertical_rotation

    rng = np.random.default_rng(7)
    vectors = rng.normal(size=(3000, 2, 3)) * rng.uniform(1e-3, 2.0, size=(3000, 2, 1))
    vectors[:50, 1] = vectors[:50, 0] * rng.uniform(0.1, 3.0, size=(50, 1))  # parallel
    vectors[50:100, 1] = -vectors[50:100, 0]  # opposite
    vectors[100:120, 0, :2] = 0.0  # no horizontal part
    vectors[120:140, 1] = 1e-9  # (near) zero
    for ref, new in vectors:
        np.testing.assert_array_equal(alignment_transform(ref, new), _old_alignment(ref, new))
        np.testing.assert_array_equal(vertical_rotation(ref, new), _old_vertical_rotation(ref, new))
        np.testing.assert_array_equal(
            vertical_rotation(ref[:2], new[:2]), _old_vertical_rotation(ref[:2], new[:2])
        )
        start = rng.normal(size=3)
        np.testing.assert_array_equal(
            forcing_transform("planar", start, start + new, start, start + ref),
            _old_planar(start, start + new, start, start + ref),
        )


def _state(controller: DMPController) -> list[np.ndarray]:
    """Every array a reset leaves for the step kernels, with the goal poses."""
    bundle = controller.kernel_arrays()
    arrays = [bundle.state, *bundle.movement, *bundle.goals[:7], *bundle.goals.predictor]
    arrays += [np.concatenate([p.position, p.quaternion]) for p in controller.goal_poses]
    return [np.array(a) for a in arrays]


def test_a_reset_from_the_same_pose_to_the_same_goals_is_planned_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A reset's rollouts and forcing maps are kept (``_dmp._PLANS``): a study trial's first
    subtask starts from the same pose with the same goals every trial. The kept plan gives
    the state a computed one gives, bit for bit, in arrays of the controller's own."""
    skill = learn_demo_skill()
    start, goals = demo_scene()
    rollouts: list[int] = []
    plain = PoseDMP.rollout

    def counted(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        rollouts.append(1)
        return plain(self, *args, **kwargs)

    monkeypatch.setattr(PoseDMP, "rollout", counted)
    _dmp._PLANS.clear()
    first = DMPController(skill)
    first.reset(goals, start)
    assert len(rollouts) == len(goals)
    computed = _state(first)
    second = DMPController(skill)
    second.reset(goals, start)
    assert len(rollouts) == len(goals)  # none: the plan was kept
    kept = _state(second)
    assert len(kept) == len(computed)
    for a, b in zip(kept, computed, strict=True):
        assert a.tobytes() == b.tobytes()
    ours, theirs = second.kernel_arrays(), first.kernel_arrays()
    for a, b in zip(ours.movement, theirs.movement, strict=True):
        assert not np.shares_memory(a, b)
    # Another pose, other goals' poses, other options or another skill: computed.
    moved = Pose(start.position + 0.01, start.quaternion)
    DMPController(skill).reset(goals, moved)
    assert len(rollouts) == 2 * len(goals)
    DMPController(skill).reset(goals[:2], start)
    assert len(rollouts) == 2 * len(goals) + 2
    DMPController(learn_demo_skill()).reset(goals, start)
    assert len(rollouts) == 3 * len(goals) + 2
    # At most PLANS_KEPT plans are kept, the least recently used forgotten first.
    for k in range(_dmp.PLANS_KEPT + 2):
        DMPController(skill).reset(goals, Pose(start.position + 0.001 * k, start.quaternion))
    assert len(_dmp._PLANS) == _dmp.PLANS_KEPT


def test_one_quaternion_is_normalised_as_a_batch_of_them_bit_for_bit() -> None:
    """``normalize_quaternion`` of one (4,) array: float arithmetic, the array form's bits."""
    rng = np.random.default_rng(5)
    qs = rng.normal(size=(3000, 4)) * 10.0 ** rng.integers(-8, 150, size=(3000, 1))
    qs[:5] = [[0, 0, 0, 1], [0, 0, 0, -1], [-0.0, 0, 0, 1], [1e-9, 0, 0, 0], [1e150, 1, 0, 0]]
    batch = normalize_quaternion(qs)
    for q, expected in zip(qs, batch, strict=True):
        assert normalize_quaternion(q).tobytes() == expected.tobytes()
    for bad in ([0.0, 0.0, 0.0, 1e-12], [np.nan, 0, 0, 1], [np.inf, 0, 0, 1], [1, 0, 0, np.nan]):
        with pytest.raises(InvalidInputError, match="quaternion"):
            normalize_quaternion(np.array(bad))


def test_options_that_passed_are_not_checked_again(monkeypatch: pytest.MonkeyPatch) -> None:
    """``DMPAssistConfig`` checks a set of values (by type and value) once per process."""
    checked: list[int] = []
    plain = _dmp.check_options

    def counted(values):  # type: ignore[no-untyped-def]
        checked.append(1)
        return plain(values)

    monkeypatch.setattr(_dmp, "check_options", counted)
    _dmp._CHECKED.clear()
    DMPAssistConfig(alpha_max=0.7)
    DMPAssistConfig(alpha_max=0.7)
    assert len(checked) == 1
    DMPAssistConfig(alpha_max=0.6)
    assert len(checked) == 2
    # A value of another type is checked on its own: a bool is not taken for a number.
    with pytest.raises(InvalidInputError):
        DMPAssistConfig(speed_weight=1)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError):
        DMPAssistConfig(alpha_max=1.5)
    with pytest.raises(InvalidInputError):
        DMPAssistConfig(alpha_max=1.5)  # refused every time
    assert len(checked) == 5
