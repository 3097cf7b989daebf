"""lfdassist: shared autonomy for assistive robot arms.

Goal prediction and blended assistance from motion skills learned from demonstration as
Dynamic Movement Primitives (Qiao, Sakr, Muelling, Admoni), with the hindsight-optimization
and direct-control baselines.
"""

from lfdassist.assist import ControlOutput, Controller, Goal
from lfdassist.command import CommandScale
from lfdassist.errors import DataFileError, InvalidInputError, LfdassistError, SkillFileError
from lfdassist.predict import LogBelief
from lfdassist.spatial import Pose, pose_distance

__version__ = "0.1.0"

__all__ = [
    "CommandScale",
    "ControlOutput",
    "Controller",
    "DataFileError",
    "Goal",
    "InvalidInputError",
    "LfdassistError",
    "LogBelief",
    "Pose",
    "SkillFileError",
    "__version__",
    "pose_distance",
]
