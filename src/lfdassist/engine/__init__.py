"""The compiled closed loop (from :mod:`lfdassist.loop`), where the docs name it.

:func:`run_compiled_episode` runs a study trial (a simulated user on the kinematic or
MuJoCo world) with the whole loop in compiled code; it runs the same step body as
:func:`lfdassist.episode.run_episode` and gives the same episode.
"""

from lfdassist.loop import compiled_kind, run_compiled_episode, warm_up

__all__ = ["compiled_kind", "run_compiled_episode", "warm_up"]
