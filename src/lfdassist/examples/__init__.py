"""A small example data set to try every command and the README's code on.

``data/`` holds, for the default scene (:func:`lfdassist.tasks.paper_layout`):

- ``goals.json``: the candidate goals ``bottle``, ``cup`` and ``bowl`` (their goal frames);
- ``reach1.csv``, ``reach2.csv``: two demonstrations of the reach skill by the
  demonstrator, each carrying its target's pose (``target_*`` columns);
- ``log.csv``: a simulated user of the ``direct`` population reaching for the bottle under
  direct control: poses and the user's twist ``vx..wz`` (m/s, rad/s), 100 Hz.

:func:`copy_examples` (``lfdassist examples copy DIR``) copies them into a folder, with the
shipped reach skill as ``skill.json``, and the example scripts of ``scripts/``, one per
README section, each run there with ``python NAME.py``: ``learn.py`` (fit a skill to the
demonstrations), ``rollout.py`` (its open-loop trajectory to the bottle), ``predict.py``
(each method's belief over the log), ``controller_loop.py`` (the DMP controller in closed
loop with the kinematic arm), ``small_study.py`` (a study of one user, one trial per
method). ``make examples`` records the data again.
"""

from __future__ import annotations

from lfdassist.examples._copy import EXAMPLES, SCRIPTS, copy_examples

__all__ = ["EXAMPLES", "SCRIPTS", "copy_examples"]
