"""The predictors' kernels that other packages' compiled loops call.

Not user API: the predictors of :mod:`lfdassist.predict` are.
"""

from lfdassist.predict._kernels import cosine_update, hindsight_update_into

__all__ = ["cosine_update", "hindsight_update_into"]
