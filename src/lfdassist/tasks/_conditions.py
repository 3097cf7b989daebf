"""Physical conditions of the task: can the fingers close on the bottle, is it back home.

Both simulation backends use these functions, so that a subtask succeeds under exactly the
same conditions in either.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lfdassist._validation import clip_float
from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose
from lfdassist.tasks._axes import frame_axis
from lfdassist.tasks._layout import Bottle
from lfdassist.tasks._liquid import bottle_tilt

__all__ = ["TaskTolerances", "grasp_fits", "placed_on"]


@dataclass(frozen=True)
class TaskTolerances:
    """Tolerances of the task conditions.

    Parameters
    ----------
    grasp_radial : float
        Largest distance, m, of the end-effector origin (between the finger pads) from
        the bottle's axis for the fingers to close on the bottle (default 0.02).
    grasp_low, grasp_high : float
        Range of heights along the bottle, as fractions of its height, where it can be
        grasped (default 0.2-0.8).
    grasp_angle : float
        Largest deviation, rad, of the finger closing direction from the plane
        perpendicular to the bottle's axis (default 30 degrees).
    release_margin : float
        Opening beyond the bottle's diameter, m, at which the fingers let go (0.01).
    place_distance : float
        Largest horizontal distance, m, of the released bottle from its original spot
        (default 0.03).
    upright : float
        Largest tilt, rad, of the released bottle (default 10 degrees).
    resting_height : float
        Largest height of the bottle's base above the table, m, for it to stand on the
        table (default 0.005).
    """

    grasp_radial: float = 0.02
    grasp_low: float = 0.2
    grasp_high: float = 0.8
    grasp_angle: float = float(np.deg2rad(30.0))
    release_margin: float = 0.01
    place_distance: float = 0.03
    upright: float = float(np.deg2rad(10.0))
    resting_height: float = 0.005

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if not (np.isfinite(value) and value >= 0):
                raise InvalidInputError(f"task tolerance {name}: expected >= 0, got {value}")
        if not self.grasp_low < self.grasp_high:
            raise InvalidInputError("task tolerances: expected grasp_low < grasp_high")


def grasp_fits(ee: Pose, bottle_pose: Pose, bottle: Bottle, tol: TaskTolerances) -> bool:
    """Whether closing the fingers now would close them on the bottle.

    Parameters
    ----------
    ee : Pose
        End-effector pose (origin between the finger pads, x = closing direction).
    bottle_pose : Pose
        Pose of the bottle's frame.
    bottle : Bottle
        Its size.
    tol : TaskTolerances

    Returns
    -------
    bool
    """
    axis = frame_axis(bottle_pose.quaternion, 2)
    rel = ee.position - bottle_pose.position
    along = float(rel @ axis)
    off_axis = rel - along * axis
    # What numpy.linalg.norm computes for a vector: the root of its dot product.
    radial = math.sqrt(off_axis.dot(off_axis))
    closing = frame_axis(ee.quaternion, 0)
    off_plane = math.asin(clip_float(abs(float(closing @ axis)), 0.0, 1.0))
    return (
        radial <= tol.grasp_radial
        and tol.grasp_low * bottle.height <= along <= tol.grasp_high * bottle.height
        and off_plane <= tol.grasp_angle
    )


def placed_on(bottle_pose: Pose, spot: Pose, tol: TaskTolerances) -> bool:
    """Whether the bottle stands upright on the table within tolerance of ``spot``."""
    offset = bottle_pose.position[:2] - spot.position[:2]
    horizontal = math.sqrt(offset.dot(offset))
    return (
        horizontal <= tol.place_distance
        and abs(float(bottle_pose.position[2])) <= tol.resting_height
        and bottle_tilt(bottle_pose) <= tol.upright
    )
