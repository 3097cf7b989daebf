"""Goal predictors: beliefs over candidate goals from the user's commands."""

from lfdassist.predict._belief import LogBelief
from lfdassist.predict._distance import DistancePredictor
from lfdassist.predict._dmp_cosine import DEFAULT_ZERO_ASSIST_COST, DMPCosinePredictor, angle_costs
from lfdassist.predict._hindsight import (
    HindsightModel,
    HindsightParams,
    HindsightPredictor,
    TargetsFn,
)

__all__ = [
    "DEFAULT_ZERO_ASSIST_COST",
    "DMPCosinePredictor",
    "DistancePredictor",
    "HindsightModel",
    "HindsightParams",
    "HindsightPredictor",
    "LogBelief",
    "TargetsFn",
    "angle_costs",
]
