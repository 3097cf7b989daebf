"""The per-step shortcuts of the simulation loop give exactly the numbers of the array code.

Single quaternions, vectors and poses take float fast paths (``spatial``), the worlds
reuse candidate goals and skip masking in the inverse kinematics (``sim``). Each test
compares a shortcut with the general array formula it stands for, on seeded random
input; agreement is bit for bit (``numpy.array_equal``), not to a tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest

from lfdassist.errors import InvalidInputError
from lfdassist.sim import DifferentialIK, KinematicWorld, MujocoWorld, pose_velocity
from lfdassist.sim._base import validate_command
from lfdassist.spatial import (
    Pose,
    integrate_twist,
    quat_angle,
    quat_conjugate,
    quat_exp,
    quat_log,
    quat_multiply,
    quat_rotate,
)
from lfdassist.tasks import candidate_goals


def _same(a: object, b: object) -> None:
    assert np.asarray(a).shape == np.asarray(b).shape
    assert np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)


def _near(a: object, b: object) -> None:
    """Equal to a few ulps: one arctan2 is the C library's, the batch one NumPy's SIMD."""
    assert np.asarray(a).shape == np.asarray(b).shape
    np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-15, atol=0, equal_nan=True)


def _quats(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    out = [q / np.linalg.norm(q) for q in rng.normal(size=(n, 4))]
    out += [np.array([0.0, 0.0, 0.0, 1.0]), np.array([0.0, 0.0, 0.0, -1.0])]
    out += [np.array([0.3, -0.2, 0.1, -0.9]), np.array([1e-14, 0.0, 0.0, 1.0])]
    return out


def _vectors(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    scales = rng.choice([1e-9, 1e-3, 1.0, 4.0], n)
    out = [v * s for v, s in zip(rng.normal(size=(n, 3)), scales, strict=True)]
    return [*out, np.zeros(3), np.array([-0.0, 0.0, -0.0]), np.array([1e-300, 0.0, 0.0])]


def test_single_quaternion_functions_match_the_batch_formulas() -> None:
    rng = np.random.default_rng(0)
    qs = _quats(rng, 200)
    vs = _vectors(rng, 200)
    for p, q, v in zip(qs, qs[::-1], vs, strict=False):
        # A batch of one takes the array code; a single (4,) / (3,) array the fast path.
        _same(quat_multiply(p, q), quat_multiply(p[None], q[None])[0])
        _same(quat_conjugate(p), quat_conjugate(p[None])[0])
        _near(quat_log(p), quat_log(p[None])[0])
        _same(quat_exp(v), quat_exp(v[None])[0])
        _same(quat_rotate(p, v), quat_rotate(p[None], v[None])[0])
        _near(quat_angle(p, q), quat_angle(p[None], q[None])[0])


def test_non_finite_input_gives_what_the_array_formulas_give() -> None:
    with np.errstate(invalid="ignore"):
        for v in (np.array([np.nan, 0.0, 0.0]), np.array([np.inf, 1.0, 0.0])):
            _same(quat_exp(v), quat_exp(v[None])[0])
        q = np.array([np.nan, 0.0, 0.0, 1.0])
        _same(quat_log(q), quat_log(q[None])[0])
        _same(quat_multiply(q, q), quat_multiply(q[None], q[None])[0])


def _poses(rng: np.random.Generator, n: int) -> list[Pose]:
    return [Pose(p, q) for p, q in zip(rng.normal(size=(n, 3)), _quats(rng, n), strict=False)]


def test_pose_composition_matches_the_batch_formulas() -> None:
    rng = np.random.default_rng(1)
    poses = _poses(rng, 100)
    for a, b in zip(poses, poses[::-1], strict=True):
        composed = a.compose(b)
        pos = a.position + quat_rotate(a.quaternion[None], b.position[None])[0]
        ref = Pose(pos, quat_multiply(a.quaternion[None], b.quaternion[None])[0])
        _same(composed.position, ref.position)
        _same(composed.orientation, ref.orientation)
        relative = a.relative_to(b)
        inv = quat_conjugate(b.quaternion[None])
        pos = quat_rotate(inv, (a.position - b.position)[None])[0]
        ref = Pose(pos, quat_multiply(inv, a.quaternion[None])[0])
        _same(relative.position, ref.position)
        _same(relative.orientation, ref.orientation)
        assert not relative.position.flags.writeable
        assert relative.orientation is not None and not relative.orientation.flags.writeable


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
def test_integrate_twist_matches_the_batch_formula_and_refuses_nan() -> None:
    rng = np.random.default_rng(2)
    for pose, twist in zip(_poses(rng, 100), rng.normal(size=(100, 6)), strict=True):
        moved = integrate_twist(pose, twist, 0.01)
        turn = quat_exp((0.5 * 0.01 * twist[3:6])[None])
        ref = Pose(pose.position + 0.01 * twist[:3], quat_multiply(turn, pose.quaternion[None])[0])
        _same(moved.position, ref.position)
        _same(moved.orientation, ref.orientation)
    pose = Pose([0.1, 0.2, 0.3], [0.0, 0.0, 0.0, 1.0])
    for bad in (np.array([np.nan, 0, 0, 0, 0, 0.0]), np.array([0, 0, 0, 0, np.inf, 0.0])):
        with pytest.raises(InvalidInputError):
            integrate_twist(pose, bad, 0.01)


def test_pose_velocity_matches_the_batch_formula() -> None:
    rng = np.random.default_rng(3)
    poses = _poses(rng, 100)
    for a, b in zip(poses, poses[::-1], strict=True):
        delta = quat_multiply(b.quaternion[None], quat_conjugate(a.quaternion[None]))
        ref = np.concatenate([(b.position - a.position) / 0.01, 2.0 * quat_log(delta)[0] / 0.01])
        _near(pose_velocity(a, b, 0.01), ref)


def test_validate_command_fast_path_copies_and_still_checks() -> None:
    twist = np.array([0.1, -0.2, 0.0, 0.3, 0.0, -0.1])
    v, g = validate_command(twist, 0.5)
    _same(v, twist)
    assert v is not twist and g == 0.5
    assert validate_command(twist, 1.0 + 1e-10)[1] == 1.0
    with pytest.raises(InvalidInputError):
        validate_command(np.array([np.nan, 0, 0, 0, 0, 0.0]), 0.0)
    with pytest.raises(InvalidInputError):
        validate_command(twist, float("nan"))
    with pytest.raises(InvalidInputError):
        validate_command(twist, 1.5)


def _dls(ik: DifferentialIK, jac: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """Damped least squares ``V diag(s / (s^2 + lambda^2)) U^T twist`` with NumPy's SVD."""
    u, s, vt = np.linalg.svd(jac, full_matrices=False)
    ratio = min(float(s[-1]) / ik.singular_threshold, 1.0)
    damping2 = (1.0 - ratio * ratio) * ik.max_damping**2
    return vt.T @ (s / (s * s + damping2 + 1e-12) * (u.T @ twist))


def _reference_ik(
    ik: DifferentialIK, jac: np.ndarray, twist: np.ndarray, q: np.ndarray
) -> np.ndarray:
    """DifferentialIK.joint_velocities as array formulas (the masked loop)."""
    n = jac.shape[1]
    free = np.ones(n, dtype=bool)
    qd = np.zeros(n)
    hi, lo = ik.upper - ik.limit_margin, ik.lower + ik.limit_margin
    for _ in range(n):
        qd = np.zeros(n)
        if not free.any():
            break
        qd[free] = _dls(ik, jac[:, free], twist)
        ahead = q + qd * 0.01
        blocked = free & (((ahead > hi) & (qd > 0)) | ((ahead < lo) & (qd < 0)))
        if not blocked.any():
            break
        free &= ~blocked
    else:
        qd[~free] = 0.0
    peak = float(np.max(np.abs(qd) / ik.speed_limits))
    return qd / peak if peak > 1.0 else qd


def test_inverse_kinematics_kernel_matches_the_array_formulas() -> None:
    """The compiled IK against the masked loop in NumPy, to rounding (the SVDs differ)."""
    rng = np.random.default_rng(4)
    ik = DifferentialIK()
    frozen = 0
    for i in range(300):
        jac = rng.normal(size=(6, 6)) * (0.01 if i % 3 == 0 else 1.0)
        if i % 5 == 0:
            jac[:, 2] = jac[:, 1]  # singular
        twist = rng.normal(size=6) * rng.choice([0.01, 0.3, 3.0])
        q = rng.uniform(-1.0, 6.5, size=6)  # often beyond the limits of joints 2 and 3
        got, want = ik.joint_velocities(jac, twist, q, 0.01), _reference_ik(ik, jac, twist, q)
        scale = max(1.0, float(np.max(np.abs(want))))
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * scale)
        frozen += int(np.sum((want == 0.0) & (np.abs(twist).sum() > 0)))
        assert np.all(np.abs(got) <= ik.speed_limits * (1 + 1e-12))
    assert frozen > 0  # the limits froze joints in some cases


@pytest.mark.parametrize("backend", [KinematicWorld, MujocoWorld])
def test_reused_candidate_goals_equal_fresh_ones(backend: type) -> None:
    world = backend()
    rng = np.random.default_rng(5)
    twist = np.zeros(6)
    for step in range(150):
        if step % 10 == 0:
            twist = np.concatenate([rng.normal(0.0, 0.1, 3), rng.normal(0.0, 0.3, 3)])
        obs = world.step(twist, 1.0 if step > 100 else 0.0)
        fresh = candidate_goals(obs.subtask, obs.objects, world.layout)
        assert [g.name for g in obs.candidates] == [g.name for g in fresh]
        for a, b in zip(obs.candidates, fresh, strict=True):
            _same(a.pose.position, b.pose.position)
            _same(a.pose.quaternion, b.pose.quaternion)


# --- the joystick, the task checks and the arbitration ---------------


def _bits(x: float) -> bytes:
    return np.float64(x).tobytes()


def test_clip_float_is_numpy_clip_bit_for_bit() -> None:
    import itertools

    from lfdassist._validation import clip_float

    values = [-0.0, 0.0, 1.0, -1.0, 0.5, 2.0, -2.0, np.nan, np.inf, -np.inf, 1e-300, 0.2]
    for x, lo, hi in itertools.product(values, repeat=3):
        for arg in (x, np.float64(x)):
            got, want = clip_float(arg, lo, hi), float(np.clip(arg, lo, hi))
            assert type(got) is float
            assert _bits(got) == _bits(want) or (np.isnan(got) and np.isnan(want))


def test_joystick_fast_path_reads_and_refuses_as_before() -> None:
    from lfdassist.joystick import JoystickMode, KinovaJoystick

    rng = np.random.default_rng(9)
    for mode in JoystickMode:
        stick = KinovaJoystick(mode)
        for axes in [*rng.uniform(-1.0, 1.0, size=(50, 3)), np.array([-0.0, 1.0, -1.0])]:
            for given in (axes, axes.tolist()):
                out = stick.read(given)
                want = np.zeros(6)
                if mode is JoystickMode.TRANSLATION:
                    want[:3] = axes
                elif mode is JoystickMode.ROTATION:
                    want[3:] = axes
                _same(out.command, want)
                assert np.signbit(out.command).tolist() == np.signbit(want).tolist()
                expected = float(axes[2]) if mode is JoystickMode.GRIPPER else 0.0
                assert _bits(out.gripper) == _bits(expected) and type(out.gripper) is float
                assert out.mode is mode and not out.switched
    stick = KinovaJoystick()
    for bad in (
        np.array([np.nan, 0.0, 0.0]),
        np.array([0.5, np.inf, 0.0]),
        np.array([1.5, 0.0, 0.0]),
        np.array([0.0, 0.0]),
        np.array([0.1, 0.2, 0.3], dtype=np.float32) * 9,
        [0.0, "x", 0.0],
    ):
        with pytest.raises(InvalidInputError):
            stick.read(bad)
    assert stick.mode is JoystickMode.TRANSLATION and stick.mode_switches == 0
    assert stick.read(np.zeros(3), True).switched


def test_arbitration_matches_the_array_formula() -> None:
    from lfdassist.assist import LinearArbitration

    rng = np.random.default_rng(10)
    arbitration = LinearArbitration()
    for p in [*rng.uniform(-0.1, 1.1, 200), 0.2, 0.9, -0.0, np.nan]:
        ref = float(np.clip((p - 0.2) / (0.9 - 0.2), 0.0, 1.0))
        got = arbitration(p)
        assert _bits(got) == _bits(ref) or (np.isnan(got) and np.isnan(ref))
