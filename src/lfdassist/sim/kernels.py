"""The kinematic world's and the gripper's kernels and records, for other packages' loops.

Not part of the user API: :class:`lfdassist.sim.KinematicWorld` is. Importing this
module imports numba. :func:`kinematic_step` is the whole step of the kinematic world
(its signature: :mod:`lfdassist.sim._kernels`).
"""

from lfdassist.sim._base import WorldArrays
from lfdassist.sim._kernels import (
    BAD_GRIPPER,
    BAD_TWIST,
    GRIPPER_PARAMS,
    GRIPPER_STATE,
    KINEMATIC_PARAMS,
    KINEMATIC_STATE,
    STEP_OK,
    attach,
    gripper_step,
    kinematic_step,
    move,
    release,
)
from lfdassist.sim._kinematic import kinematic_params

__all__ = [
    "BAD_GRIPPER",
    "BAD_TWIST",
    "GRIPPER_PARAMS",
    "GRIPPER_STATE",
    "KINEMATIC_PARAMS",
    "KINEMATIC_STATE",
    "STEP_OK",
    "WorldArrays",
    "attach",
    "gripper_step",
    "kinematic_params",
    "kinematic_step",
    "move",
    "release",
]
