"""Dynamic Movement Primitives: position and quaternion DMPs, skills, phase estimation."""

from lfdassist.dmp._basis import (
    DEFAULT_ALPHA_X,
    LOGIT_FLOOR,
    MAX_BASIS,
    MAX_ROLLOUT_SAMPLES,
    BasisFunctions,
    canonical_phase,
    check_rollout,
)
from lfdassist.dmp._gains import DMPGains
from lfdassist.dmp._generalisation import MODES, Mode
from lfdassist.dmp._orientation import QuaternionDMP
from lfdassist.dmp._phase import PhaseEstimator, estimate_phase
from lfdassist.dmp._pose_dmp import PoseDMP, PoseRollout
from lfdassist.dmp._position import PositionDMP
from lfdassist.dmp._promp import DEFAULT_PROMP_BASIS, ProMP
from lfdassist.dmp._skill import SKILL_FORMAT, SKILL_VERSION, Demonstration, Skill, fit_skill

__all__ = [
    "DEFAULT_ALPHA_X",
    "DEFAULT_PROMP_BASIS",
    "LOGIT_FLOOR",
    "MAX_BASIS",
    "MAX_ROLLOUT_SAMPLES",
    "MODES",
    "SKILL_FORMAT",
    "SKILL_VERSION",
    "BasisFunctions",
    "DMPGains",
    "Demonstration",
    "Mode",
    "PhaseEstimator",
    "PoseDMP",
    "PoseRollout",
    "PositionDMP",
    "ProMP",
    "QuaternionDMP",
    "Skill",
    "canonical_phase",
    "check_rollout",
    "estimate_phase",
    "fit_skill",
]
