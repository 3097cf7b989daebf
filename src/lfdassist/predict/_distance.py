"""Nearest-goal prediction: a belief from the distance to each goal alone.

A simple reference predictor with no memory and no use of the user's command:

``b(g) = softmax_g(-d_g / temperature)``, with ``d_g`` the smallest pose distance
``sqrt(|dp|^2 + (rho * angle)^2)`` (``rho`` in m/rad) from the robot's pose to the goal's target
poses; the rotation term counts when both poses have an orientation. The closest goal
always has the top belief; two goals ``temperature * ln(k)`` m apart in distance have
beliefs in the ratio ``k``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.special import softmax

from lfdassist.command import command_size
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal, check_pose_kind, validate_step
from lfdassist.predict._hindsight import TargetsFn, resolve_targets
from lfdassist.spatial import DEFAULT_RHO, Pose, pose_distance

__all__ = ["DEFAULT_TEMPERATURE", "DistancePredictor"]

DEFAULT_TEMPERATURE = 0.05
"""Default softmax temperature, m: a goal 5 cm closer than another is e times as likely,
so between objects about 0.25 m apart the belief is ~0.99 on the one the hand is at."""


class DistancePredictor:
    """Belief ``softmax(-d_g / temperature)`` over the candidate goals.

    Parameters
    ----------
    temperature : float, optional
        Softmax temperature, m (> 0).
    rho : float, optional
        Weight of rotation in the pose distance, m/rad (>= 0).
    targets : callable, optional
        ``Goal -> sequence of Pose``; default the goal's pose. A goal's distance is the
        smallest over its targets.
    """

    def __init__(
        self,
        temperature: float = DEFAULT_TEMPERATURE,
        rho: float = DEFAULT_RHO,
        targets: TargetsFn | None = None,
    ) -> None:
        if not (np.isfinite(temperature) and temperature > 0):
            raise InvalidInputError(f"distance temperature: expected > 0 m, got {temperature}")
        if not (np.isfinite(rho) and rho >= 0):
            raise InvalidInputError(f"distance rho: expected >= 0 m/rad, got {rho}")
        self.temperature = float(temperature)
        self.rho = float(rho)
        self._targets = targets
        self._goals: tuple[Goal, ...] = ()
        self._per_goal: list[list[Pose]] = []
        self._belief: np.ndarray | None = None
        self._pose: Pose | None = None

    @property
    def goals(self) -> tuple[Goal, ...]:
        """The current candidate goals."""
        return self._goals

    @property
    def belief(self) -> np.ndarray:
        """Current belief over the goals, shape (n_goals,)."""
        if self._belief is None:
            raise InvalidInputError("distance predictor: call reset(goals, pose) first")
        return self._belief.copy()

    def reset(self, goals: Sequence[Goal], pose: Pose) -> None:
        """Set the candidate goals; the belief is that of ``pose``."""
        per_goal = resolve_targets(goals, pose, self._targets)
        self._goals = tuple(goals)
        self._per_goal = per_goal
        self._pose = pose
        self._belief = self._from_pose(pose)

    def update(self, pose: Pose, command: np.ndarray, dt: float) -> np.ndarray:
        """Belief at ``pose``; ``command`` and ``dt`` are validated but not used.

        Parameters
        ----------
        pose : Pose
            The robot's pose (same dimension and orientation presence as at reset).
        command : numpy.ndarray, shape (m,)
            The user's command, command space.
        dt : float
            Control period, s.

        Returns
        -------
        numpy.ndarray, shape (n_goals,)
        """
        if self._pose is None:
            raise InvalidInputError("distance predictor: call reset(goals, pose) first")
        check_pose_kind("distance predictor", pose, self._pose.dim, self._pose.has_orientation)
        validate_step(pose, command, dt, command_size(pose.dim, pose.has_orientation))
        self._belief = self._from_pose(pose)
        return self._belief.copy()

    def _from_pose(self, pose: Pose) -> np.ndarray:
        d = np.array([min(pose_distance(pose, t, self.rho) for t in ts) for ts in self._per_goal])
        return softmax(-d / self.temperature)
