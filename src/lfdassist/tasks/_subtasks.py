"""A task's subtasks: their goals, candidate goals, conditions and the operators' plans.

A :class:`Subtask` is one entry of a task definition's ``[[subtasks]]``
(:mod:`lfdassist.tasks._definition`); the pouring task's three
(:data:`lfdassist.tasks.SUBTASKS`) are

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
from dataclasses import dataclass, field
from typing import Literal

from lfdassist.goals import Goal
from lfdassist.spatial import Pose
from lfdassist.tasks._codes import CONDITIONS, FAILURES, MAX_SUBTASKS
from lfdassist.tasks._layout import SceneLayout
from lfdassist.tasks._poses import goal_frame

__all__ = [
    "CONDITIONS",
    "CONTAINER_POSES",
    "FAILURES",
    "GOAL_POSES",
    "GRIPS",
    "HELD_POSES",
    "MAX_SUBTASKS",
    "STEP_POSES",
    "PlanStep",
    "Subtask",
    "candidate_goals",
]

GOAL_POSES = ("pregrasp", "grasp", "over_container", "pour", "place")
"""The hand poses a subtask's goal can be (:mod:`lfdassist.tasks._poses`): above and
behind a grasp, the grasp of the bottle, the upright bottle over a container, pouring
into a container, the bottle standing on a spot."""

STEP_POSES = (*GOAL_POSES, "lift")
"""The hand poses of a plan step: those of the goal and ``lift`` (the hand where it is,
raised or lowered to a height)."""

HELD_POSES = ("over_container", "pour", "place")
"""The poses of the held bottle: they need the grasp (a subtask that grasps comes first)."""

CONTAINER_POSES = ("over_container", "pour")
"""The poses relative to a container: their subtask's candidates are containers."""

GRIPS = ("close", "open")
"""Finger actions at the end of a step."""

Grip = Literal["close", "open"]


@dataclass(frozen=True)
class PlanStep:
    """One step of an operator's plan: a hand pose, its tolerances and a finger action.

    Parameters
    ----------
    pose : str
        One of :data:`STEP_POSES`.
    grip : {"close", "open"} or None
        Finger action once the pose is reached.
    position_tolerance, angle_tolerance : float or None
        How close the operator must come (m, rad); None: the operator's own.
    upright : bool
        Keep the held bottle upright (within ``angle_tolerance``) on the way.
    keep_position : bool
        Stay where the hand is and take only the pose's orientation (turn in place).
    height : float or None
        ``lift``: height of the hand above the table, m.
    back, up : float or None
        ``pregrasp``: how far behind and above the grasp, m (default 0.05, 0.10).
    lift : float or None
        ``place``: height of the bottle's base above the spot, m (default 0.003).
    """

    pose: str
    grip: Grip | None = None
    position_tolerance: float | None = None
    angle_tolerance: float | None = None
    upright: bool = False
    keep_position: bool = False
    height: float | None = None
    back: float | None = None
    up: float | None = None
    lift: float | None = None


@dataclass(frozen=True)
class Subtask:
    """One step of the task.

    Attributes
    ----------
    index : int
        Position in the task, from 0.
    name : str
        E.g. ``"reach"``, ``"pour"`` or ``"return"``.
    intended : str
        The name of the goal the user is asked to go for.
    candidates : tuple of str
        The objects competing as goals, in order (the roles of the definition expanded).
    spots : bool
        Whether the layout's spots (the bottle's own, then the free ones) are candidates
        too, after the objects.
    success : str
        One of :data:`CONDITIONS`.
    failures : tuple of str
        Some of :data:`FAILURES`.
    plan : tuple of PlanStep
        The operators' steps: the via points, then the goal (whose ``pose`` is one of
        :data:`GOAL_POSES`).
    """

    index: int
    name: str
    intended: str
    candidates: tuple[str, ...] = field(repr=False)
    spots: bool = field(repr=False)
    success: str = field(repr=False)
    failures: tuple[str, ...] = field(repr=False)
    plan: tuple[PlanStep, ...] = field(repr=False)

    @property
    def goal_step(self) -> PlanStep:
        """The last step of the plan: the hand pose and finger action at the goal."""
        return self.plan[-1]


def candidate_goals(
    subtask: Subtask, objects: Mapping[str, Pose], layout: SceneLayout
) -> tuple[Goal, ...]:
    """Candidate goals of ``subtask``: its objects, then the layout's spots if it has them.

    Parameters
    ----------
    subtask : Subtask
    objects : mapping of str to Pose
        Current poses of the objects (at least the subtask's candidates).
    layout : SceneLayout
        For the spots.

    Returns
    -------
    tuple of Goal
    """
    goals = tuple(Goal(n, goal_frame(objects[n].position)) for n in subtask.candidates)
    if subtask.spots:
        goals += tuple(Goal(g.name, goal_frame(g.pose.position)) for g in layout.spot_goals)
    return goals
