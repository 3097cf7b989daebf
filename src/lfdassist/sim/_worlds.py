"""The simulation backends by name."""

from __future__ import annotations

from lfdassist.errors import InvalidInputError
from lfdassist.sim._base import TaskWorld
from lfdassist.sim._kinematic import KinematicWorld
from lfdassist.sim._mujoco import MujocoWorld
from lfdassist.tasks import SceneLayout, TaskConfig

__all__ = ["BACKENDS", "make_world"]

BACKENDS = ("mujoco", "kinematic")
"""Names of the simulation backends."""


def make_world(
    backend: str = "mujoco", layout: SceneLayout | None = None, config: TaskConfig | None = None
) -> TaskWorld:
    """A world of the named backend.

    Parameters
    ----------
    backend : {"mujoco", "kinematic"}, optional
        :class:`~lfdassist.sim.MujocoWorld` (physics) or
        :class:`~lfdassist.sim.KinematicWorld` (ideal twist integration).
    layout : SceneLayout, optional
        The scene; default :func:`~lfdassist.tasks.paper_layout`.
    config : TaskConfig, optional
        The task's parameters and definition (default: the pouring task's).

    Returns
    -------
    TaskWorld

    Raises
    ------
    InvalidInputError
        If ``backend`` is not one of :data:`BACKENDS`.
    """
    if backend == "mujoco":
        return MujocoWorld(layout, config)
    if backend == "kinematic":
        return KinematicWorld(layout, config)
    raise InvalidInputError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
