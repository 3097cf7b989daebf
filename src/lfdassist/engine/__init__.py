"""The compiled closed loop: whole trials at the speed of compiled code, same results.

:func:`run_compiled_episode` runs :func:`lfdassist.episode.run_episode`'s loop (simulated
user, Kinova joystick, DMP or direct controller, kinematic world, per-step log) as one
numba kernel and gives the same episode bit for bit; the study uses it for the kinematic
backend wherever :func:`compiled_kind` accepts the method's controller (``engine="auto"``).
"""

from lfdassist.engine._episode import compiled_kind, run_compiled_episode, warm_up

__all__ = ["compiled_kind", "run_compiled_episode", "warm_up"]
