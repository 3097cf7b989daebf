"""The codes by which a task definition chooses among the task kernels' conditions.

A leaf module (it imports nothing), so that both the compiled kernels
(:mod:`lfdassist.tasks._kernels`) and the definition's reader import it.
"""

from __future__ import annotations

__all__ = [
    "CONDITIONS",
    "COND_GRASPED",
    "COND_PLACED_ON",
    "COND_POURED_INTO",
    "FAILURES",
    "FAIL_LOST",
    "FAIL_SPILL",
    "MAX_SUBTASKS",
]

MAX_SUBTASKS = 3
"""Most subtasks a task may have: its compiled state records three
(``TASK_STATE["done"]`` of :mod:`lfdassist.tasks.kernels`); a task with fewer has the
rest marked done from the start."""

COND_GRASPED = 0
"""Success condition code: the bottle is held."""
COND_POURED_INTO = 1
"""Success condition code: the bowl holds the pour target."""
COND_PLACED_ON = 2
"""Success condition code: the released bottle stands upright on its own spot."""

CONDITIONS = ("grasped", "poured_into", "placed_on")
"""Success conditions by name, each at the index of its code (``COND_*``): the bottle
held, the pour target in the bowl, the released bottle upright on its own spot."""

FAIL_LOST = 1
"""Failure bit: the bowl and the bottle together hold less than the pour target."""
FAIL_SPILL = 2
"""Failure bit: more than the task's spill limit went on the table."""

FAILURES = ("lost", "spill")
"""Failure conditions by name; the bit of the one at index ``i`` is ``1 << i``
(``FAIL_*``): ``lost``, the bowl and the bottle together hold less than the pour target;
``spill``, more than the task's ``spill_limit`` went on the table."""
