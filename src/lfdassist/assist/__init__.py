"""Arbitration and the shared-control controllers, all behind one interface."""

from lfdassist.assist._arbitration import Arbitration, LinearArbitration, SigmoidArbitration
from lfdassist.assist._base import Controller, ControlOutput, notice_input
from lfdassist.assist._blend import BlendMode, blend
from lfdassist.assist._direct import DirectController, GoalPredictor
from lfdassist.assist._dmp import (
    BlendAxes,
    CompareMode,
    DMPAssistConfig,
    DMPController,
    VelocityState,
)
from lfdassist.assist._dmp_options import PredictorName
from lfdassist.assist._factory import (
    CONTROLLERS,
    DMP_PRESETS,
    dmp_config_from_params,
    make_controller,
    parse_value,
)
from lfdassist.assist._hindsight import HindsightController
from lfdassist.assist._replay import replay
from lfdassist.assist._targets import TARGET_FORMS, hindsight_targets
from lfdassist.goals import Goal, validate_step

__all__ = [
    "CONTROLLERS",
    "DMP_PRESETS",
    "TARGET_FORMS",
    "Arbitration",
    "BlendAxes",
    "BlendMode",
    "CompareMode",
    "ControlOutput",
    "Controller",
    "DMPAssistConfig",
    "DMPController",
    "DirectController",
    "Goal",
    "GoalPredictor",
    "HindsightController",
    "LinearArbitration",
    "PredictorName",
    "SigmoidArbitration",
    "VelocityState",
    "blend",
    "dmp_config_from_params",
    "hindsight_targets",
    "make_controller",
    "notice_input",
    "parse_value",
    "replay",
    "validate_step",
]
