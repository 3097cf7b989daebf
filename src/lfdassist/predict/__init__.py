"""Goal predictors: beliefs over candidate goals from the user's commands."""

from lfdassist.predict._belief import LogBelief
from lfdassist.predict._dmp_cosine import DEFAULT_ZERO_ASSIST_COST, DMPCosinePredictor, angle_costs

__all__ = ["DEFAULT_ZERO_ASSIST_COST", "DMPCosinePredictor", "LogBelief", "angle_costs"]
