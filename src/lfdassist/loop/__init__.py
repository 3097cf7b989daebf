"""The closed loop: one step body, one step log, and the drivers that run them.

A control step is the same wherever it runs (``loop._step.step_body``, compiled): the
Kinova joystick's reading, the current controller's step, the twist, one log row. Three
drivers run it:

- :func:`run_episode` (also :func:`lfdassist.episode.run_episode`): any operator, any
  world, any controller, driven from Python through a :class:`Stepper`;
- :func:`run_compiled_episode` (also :func:`lfdassist.engine.run_compiled_episode`): a
  study trial with a simulated user on the kinematic or MuJoCo world, the whole trial in
  compiled code (``loop._trial``);
- the teleoperation loop (:class:`lfdassist.teleop.TeleopLoop`), an input device in real
  time, through a :class:`Stepper`.

The step log is defined once (:data:`COLUMNS`); the controllers that the step body runs
as kernels are in :data:`REGISTRY` (any other runs in Python, through its ``step``).
"""

from lfdassist.loop._compiled import run_compiled_episode, warm_up
from lfdassist.loop._episode import Episode, Operator, plan_subtask, run_episode
from lfdassist.loop._log import (
    COLUMNS,
    GOAL_NAMES,
    LOG_COLUMNS,
    TELEOP_COLUMNS,
    Column,
    Subtask,
    log_frame,
)
from lfdassist.loop._registry import REGISTRY, Compiled, ControllerSlot, compiled_kind
from lfdassist.loop._stepper import Stepper, closure

__all__ = [
    "COLUMNS",
    "GOAL_NAMES",
    "LOG_COLUMNS",
    "REGISTRY",
    "TELEOP_COLUMNS",
    "Column",
    "Compiled",
    "ControllerSlot",
    "Episode",
    "Operator",
    "Stepper",
    "Subtask",
    "closure",
    "compiled_kind",
    "log_frame",
    "plan_subtask",
    "run_compiled_episode",
    "run_episode",
    "warm_up",
]
