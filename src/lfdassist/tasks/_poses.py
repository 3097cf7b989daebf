"""Hand poses of the task: how the hand holds, carries, tilts and places the bottle.

The end-effector frame is the one of :mod:`lfdassist.sim`: origin between the finger pads,
z the approach direction, x the finger closing direction. The bottle is grasped from the
side, the hand horizontal and pointing away from the robot's base, at half the bottle's
height; it is carried upright and poured by rolling the hand about its approach axis.
The scripted operator, the simulated users and the demonstrator all plan with these
poses, so every operator of the task aims at the same hand poses.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfdassist.spatial import Pose, quat_conjugate, quat_exp, quat_multiply, quat_rotate
from lfdassist.tasks._layout import Container, SceneLayout
from lfdassist.tasks._liquid import PourModel

__all__ = [
    "POUR_TILT",
    "carry_height",
    "goal_frame",
    "grasp_pose",
    "hand_orientation",
    "mouth_in_hand",
    "over_container_pose",
    "place_pose",
    "pour_pose",
    "pregrasp_pose",
    "tilted_orientation",
]

POUR_TILT = float(np.deg2rad(115.0))
"""Roll of the hand, rad, at which the operators pour."""

_UP = np.array([0.0, 0.0, 1.0])


def hand_orientation(xy: npt.ArrayLike) -> np.ndarray:
    """Hand horizontal and pointing away from the base towards ``xy``, shape (4,).

    z (approach) radial, x (finger closing) horizontal and tangential, y up.
    """
    xy = np.asarray(xy, dtype=float)
    yaw = float(np.arctan2(xy[1], xy[0]))
    base = np.array([0.5, 0.5, 0.5, 0.5])  # z_ee = +x, x_ee = +y, y_ee = +z
    return quat_multiply(quat_exp(np.array([0.0, 0.0, 0.5 * yaw])), base)


def goal_frame(position: npt.ArrayLike) -> Pose:
    """Frame of a round object (or spot) as a goal: at ``position``, z up, x radial.

    Parameters
    ----------
    position : array-like, shape (3,)
        The object's base centre, m.

    Returns
    -------
    Pose
        Rotated about z by the azimuth of ``position`` seen from the robot's base.
    """
    p = np.asarray(position, dtype=float)
    yaw = float(np.arctan2(p[1], p[0]))
    return Pose(p, quat_exp(np.array([0.0, 0.0, 0.5 * yaw])))


def grasp_pose(layout: SceneLayout, xy: npt.ArrayLike) -> Pose:
    """Hand pose that grasps a bottle standing at ``xy`` (m) at half its height."""
    xy = np.asarray(xy, dtype=float)
    return Pose([xy[0], xy[1], 0.5 * layout.bottle.height], hand_orientation(xy))


def pregrasp_pose(grasp: Pose, back: float = 0.05, up: float = 0.10) -> Pose:
    """The pose ``back`` m behind and ``up`` m above a grasp, same orientation."""
    approach = quat_rotate(grasp.quaternion, _UP)
    return Pose(grasp.position - back * approach + up * _UP, grasp.quaternion)


def mouth_in_hand(layout: SceneLayout, hand_in_bottle: Pose) -> np.ndarray:
    """The bottle's mouth in the hand frame, m, for a grasp ``hand_in_bottle``."""
    inv = quat_conjugate(hand_in_bottle.quaternion)
    mouth = np.array([0.0, 0.0, layout.bottle.height])
    return quat_rotate(inv, mouth - hand_in_bottle.position)


def tilted_orientation(container: Container, tilt: float = POUR_TILT) -> np.ndarray:
    """Hand orientation pouring into ``container``: carried towards it, rolled by ``tilt``."""
    carry = hand_orientation(container.xy)
    axis = quat_rotate(carry, _UP)
    return quat_multiply(quat_exp(0.5 * tilt * axis), carry)


def _mouth_target(
    layout: SceneLayout, hand_in_bottle: Pose, hand_q: np.ndarray, container: Container
) -> np.ndarray:
    """Mouth position, 10 cm above the rim, whose stream at ``hand_q`` hits the centre."""
    height = container.height + 0.10
    bottle_q = quat_multiply(hand_q, quat_conjugate(hand_in_bottle.quaternion))
    axis = quat_rotate(bottle_q, _UP)
    drop = height - container.height
    start = Pose(np.array([0.0, 0.0, drop]) - layout.bottle.height * axis, bottle_q)
    landing = PourModel().landing(start, layout.bottle.height, {})
    shift = landing.point[:2] - landing.mouth[:2]
    return np.array([container.xy[0] - shift[0], container.xy[1] - shift[1], height])


def carry_height(layout: SceneLayout, container: Container) -> float:
    """Height of the mouth that clears ``container`` with the bottle upright, m."""
    return container.height + layout.bottle.height + 0.03


def over_container_pose(layout: SceneLayout, hand_in_bottle: Pose, container: Container) -> Pose:
    """Hand pose with the upright bottle's mouth above the pouring point of ``container``."""
    carry = hand_orientation(container.xy)
    mouth_ee = mouth_in_hand(layout, hand_in_bottle)
    tilted = tilted_orientation(container)
    mouth = _mouth_target(layout, hand_in_bottle, tilted, container)
    above = np.array([mouth[0], mouth[1], carry_height(layout, container)])
    return Pose(above - quat_rotate(carry, mouth_ee), carry)


def pour_pose(
    layout: SceneLayout, hand_in_bottle: Pose, container: Container, tilt: float = POUR_TILT
) -> Pose:
    """Hand pose pouring into ``container``: the stream lands in its centre."""
    hand_q = tilted_orientation(container, tilt)
    mouth = _mouth_target(layout, hand_in_bottle, hand_q, container)
    return Pose(mouth - quat_rotate(hand_q, mouth_in_hand(layout, hand_in_bottle)), hand_q)


def place_pose(spot: Pose, hand_in_bottle: Pose, lift: float = 0.003) -> Pose:
    """Hand pose that holds the bottle upright ``lift`` m above ``spot``."""
    return Pose(spot.position + [0.0, 0.0, lift], spot.quaternion).compose(hand_in_bottle)
