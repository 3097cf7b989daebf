"""The three subtasks in sequence and their candidate goals.

1. ``reach``: reach and grasp the bottle. Candidates: ``bottle``, ``cup``, ``bowl``.
2. ``pour``: pour into the bowl. Candidates: ``cup``, ``bowl``.
3. ``return``: put the bottle back where it stood and let go. Candidates: ``bottle_spot``
   (the original spot) and the layout's free spots ``free_spot_1``, ``free_spot_2``, ...

Candidate goal poses are *goal frames* (:func:`lfdassist.tasks.goal_frame`): the origin
at the object's base centre on the table (for a spot, where the bottle's base stands),
z up, x pointing horizontally away from the robot's base. The objects are round, so
their own yaw says nothing about how a hand approaches them; the radial frame does, and a
skill's goal stored in it (a grasp from the side facing the robot, a pour, a placement)
carries over to any object anywhere on the table. Skills apply their object-relative
offsets to these frames.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from lfdassist.goals import Goal
from lfdassist.spatial import Pose
from lfdassist.tasks._layout import SceneLayout
from lfdassist.tasks._poses import goal_frame

__all__ = ["SUBTASKS", "Subtask", "candidate_goals"]


@dataclass(frozen=True)
class Subtask:
    """One step of the task.

    Attributes
    ----------
    index : int
        0, 1 or 2.
    name : str
        ``"reach"``, ``"pour"`` or ``"return"``.
    intended : str
        The name of the goal the user is asked to go for.
    """

    index: int
    name: str
    intended: str


SUBTASKS = (
    Subtask(0, "reach", "bottle"),
    Subtask(1, "pour", "bowl"),
    Subtask(2, "return", "bottle_spot"),
)
"""The task's subtasks in order."""


def candidate_goals(
    subtask: Subtask, objects: Mapping[str, Pose], layout: SceneLayout
) -> tuple[Goal, ...]:
    """Candidate goals of ``subtask``.

    Parameters
    ----------
    subtask : Subtask
    objects : mapping of str to Pose
        Current poses of ``bottle``, ``cup`` and ``bowl``.
    layout : SceneLayout
        For the spots of the return subtask.

    Returns
    -------
    tuple of Goal
    """
    if subtask.name == "reach":
        names: tuple[str, ...] = ("bottle", "cup", "bowl")
    elif subtask.name == "pour":
        names = ("cup", "bowl")
    else:
        return tuple(Goal(g.name, goal_frame(g.pose.position)) for g in layout.spot_goals)
    return tuple(Goal(n, goal_frame(objects[n].position)) for n in names)
