"""The task's skills: recording demonstrations with the demonstrator, learning, shipped skills."""

from lfdassist.skills._plot import plot_skills
from lfdassist.skills._record import (
    SKILL_TARGETS,
    SKILLS,
    moving_span,
    read_demonstrations,
    record_demonstrations,
    write_demonstrations,
)
from lfdassist.skills._shipped import DATA, N_BASIS, build_skills, learn_skills, shipped_skills

__all__ = [
    "DATA",
    "N_BASIS",
    "SKILLS",
    "SKILL_TARGETS",
    "build_skills",
    "learn_skills",
    "moving_span",
    "plot_skills",
    "read_demonstrations",
    "record_demonstrations",
    "shipped_skills",
    "write_demonstrations",
]
