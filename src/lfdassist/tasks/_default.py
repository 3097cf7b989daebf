"""The pouring task, read from ``tasks/data/pour.toml``, and its scenes by their old names.

:data:`POUR` is the loaded definition; :data:`SUBTASKS`, :data:`LAYOUTS`,
:func:`paper_layout`, :func:`clear_layout`, :func:`random_layout` and
:func:`layout_named` read it.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np

from lfdassist.tasks._definition import TaskDefinition, load_task
from lfdassist.tasks._layout import SceneLayout
from lfdassist.tasks._subtasks import Subtask

__all__ = [
    "LAYOUTS",
    "POUR",
    "SUBTASKS",
    "clear_layout",
    "layout_named",
    "paper_layout",
    "pour_task",
    "random_layout",
]

POUR: TaskDefinition = load_task("pour")
"""The pouring task (``lfdassist/tasks/data/pour.toml``)."""

SUBTASKS: tuple[Subtask, ...] = POUR.subtasks
"""The pouring task's subtasks in order: ``reach`` (the bottle), ``pour`` (into the
bowl), ``return`` (the bottle to its spot)."""

LAYOUTS: dict[str, Callable[[], SceneLayout]] = {
    name: partial(POUR.layout, name) for name in POUR.layout_names
}
"""The study's scenes by name: ``paper`` (the distractor on the carry path) and ``clear``
(the distractor off every path), each a function returning a new :class:`SceneLayout`."""


def pour_task() -> TaskDefinition:
    """The pouring task's definition (:data:`POUR`)."""
    return POUR


def paper_layout() -> SceneLayout:
    """The default scene: the paper's Fig. 3 (``[layouts.paper]`` of ``pour.toml``).

    The bottle in front of the robot, the cup beside it on the way to the bowl (so that
    it competes as a goal both when reaching for the bottle and when carrying it to the
    bowl), the bowl on the other side, two free spots.
    """
    return POUR.layout("paper")


def clear_layout() -> SceneLayout:
    """The paper layout with the distractor (the cup) off every path (``[layouts.clear]``)."""
    return POUR.layout("clear")


def layout_named(name: str) -> SceneLayout:
    """The scene of :data:`LAYOUTS` called ``name``.

    Raises
    ------
    InvalidInputError
        If there is no scene of that name (the message lists them).
    """
    return POUR.layout(name)


def random_layout(seed: int | np.random.Generator | None = None) -> SceneLayout:
    """A random scene with the structure of :func:`paper_layout` (``[random_layout]``).

    The bottle and the bowl are drawn on an arc of radius 0.50-0.60 m in front of the
    robot, at least 0.30 m apart; the cup stands near the middle of the way between them
    (offset sideways by up to 4 cm), so that it competes with the bottle when reaching and
    with the bowl when pouring; two free spots are drawn on the arc away from everything
    (:func:`lfdassist.tasks._layout.draw_layout`).

    Parameters
    ----------
    seed : int or numpy.random.Generator, optional

    Returns
    -------
    SceneLayout
    """
    return POUR.random_layout(seed)
