"""What an operator plans to do in each subtask, as steps for the user models.

A person asked to grasp the bottle goes above and behind it, then to the grasp, then
closes the fingers; asked to pour, lifts the bottle, carries it upright over the
container, moves to where the stream will land in it and tilts; asked to put it back,
turns it upright, carries it over the spot, lowers it and opens the fingers. The poses are
those of :mod:`lfdassist.tasks` (the same the scripted operator uses).
"""

from __future__ import annotations

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose, quat_conjugate, quat_rotate
from lfdassist.tasks import (
    SceneLayout,
    grasp_pose,
    over_container_pose,
    place_pose,
    pour_pose,
    pregrasp_pose,
)
from lfdassist.users._task import UserTask

__all__ = ["CARRY_TILT", "LIFT_HEIGHT", "VIA_TOLERANCE", "subtask_plan"]

LIFT_HEIGHT = 0.25
"""Height the hand lifts the grasped bottle to before carrying it, m."""

VIA_TOLERANCE = 0.04
"""How close an operator passes a via point (above the bottle, over the container), m.

People treat intermediate points loosely: they head on to the goal once near them, and
their orientation there does not matter.
"""


CARRY_TILT = 0.5
"""How far an operator lets a carried bottle tilt before turning it back upright, rad."""


def _via(
    pose: Pose, goal: str, angle: float = np.pi, upright: np.ndarray | None = None
) -> UserTask:
    return UserTask(
        pose,
        name=goal,
        position_tolerance=VIA_TOLERANCE,
        angle_tolerance=angle,
        upright_axis=upright,
    )


def subtask_plan(
    subtask: str,
    goal: str,
    goal_pose: Pose,
    hand: Pose,
    layout: SceneLayout,
    hand_in_bottle: Pose | None = None,
) -> list[UserTask]:
    """Steps of a subtask towards one goal.

    Parameters
    ----------
    subtask : {"reach", "pour", "return"}
    goal : str
        Name of the goal (``bottle``; ``bowl`` or ``cup``; a spot name).
    goal_pose : Pose
        The goal object's (or spot's) pose.
    hand : Pose
        The hand's pose now.
    layout : SceneLayout
        Sizes of the objects.
    hand_in_bottle : Pose, optional
        The grasp (hand pose in the bottle frame); needed to pour and to return.

    Returns
    -------
    list of UserTask
    """
    if subtask == "reach":
        grasp = grasp_pose(layout, goal_pose.position[:2])
        return [
            _via(pregrasp_pose(grasp), goal),
            UserTask(grasp, "close", goal, position_tolerance=0.008, angle_tolerance=0.15),
        ]
    if hand_in_bottle is None:
        raise InvalidInputError(f"plan: the {subtask!r} subtask needs the grasp (hand in bottle)")
    # The bottle's axis in the hand frame: the user keeps it upright while carrying.
    axis = quat_rotate(quat_conjugate(hand_in_bottle.quaternion), np.array([0.0, 0.0, 1.0]))
    if subtask == "pour":
        containers = {"bowl": layout.bowl, "cup": layout.cup}
        if goal not in containers:
            raise InvalidInputError(f"plan: cannot pour into {goal!r}; expected bowl or cup")
        box = containers[goal]
        lifted = Pose([hand.position[0], hand.position[1], LIFT_HEIGHT], hand.quaternion)
        return [
            _via(lifted, goal, CARRY_TILT, axis),
            _via(over_container_pose(layout, hand_in_bottle, box), goal, CARRY_TILT, axis),
            UserTask(pour_pose(layout, hand_in_bottle, box), name=goal, position_tolerance=0.01),
        ]
    if subtask == "return":
        above = place_pose(goal_pose, hand_in_bottle, 0.06)
        return [
            UserTask(Pose(hand.position, above.quaternion), name=goal, position_tolerance=0.05),
            _via(above, goal, CARRY_TILT, axis),
            UserTask(
                place_pose(goal_pose, hand_in_bottle, 0.003),
                "open",
                goal,
                position_tolerance=0.006,
                angle_tolerance=0.1,
            ),
        ]
    raise InvalidInputError(f"plan: unknown subtask {subtask!r}; expected reach, pour or return")
