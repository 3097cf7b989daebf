"""The Mico model: MuJoCo forward kinematics against Kinova's DH table, Jacobian, home."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from lfdassist.sim import HOME_JOINTS, JOINT_LOWER, JOINT_UPPER, dh_forward, dh_jacobian
from lfdassist.sim._mico import JOINT_NAMES
from lfdassist.sim._scene import scene_xml
from lfdassist.tasks import paper_layout


def _random_joints(rng: np.random.Generator, n: int) -> np.ndarray:
    lo = np.where(np.isfinite(JOINT_LOWER), JOINT_LOWER, -np.pi)
    hi = np.where(np.isfinite(JOINT_UPPER), JOINT_UPPER, np.pi)
    return rng.uniform(lo, hi, (n, 6))


@pytest.fixture(scope="module")
def model() -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = mujoco.MjModel.from_xml_string(scene_xml(paper_layout()))
    return m, mujoco.MjData(m)


def _site_pose(m: mujoco.MjModel, d: mujoco.MjData, q: np.ndarray) -> np.ndarray:
    d.qpos[[int(m.joint(n).qposadr[0]) for n in JOINT_NAMES]] = q
    mujoco.mj_kinematics(m, d)
    site = m.site("end_effector").id
    frame = np.eye(4)
    frame[:3, :3] = d.site_xmat[site].reshape(3, 3)
    frame[:3, 3] = d.site_xpos[site]
    return frame


def test_mujoco_forward_kinematics_matches_kinova_dh(model) -> None:  # type: ignore[no-untyped-def]
    m, d = model
    rng = np.random.default_rng(0)
    pos_err, rot_err = [], []
    for q in _random_joints(rng, 500):
        mj = _site_pose(m, d, q)
        dh = dh_forward(q)
        pos_err.append(np.linalg.norm(mj[:3, 3] - dh[:3, 3]))
        cos = (np.trace(mj[:3, :3].T @ dh[:3, :3]) - 1.0) / 2.0
        rot_err.append(np.arccos(np.clip(cos, -1.0, 1.0)))
    # The URDF joint origins and the DH table differ by 0.2 mm (D3: 0.1231 vs 0.1233 m).
    assert max(pos_err) < 1e-3
    assert max(pos_err) < 4e-4
    assert np.rad2deg(max(rot_err)) < 0.01


def test_dh_jacobian_matches_finite_differences() -> None:
    rng = np.random.default_rng(1)
    h = 1e-6
    for q in _random_joints(rng, 20):
        jac = dh_jacobian(q)
        f0 = dh_forward(q)
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            f1 = dh_forward(q + dq)
            v = (f1[:3, 3] - f0[:3, 3]) / h
            skew = (f1[:3, :3] @ f0[:3, :3].T - np.eye(3)) / h
            w = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
            np.testing.assert_allclose(jac[:3, i], v, atol=1e-5)
            np.testing.assert_allclose(jac[3:, i], w, atol=1e-5)


def test_home_posture_is_the_documented_pose_inside_the_limits() -> None:
    frame = dh_forward(HOME_JOINTS)
    np.testing.assert_allclose(frame[:3, 3], [0.45, 0.0, 0.40], atol=1e-6)
    # approach (z) along +x, fingers closing (x) along +y
    np.testing.assert_allclose(frame[:3, 2], [1.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(frame[:3, 0], [0.0, 1.0, 0.0], atol=1e-6)
    assert np.all(HOME_JOINTS > JOINT_LOWER + 0.3)
    assert np.all(HOME_JOINTS < JOINT_UPPER - 0.3)
