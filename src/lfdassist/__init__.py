"""lfdassist: shared autonomy for assistive robot arms.

Goal prediction and blended assistance from motion skills learned from demonstration as
Dynamic Movement Primitives (Qiao, Sakr, Muelling, Admoni), with the hindsight-optimization
and direct-control baselines.
"""

from lfdassist.assist import (
    CONTROLLERS,
    Controller,
    ControlOutput,
    DirectController,
    DMPAssistConfig,
    DMPController,
    Goal,
    HindsightController,
    LinearArbitration,
    SigmoidArbitration,
    make_controller,
)
from lfdassist.command import CommandScale
from lfdassist.dmp import DMPGains, PoseDMP, PositionDMP, QuaternionDMP, Skill, fit_skill
from lfdassist.errors import DataFileError, InvalidInputError, LfdassistError, SkillFileError
from lfdassist.io import Trajectory, read_goals, read_trajectory, write_goals, write_trajectory
from lfdassist.joystick import JoystickMode, KinovaJoystick
from lfdassist.predict import (
    DistancePredictor,
    DMPCosinePredictor,
    HindsightParams,
    HindsightPredictor,
    LogBelief,
)
from lfdassist.spatial import Pose, pose_distance

__version__ = "0.1.0"

__all__ = [
    "CONTROLLERS",
    "CommandScale",
    "ControlOutput",
    "Controller",
    "DMPAssistConfig",
    "DMPController",
    "DMPCosinePredictor",
    "DMPGains",
    "DataFileError",
    "DirectController",
    "DistancePredictor",
    "Goal",
    "HindsightController",
    "HindsightParams",
    "HindsightPredictor",
    "InvalidInputError",
    "JoystickMode",
    "KinovaJoystick",
    "LfdassistError",
    "LinearArbitration",
    "LogBelief",
    "Pose",
    "PoseDMP",
    "PositionDMP",
    "QuaternionDMP",
    "SigmoidArbitration",
    "Skill",
    "SkillFileError",
    "Trajectory",
    "__version__",
    "fit_skill",
    "make_controller",
    "pose_distance",
    "read_goals",
    "read_trajectory",
    "write_goals",
    "write_trajectory",
]
