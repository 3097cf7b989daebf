"""Labelled sets from the simulated users driving the task under direct control.

Every user of a population (:func:`lfdassist.users.population`) does the whole task on the
paper's layout with direct control, so the motion is the user's own and no predictor's
assistance shapes it. Each completed subtask of a trial becomes one movement: the rows of
that subtask from the first to the last with a non-zero user twist (the mode switch
before the first motion and the grasp or release after the last are dropped), the
subtask's candidate goals at the layout's objects, the subtask's intended goal, and the
subtask's skill. A subtask the trial did not complete (a timeout) is left out.

Two variants per population, with the same rows:

- ``pose``: positions and orientations, the full twist, goals with their frames'
  orientations, the shipped skills;
- ``position``: positions and the translational twist only, position-only goals, and
  position-only skills fitted from the shipped demonstrations' positions
  (:func:`position_skills`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from lfdassist.assist import Controller, make_controller
from lfdassist.dmp import Skill, fit_skill
from lfdassist.episode import Episode
from lfdassist.errors import InvalidInputError
from lfdassist.evaluate._data import EvalSet, Movement, Tag
from lfdassist.goals import Goal
from lfdassist.io import Trajectory
from lfdassist.sim import BACKENDS, make_world
from lfdassist.skills import DATA, N_BASIS, SKILLS, read_demonstrations, shipped_skills
from lfdassist.spatial import Pose
from lfdassist.tasks import SUBTASKS, SceneLayout, candidate_goals, paper_layout
from lfdassist.users import POPULATIONS, SimulatedUser, UserParams, population

__all__ = ["position_skills", "simulated_sets", "subtask_movements"]

_TWIST = ["vx", "vy", "vz", "wx", "wy", "wz"]


def position_skills(demos: Mapping[str, Sequence[Trajectory]] | None = None) -> dict[str, Skill]:
    """Position-only skills fitted from demonstrations' positions.

    Parameters
    ----------
    demos : mapping of str to sequence of Trajectory, optional
        Per skill, its demonstrations (default: the shipped ones). Orientations and the
        angular twist are dropped and each target keeps its position only (so the goal
        offset is stored in the base frame's axes); fitted with the shipped skills'
        settings (:data:`lfdassist.skills.N_BASIS` bases, mode ``planar``).

    Returns
    -------
    dict of str to Skill
        ``reach``, ``pour`` and ``return``, named ``<skill>-position``.
    """
    demos = read_demonstrations(DATA / "demos") if demos is None else demos
    skills = {}
    for name in SKILLS:
        items = [
            Trajectory(
                d.t,
                d.position,
                twist=None if d.twist is None else d.twist[:, :3],
                target=None if d.target is None else Pose(d.target.position),
                source=d.source,
            )
            for d in demos[name]
        ]
        skills[name] = fit_skill(items, n_basis=N_BASIS, mode="planar", name=f"{name}-position")
    return skills


def _objects(layout: SceneLayout) -> dict[str, Pose]:
    return {"bottle": layout.bottle.pose, "cup": layout.cup.pose, "bowl": layout.bowl.pose}


def subtask_movements(
    episode: Episode, layout: SceneLayout, name: str
) -> list[tuple[str, Trajectory, tuple[Goal, ...], str]]:
    """Cut a direct-control episode into one movement per completed subtask (full pose).

    Parameters
    ----------
    episode : Episode
        A run of :func:`lfdassist.episode.run_episode` (or the compiled loop).
    layout : SceneLayout
        Its layout.
    name : str
        Prefix of the movements' names (``<name>-<subtask>``).

    Returns
    -------
    list of (name, trajectory, goals, intended)
        The subtask's active rows (first to last non-zero user twist), its candidates, its
        intended goal.
    """
    log = episode.log
    if log.empty:
        return []
    last = int(log["subtask"].max())
    out = []
    for sub in SUBTASKS:
        done = sub.index < last or (sub.index == last and episode.final.success)
        if not done:
            continue
        part: pd.DataFrame = log[log["subtask"] == sub.index]
        moving = np.flatnonzero(np.any(part[_TWIST].to_numpy() != 0.0, axis=1))
        if moving.size < 2:
            continue
        part = part.iloc[int(moving[0]) : int(moving[-1]) + 1]
        intended = set(part["intended"])
        if intended != {sub.intended}:
            raise InvalidInputError(
                f"{name}: subtask {sub.name}: intended goals {sorted(intended)}"
            )
        trajectory = Trajectory(
            part["t"].to_numpy(),
            part[["x", "y", "z"]].to_numpy(),
            part[["qx", "qy", "qz", "qw"]].to_numpy(),
            part[_TWIST].to_numpy(),
            source=f"{name}-{sub.name}",
        )
        goals = candidate_goals(sub, _objects(layout), layout)
        out.append((f"{name}-{sub.name}", trajectory, goals, sub.intended))
    return out


def _position_only(log: Trajectory) -> Trajectory:
    assert log.twist is not None
    return Trajectory(log.t, log.position, twist=log.twist[:, :3], source=log.source)


def _run(
    backend: str, params: UserParams, seed: int, max_time: float
) -> tuple[Episode, SceneLayout]:
    """One direct-control trial on the paper's layout, in the compiled loop."""
    from lfdassist.engine import run_compiled_episode

    layout = paper_layout()
    world = make_world(backend, layout)
    world.reset(layout)
    user = SimulatedUser(params, seed=seed)

    def direct(_: str) -> Controller:
        return make_controller("direct")

    return run_compiled_episode(world, layout, user, direct, max_time), layout  # type: ignore[arg-type]


def simulated_sets(
    users: int = 3,
    trials: int = 1,
    seed: int = 0,
    backend: str = "kinematic",
    populations: Sequence[str] = POPULATIONS,
    max_time: float = 180.0,
    say: Callable[[str], None] | None = None,
) -> list[EvalSet]:
    """Two sets per population (``sim-<population>-pose`` and ``-position``).

    Parameters
    ----------
    users : int, optional
        Users drawn per population (:func:`lfdassist.users.population` with ``seed``).
    trials : int, optional
        Trials per user; trial ``k`` of user ``u`` of the ``p``-th population uses the seed
        drawn from ``numpy.random.default_rng([seed, p, u, k])``.
    seed : int, optional
    backend : {"kinematic", "mujoco"}, optional
        The world; either runs in the compiled loop (the study's; the same trials as
        :func:`lfdassist.episode.run_episode`).
    populations : sequence of str, optional
    max_time : float, optional
        A trial stops after this long, s; its unfinished subtask is left out.
    say : callable, optional
        Called with a line naming each population as its trials start.

    Returns
    -------
    list of EvalSet
    """
    if backend not in BACKENDS:
        raise InvalidInputError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    if users < 1 or trials < 1:
        raise InvalidInputError(f"users and trials: expected at least 1, got {users}, {trials}")
    pose_skills = shipped_skills()
    pos_skills = position_skills()
    sets = []
    for p, pop in enumerate(populations):
        if say is not None:
            say(f"  {pop}: {users} user(s) x {trials} trial(s) ({p + 1} of {len(populations)})")
        drawn = population(pop, users, seed=seed)
        full: list[Movement] = []
        flat: list[Movement] = []
        for u, params in enumerate(drawn):
            for k in range(trials):
                trial_seed = int(np.random.default_rng([seed, p, u, k]).integers(2**31))
                episode, layout = _run(backend, params, trial_seed, max_time)
                for name, log, goals, intended in subtask_movements(episode, layout, f"u{u}-t{k}"):
                    subtask = name.rsplit("-", 1)[1]
                    tags: dict[str, Tag] = {
                        "population": pop,
                        "user": u,
                        "trial": k,
                        "subtask": subtask,
                        "style": params.style,
                    }
                    full.append(
                        Movement(name, log, goals, intended, pose_skills[subtask], tags, name)
                    )
                    flat_goals = tuple(Goal(g.name, Pose(g.pose.position)) for g in goals)
                    flat.append(
                        Movement(
                            name,
                            _position_only(log),
                            flat_goals,
                            intended,
                            pos_skills[subtask],
                            tags,
                            name,
                        )
                    )
        what = (
            f"simulated '{pop}' users ({users} users x {trials} trials, seed {seed}, "
            f"{backend} backend) on direct control, one movement per completed subtask"
        )
        sets.append(EvalSet(f"sim-{pop}-pose", tuple(full), description=what + "; full pose."))
        sets.append(
            EvalSet(
                f"sim-{pop}-position",
                tuple(flat),
                description=what
                + "; position only, with skills fitted from the demonstrations' positions.",
            )
        )
    return sets
