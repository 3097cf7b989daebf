"""The pouring task: the table scene, the three subtasks, their conditions and the liquid.

See :mod:`lfdassist.tasks._layout` for the frames (every object frame: origin at the
centre of its base on the table top, z up; the table top is ``z = 0`` of the robot's base
frame) and ``docs/sim.md`` for the whole model.
"""

from lfdassist.tasks._conditions import TaskTolerances, grasp_fits
from lfdassist.tasks._layout import (
    LAYOUTS,
    Bottle,
    Container,
    SceneLayout,
    clear_layout,
    layout_named,
    paper_layout,
    random_layout,
)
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
from lfdassist.tasks._subtasks import SUBTASKS, Subtask, candidate_goals

__all__ = [
    "LAYOUTS",
    "POUR_TILT",
    "SUBTASKS",
    "Bottle",
    "Container",
    "GraspEvent",
    "LiquidState",
    "PourModel",
    "SceneLayout",
    "StreamLanding",
    "Subtask",
    "TaskConfig",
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
    "mouth_in_hand",
    "over_container_pose",
    "paper_layout",
    "place_pose",
    "pour_pose",
    "pregrasp_pose",
    "random_layout",
    "tilted_orientation",
]
