"""Goal predictors: beliefs over candidate goals from the user's commands."""

from lfdassist.predict._belief import LogBelief

__all__ = ["LogBelief"]
