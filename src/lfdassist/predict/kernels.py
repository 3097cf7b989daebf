"""The compiled belief updates of the goal predictors, for the compiled loops of other packages.

Not part of the user API: the predictors call them through their own methods. Importing
this module imports numba.
"""

from lfdassist.predict._kernels import cosine_update, hindsight_update_into

__all__ = ["cosine_update", "hindsight_update_into"]
