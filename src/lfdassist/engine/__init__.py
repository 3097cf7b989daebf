"""The compiled closed loop: whole study trials at the speed of compiled code.

:func:`run_compiled_episode` runs :func:`lfdassist.episode.run_episode`'s loop over the
kinematic world in compiled code. It calls the components' own kernels (the simulated
user, the Kinova joystick, the DMP or hindsight controller or direct control, the
kinematic world and its task) on the components' own state, so both loops run one
implementation of every step and give the same episode; it adds only the loop's order
and the per-step log. The study uses it for the kinematic backend wherever
:func:`compiled_kind` accepts the method's controller.
"""

from lfdassist.engine._episode import compiled_kind, run_compiled_episode, warm_up

__all__ = ["compiled_kind", "run_compiled_episode", "warm_up"]
