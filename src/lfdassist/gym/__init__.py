"""A gymnasium environment around either simulated world (see ``docs/sim.md``).

Above :mod:`lfdassist.render`, which draws its frames (``render_mode="rgb_array"``).
"""

from lfdassist.gym._env import MicoPourEnv

__all__ = ["MicoPourEnv"]
