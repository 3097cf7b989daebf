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
    notice_input,
    replay,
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

_LAZY = {"StudyConfig", "StudyOutcome", "run_study"}
"""Names of :mod:`lfdassist.study` served from here on first use (it imports matplotlib)."""
_LAZY_ENGINE = {"run_compiled_episode"}
"""Names of :mod:`lfdassist.engine` served from here on first use (it imports numba)."""


def __getattr__(name: str) -> object:
    if name in _LAZY:
        from lfdassist import study

        return getattr(study, name)
    if name in _LAZY_ENGINE:
        from lfdassist import engine

        return getattr(engine, name)
    raise AttributeError(f"module 'lfdassist' has no attribute {name!r}")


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
    "StudyConfig",
    "StudyOutcome",
    "Trajectory",
    "__version__",
    "fit_skill",
    "make_controller",
    "notice_input",
    "pose_distance",
    "read_goals",
    "read_trajectory",
    "replay",
    "run_compiled_episode",
    "run_study",
    "write_goals",
    "write_trajectory",
]
