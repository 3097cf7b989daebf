"""The simulated pilot study: statistics and figures (the runner follows with the world)."""

from lfdassist.study._figures import belief_plot, box_plot
from lfdassist.study._stats import BlockMode, FriedmanResult, block_matrix, friedman_conover

__all__ = [
    "BlockMode",
    "FriedmanResult",
    "belief_plot",
    "block_matrix",
    "box_plot",
    "friedman_conover",
]
