"""The compiled DMP kernels, for the compiled loops of other packages.

Not part of the user API: the DMP controller (:mod:`lfdassist.assist`) and the compiled
study loop call them. Importing this module imports numba.
"""

from lfdassist.dmp._kernels import step_goals, step_goals_into

__all__ = ["step_goals", "step_goals_into"]
