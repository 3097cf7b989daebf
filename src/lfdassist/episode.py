"""One closed-loop run of the task in Python: :func:`run_episode` (from :mod:`lfdassist.loop`).

Kept where the docs name it; the loop, its step body and its log live in
:mod:`lfdassist.loop`.
"""

from lfdassist.loop import (
    GOAL_NAMES,
    LOG_COLUMNS,
    Episode,
    Operator,
    closure,
    plan_subtask,
    run_episode,
)

__all__ = [
    "GOAL_NAMES",
    "LOG_COLUMNS",
    "Episode",
    "Operator",
    "closure",
    "plan_subtask",
    "run_episode",
]
