"""Arbitration and the shared-control controllers, all behind one interface."""

from lfdassist.assist._arbitration import Arbitration, LinearArbitration, SigmoidArbitration
from lfdassist.assist._base import ControlOutput, Controller, Goal, validate_step
from lfdassist.assist._blend import BlendMode, blend
from lfdassist.assist._dmp import CompareMode, DMPAssistConfig, DMPController

__all__ = [
    "Arbitration",
    "BlendMode",
    "CompareMode",
    "ControlOutput",
    "Controller",
    "DMPAssistConfig",
    "DMPController",
    "Goal",
    "LinearArbitration",
    "SigmoidArbitration",
    "blend",
    "validate_step",
]
