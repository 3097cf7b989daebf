"""Direct control: the robot executes the user's joystick command as it is.

No assistance. The belief is uniform over the candidates unless a goal predictor is given
(e.g. to log goal-prediction accuracy under direct control); it is never acted upon.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from lfdassist.assist._base import ControlOutput
from lfdassist.command import command_size
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal, check_pose_kind, validate_step
from lfdassist.spatial import Pose

__all__ = ["DirectController", "GoalPredictor"]


@runtime_checkable
class GoalPredictor(Protocol):
    """Anything that keeps a belief over candidate goals from the user's commands."""

    def reset(self, goals: Sequence[Goal], pose: Pose) -> None:
        """Start over with candidate ``goals`` from ``pose``."""
        ...

    def update(self, pose: Pose, command: np.ndarray, dt: float) -> np.ndarray:
        """Belief over the goals, shape (n_goals,), after one step of user input."""
        ...


class DirectController:
    """Direct joystick control behind the controller interface.

    Parameters
    ----------
    predictor : GoalPredictor, optional
        Source of the reported belief; default a uniform belief.
    """

    def __init__(self, predictor: GoalPredictor | None = None) -> None:
        self.predictor = predictor
        self._goals: tuple[Goal, ...] = ()
        self._pose: Pose | None = None

    def reset(self, goals: Sequence[Goal], pose: Pose) -> None:
        """Start a subtask with candidate ``goals`` from the robot's current ``pose``."""
        if len(goals) == 0:
            raise InvalidInputError("direct control: expected at least one candidate goal")
        self._goals = tuple(goals)
        self._pose = pose
        if self.predictor is not None:
            self.predictor.reset(goals, pose)

    def step(self, pose: Pose, command: np.ndarray, dt: float) -> ControlOutput:
        """Execute the user's command.

        Parameters
        ----------
        pose : Pose
            The robot's current end-effector pose (same dimension and orientation
            presence as at reset).
        command : numpy.ndarray, shape (m,)
            The user's command, command space.
        dt : float
            Control period, s.

        Returns
        -------
        ControlOutput
            ``executed`` equal to the command, ``assistive`` zeros, ``alpha`` 0.
        """
        if self._pose is None:
            raise InvalidInputError("direct control: call reset(goals, pose) first")
        check_pose_kind("direct control", pose, self._pose.dim, self._pose.has_orientation)
        u = validate_step(pose, command, dt, command_size(pose.dim, pose.has_orientation))
        n = len(self._goals)
        belief = (
            np.full(n, 1.0 / n) if self.predictor is None else self.predictor.update(pose, u, dt)
        )
        top = int(np.argmax(belief))
        return ControlOutput(
            executed=u,
            assistive=np.zeros_like(u),
            belief=belief,
            alpha=0.0,
            goal=top,
            goal_name=self._goals[top].name,
        )
