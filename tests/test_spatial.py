"""Property tests of lfdassist.spatial: quaternion maps, poses and the pose distance.

Quaternions are scalar-last ``(qx, qy, qz, qw)``, the order of
:class:`scipy.spatial.transform.Rotation`, which serves as the reference implementation.
Each property is checked on many seeded random samples (``np.random.default_rng(0)``),
and a few with hypothesis where a search for edge cases is natural.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.spatial.transform import Rotation

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import (
    DEFAULT_RHO,
    IDENTITY_QUATERNION,
    Pose,
    mean_quaternion,
    normalize_quaternion,
    pose_distance,
    pose_distances,
    quat_angle,
    quat_conjugate,
    quat_exp,
    quat_log,
    quat_multiply,
    quat_rotate,
    quat_to_matrix,
    slerp,
    smooth_sign_flips,
)

N = 1000
ATOL = 1e-10


def _rng(offset: int = 0) -> np.random.Generator:
    return np.random.default_rng(offset)


def _unit_quaternions(rng: np.random.Generator, n: int = N) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _random_signs(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.choice([-1.0, 1.0], size=(n, 1))


def _assert_same_rotation(a: np.ndarray, b: np.ndarray, atol: float = ATOL) -> None:
    """``a == +-b`` row by row (``q`` and ``-q`` are the same rotation)."""
    err = np.minimum(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))
    assert np.max(err) < atol


def _random_pose(rng: np.random.Generator, orientation: bool = True, dim: int = 3) -> Pose:
    position = rng.uniform(-1.0, 1.0, dim)
    return Pose(position, _unit_quaternions(rng, 1)[0] if orientation else None)


def _assert_pose_close(a: Pose, b: Pose, atol: float = ATOL) -> None:
    np.testing.assert_allclose(a.position, b.position, atol=atol)
    assert a.has_orientation == b.has_orientation
    if a.orientation is not None and b.orientation is not None:
        _assert_same_rotation(a.orientation[None], b.orientation[None], atol)


unit_quaternion = (
    hnp.arrays(np.float64, 4, elements=st.floats(-1.0, 1.0, allow_subnormal=False))
    .filter(lambda q: np.linalg.norm(q) > 1e-3)
    .map(lambda q: q / np.linalg.norm(q))
)


# --- exponential and logarithm -------------------------------------------------------------


def test_exp_of_log_is_the_same_rotation():
    q = _unit_quaternions(_rng())
    _assert_same_rotation(quat_exp(quat_log(q)), q)


def test_log_takes_the_shortest_representative():
    q = _unit_quaternions(_rng())
    v = quat_log(q)
    np.testing.assert_allclose(quat_log(-q), v, atol=ATOL)
    assert np.all(np.linalg.norm(v, axis=-1) <= np.pi / 2 + ATOL)


def test_log_of_exp_is_identity_below_half_pi():
    rng = _rng()
    axes = rng.normal(size=(N, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    v = axes * rng.uniform(0.0, np.pi / 2 - 1e-6, (N, 1))
    np.testing.assert_allclose(quat_log(quat_exp(v)), v, atol=1e-9)


@pytest.mark.parametrize("norm", [0.0, 1e-300, 1e-15, 1e-8, 1e-4])
def test_exp_log_near_identity(norm: float):
    v = np.array([1.0, -2.0, 0.5]) / np.sqrt(5.25) * norm
    q = quat_exp(v)
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, atol=1e-15)
    np.testing.assert_allclose(quat_log(q), v, rtol=1e-9, atol=1e-300)


def test_exp_gives_unit_quaternions():
    v = _rng().normal(scale=3.0, size=(N, 3))
    np.testing.assert_allclose(np.linalg.norm(quat_exp(v), axis=-1), 1.0, atol=1e-12)


def test_twice_log_is_scipy_rotation_vector():
    q = _unit_quaternions(_rng())
    np.testing.assert_allclose(2.0 * quat_log(q), Rotation.from_quat(q).as_rotvec(), atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(unit_quaternion)
def test_exp_log_round_trip_hypothesis(q: np.ndarray):
    _assert_same_rotation(quat_exp(quat_log(q))[None], q[None], 1e-9)


@settings(max_examples=200, deadline=None)
@given(hnp.arrays(np.float64, 3, elements=st.floats(-0.9, 0.9)))
def test_log_exp_round_trip_hypothesis(v: np.ndarray):
    # Each component below 0.9 keeps |v| < sqrt(3) * 0.9 < pi/2.
    np.testing.assert_allclose(quat_log(quat_exp(v)), v, atol=1e-9)


# --- group axioms --------------------------------------------------------------------------


def test_multiply_is_associative():
    rng = _rng()
    p, q, r = _unit_quaternions(rng), _unit_quaternions(rng), _unit_quaternions(rng)
    left = quat_multiply(quat_multiply(p, q), r)
    right = quat_multiply(p, quat_multiply(q, r))
    np.testing.assert_allclose(left, right, atol=ATOL)


def test_identity_is_neutral():
    q = _unit_quaternions(_rng())
    np.testing.assert_allclose(quat_multiply(IDENTITY_QUATERNION, q), q, atol=ATOL)
    np.testing.assert_allclose(quat_multiply(q, IDENTITY_QUATERNION), q, atol=ATOL)


def test_conjugate_is_inverse():
    q = _unit_quaternions(_rng())
    eye = np.broadcast_to(IDENTITY_QUATERNION, q.shape)
    np.testing.assert_allclose(quat_multiply(q, quat_conjugate(q)), eye, atol=ATOL)
    np.testing.assert_allclose(quat_multiply(quat_conjugate(q), q), eye, atol=ATOL)


def test_multiply_matches_scipy_composition():
    rng = _rng()
    p, q = _unit_quaternions(rng), _unit_quaternions(rng)
    expected = (Rotation.from_quat(p) * Rotation.from_quat(q)).as_quat()
    _assert_same_rotation(quat_multiply(p, q), expected)


@settings(max_examples=200, deadline=None)
@given(unit_quaternion, unit_quaternion, unit_quaternion)
def test_multiply_associative_hypothesis(p: np.ndarray, q: np.ndarray, r: np.ndarray):
    left = quat_multiply(quat_multiply(p, q), r)
    right = quat_multiply(p, quat_multiply(q, r))
    np.testing.assert_allclose(left, right, atol=1e-12)


def test_normalize_gives_unit_norm_and_keeps_direction():
    rng = _rng()
    raw = rng.normal(size=(N, 4)) * rng.uniform(1e-6, 1e3, (N, 1))
    q = normalize_quaternion(raw)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(q * np.linalg.norm(raw, axis=-1, keepdims=True), raw, rtol=1e-12)


# --- rotating vectors ----------------------------------------------------------------------


def test_rotate_matches_scipy():
    rng = _rng()
    q = _unit_quaternions(rng)
    v = rng.normal(size=(N, 3))
    np.testing.assert_allclose(quat_rotate(q, v), Rotation.from_quat(q).apply(v), atol=ATOL)


def test_to_matrix_matches_scipy():
    q = _unit_quaternions(_rng())
    np.testing.assert_allclose(quat_to_matrix(q), Rotation.from_quat(q).as_matrix(), atol=ATOL)


def test_to_matrix_single_quaternion():
    q = _unit_quaternions(_rng(), 1)[0]
    m = quat_to_matrix(q)
    assert m.shape == (3, 3)
    np.testing.assert_allclose(m @ m.T, np.eye(3), atol=ATOL)
    np.testing.assert_allclose(np.linalg.det(m), 1.0, atol=ATOL)


def test_rotate_is_a_homomorphism_and_sign_insensitive():
    rng = _rng()
    p, q = _unit_quaternions(rng), _unit_quaternions(rng)
    v = rng.normal(size=(N, 3))
    np.testing.assert_allclose(
        quat_rotate(quat_multiply(p, q), v), quat_rotate(p, quat_rotate(q, v)), atol=ATOL
    )
    np.testing.assert_allclose(quat_rotate(-q, v), quat_rotate(q, v), atol=ATOL)
    np.testing.assert_allclose(
        np.linalg.norm(quat_rotate(q, v), axis=-1), np.linalg.norm(v, axis=-1), atol=ATOL
    )


def test_exp_rotates_about_its_axis():
    rng = _rng()
    axes = rng.normal(size=(N, 3))
    angles = rng.uniform(-np.pi, np.pi, N)
    q = quat_exp(0.5 * axes / np.linalg.norm(axes, axis=-1, keepdims=True) * angles[:, None])
    np.testing.assert_allclose(quat_rotate(q, axes), axes, atol=ATOL)


# --- angles --------------------------------------------------------------------------------


def test_angle_symmetric_and_sign_insensitive():
    rng = _rng()
    q0, q1 = _unit_quaternions(rng), _unit_quaternions(rng)
    s0, s1 = _random_signs(rng, N), _random_signs(rng, N)
    a = quat_angle(q0, q1)
    np.testing.assert_allclose(quat_angle(q1, q0), a, atol=ATOL)
    np.testing.assert_allclose(quat_angle(s0 * q0, s1 * q1), a, atol=ATOL)


def test_angle_matches_scipy_relative_magnitude():
    rng = _rng()
    q0, q1 = _unit_quaternions(rng), _unit_quaternions(rng)
    expected = (Rotation.from_quat(q0).inv() * Rotation.from_quat(q1)).magnitude()
    np.testing.assert_allclose(quat_angle(q0, q1), expected, atol=1e-9)


def test_angle_range_and_zero_to_itself():
    rng = _rng()
    q0, q1 = _unit_quaternions(rng), _unit_quaternions(rng)
    a = quat_angle(q0, q1)
    assert a.shape == (N,)
    assert np.all((a >= 0.0) & (a <= np.pi))
    np.testing.assert_allclose(quat_angle(q0, q0), 0.0, atol=1e-7)
    np.testing.assert_allclose(quat_angle(q0, -q0), 0.0, atol=1e-7)


def test_angle_of_known_rotations():
    for angle in [0.0, 0.1, 1.0, np.pi / 2, 3.0, np.pi]:
        q = quat_exp(np.array([0.0, 0.0, angle / 2]))
        np.testing.assert_allclose(quat_angle(IDENTITY_QUATERNION, q), angle, atol=1e-12)


def test_angle_is_left_invariant():
    rng = _rng()
    g, q0, q1 = _unit_quaternions(rng), _unit_quaternions(rng), _unit_quaternions(rng)
    np.testing.assert_allclose(
        quat_angle(quat_multiply(g, q0), quat_multiply(g, q1)), quat_angle(q0, q1), atol=1e-9
    )


# --- slerp ---------------------------------------------------------------------------------


def test_slerp_endpoints():
    rng = _rng()
    q0, q1 = _unit_quaternions(rng), _unit_quaternions(rng)
    np.testing.assert_allclose(slerp(q0, q1, np.zeros(N)), q0, atol=ATOL)
    _assert_same_rotation(slerp(q0, q1, np.ones(N)), q1, 1e-9)


def test_slerp_scalar_t():
    rng = _rng()
    q0, q1 = _unit_quaternions(rng, 1)[0], _unit_quaternions(rng, 1)[0]
    assert slerp(q0, q1, 0.5).shape == (4,)
    _assert_same_rotation(slerp(q0, q1, 1.0)[None], q1[None], 1e-9)


def test_slerp_midpoint_is_half_the_angle():
    rng = _rng()
    q0, q1 = _unit_quaternions(rng), _unit_quaternions(rng)
    mid = slerp(q0, q1, np.full(N, 0.5))
    total = quat_angle(q0, q1)
    np.testing.assert_allclose(quat_angle(q0, mid), total / 2, atol=1e-9)
    np.testing.assert_allclose(quat_angle(mid, q1), total / 2, atol=1e-9)


def test_slerp_has_constant_angular_speed():
    rng = _rng()
    ts = np.linspace(0.0, 1.0, 21)
    for _ in range(50):
        q0, q1 = _unit_quaternions(rng, 2)
        path = slerp(q0, q1, ts)
        steps = quat_angle(path[:-1], path[1:])
        total = quat_angle(q0, q1)
        np.testing.assert_allclose(steps, total / (ts.size - 1), atol=1e-9)
        np.testing.assert_allclose(quat_angle(q0, path), ts * total, atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(path, axis=-1), 1.0, atol=1e-12)


def test_slerp_takes_the_shortest_arc():
    rng = _rng()
    q0, q1 = _unit_quaternions(rng), _unit_quaternions(rng)
    mid_plus = slerp(q0, q1, np.full(N, 0.5))
    mid_minus = slerp(q0, -q1, np.full(N, 0.5))
    _assert_same_rotation(mid_plus, mid_minus, 1e-9)


# --- sign continuity and averaging ---------------------------------------------------------


def _flipped_path(rng: np.random.Generator, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """A smooth rotation path, and the same path with every sample's sign random."""
    q0, q1 = _unit_quaternions(rng, 2)
    smooth = slerp(q0, q1, np.linspace(0.0, 1.0, n))
    return smooth, smooth * _random_signs(rng, n)


def test_smooth_sign_flips_makes_consecutive_dots_non_negative():
    rng = _rng()
    for _ in range(50):
        smooth, flipped = _flipped_path(rng)
        out = smooth_sign_flips(flipped)
        assert np.all(np.einsum("ij,ij->i", out[1:], out[:-1]) >= 0.0)
        # A continuous path comes back as itself, up to one global sign.
        np.testing.assert_allclose(out * np.sign(out[0] @ smooth[0]), smooth, atol=ATOL)
    random = _unit_quaternions(rng)
    out = smooth_sign_flips(random)
    assert np.all(np.einsum("ij,ij->i", out[1:], out[:-1]) >= 0.0)


def test_smooth_sign_flips_keeps_rotations():
    rng = _rng()
    q = _unit_quaternions(rng)
    out = smooth_sign_flips(q)
    sign = np.einsum("ij,ij->i", out, q)
    np.testing.assert_allclose(np.abs(sign), 1.0, atol=ATOL)
    np.testing.assert_allclose(out, sign[:, None] * q, atol=ATOL)
    np.testing.assert_allclose(out[0], q[0])


def test_smooth_sign_flips_does_not_modify_its_input():
    q = _unit_quaternions(_rng(), 10)
    q[1::2] *= -1.0
    before = q.copy()
    smooth_sign_flips(q)
    np.testing.assert_array_equal(q, before)


def test_mean_of_sign_flipped_copies_is_the_rotation():
    rng = _rng()
    for q in _unit_quaternions(rng, 200):
        copies = np.tile(q, (7, 1)) * _random_signs(rng, 7)
        mean = mean_quaternion(copies)
        assert mean[3] >= 0.0
        np.testing.assert_allclose(np.linalg.norm(mean), 1.0, atol=1e-12)
        np.testing.assert_allclose(quat_angle(mean, q), 0.0, atol=1e-7)


def test_mean_of_symmetric_spread_is_the_centre():
    rng = _rng()
    for centre in _unit_quaternions(rng, 100):
        offsets = rng.normal(scale=0.2, size=(5, 3))
        spread = np.concatenate([quat_exp(offsets), quat_exp(-offsets)])
        samples = quat_multiply(centre, spread) * _random_signs(rng, 10)
        np.testing.assert_allclose(quat_angle(mean_quaternion(samples), centre), 0.0, atol=1e-7)


def test_mean_is_invariant_to_a_common_rotation():
    rng = _rng()
    for _ in range(100):
        g = _unit_quaternions(rng, 1)[0]
        q = quat_exp(rng.normal(scale=0.3, size=(6, 3)))
        moved = mean_quaternion(quat_multiply(g, q))
        np.testing.assert_allclose(
            quat_angle(moved, quat_multiply(g, mean_quaternion(q))), 0.0, atol=1e-7
        )


# --- poses ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("frame_q", "pose_q"), [(True, True), (True, False), (False, True), (False, False)]
)
def test_compose_inverts_relative_to_3d(frame_q: bool, pose_q: bool):
    rng = _rng()
    for _ in range(200):
        a = _random_pose(rng, frame_q)
        b = _random_pose(rng, pose_q)
        _assert_pose_close(a.compose(b.relative_to(a)), b)
        _assert_pose_close(a.compose(b).relative_to(a), b)


def test_compose_inverts_relative_to_2d():
    rng = _rng()
    for _ in range(200):
        a = _random_pose(rng, orientation=False, dim=2)
        b = _random_pose(rng, orientation=False, dim=2)
        _assert_pose_close(a.compose(b.relative_to(a)), b)
        np.testing.assert_allclose(b.relative_to(a).position, b.position - a.position, atol=ATOL)


def test_compose_is_associative():
    rng = _rng()
    for _ in range(200):
        a, b, c = (_random_pose(rng) for _ in range(3))
        _assert_pose_close(a.compose(b).compose(c), a.compose(b.compose(c)))


def test_compose_matches_homogeneous_matrices():
    rng = _rng()

    def matrix(p: Pose) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = Rotation.from_quat(p.quaternion).as_matrix()
        m[:3, 3] = p.position
        return m

    for _ in range(200):
        a, b = _random_pose(rng), _random_pose(rng)
        np.testing.assert_allclose(matrix(a.compose(b)), matrix(a) @ matrix(b), atol=ATOL)


def test_pose_normalises_and_freezes():
    pose = Pose([1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 2.0])
    np.testing.assert_array_equal(pose.orientation, IDENTITY_QUATERNION)
    with pytest.raises(ValueError):
        pose.position[0] = 5.0
    assert Pose([1.0, 2.0]).dim == 2
    assert not Pose([1.0, 2.0]).has_orientation
    np.testing.assert_array_equal(Pose([1.0, 2.0]).quaternion, IDENTITY_QUATERNION)


def test_pose_array_round_trip():
    rng = _rng()
    for orientation in (True, False):
        pose = _random_pose(rng, orientation)
        _assert_pose_close(Pose.from_array(pose.as_array()), pose)
    flat = Pose([1.0, 2.0])
    _assert_pose_close(Pose.from_array(flat.as_array()), flat)


# --- pose distance -------------------------------------------------------------------------


def test_distance_zero_to_itself_and_symmetric():
    rng = _rng()
    for _ in range(200):
        a, b = _random_pose(rng), _random_pose(rng)
        assert pose_distance(a, a) == pytest.approx(0.0, abs=1e-7)
        assert pose_distance(a, b) == pytest.approx(pose_distance(b, a), abs=1e-12)
        assert pose_distance(a, b) > 0.0


def test_distance_triangle_inequality():
    rng = _rng()
    for rho in (0.0, DEFAULT_RHO, 1.0, 10.0):
        p = rng.uniform(-1.0, 1.0, (3, N, 3))
        q = np.stack([_unit_quaternions(rng) for _ in range(3)])
        ab = pose_distances(p[0], p[1], q[0], q[1], rho)
        bc = pose_distances(p[1], p[2], q[1], q[2], rho)
        ac = pose_distances(p[0], p[2], q[0], q[2], rho)
        assert np.all(ac <= ab + bc + 1e-9)


def test_distance_rho_weighting():
    rng = _rng()
    for _ in range(200):
        angle = rng.uniform(0.0, np.pi)
        rho = rng.uniform(0.0, 2.0)
        axis = rng.normal(size=3)
        base = _random_pose(rng)
        turn = quat_exp(0.5 * angle * axis / np.linalg.norm(axis))
        turned = Pose(base.position, quat_multiply(base.quaternion, turn))
        assert pose_distance(base, turned, rho) == pytest.approx(rho * angle, abs=1e-7)
    moved = Pose([0.3, 0.4, 0.0], quat_exp(np.array([0.0, 0.0, 0.5])))
    assert pose_distance(Pose([0.0, 0.0, 0.0], IDENTITY_QUATERNION), moved) == pytest.approx(
        np.sqrt(0.5**2 + (DEFAULT_RHO * 1.0) ** 2)
    )


def test_distance_ignores_rotation_without_orientation():
    rng = _rng()
    for _ in range(200):
        a, b = _random_pose(rng), _random_pose(rng)
        flat_a, flat_b = Pose(a.position), Pose(b.position)
        expected = np.linalg.norm(a.position - b.position)
        assert pose_distance(a, flat_b) == pytest.approx(expected)
        assert pose_distance(flat_a, b) == pytest.approx(expected)
        assert pose_distance(flat_a, flat_b) == pytest.approx(expected)
    a2, b2 = Pose([0.0, 0.0]), Pose([3.0, 4.0])
    assert pose_distance(a2, b2) == pytest.approx(5.0)


def test_distance_is_left_invariant():
    rng = _rng()
    for _ in range(200):
        g, a, b = (_random_pose(rng) for _ in range(3))
        assert pose_distance(g.compose(a), g.compose(b)) == pytest.approx(
            pose_distance(a, b), abs=1e-9
        )


def test_vectorised_distances_match_single():
    rng = _rng()
    poses = [(_random_pose(rng), _random_pose(rng)) for _ in range(50)]
    pa = np.array([a.position for a, _ in poses])
    pb = np.array([b.position for _, b in poses])
    qa = np.array([a.quaternion for a, _ in poses])
    qb = np.array([b.quaternion for _, b in poses])
    expected = [pose_distance(a, b, 0.3) for a, b in poses]
    np.testing.assert_allclose(pose_distances(pa, pb, qa, qb, 0.3), expected, atol=1e-12)
    # One pose against many broadcasts.
    np.testing.assert_allclose(
        pose_distances(pa[0], pb, qa[0], qb, 0.3),
        [pose_distance(poses[0][0], b, 0.3) for _, b in poses],
        atol=1e-12,
    )


# --- bad inputs ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("position", "orientation", "match"),
    [
        ([1.0, np.nan, 0.0], None, "pose position.*NaN"),
        ([1.0, np.inf, 0.0], None, "pose position.*NaN or Inf"),
        ([[1.0, 2.0, 3.0]], None, r"pose position.*shape"),
        ([], None, "pose position"),
        ("abc", None, "pose position.*numbers"),
        ([1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 0.0], "pose orientation.*zero norm"),
        ([1.0, 2.0, 3.0], [0.0, np.nan, 0.0, 1.0], "pose orientation.*NaN"),
        ([1.0, 2.0, 3.0], [0.0, 0.0, 1.0], r"pose orientation.*shape \(4\)"),
        ([1.0, 2.0, 3.0], [[0.0, 0.0, 0.0, 1.0]], r"pose orientation.*shape"),
        ([1.0, 2.0], [0.0, 0.0, 0.0, 1.0], "orientation needs a 3-D position"),
    ],
)
def test_bad_pose_raises(position: object, orientation: object, match: str):
    with pytest.raises(InvalidInputError, match=match):
        Pose(position, orientation)  # type: ignore[arg-type]


def test_bad_from_array_raises():
    with pytest.raises(InvalidInputError, match="pose"):
        Pose.from_array([1.0, 2.0, 3.0, 4.0, 5.0], dim=3)
    with pytest.raises(InvalidInputError, match=r"pose.*NaN"):
        Pose.from_array([1.0, np.nan, 3.0])


def test_compose_dimension_mismatch_raises():
    with pytest.raises(InvalidInputError, match="dimension mismatch"):
        Pose([0.0, 0.0, 0.0]).compose(Pose([1.0, 1.0]))
    with pytest.raises(InvalidInputError, match="dimension mismatch"):
        Pose([1.0, 1.0]).relative_to(Pose([0.0, 0.0, 0.0]))


@pytest.mark.parametrize(
    ("value", "match"),
    [
        ([0.0, 0.0, 0.0, 0.0], "goal orientation.*zero norm"),
        ([1e-12, 0.0, 0.0, 0.0], "goal orientation.*zero norm"),
        ([np.nan, 0.0, 0.0, 1.0], "goal orientation.*NaN"),
        ([np.inf, 0.0, 0.0, 1.0], "goal orientation.*NaN"),
        ([0.0, 0.0, 1.0], r"goal orientation.*shape \(\.\.\., 4\)"),
        ([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]], "goal orientation.*zero norm"),
    ],
)
def test_bad_quaternion_raises(value: list[float], match: str):
    with pytest.raises(InvalidInputError, match=match):
        normalize_quaternion(value, "goal orientation")


def test_bad_sequences_raise():
    with pytest.raises(InvalidInputError, match=r"quaternion sequence.*\(N, 4\)"):
        smooth_sign_flips([0.0, 0.0, 0.0, 1.0])
    with pytest.raises(InvalidInputError, match=r"quaternion sequence.*\(N, 4\)"):
        smooth_sign_flips(np.zeros((3, 3)))
    with pytest.raises(InvalidInputError, match="zero norm"):
        mean_quaternion([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]])
    with pytest.raises(InvalidInputError, match="NaN"):
        mean_quaternion([[0.0, 0.0, np.nan, 1.0]])


def test_distance_dimension_mismatch_raises():
    with pytest.raises(InvalidInputError, match="dimension"):
        pose_distance(Pose([0.0, 0.0, 0.0]), Pose([1.0, 1.0]))


@pytest.mark.parametrize("rho", [np.nan, -0.1, np.inf])
def test_distance_bad_rho_raises(rho: float):
    a = Pose([0.0, 0.0, 0.0], IDENTITY_QUATERNION)
    b = Pose([1.0, 0.0, 0.0], quat_exp(np.array([0.0, 0.0, 0.3])))
    with pytest.raises(InvalidInputError, match="rho"):
        pose_distance(a, b, rho)


def test_integrate_twist_moves_and_turns_by_the_twist() -> None:
    from lfdassist.spatial import integrate_twist

    rng = np.random.default_rng(3)
    for _ in range(100):
        q = rng.normal(size=4)
        pose = Pose(rng.normal(size=3), q)
        twist = rng.normal(size=6)
        moved = integrate_twist(pose, twist, 0.01)
        assert np.allclose(moved.position, pose.position + 0.01 * twist[:3])
        assert quat_angle(pose.orientation, moved.orientation) == pytest.approx(
            0.01 * np.linalg.norm(twist[3:])
        )
        rot = Rotation.from_rotvec(0.01 * twist[3:]) * Rotation.from_quat(pose.orientation)
        assert quat_angle(moved.orientation, rot.as_quat()) < 1e-12
    flat = integrate_twist(Pose([0.0, 1.0]), [2.0, -1.0], 0.5)
    assert np.allclose(flat.position, [1.0, 0.5]) and flat.orientation is None
