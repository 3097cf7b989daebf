"""What a simulated user wants in the current subtask."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from lfdassist.spatial import Pose

__all__ = ["GripperAction", "UserTask"]

GripperAction = Literal["close", "open"]


@dataclass(frozen=True, eq=False)
class UserTask:
    """The user's intention for one subtask.

    Parameters
    ----------
    target : Pose
        End-effector pose the user drives to (its orientation matters when given).
    gripper : {"close", "open"} or None, optional
        Finger action once the pose is reached (grasp, release), if any.
    name : str, optional
        Name of the intended goal, for logs.
    position_tolerance, angle_tolerance : float, optional
        Tolerances of this step (m, rad), for steps that need more precision than the
        user's own (a grasp, a placement); default the user's.
    upright_axis : numpy.ndarray, shape (3,), optional
        Axis of a carried bottle with liquid, in the hand frame. While the bottle's tilt
        from vertical exceeds ``angle_tolerance``, the user turns it back before going on
        translating, wherever the hand is (people watch a full bottle on the way).
    """

    target: Pose
    gripper: GripperAction | None = None
    name: str = ""
    position_tolerance: float | None = None
    angle_tolerance: float | None = None
    upright_axis: np.ndarray | None = None
