"""The simulated user's compiled kernels, for the compiled loops of other packages.

:class:`lfdassist.users.SimulatedUser` calls the same kernels. The interface (the
state and constant records, the plan, path and seen-pose arrays, the kernels'
arguments) is described in full in the module that defines them; importing this module
loads numba.
"""

from lfdassist.users._kernels import (
    ACTION_NAMES,
    CLOSE,
    DONE,
    ERROR_SEEN,
    GRIPPER,
    GRIPPING,
    MOVING,
    NO_ACTION,
    NO_MODE,
    OPEN,
    PATH_BLOCKS,
    PATH_POINTS,
    PAUSING,
    PLAN_COLUMNS,
    ROTATION,
    SWITCHING,
    TRANSLATION,
    USER_PARAMS,
    USER_STATE,
    fill_plan,
    new_user_state,
    user_act,
    user_params,
    user_start,
)

__all__ = [
    "ACTION_NAMES",
    "CLOSE",
    "DONE",
    "ERROR_SEEN",
    "GRIPPER",
    "GRIPPING",
    "MOVING",
    "NO_ACTION",
    "NO_MODE",
    "OPEN",
    "PATH_BLOCKS",
    "PATH_POINTS",
    "PAUSING",
    "PLAN_COLUMNS",
    "ROTATION",
    "SWITCHING",
    "TRANSLATION",
    "USER_PARAMS",
    "USER_STATE",
    "fill_plan",
    "new_user_state",
    "user_act",
    "user_params",
    "user_start",
]
