"""One trial of the simulated study: a simulated user does the task with one method."""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lfdassist.assist import make_controller
from lfdassist.command import CommandScale
from lfdassist.dmp import Skill
from lfdassist.sim import DT, make_world
from lfdassist.skills import shipped_skills
from lfdassist.study._metrics import trial_metrics
from lfdassist.study._protocol import TrialSpec
from lfdassist.study._runner import TrialResult
from lfdassist.tasks import paper_layout
from lfdassist.users import SimulatedUser, population

__all__ = ["StudyConfig", "default_workers", "load_skills", "run_study_trial"]


@dataclass(frozen=True)
class StudyConfig:
    """How every trial of a study is run.

    Parameters
    ----------
    users : int
        Users per population (the paper: 6).
    trials : int
        Trials per method and user (the paper: 5).
    methods : tuple of str
        Controllers compared.
    populations : tuple of str
        User populations; each gets its own users and its own statistics.
    backend : {"mujoco", "kinematic"}
    seed : int
        Study seed (users, trial seeds).
    max_time : float
        A trial not finished by then counts as failed, s.
    skills : str or None
        Folder of ``reach.json``, ``pour.json``, ``return.json``; None: the shipped ones.
    scale : CommandScale
    params : mapping of str to mapping, optional
        Parameter overrides per method, as ``make_controller`` takes them
        (e.g. ``{"dmp": {"velocity_state": "robot"}}``).
    """

    users: int = 6
    trials: int = 5
    methods: tuple[str, ...] = ("dmp", "hindsight", "direct")
    populations: tuple[str, ...] = ("demo-like", "direct", "axis")
    backend: str = "kinematic"
    seed: int = 0
    max_time: float = 180.0
    skills: str | None = None
    scale: CommandScale = field(default_factory=CommandScale)
    params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)


def load_skills(folder: str | None) -> dict[str, Skill]:
    """The skills of a study (``None``: the shipped ones), loaded once per process."""
    return _skills(None if folder is None else str(Path(folder)))


@functools.lru_cache(maxsize=4)
def _skills(folder: str | None) -> dict[str, Skill]:
    return shipped_skills(folder)


def run_study_trial(spec: TrialSpec, config: StudyConfig) -> TrialResult:
    """Run one trial: the spec's user does the whole task with the spec's method.

    Parameters
    ----------
    spec : TrialSpec
    config : StudyConfig

    Returns
    -------
    TrialResult
    """
    from lfdassist.episode import run_episode  # it imports the study's log columns

    skills = load_skills(config.skills)
    params = population(spec.population, config.users, seed=config.seed)[spec.user]
    user = SimulatedUser(params, seed=spec.seed)
    layout = paper_layout()
    world = make_world(config.backend, layout)
    world.reset(layout)

    def controller_for(subtask: str):  # type: ignore[no-untyped-def]
        return make_controller(
            spec.method, skills[subtask], config.params.get(spec.method), config.scale
        )

    episode = run_episode(world, layout, user, controller_for, config.max_time, config.scale)
    final = episode.final
    metrics = trial_metrics(
        episode.log,
        DT,
        success=final.success,
        spill=final.spilled,
        poured=final.in_bowl,
        assisted=spec.method != "direct",
        time_limit=config.max_time,
        outcome=episode.outcome,
    )
    return TrialResult(spec, dict(metrics.as_dict()), episode.log)


def default_workers() -> int:
    """Parallel processes by default: the machine's cores (at least 1)."""
    return max(1, os.cpu_count() or 1)
