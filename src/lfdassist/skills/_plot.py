"""Plots of skills (the shipped ones or a user's): towards their own objects and the others."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from lfdassist.dmp import Skill
from lfdassist.io import Trajectory, atomic_write
from lfdassist.sim import make_world
from lfdassist.tasks import SUBTASKS, candidate_goals, paper_layout

__all__ = ["plot_skills"]


def plot_skills(
    skills: Mapping[str, Skill],
    demos: Mapping[str, Sequence[Trajectory]],
    path: str | os.PathLike[str],
    source: str = "Shipped skills",
) -> None:
    """Top view and height profile of each skill applied to every candidate of its subtask.

    Each skill is rolled out open loop from its demonstrations' mean start to the goal it
    gives at every candidate of its subtask in the default layout; the demonstrations are
    drawn in grey.

    Parameters
    ----------
    skills : mapping of str to Skill
        ``reach``, ``pour`` and ``return``.
    demos : mapping of str to sequence of Trajectory
        Their demonstrations.
    path : path-like
        PNG to write.
    source : str, optional
        Where the skills came from, the start of the figure's title (default: the
        shipped skills; ``lfdassist skills plot --skills DIR`` gives ``Skills of DIR``).
    """
    layout = paper_layout()
    world = make_world("kinematic", layout)
    objects = world.reset(layout).objects
    fig = Figure(figsize=(11, 6.5), dpi=110)
    axes = fig.subplots(2, 3)
    for col, sub in enumerate(SUBTASKS):
        skill = skills[sub.name]
        top, side = axes[0, col], axes[1, col]
        for demo in demos.get(sub.name, []):
            top.plot(demo.position[:, 0], demo.position[:, 1], color="0.8", linewidth=0.8)
            side.plot(demo.t / demo.t[-1], demo.position[:, 2], color="0.8", linewidth=0.8)
        for goal in candidate_goals(sub, objects, layout):
            target = skill.goal_for(goal.pose)
            roll = skill.dmp.rollout(skill.demo_start, target, dt=0.02)
            style = "-" if goal.name == sub.intended else "--"
            line = top.plot(roll.position[:, 0], roll.position[:, 1], style, label=goal.name)[0]
            top.plot(*target.position[:2], "o", color=line.get_color())
            side.plot(roll.t / roll.t[-1], roll.position[:, 2], style, color=line.get_color())
        top.set_title(f"{sub.name} (T = {skill.duration:.1f} s)")
        top.set_xlabel("x (m)")
        top.set_ylabel("y (m)")
        top.set_aspect("equal", adjustable="datalim")
        top.legend(fontsize=7)
        side.set_xlabel("normalised time")
        side.set_ylabel("z (m)")
        side.set_ylim(bottom=min(0.0, float(np.min(side.get_ylim()))))
    fig.suptitle(f"{source}: demonstrations (grey) and rollouts to each candidate goal")
    fig.tight_layout()
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png")
