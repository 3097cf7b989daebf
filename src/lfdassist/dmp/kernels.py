"""The DMP kernels that other packages' compiled loops call.

Not user API: the DMP classes of :mod:`lfdassist.dmp` are.
"""

from lfdassist.dmp._kernels import phase_clock, step_goals_into

__all__ = ["phase_clock", "step_goals_into"]
