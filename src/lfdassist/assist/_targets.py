"""Hindsight optimization's targets per goal: one pose, its position, or a target set.

The published hindsight-optimization system (Javdani et al., RSS 2015 / IJRR 2018) gives
each goal object a *set* of targets, grasp poses drawn from task-space regions (TSRs)
around the object, about 30 per object, and a goal's cost-to-go is the smallest over its
targets (the model's ``min``); it never aims at a task's end pose. Its cost (the paper's
eq. 13) is a distance cost. The forms here, by name (``hindsight.targets=...``):

- ``pose``: one target per goal, the subtask skill's end-effector goal at that object
  (for pouring, the tilted pose). The form used before target sets.
- ``position``: that goal's position only; the orientation is left to the user (eq. 13,
  a distance cost on position).
- ``set`` (the default): a target set per goal, a TSR with the yaw about the object's
  vertical axis free. The skill's object-relative goal is swept about the axis of the
  goal frame at ``n_targets`` yaws ``2 pi k / n``. For reaching (skill ``reach``) these
  are grasp poses on a circle around the object's axis at grasp height, the gripper
  pointing at the axis (the shipped grasp's end-effector origin is on the axis, so the
  circle's radius is the skill's, about 0). With ``grasp_orientation=True`` (the
  published form) the grasp targets keep their orientation; by default they do not, and
  the grasp set is its positions (on the axis: one point), because the fixed-magnitude
  rotation assistance holds the hand at the nearest grasp sample against a user who
  turns it towards another grasp (measured in ``docs/baselines.md``). For pouring (skill
  ``pour``) the targets are the positions of that sweep, a circle around the container
  at the pouring height, with the orientation left to the user; for returning (skill
  ``return``) the placement spot's position, likewise (positions closer than 1 mm to an
  earlier target are dropped, so a sweep about the axis itself is one point).

The sets are the task's: the subtask is read from the skill's name, which is the
subtask's for the study's skills (``reach``, ``pour``, ``return``). A skill of any other
name, or one not in 3-D, has no task-space region here, and ``set`` gives it the ``pose``
target (so the goal-prediction evaluation's held-out skills keep theirs).
"""

from __future__ import annotations

from typing import Literal, get_args

import numpy as np

from lfdassist.dmp import Skill
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.predict import TargetsFn
from lfdassist.spatial import Pose, quat_exp, quat_multiply

__all__ = [
    "DEFAULT_GRASP_ORIENTATION",
    "DEFAULT_TARGETS",
    "N_TARGETS",
    "TARGET_FORMS",
    "TargetForm",
    "hindsight_targets",
]

TargetForm = Literal["set", "pose", "position"]
TARGET_FORMS: tuple[str, ...] = get_args(TargetForm)
"""The target forms by name (see the module docstring)."""

DEFAULT_TARGETS: TargetForm = "set"
"""The form the study uses unless ``hindsight.targets`` says otherwise."""

DEFAULT_GRASP_ORIENTATION = False
"""Whether a ``set``'s grasp targets keep their orientation unless told (see above)."""

N_TARGETS = 30
"""Targets per goal of a TSR sweep (the published system: about 30 grasps per object)."""

_TASK_SETS = {"reach": True, "pour": False, "return": False}
"""The skills with a target set, and whether its targets keep their orientation."""

_SAME_POSITION = 1e-3
"""Targets of a position-only sweep closer than this (m) to an earlier one are dropped."""


def _yawed(frame: Pose, yaw: float) -> Pose:
    """``frame`` turned by ``yaw`` (rad) about its own origin's vertical axis."""
    q = frame.quaternion if frame.has_orientation else np.array([0.0, 0.0, 0.0, 1.0])
    turn = quat_exp(np.array([0.0, 0.0, 0.5 * yaw]))
    return Pose(frame.position, quat_multiply(turn, q))


def _sweep(skill: Skill, goal: Goal, n: int, oriented: bool) -> list[Pose]:
    """The skill's goal at ``goal`` swept about its vertical axis at ``n`` yaws."""
    poses = [skill.goal_for(_yawed(goal.pose, 2.0 * np.pi * k / n)) for k in range(n)]
    if oriented:
        return poses
    kept: list[Pose] = []
    for p in poses:
        if all(np.linalg.norm(p.position - q.position) >= _SAME_POSITION for q in kept):
            kept.append(Pose(p.position))
    return kept


def hindsight_targets(
    skill: Skill | None,
    form: str = DEFAULT_TARGETS,
    n_targets: int = N_TARGETS,
    grasp_orientation: bool = DEFAULT_GRASP_ORIENTATION,
) -> TargetsFn | None:
    """The targets of each goal for hindsight optimization with ``skill``.

    Parameters
    ----------
    skill : Skill or None
        The subtask's skill; None: every goal's target is its own pose (``None`` returned).
    form : {"set", "pose", "position"}, optional
        See the module docstring.
    n_targets : int, optional
        Yaws of a ``set`` sweep, ``>= 1`` (30).
    grasp_orientation : bool, optional
        Whether the grasp targets of a ``set`` (skill ``reach``) keep their orientation
        (True, the published form); False (the default) leaves it to the user there too,
        so the grasp set is its positions (on the axis: one point).

    Returns
    -------
    callable or None
        ``Goal -> list of Pose`` (one or more targets), or None without a skill.

    Raises
    ------
    InvalidInputError
        If ``form`` is not a target form or ``n_targets`` is not a whole number >= 1.
    """
    if form not in TARGET_FORMS:
        raise InvalidInputError(
            f"hindsight targets: expected one of {', '.join(TARGET_FORMS)}, got {form!r}"
        )
    if (
        isinstance(n_targets, bool)
        or not isinstance(n_targets, int | float | np.integer | np.floating)
        or not np.isfinite(n_targets)
        or n_targets != int(n_targets)
        or n_targets < 1
    ):
        raise InvalidInputError(
            f"hindsight n_targets: expected a whole number >= 1, got {n_targets!r}"
        )
    n = int(n_targets)
    if not isinstance(grasp_orientation, bool | np.bool_):
        raise InvalidInputError(
            f"hindsight grasp_orientation: expected true or false, got {grasp_orientation!r}"
        )
    if skill is None:
        return None
    fitted = skill

    if form == "set" and (fitted.name not in _TASK_SETS or fitted.dmp.dim != 3):
        form = "pose"
    if form == "pose":

        def targets(goal: Goal) -> list[Pose]:
            return [fitted.goal_for(goal.pose)]

    elif form == "position":

        def targets(goal: Goal) -> list[Pose]:
            return [Pose(fitted.goal_for(goal.pose).position)]

    else:
        oriented = fitted.has_orientation and _TASK_SETS[fitted.name] and bool(grasp_orientation)

        def targets(goal: Goal) -> list[Pose]:
            return _sweep(fitted, goal, n, oriented)

    return targets
