"""The skills shipped with lfdassist, learned from shipped demonstrations.

``data/demos`` holds the demonstrations recorded by :func:`record_demonstrations` and
``data/<skill>.json`` the skills learned from them; ``lfdassist skills build`` makes both
again.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from lfdassist.dmp import Skill, fit_skill
from lfdassist.io import Trajectory
from lfdassist.skills._record import (
    SKILLS,
    read_demonstrations,
    record_demonstrations,
    write_demonstrations,
)

__all__ = ["DATA", "N_BASIS", "build_skills", "learn_skills", "shipped_skills"]

DATA = Path(__file__).parent / "data"
"""Folder of the shipped demonstrations (``demos/``) and skills (``<skill>.json``)."""

N_BASIS = 50
"""Basis functions per dimension of the shipped skills."""


def learn_skills(
    demos: Mapping[str, Sequence[Trajectory]], n_basis: int = N_BASIS, mode: str = "planar"
) -> dict[str, Skill]:
    """Fit one skill per subtask from its demonstrations (goals relative to their targets)."""
    return {s: fit_skill(list(demos[s]), n_basis=n_basis, mode=mode, name=s) for s in SKILLS}


def shipped_skills(folder: str | os.PathLike[str] | None = None) -> dict[str, Skill]:
    """The skills ``reach``, ``pour`` and ``return`` (from ``folder``, default the shipped ones)."""
    base = DATA if folder is None else Path(folder)
    return {s: Skill.load(base / f"{s}.json") for s in SKILLS}


def build_skills(
    folder: str | os.PathLike[str] | None = None,
    n: int = 6,
    backend: str = "kinematic",
    seed: int = 0,
    say: Callable[[str], None] | None = None,
) -> dict[str, Skill]:
    """Record demonstrations, learn the skills and write both to ``folder`` (default: shipped).

    ``say``, when given, is called with a line per stage and one with its duration.
    """
    tell = say or (lambda text: None)
    base = DATA if folder is None else Path(folder)
    started = time.perf_counter()
    tell(f"the demonstrator records {n} demonstration(s) of each skill ({backend})")
    demos = record_demonstrations(n, backend, seed)
    for old in (base / "demos").glob("*.parquet") if (base / "demos").is_dir() else []:
        old.unlink()
    write_demonstrations(demos, base / "demos")
    tell(f"  done ({time.perf_counter() - started:.1f} s); learning the skills")
    started = time.perf_counter()
    skills = learn_skills(read_demonstrations(base / "demos"))
    for name, skill in skills.items():
        skill.save(base / f"{name}.json")
    tell(f"  done ({time.perf_counter() - started:.1f} s)")
    return skills
