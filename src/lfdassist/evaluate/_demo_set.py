"""A labelled set from the demonstrator's recordings shipped with the skills.

The shipped demonstrations (``lfdassist/skills/data/demos/<skill>_<k>.parquet``, recorded
by :func:`lfdassist.skills.record_demonstrations`) are the demonstrator teleoperating the
task with direct control: poses, the twist it commanded, and the pose of the object it
went to (``target_*``), one table per subtask. They do not store the other candidates, so
each run's layout is recovered: the recorder draws its layouts from
``numpy.random.default_rng(seed)`` (the first run: the paper's layout; run ``a > 0``: a
:func:`lfdassist.tasks.random_layout` from the next integer draw, then a start offset
from three uniform draws), and the layout whose bottle, bowl and bottle spot match a run's
three targets exactly is that run's. Each demonstration is then one movement with its
subtask's candidates at that layout, its target as the true goal, and a skill fitted
*leave-one-out* from the other demonstrations of the same skill (so no predictor sees the
movement it predicts), with the shipped skills' settings.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from lfdassist.dmp import fit_skill
from lfdassist.errors import DataFileError
from lfdassist.evaluate._data import EvalSet, Movement
from lfdassist.io import Trajectory
from lfdassist.skills import DATA, N_BASIS, SKILLS, read_demonstrations
from lfdassist.spatial import Pose
from lfdassist.tasks import SUBTASKS, SceneLayout, candidate_goals, paper_layout, random_layout

__all__ = ["demonstration_set", "recorded_layouts"]

_TOLERANCE = 1e-9
"""Match of a recovered goal frame's position to a demonstration's target, m."""


def recorded_layouts(runs: int, seed: int = 0) -> list[SceneLayout]:
    """The layouts that :func:`lfdassist.skills.record_demonstrations` draws for ``runs`` runs."""
    rng = np.random.default_rng(seed)
    layouts = [paper_layout()]
    while len(layouts) < runs:
        layouts.append(random_layout(int(rng.integers(2**31))))
        rng.uniform(-0.05, 0.05, 3)
    return layouts


def _objects(layout: SceneLayout) -> dict[str, Pose]:
    return {"bottle": layout.bottle.pose, "cup": layout.cup.pose, "bowl": layout.bowl.pose}


def _true_goal(demo: Trajectory, skill: str, layout: SceneLayout) -> str | None:
    """The candidate of ``skill``'s subtask at ``layout`` that is ``demo``'s target, if any."""
    assert demo.target is not None
    sub = SUBTASKS[SKILLS.index(skill)]
    for g in candidate_goals(sub, _objects(layout), layout):
        if np.allclose(g.pose.position, demo.target.position, atol=_TOLERANCE, rtol=0.0):
            return g.name
    return None


def demonstration_set(folder: str | os.PathLike[str] | None = None, seed: int = 0) -> EvalSet:
    """The shipped demonstrations as a labelled set (full pose, leave-one-out skills).

    Parameters
    ----------
    folder : path-like, optional
        Folder of ``<skill>_<k>.parquet`` files (default: the shipped ones).
    seed : int, optional
        The seed they were recorded with (``lfdassist skills build --seed``).

    Returns
    -------
    EvalSet
        ``demos-pose``.

    Raises
    ------
    DataFileError
        If a demonstration has no target or twist, or no recorded layout matches it.
    """
    base = Path(folder) if folder is not None else DATA / "demos"
    demos = read_demonstrations(base)
    count = len(demos["reach"])
    if count < 2 or any(len(demos[s]) != count for s in SKILLS):
        raise DataFileError(
            f"{base}: expected the same number (at least 2) of demonstrations of each skill "
            f"{', '.join(SKILLS)}, got {', '.join(str(len(demos[s])) for s in SKILLS)}"
        )
    layouts = recorded_layouts(3 * count + 2, seed)
    movements = []
    for skill in SKILLS:
        for k, demo in enumerate(demos[skill]):
            src = f"{base}/{skill}_{k + 1:02d}.parquet"
            if demo.target is None or demo.twist is None:
                raise DataFileError(f"{src}: expected target_* and twist columns")
            found = [(i, _true_goal(demo, skill, lay)) for i, lay in enumerate(layouts)]
            match = [(i, g) for i, g in found if g is not None]
            if not match:
                raise DataFileError(
                    f"{src}: no layout recorded with seed {seed} has this target "
                    f"{demo.target.position.tolist()}; expected demonstrations of "
                    f"'lfdassist skills build --seed {seed}'"
                )
            run, intended = match[0]
            layout = layouts[run]
            others = [d for j, d in enumerate(demos[skill]) if j != k]
            held_out = fit_skill(
                others, n_basis=N_BASIS, mode="planar", name=f"{skill}-without-{k + 1:02d}"
            )
            sub = SUBTASKS[SKILLS.index(skill)]
            movements.append(
                Movement(
                    f"{skill}-{k + 1:02d}",
                    Trajectory(demo.t, demo.position, demo.orientation, demo.twist, source=src),
                    candidate_goals(sub, _objects(layout), layout),
                    intended,
                    held_out,
                    {
                        "subtask": skill,
                        "demo": k + 1,
                        "layout": "paper" if run == 0 else f"random-{run}",
                    },
                    src,
                )
            )
    return EvalSet(
        "demos-pose",
        tuple(movements),
        description=(
            f"the demonstrator's {count} recordings per skill shipped with the skills (direct "
            "control, full pose), candidates from each run's recovered layout, skills fitted "
            "leave-one-out."
        ),
    )
