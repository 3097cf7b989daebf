"""The tasks: their definitions as data, the table scene, the subtasks, their conditions.

A task is a definition file (TOML; ``docs/tasks.md``) read by :func:`load_task` into a
:class:`TaskDefinition`: the scene, the layouts, the ordered subtasks with their
conditions and the operators' plans. The pouring task ships as
``lfdassist/tasks/data/pour.toml`` and is :data:`POUR`; :data:`SUBTASKS`,
:data:`LAYOUTS` and the layout functions are its.

See :mod:`lfdassist.tasks._layout` for the frames (every object frame: origin at the
centre of its base on the table top, z up; the table top is ``z = 0`` of the robot's base
frame) and ``docs/sim.md`` for the whole model.
"""

from lfdassist.tasks._conditions import TaskTolerances, grasp_fits
from lfdassist.tasks._default import (
    LAYOUTS,
    POUR,
    SUBTASKS,
    clear_layout,
    layout_named,
    paper_layout,
    pour_task,
    random_layout,
)
from lfdassist.tasks._definition import (
    REACH,
    SHIPPED_TASKS,
    LayoutSpec,
    SceneObject,
    TaskDefinition,
    load_task,
    parse_task,
)
from lfdassist.tasks._layout import Bottle, Container, RandomLayoutRanges, SceneLayout
from lfdassist.tasks._liquid import PourModel, StreamLanding, bottle_tilt
from lfdassist.tasks._poses import (
    POUR_TILT,
    carry_height,
    goal_frame,
    grasp_pose,
    hand_orientation,
    mouth_in_hand,
    over_container_pose,
    place_pose,
    pour_pose,
    pregrasp_pose,
    tilted_orientation,
)
from lfdassist.tasks._state import GraspEvent, LiquidState, TaskConfig, TaskState
from lfdassist.tasks._subtasks import (
    CONDITIONS,
    CONTAINER_POSES,
    FAILURES,
    GOAL_POSES,
    GRIPS,
    HELD_POSES,
    STEP_POSES,
    PlanStep,
    Subtask,
    candidate_goals,
)

__all__ = [
    "CONDITIONS",
    "CONTAINER_POSES",
    "FAILURES",
    "GOAL_POSES",
    "GRIPS",
    "HELD_POSES",
    "LAYOUTS",
    "POUR",
    "POUR_TILT",
    "REACH",
    "SHIPPED_TASKS",
    "STEP_POSES",
    "SUBTASKS",
    "Bottle",
    "Container",
    "GraspEvent",
    "LayoutSpec",
    "LiquidState",
    "PlanStep",
    "PourModel",
    "RandomLayoutRanges",
    "SceneLayout",
    "SceneObject",
    "StreamLanding",
    "Subtask",
    "TaskConfig",
    "TaskDefinition",
    "TaskState",
    "TaskTolerances",
    "bottle_tilt",
    "candidate_goals",
    "carry_height",
    "clear_layout",
    "goal_frame",
    "grasp_fits",
    "grasp_pose",
    "hand_orientation",
    "layout_named",
    "load_task",
    "mouth_in_hand",
    "over_container_pose",
    "paper_layout",
    "parse_task",
    "place_pose",
    "pour_pose",
    "pour_task",
    "pregrasp_pose",
    "random_layout",
    "tilted_orientation",
]
