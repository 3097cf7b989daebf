"""Forward kinematics and the geometric Jacobian of the Mico from Kinova's DH table.

Pure numpy; the MuJoCo model is checked against it, and the kinematic backend's renderer
uses it to pose the arm.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfdassist._validation import finite_array
from lfdassist.sim._mico import DH_TABLE, dh_angles

__all__ = ["dh_forward", "dh_jacobian", "dh_transforms"]


def dh_transforms(joints: npt.ArrayLike) -> np.ndarray:
    """Frames of the DH chain, base frame.

    Parameters
    ----------
    joints : array-like, shape (6,)
        Physical joint angles, rad.

    Returns
    -------
    numpy.ndarray, shape (7, 4, 4)
        Homogeneous transforms of frames 0 (base) to 6 (end effector).
    """
    q = dh_angles(finite_array(joints, "joint angles", (6,)))
    frames = np.empty((7, 4, 4))
    frames[0] = np.eye(4)
    for i, ((d, a, alpha), theta) in enumerate(zip(DH_TABLE, q, strict=True)):
        ct, st = np.cos(theta), np.sin(theta)
        ca, sa = np.cos(alpha), np.sin(alpha)
        link = np.array(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0.0, sa, ca, d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        frames[i + 1] = frames[i] @ link
    return frames


def dh_forward(joints: npt.ArrayLike) -> np.ndarray:
    """End-effector pose of physical joint angles.

    The DH end-effector frame coincides with the URDF ``end_effector`` frame (z = approach,
    x = finger closing direction).

    Parameters
    ----------
    joints : array-like, shape (6,)
        Physical joint angles, rad.

    Returns
    -------
    numpy.ndarray, shape (4, 4)
        Homogeneous transform of the end-effector frame in the base frame (m).
    """
    return dh_transforms(joints)[-1]


def dh_jacobian(joints: npt.ArrayLike) -> np.ndarray:
    """Geometric Jacobian at the end-effector origin, base frame.

    Parameters
    ----------
    joints : array-like, shape (6,)
        Physical joint angles, rad.

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        Rows ``(vx, vy, vz, wx, wy, wz)`` per unit physical joint velocity (m/s and rad/s
        per rad/s). Column 0 is negated with respect to the DH joint, whose sense is
        opposite to the physical joint 1.
    """
    frames = dh_transforms(joints)
    tip = frames[-1][:3, 3]
    jac = np.empty((6, 6))
    for i in range(6):
        axis = frames[i][:3, 2]
        jac[:3, i] = np.cross(axis, tip - frames[i][:3, 3])
        jac[3:, i] = axis
    jac[:, 0] *= -1.0
    return jac
