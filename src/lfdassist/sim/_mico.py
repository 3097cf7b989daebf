"""The Kinova Mico m1n6s200: Kinova's published kinematics, limits and the home posture.

Two published descriptions of the same arm are kept side by side, so that each checks the
other (``tests/test_sim_kinematics.py``):

- the classic Denavit-Hartenberg table of Kinova's "DH parameters of Mico" document
  (v1.0.1, 2013): lengths ``D1 = 0.2755``, ``D2 = 0.29``, ``D3 = 0.1233``,
  ``D4 = D5 = 0.0741``, ``D6 = 0.160``, ``e2 = 0.0070`` m and the 60 degree wrist bends
  (``aa = 30`` degrees);
- the joint origins of the m1n6s200 URDF of ``kinova-ros`` (``kinova_description``), from
  which the MuJoCo model ``assets/m1n6s200.xml`` is written.

Joint angles everywhere in :mod:`lfdassist.sim` are Kinova's *physical* angles, the ones
that the kinova-ros driver reports (and that the URDF uses). Kinova's DH angles follow
from them by :func:`dh_angles` (the mapping of Kinova's DH document:
``q_dh = (-q1, q2 - 90, q3 + 90, q4, q5 - 180, q6 + 90)`` degrees).

The base frame is the URDF ``m1n6s200_link_base`` frame: origin at the centre of the
base's bottom face, z up; in the lfdassist scene x points from the robot towards the
table's objects. The end-effector frame is the URDF ``m1n6s200_end_effector``: 0.16 m
beyond the wrist along the hand, z = approach direction (out of the palm), x = the
direction in which the two fingers close.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "D1",
    "D2",
    "D3",
    "D4",
    "D5",
    "D6",
    "DH_TABLE",
    "E2",
    "HOME_JOINTS",
    "JOINT_LOWER",
    "JOINT_NAMES",
    "JOINT_SPEED_LIMITS",
    "JOINT_UPPER",
    "WRIST_ANGLE",
    "dh_angles",
]

D1 = 0.2755
"""Base to shoulder, m."""
D2 = 0.29
"""Upper arm length, m."""
D3 = 0.1233
"""Forearm length, m."""
D4 = 0.0741
"""First wrist length, m."""
D5 = 0.0741
"""Second wrist length, m."""
D6 = 0.160
"""Wrist centre to the end-effector frame, m."""
E2 = 0.0070
"""Elbow offset, m."""
WRIST_ANGLE = np.deg2rad(60.0)
"""Bend between consecutive wrist axes, rad (``2 * aa`` in Kinova's document)."""

_AA = WRIST_ANGLE / 2.0
_S = np.sin(_AA) / np.sin(2.0 * _AA)
_D4B = D3 + _S * D4
_D5B = _S * D4 + _S * D5
_D6B = _S * D5 + D6

DH_TABLE = np.array(
    [
        # d, a, alpha (classic DH: Rz(theta) Tz(d) Tx(a) Rx(alpha))
        [D1, 0.0, np.pi / 2],
        [0.0, D2, np.pi],
        [-E2, 0.0, np.pi / 2],
        [-_D4B, 0.0, WRIST_ANGLE],
        [-_D5B, 0.0, WRIST_ANGLE],
        [-_D6B, 0.0, np.pi],
    ]
)
"""Kinova's classic DH table of the m1n6s200, shape (6, 3): ``d`` (m), ``a`` (m), ``alpha``
(rad) per joint; ``theta`` is the DH joint angle."""

_DH_SIGN = np.array([-1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
_DH_OFFSET = np.deg2rad([0.0, -90.0, 90.0, 0.0, -180.0, 90.0])

JOINT_NAMES = tuple(f"joint_{i}" for i in range(1, 7))
"""Names of the six arm joints in the MuJoCo model."""

JOINT_LOWER = np.array([-np.inf, np.deg2rad(50.0), np.deg2rad(35.0), -np.inf, -np.inf, -np.inf])
"""Lower joint limits, rad (physical angles); joints 1, 4, 5, 6 turn without limit."""
JOINT_UPPER = np.array([np.inf, np.deg2rad(310.0), np.deg2rad(325.0), np.inf, np.inf, np.inf])
"""Upper joint limits, rad (the URDF's 310 and 325 degrees for joints 2 and 3)."""

JOINT_SPEED_LIMITS = np.deg2rad([36.0, 36.0, 36.0, 48.0, 48.0, 48.0])
"""Joint speed limits, rad/s: Kinova's 36 deg/s for the large actuators (joints 1-3) and
48 deg/s for the small ones (joints 4-6), as in the kinova-ros URDFs that carry them (the
m1n6s200 URDF has only a placeholder)."""

HOME_JOINTS = np.array([2.8699852, 3.46700029, 1.14562214, -0.14486679, -0.91980136, 0.52285972])
"""Home posture, rad (physical angles): the hand at ``(0.45, 0, 0.40)`` m, pointing along
+x (approach), fingers closing along +y, well inside the joint limits. Found by inverse
kinematics; ``tests/test_sim_kinematics.py`` checks the pose."""


def dh_angles(joints: np.ndarray) -> np.ndarray:
    """Kinova's DH joint angles of physical joint angles.

    Parameters
    ----------
    joints : numpy.ndarray, shape (..., 6)
        Physical joint angles, rad.

    Returns
    -------
    numpy.ndarray, shape (..., 6)
        DH angles ``theta``, rad.
    """
    return _DH_SIGN * np.asarray(joints, dtype=float) + _DH_OFFSET
