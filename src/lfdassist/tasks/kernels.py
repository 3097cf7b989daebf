"""The task's compiled kernels and state records, for the compiled loops of other packages.

Not part of the user API: :class:`lfdassist.tasks.TaskState` is. Importing this module
imports numba.
"""

from lfdassist.tasks._conditions import condition_params
from lfdassist.tasks._kernels import (
    EVENT_GRASP,
    EVENT_NONE,
    EVENT_RELEASE,
    NO_STREAM,
    TARGET_BOWL,
    TARGET_CUP,
    TARGET_TABLE,
    TARGETS,
    TASK_PARAMS,
    TASK_STATE,
    advance_task,
    axis_x,
    axis_z,
    ballistic,
    grasp_fits,
    grasp_stop,
    landing,
    lost,
    placed_on,
    pour,
    pour_flow,
    pour_needed,
    tilt,
    update_grasp,
)
from lfdassist.tasks._liquid import container_rows
from lfdassist.tasks._state import task_params, task_state

__all__ = [
    "EVENT_GRASP",
    "EVENT_NONE",
    "EVENT_RELEASE",
    "NO_STREAM",
    "TARGETS",
    "TARGET_BOWL",
    "TARGET_CUP",
    "TARGET_TABLE",
    "TASK_PARAMS",
    "TASK_STATE",
    "advance_task",
    "axis_x",
    "axis_z",
    "ballistic",
    "condition_params",
    "container_rows",
    "grasp_fits",
    "grasp_stop",
    "landing",
    "lost",
    "placed_on",
    "pour",
    "pour_flow",
    "pour_needed",
    "task_params",
    "task_state",
    "tilt",
    "update_grasp",
]
