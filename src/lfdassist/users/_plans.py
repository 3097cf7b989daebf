"""What an operator plans to do in each subtask, as steps for the user models.

The steps are data: each subtask of the task definition (:mod:`lfdassist.tasks`) has
its plan, via points then the goal, each a hand pose of a named kind with its tolerances
and finger action. In the pouring task a person asked to grasp the bottle goes above and
behind it, then to the grasp, then closes the fingers; asked to pour, lifts the bottle,
carries it upright over the container, moves to where the stream will land in it and
tilts; asked to put it back, turns it upright, carries it over the spot, lowers it and
opens the fingers. The poses are those of :mod:`lfdassist.tasks` (the same the scripted
operator uses); the demonstrator follows the same plans.
"""

from __future__ import annotations

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose, quat_conjugate, quat_rotate
from lfdassist.tasks import (
    HELD_POSES,
    POUR,
    Container,
    PlanStep,
    SceneLayout,
    Subtask,
    grasp_pose,
    over_container_pose,
    place_pose,
    pour_pose,
    pregrasp_pose,
)
from lfdassist.users._task import UserTask

__all__ = ["CARRY_TILT", "LIFT_HEIGHT", "VIA_TOLERANCE", "step_target", "subtask_plan"]


def _pour_number(subtask: str, step: int, name: str) -> float:
    """A number of a plan step of the pouring task (the constants below are its)."""
    value = getattr(POUR.subtask(subtask).plan[step], name)
    assert isinstance(value, float)
    return value


LIFT_HEIGHT = _pour_number("pour", 0, "height")
"""Height the hand lifts the grasped bottle to before carrying it in the pouring task, m
(the ``height`` of its pour's ``lift`` step)."""

VIA_TOLERANCE = _pour_number("reach", 0, "position_tolerance")
"""How close an operator passes a via point of the pouring task (above the bottle, over
the container), m.

People treat intermediate points loosely: they head on to the goal once near them, and
their orientation there does not matter.
"""

CARRY_TILT = _pour_number("pour", 0, "angle_tolerance")
"""How far an operator lets a carried bottle tilt before turning it back upright in the
pouring task, rad."""


def step_target(
    step: PlanStep,
    goal: str,
    goal_pose: Pose,
    hand: Pose,
    layout: SceneLayout,
    hand_in_bottle: Pose | None,
) -> Pose:
    """The hand pose of one plan step towards ``goal``.

    Parameters
    ----------
    step : PlanStep
    goal : str
        Name of the goal (a container's name for ``over_container`` and ``pour``).
    goal_pose : Pose
        The goal object's (or spot's) pose.
    hand : Pose
        The hand's pose when the plan is made.
    layout : SceneLayout
        Sizes and places of the objects.
    hand_in_bottle : Pose or None
        The grasp; needed by ``over_container``, ``pour`` and ``place``.

    Returns
    -------
    Pose
    """
    kind = step.pose
    if kind in ("pregrasp", "grasp"):
        grasp = grasp_pose(layout, goal_pose.position[:2])
        if kind == "grasp":
            pose = grasp
        else:
            back = 0.05 if step.back is None else step.back
            up = 0.10 if step.up is None else step.up
            pose = pregrasp_pose(grasp, back, up)
    elif kind == "lift":
        pose = Pose([hand.position[0], hand.position[1], step.height], hand.quaternion)
    else:
        assert hand_in_bottle is not None
        if kind == "place":
            pose = place_pose(goal_pose, hand_in_bottle, 0.003 if step.lift is None else step.lift)
        else:
            containers: dict[str, Container] = {"bowl": layout.bowl, "cup": layout.cup}
            if goal not in containers:
                raise InvalidInputError(
                    f"plan: cannot pour into {goal!r}; expected {' or '.join(containers)}"
                )
            box = containers[goal]
            if kind == "over_container":
                pose = over_container_pose(layout, hand_in_bottle, box)
            else:
                pose = pour_pose(layout, hand_in_bottle, box)
    if step.keep_position:
        return Pose(hand.position, pose.quaternion)
    return pose


def subtask_plan(
    subtask: str | Subtask,
    goal: str,
    goal_pose: Pose,
    hand: Pose,
    layout: SceneLayout,
    hand_in_bottle: Pose | None = None,
) -> list[UserTask]:
    """Steps of a subtask towards one goal, from the subtask's plan in its definition.

    Parameters
    ----------
    subtask : Subtask or str
        The subtask, or the name of a subtask of the pouring task (``"reach"``,
        ``"pour"``, ``"return"``).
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
    if isinstance(subtask, str):
        if subtask not in {s.name for s in POUR.subtasks}:
            names = ", ".join(s.name for s in POUR.subtasks)
            raise InvalidInputError(f"plan: unknown subtask {subtask!r}; expected {names}")
        subtask = POUR.subtask(subtask)
    needs_grasp = any(s.upright or s.pose in HELD_POSES for s in subtask.plan)
    if needs_grasp and hand_in_bottle is None:
        raise InvalidInputError(
            f"plan: the {subtask.name!r} subtask needs the grasp (hand in bottle)"
        )
    axis = None
    if hand_in_bottle is not None:
        # The bottle's axis in the hand frame: the user keeps it upright while carrying.
        axis = quat_rotate(quat_conjugate(hand_in_bottle.quaternion), np.array([0.0, 0.0, 1.0]))
    return [
        UserTask(
            step_target(step, goal, goal_pose, hand, layout, hand_in_bottle),
            step.grip,
            goal,
            position_tolerance=step.position_tolerance,
            angle_tolerance=step.angle_tolerance,
            upright_axis=axis if step.upright else None,
        )
        for step in subtask.plan
    ]
