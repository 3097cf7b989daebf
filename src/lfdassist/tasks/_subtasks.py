"""The three subtasks in sequence and their candidate goals (DESIGN §8).

1. ``reach``: reach and grasp the bottle. Candidates: ``bottle``, ``cup``, ``bowl``.
2. ``pour``: pour into the bowl. Candidates: ``cup``, ``bowl``.
3. ``return``: put the bottle back where it stood and let go. Candidates: ``bottle_spot``
   (the original spot) and the layout's free spots ``free_spot_1``, ``free_spot_2``, ...

Candidate goal poses are object frames (base centre on the table, z up); the spots are
the bottle's frame standing there. Skills apply their object-relative offsets to them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from lfdassist.assist import Goal
from lfdassist.spatial import Pose
from lfdassist.tasks._layout import SceneLayout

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
        return tuple(Goal(n, objects[n]) for n in ("bottle", "cup", "bowl"))
    if subtask.name == "pour":
        return tuple(Goal(n, objects[n]) for n in ("cup", "bowl"))
    return layout.spot_goals
