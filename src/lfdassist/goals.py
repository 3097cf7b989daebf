"""Candidate goals and the check of one control step's inputs.

The value types shared by the predictors (:mod:`lfdassist.predict`), the controllers
(:mod:`lfdassist.assist`), the task (:mod:`lfdassist.tasks`) and the files
(:mod:`lfdassist.io`); they sit below all of them, so none of those packages imports
another to name a goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NoReturn

import numpy as np
import numpy.typing as npt

from lfdassist._validation import finite_array
from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose

__all__ = ["Goal", "check_pose_kind", "refuse_step", "validate_step"]

# lfdassist: kernel constants
_MAX_AXIS = 1.0 + 1e-9
"""Largest accepted command axis; the tolerance absorbs rounding in callers' scaling."""


@dataclass(frozen=True)
class Goal:
    """A candidate goal: a named object and its pose in the base frame.

    Parameters
    ----------
    name : str
        Name of the object (``"bottle"``, ``"cup"``, ...).
    pose : Pose
        The object's pose, m (and orientation, if known). Controllers that assist towards
        an end-effector pose derive it from this (the DMP controller applies its skill's
        object-relative goal).
    """

    name: str
    pose: Pose


def validate_step(pose: Pose, command: np.ndarray, dt: float, size: int) -> np.ndarray:
    """Check one step's inputs and return the command as a float array.

    Parameters
    ----------
    pose : Pose
        The robot's pose (already validated by :class:`Pose`).
    command : array-like, shape (size,)
        The user's command, each axis in ``[-1, 1]``.
    dt : float
        Control period, s; must be finite and > 0.
    size : int
        Expected number of command axes.

    Returns
    -------
    numpy.ndarray, shape (size,)

    Raises
    ------
    InvalidInputError
        If the command has the wrong size, is not finite or leaves ``[-1, 1]``, or ``dt``
        is not a positive finite number.
    """
    del pose
    try:
        u = np.array(command, dtype=float)
    except (TypeError, ValueError):
        u = np.zeros(0)
    if u.shape == (size,):
        values = u.tolist()
        # The common case, checked in well under a microsecond. A NaN can hide from
        # max(); it cannot from the sum of values that are all at most 1 in magnitude.
        if (
            max(map(abs, values), default=0.0) <= _MAX_AXIS
            and math.isfinite(sum(values))
            and 0.0 < dt < math.inf
        ):
            return u
    return _checked(command, dt, size)


def _checked(command: npt.ArrayLike, dt: float, size: int) -> np.ndarray:
    """The checks that name what is wrong with a step's inputs; the command if nothing is."""
    u = finite_array(command, "user command", (size,))
    if np.any(np.abs(u) > _MAX_AXIS):
        raise InvalidInputError(
            f"user command: each axis must lie in [-1, 1] (command space), got {u.tolist()}"
        )
    if not (np.isfinite(dt) and dt > 0.0):
        raise InvalidInputError(f"dt: expected a positive finite period in s, got {dt}")
    return u


def refuse_step(command: npt.ArrayLike, dt: float, size: int) -> NoReturn:
    """Raise the error that names what is wrong with a step's command or period.

    For a caller whose own check (a kernel's, with :func:`validate_step`'s bounds) has
    refused them.

    Parameters
    ----------
    command : array-like, shape (size,)
        The user's command, as given.
    dt : float
        Control period, s.
    size : int
        Expected number of command axes.

    Raises
    ------
    InvalidInputError
        Always: the command's shape, a non-finite axis, an axis outside ``[-1, 1]``, or
        ``dt``, whichever comes first.
    """
    _checked(command, dt, size)
    raise InvalidInputError(
        f"user command: refused (command {command!r}, dt {dt!r}, {size} axes expected)"
    )


def check_pose_kind(who: str, pose: Pose, dim: int, has_orientation: bool) -> None:
    """Refuse a pose of another kind than the one a controller was reset with.

    Parameters
    ----------
    who : str
        Name used at the start of the message (``"direct control"``, ...).
    pose : Pose
        The pose of this step.
    dim : int
        Position dimension at reset.
    has_orientation : bool
        Whether the pose at reset had an orientation.

    Raises
    ------
    InvalidInputError
        If the dimension or the presence of an orientation differs.
    """
    if pose.dim != dim or pose.has_orientation != has_orientation:
        raise InvalidInputError(
            f"{who}: pose is {pose.dim}-D "
            f"{'with' if pose.has_orientation else 'without'} orientation, expected "
            f"{dim}-D {'with' if has_orientation else 'without'} (as at reset)"
        )
