"""The predictors' kernels that other packages' compiled loops call.

Not user API: the predictors of :mod:`lfdassist.predict` are.
"""

from lfdassist.predict._hindsight import HindsightArrays
from lfdassist.predict._kernels import (
    cosine_update,
    cost_to_go,
    cost_to_go_update,
    hindsight_update_into,
    nearest_on_path,
    normalise_into,
    trajectory_update,
)

__all__ = [
    "HindsightArrays",
    "cosine_update",
    "cost_to_go",
    "cost_to_go_update",
    "hindsight_update_into",
    "nearest_on_path",
    "normalise_into",
    "trajectory_update",
]
