"""The controllers' step kernels, for compiled loops that step a controller themselves.

Not user API: the controllers of :mod:`lfdassist.assist` are. ``dmp_*`` are the DMP
controller's step (``assist/_dmp_step.py`` says how a loop calls them and on which
arrays: :meth:`lfdassist.assist.DMPController.kernel_arrays`, a :class:`DMPBundle`);
:func:`blend` and
:func:`hindsight_act` the compiled blend and the hindsight controller's action.
"""

from lfdassist.assist._blend import _compiled as _blend_compiled
from lfdassist.assist._dmp_arrays import (
    DMPBundle,
    DMPGoals,
    DMPMovement,
    DMPPose,
    DMPPredictor,
    DMPScratch,
    DMPSkill,
)
from lfdassist.assist._dmp_step import (
    DMP_CONSTANTS,
    DMP_STATE,
    LINEAR,
    SIGMOID,
    transfer,
)
from lfdassist.assist._dmp_step import advance_phase as dmp_advance_phase
from lfdassist.assist._dmp_step import execute as dmp_execute
from lfdassist.assist._dmp_step import step as dmp_step
from lfdassist.assist._dmp_step import update as dmp_update
from lfdassist.assist._hindsight import _compiled as _hindsight_compiled
from lfdassist.dmp.kernels import notice_operation as dmp_notice

blend = _blend_compiled()
hindsight_act = _hindsight_compiled()

__all__ = [
    "DMP_CONSTANTS",
    "DMP_STATE",
    "LINEAR",
    "SIGMOID",
    "DMPBundle",
    "DMPGoals",
    "DMPMovement",
    "DMPPose",
    "DMPPredictor",
    "DMPScratch",
    "DMPSkill",
    "blend",
    "dmp_advance_phase",
    "dmp_execute",
    "dmp_notice",
    "dmp_step",
    "dmp_update",
    "hindsight_act",
    "transfer",
]
