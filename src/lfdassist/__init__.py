"""lfdassist: shared autonomy for assistive robot arms.

Goal prediction and blended assistance from motion skills learned from demonstration as
Dynamic Movement Primitives (Qiao, Sakr, Muelling, Admoni), with the hindsight-optimization
and direct-control baselines.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING

if TYPE_CHECKING:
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
    from lfdassist.engine import run_compiled_episode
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
    from lfdassist.study import StudyConfig, StudyOutcome, run_study

__version__ = "0.1.0"

_SOURCES: dict[str, str] = {
    **dict.fromkeys(
        (
            "CONTROLLERS",
            "ControlOutput",
            "Controller",
            "DMPAssistConfig",
            "DMPController",
            "DirectController",
            "Goal",
            "HindsightController",
            "LinearArbitration",
            "SigmoidArbitration",
            "make_controller",
            "notice_input",
            "replay",
        ),
        "lfdassist.assist",
    ),
    **dict.fromkeys(("CommandScale",), "lfdassist.command"),
    **dict.fromkeys(
        ("DMPGains", "PoseDMP", "PositionDMP", "QuaternionDMP", "Skill", "fit_skill"),
        "lfdassist.dmp",
    ),
    **dict.fromkeys(
        ("DataFileError", "InvalidInputError", "LfdassistError", "SkillFileError"),
        "lfdassist.errors",
    ),
    **dict.fromkeys(
        ("Trajectory", "read_goals", "read_trajectory", "write_goals", "write_trajectory"),
        "lfdassist.io",
    ),
    **dict.fromkeys(("JoystickMode", "KinovaJoystick"), "lfdassist.joystick"),
    **dict.fromkeys(
        (
            "DMPCosinePredictor",
            "DistancePredictor",
            "HindsightParams",
            "HindsightPredictor",
            "LogBelief",
        ),
        "lfdassist.predict",
    ),
    **dict.fromkeys(("Pose", "pose_distance"), "lfdassist.spatial"),
    **dict.fromkeys(("StudyConfig", "StudyOutcome", "run_study"), "lfdassist.study"),
    **dict.fromkeys(("run_compiled_episode",), "lfdassist.engine"),
}
"""The module each public name is served from on first use.

Nothing is imported with the package itself, so that ``import lfdassist`` (and with it
the ``lfdassist`` command's start-up) costs no numpy, pandas, scipy or numba; the first
use of a name imports its module.
"""


def __getattr__(name: str) -> object:
    module = _SOURCES.get(name)
    if module is None:
        # A subpackage (``lfdassist.sim``) once imported is an attribute, as before.
        if not name.startswith("_") and importlib.util.find_spec(f"lfdassist.{name}"):
            return importlib.import_module(f"lfdassist.{name}")
        raise AttributeError(f"module 'lfdassist' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_SOURCES})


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
