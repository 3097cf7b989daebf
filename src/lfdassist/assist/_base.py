"""The interface that every assistance controller implements.

A controller is reset with the candidate goals of the current subtask and the robot's
pose, then called once per control step with the robot's pose, the user's command and the
period. The DMP method, the hindsight-optimization baseline and direct control all follow
it, so the study can swap them by name.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from lfdassist._validation import finite_array
from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose

__all__ = [
    "ControlOutput",
    "Controller",
    "Goal",
    "check_pose_kind",
    "notice_input",
    "validate_step",
]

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


@dataclass(frozen=True, eq=False)
class ControlOutput:
    """What a controller did in one control step.

    Attributes
    ----------
    executed : numpy.ndarray, shape (m,)
        Command sent to the robot, command space (each axis in ``[-1, 1]``).
    assistive : numpy.ndarray, shape (m,)
        The assistive command ``u_a`` of the predicted goal, command space (zeros for
        direct control).
    belief : numpy.ndarray, shape (n_goals,)
        Probability of each candidate goal, sums to 1.
    alpha : float
        Blending factor in ``[0, 1]`` (0 = the user's command alone).
    goal : int
        Index of the predicted goal (the top belief) among the candidates.
    goal_name : str
        Name of the predicted goal.
    """

    executed: np.ndarray
    assistive: np.ndarray
    belief: np.ndarray
    alpha: float
    goal: int
    goal_name: str


@runtime_checkable
class Controller(Protocol):
    """A shared-control policy: user command in, robot command out.

    A controller may also have a ``notice_input()`` method, which the episode and teleop
    loops call when the user presses the mode button (input that is not a deflection);
    the DMP controller uses it so that a mode switch does not count as a pause.
    """

    def reset(self, goals: Sequence[Goal], pose: Pose) -> None:
        """Start a subtask with candidate ``goals`` from the robot's current ``pose``."""
        ...

    def step(self, pose: Pose, command: np.ndarray, dt: float) -> ControlOutput:
        """Run one control step.

        Parameters
        ----------
        pose : Pose
            The robot's current end-effector pose.
        command : numpy.ndarray, shape (m,)
            The user's command in command space: 6 axes ``(vx, vy, vz, wx, wy, wz)`` for
            poses with orientation, else one per position dimension.
        dt : float
            Control period, s.

        Returns
        -------
        ControlOutput
        """
        ...


def notice_input(controller: Controller) -> None:
    """Tell ``controller`` that the user pressed the mode button, if it wants to know.

    Calls its ``notice_input()`` method where it has one (see :class:`Controller`).
    """
    notice = getattr(controller, "notice_input", None)
    if notice is not None:
        notice()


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
    u = finite_array(command, "user command", (size,))
    if np.any(np.abs(u) > _MAX_AXIS):
        raise InvalidInputError(
            f"user command: each axis must lie in [-1, 1] (command space), got {u.tolist()}"
        )
    if not (np.isfinite(dt) and dt > 0.0):
        raise InvalidInputError(f"dt: expected a positive finite period in s, got {dt}")
    return u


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
