"""One trial of the simulated study: a simulated user does the task with one method."""

from __future__ import annotations

import dataclasses
import functools
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lfdassist.assist import make_controller
from lfdassist.command import CommandScale
from lfdassist.dmp import Skill
from lfdassist.errors import InvalidInputError
from lfdassist.sim import DT, make_world
from lfdassist.skills import shipped_skills
from lfdassist.study._job import TrialResult
from lfdassist.study._metrics import trial_metrics
from lfdassist.study._protocol import TrialSpec
from lfdassist.tasks import LAYOUTS, TaskConfig, TaskDefinition, load_task
from lfdassist.users import SimulatedUser, UserParams, population, with_overrides

__all__ = [
    "ENGINES",
    "StudyConfig",
    "compiled_methods",
    "default_workers",
    "load_skills",
    "run_study_trial",
    "warm_methods",
]

LAYOUT_NAMES = tuple(LAYOUTS)
"""The study's scenes by name (:data:`lfdassist.tasks.LAYOUTS`)."""

ENGINES = ("auto", "python")
"""How trials run: ``auto``, in the compiled loop (:mod:`lfdassist.engine`) where it runs
the method on the backend and in Python otherwise; ``python``, always in
:func:`lfdassist.episode.run_episode`. Both give the same trials bit for bit."""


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
    layout : {"paper", "clear"}
        The scene (:data:`lfdassist.tasks.LAYOUTS`): ``paper``, the distractor (the cup)
        on the carry path as in the paper's Fig. 3; ``clear``, the cup moved off every path.
    user : mapping of str to number or str, optional
        User-parameter overrides applied to every drawn user of every population
        (:func:`lfdassist.users.with_overrides`: a number sets the parameter, ``xF``
        scales each user's own value by ``F``), e.g. ``{"speed": "x0.8"}``.
    task : str
        The task: a shipped task's name (``pour``, the paper's) or a task definition
        file (:func:`lfdassist.tasks.load_task`); ``layout`` names one of its layouts.
        Each subtask's skill is the one of its name (``skills``).
    """

    users: int = 6
    trials: int = 5
    methods: tuple[str, ...] = ("dmp", "hindsight", "direct")
    populations: tuple[str, ...] = ("people",)
    backend: str = "kinematic"
    seed: int = 0
    max_time: float = 180.0
    skills: str | None = None
    scale: CommandScale = field(default_factory=CommandScale)
    params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    layout: str = "paper"
    user: Mapping[str, Any] = field(default_factory=dict)
    task: str = "pour"


def study_task(task: str) -> TaskDefinition:
    """The task of a study (:attr:`StudyConfig.task`), read once per process and file state.

    A definition file is read again when its size or modification time changed.
    """
    path = Path(task)
    if not path.is_file():
        return _read_task(task, None)  # a shipped task's name, or a path load_task refuses
    state = path.stat()
    return _read_task(task, (state.st_mtime_ns, state.st_size))


@functools.lru_cache(maxsize=8)
def _read_task(task: str, stamp: tuple[int, int] | None) -> TaskDefinition:
    return load_task(task)


def load_skills(folder: str | None) -> dict[str, Skill]:
    """The skills of a study (``None``: the shipped ones), loaded once per process."""
    return _skills(None if folder is None else str(Path(folder)))


@functools.lru_cache(maxsize=4)
def _skills(folder: str | None) -> dict[str, Skill]:
    return shipped_skills(folder)


def compiled_methods(config: StudyConfig, engine: str = "auto") -> set[str]:
    """The methods of ``config`` whose trials run in the compiled loop under ``engine``."""
    from lfdassist.engine import compiled_kind

    if engine not in ENGINES:
        raise InvalidInputError(f"--engine: expected one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "python":
        return set()
    skill = load_skills(config.skills).get(study_task(config.task).subtasks[0].name)
    return {
        m
        for m in config.methods
        if compiled_kind(make_controller(m, skill, config.params.get(m), config.scale)) is not None
    }


def run_study_trial(spec: TrialSpec, config: StudyConfig, engine: str = "auto") -> TrialResult:
    """Run one trial: the spec's user does the whole task with the spec's method.

    Parameters
    ----------
    spec : TrialSpec
    config : StudyConfig
    engine : {"auto", "python"}, optional
        Where the trial runs (:data:`ENGINES`); the result is the same.

    Returns
    -------
    TrialResult
    """
    from lfdassist.engine import run_compiled_episode
    from lfdassist.episode import run_episode  # it imports the study's log columns

    skills = load_skills(config.skills)
    drawn = _users(spec.population, config.users, config.seed)[spec.user]
    params = with_overrides(drawn, config.user)
    user = SimulatedUser(params, seed=spec.seed)
    task = study_task(config.task)
    layout = task.layout(config.layout)
    world = make_world(config.backend, layout, TaskConfig(task=task))
    world.reset(layout)

    def controller_for(subtask: str):  # type: ignore[no-untyped-def]
        return make_controller(
            spec.method, skills.get(subtask), config.params.get(spec.method), config.scale
        )

    compiled = _runs_compiled(spec.method, config, engine)
    run = run_compiled_episode if compiled else run_episode
    episode = run(world, layout, user, controller_for, config.max_time, config.scale)  # type: ignore[arg-type]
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


@functools.lru_cache(maxsize=8)
def _users(name: str, n: int, seed: int) -> tuple[UserParams, ...]:
    """The drawn users of a population (:func:`lfdassist.users.population`), once per process."""
    return tuple(population(name, n, seed=seed))


WARM_TIME = 0.1
"""Simulated seconds of the trial :func:`warm_methods` runs per method, s."""


def warm_methods(plan: Sequence[TrialSpec], config: StudyConfig, engine: str = "auto") -> None:
    """Run the first :data:`WARM_TIME` s of one trial of each method of ``plan``, here.

    A trial calls compiled kernels outside the compiled loop too (the DMP controller's
    rollouts and its prior, at each subtask's start); the first time on a machine they
    are compiled where they are first called. A study calls this before it forks its
    workers, so that they find those kernels ready instead of each compiling them
    (8-25 s per worker on the shared 2-core machine); afterwards they are loaded from
    the disk cache in a fraction of a second. Nothing is written: the trials are not the
    study's.

    Parameters
    ----------
    plan : sequence of TrialSpec
        The study's trials; the first of each method is run.
    config : StudyConfig
    engine : {"auto", "python"}, optional
    """
    short = dataclasses.replace(config, max_time=WARM_TIME)
    first: dict[str, TrialSpec] = {}
    for spec in plan:
        first.setdefault(spec.method, spec)
    for spec in first.values():
        run_study_trial(spec, short, engine)


_COMPILED: dict[tuple[object, ...], bool] = {}


def _runs_compiled(method: str, config: StudyConfig, engine: str) -> bool:
    """Whether ``method``'s trials run compiled (:func:`compiled_methods`), remembered."""
    params = config.params.get(method) or {}
    key = (
        method,
        repr(sorted(params.items())),
        config.backend,
        config.skills,
        config.scale,
        engine,
    )
    if key not in _COMPILED:
        _COMPILED[key] = method in compiled_methods(config, engine)
    return _COMPILED[key]


def default_workers() -> int:
    """Parallel processes by default: the machine's cores (at least 1)."""
    return max(1, os.cpu_count() or 1)
