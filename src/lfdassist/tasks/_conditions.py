"""The tolerances of the task's conditions, and whether the fingers can close on the bottle.

The conditions themselves are the task's kernels (:mod:`lfdassist.tasks.kernels`), which
both simulation backends run, so that a subtask succeeds under exactly the same
conditions in either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose
from lfdassist.tasks._layout import Bottle
from lfdassist.tasks._liquid import pose_array

__all__ = ["TaskTolerances", "condition_params", "grasp_fits"]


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

    :func:`lfdassist.tasks.kernels.grasp_fits`: the end-effector origin within
    ``tol.grasp_radial`` of the bottle's axis, between ``tol.grasp_low`` and
    ``tol.grasp_high`` of its height along it, the closing direction within
    ``tol.grasp_angle`` of the plane perpendicular to the axis.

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
    from lfdassist.tasks import _kernels

    params = condition_params(bottle, tol)
    return bool(_kernels.grasp_fits(params, pose_array(ee), pose_array(bottle_pose)))


def condition_params(bottle: Bottle, tolerances: TaskTolerances) -> np.ndarray:
    """A ``TASK_PARAMS`` record of the bottle and the tolerances, the rest zero.

    Enough for the kernels ``grasp_fits``, ``grasp_stop``, ``update_grasp`` and
    ``placed_on`` (with the bottle's own spot as home).

    Returns
    -------
    numpy.ndarray, shape (1,), dtype TASK_PARAMS
    """
    from lfdassist.tasks import _kernels

    params = np.zeros(1, _kernels.TASK_PARAMS)
    p = params[0]
    p["radius"], p["height"], p["liquid"] = bottle.radius, bottle.height, bottle.liquid
    p["home"] = bottle.pose.as_array()
    for name in (
        "grasp_radial",
        "grasp_low",
        "grasp_high",
        "grasp_angle",
        "release_margin",
        "place_distance",
        "upright",
        "resting_height",
    ):
        p[name] = getattr(tolerances, name)
    return params
