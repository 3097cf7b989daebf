"""Pose DMP: a position DMP and, for 6-DoF skills, a quaternion DMP sharing one phase."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lfdassist.dmp._gains import DMPGains
from lfdassist.dmp._generalisation import check_mode
from lfdassist.dmp._orientation import QuaternionDMP
from lfdassist.dmp._position import PositionDMP
from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose

__all__ = ["PoseDMP", "PoseRollout"]


@dataclass(frozen=True, eq=False)
class PoseRollout:
    """An open-loop rollout.

    Attributes
    ----------
    t : numpy.ndarray, shape (K,)
        s.
    position : numpy.ndarray, shape (K, n)
        m.
    orientation : numpy.ndarray, shape (K, 4) or None
        Scalar-last unit quaternions.
    velocity : numpy.ndarray, shape (K, m)
        Twist ``(vx, vy, vz, wx, wy, wz)`` in m/s and rad/s, or the n linear velocities.
    """

    t: np.ndarray
    position: np.ndarray
    orientation: np.ndarray | None
    velocity: np.ndarray


@dataclass(frozen=True, eq=False)
class PoseDMP:
    """Position DMP plus optional orientation DMP, driven by one phase.

    The state's velocity is a twist: ``(vx, vy, vz, wx, wy, wz)`` (m/s, rad/s) for 6-DoF
    skills, the ``n`` linear velocities for position-only skills.
    """

    position: PositionDMP
    orientation: QuaternionDMP | None = None

    def __post_init__(self) -> None:
        if self.orientation is not None and self.position.dim != 3:
            raise InvalidInputError("pose DMP: an orientation DMP needs a 3-D position DMP")

    @property
    def tau(self) -> float:
        """Learned duration, s."""
        return self.position.tau

    @property
    def dim(self) -> int:
        """Position dimension."""
        return self.position.dim

    @property
    def velocity_size(self) -> int:
        """Number of twist components: 6 with orientation, else the position dimension."""
        return 6 if self.orientation is not None else self.dim

    def _check(self, pose: Pose, name: str) -> None:
        if pose.dim != self.dim:
            raise InvalidInputError(f"{name}: expected a {self.dim}-D position, got {pose.dim}-D")
        if self.orientation is not None and pose.orientation is None:
            raise InvalidInputError(f"{name}: this skill needs an orientation")

    def step(
        self,
        pose: Pose,
        velocity: np.ndarray,
        phase: float,
        dt: float,
        start: Pose,
        goal: Pose,
    ) -> tuple[Pose, np.ndarray]:
        """Advance one period from an arbitrary pose and velocity at a given phase.

        Parameters
        ----------
        pose : Pose
            Current pose (the robot's, online).
        velocity : numpy.ndarray, shape (m,)
            The DMP's own carried twist, m/s and rad/s.
        phase : float
            Phase in ``(0, 1]``.
        dt : float
            Period, s.
        start, goal : Pose
            Start and goal of the movement.

        Returns
        -------
        pose : Pose
            Pose after the step.
        velocity : numpy.ndarray, shape (m,)
            Twist after the step.
        """
        for p, name in ((pose, "pose"), (start, "start"), (goal, "goal")):
            self._check(p, name)
        n = self.dim
        y, v = self.position.step(
            pose.position, velocity[:n], phase, dt, start.position, goal.position
        )
        if self.orientation is None:
            return Pose(y), v
        q, w = self.orientation.step(
            pose.quaternion,
            velocity[n:],
            phase,
            dt,
            start.quaternion,
            goal.quaternion,
        )
        return Pose(y, q), np.concatenate([v, w])

    def transforms(
        self,
        start_position: np.ndarray,
        goal_position: np.ndarray,
        start_orientation: np.ndarray | None = None,
        goal_orientation: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Forcing transforms of ``n`` movements, to be reused while they last.

        Parameters
        ----------
        start_position, goal_position : numpy.ndarray, shape (n, d)
        start_orientation, goal_orientation : numpy.ndarray, shape (n, 4), optional

        Returns
        -------
        position : numpy.ndarray, shape (n, d, d)
        orientation : numpy.ndarray, shape (n, 3, 3) or None
        """
        position = self.position.transform(start_position, goal_position)
        if self.orientation is None or start_orientation is None or goal_orientation is None:
            return position, None
        return position, self.orientation.transform(start_orientation, goal_orientation)

    def step_velocities(
        self,
        position: np.ndarray,
        orientation: np.ndarray | None,
        velocity: np.ndarray,
        phase: np.ndarray,
        dt: float,
        start_position: np.ndarray,
        goal_position: np.ndarray,
        start_orientation: np.ndarray | None,
        goal_orientation: np.ndarray | None,
        transforms: tuple[np.ndarray, np.ndarray | None],
    ) -> np.ndarray:
        """Step ``n`` movements (one per candidate goal) from one pose; their new twists.

        The batch form of :meth:`step` used in the control loop: every movement starts
        from the robot's current pose with its own carried twist, phase, start and goal.

        Parameters
        ----------
        position : numpy.ndarray, shape (d,)
            The robot's position, m.
        orientation : numpy.ndarray, shape (4,) or None
            The robot's orientation (needed when the DMP has one).
        velocity : numpy.ndarray, shape (n, m)
            Carried twists, m/s and rad/s.
        phase : numpy.ndarray, shape (n,)
        dt : float
            Period, s.
        start_position, goal_position : numpy.ndarray, shape (n, d)
        start_orientation, goal_orientation : numpy.ndarray, shape (n, 4) or None
        transforms : tuple
            From :meth:`transforms` for these starts and goals.

        Returns
        -------
        numpy.ndarray, shape (n, m)
            Twists after the step.
        """
        d = self.dim
        _, v = self.position.step(
            position,
            velocity[:, :d],
            phase,
            dt,
            start_position,
            goal_position,
            transform=transforms[0],
        )
        if self.orientation is None or orientation is None:
            return v
        assert start_orientation is not None and goal_orientation is not None
        _, w = self.orientation.step(
            orientation,
            velocity[:, d:],
            phase,
            dt,
            start_orientation,
            goal_orientation,
            transform=transforms[1],
        )
        return np.concatenate([v, w], axis=1)

    def rollout(
        self,
        start: Pose,
        goal: Pose,
        duration: float | None = None,
        dt: float = 0.01,
        start_velocity: np.ndarray | None = None,
    ) -> PoseRollout:
        """Open-loop trajectory from ``start`` to ``goal``.

        Parameters
        ----------
        start, goal : Pose
        duration : float, optional
            s; default the learned duration.
        dt : float, optional
            s.
        start_velocity : numpy.ndarray, shape (m,), optional
            Initial twist; default zero.

        Returns
        -------
        PoseRollout
        """
        self._check(start, "start")
        self._check(goal, "goal")
        n = self.dim
        v0 = None if start_velocity is None else np.asarray(start_velocity, dtype=float)
        t, y, v = self.position.rollout(
            start.position, goal.position, duration, dt, None if v0 is None else v0[:n]
        )
        if self.orientation is None:
            return PoseRollout(t, y, None, v)
        _, q, w = self.orientation.rollout(
            start.quaternion,
            goal.quaternion,
            duration,
            dt,
            None if v0 is None else v0[n:],
        )
        return PoseRollout(t, y, q, np.concatenate([v, w], axis=1))

    @classmethod
    def fit(
        cls,
        demos: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray | None]],
        n_basis: int = 50,
        mode: str = "planar",
        gains: DMPGains | None = None,
    ) -> PoseDMP:
        """Fit to demonstrations ``(t, position, orientation-or-None)``.

        Parameters
        ----------
        demos : sequence of (t, position, orientation)
            ``t`` (N_k,) s; ``position`` (N_k, n) m; ``orientation`` (N_k, 4) or None.
            Either all demonstrations have orientations or none has.
        n_basis : int, optional
        mode : {"ijspeert", "hoffmann", "similarity", "planar"}, optional
        gains : DMPGains, optional

        Returns
        -------
        PoseDMP
        """
        checked = check_mode(mode)
        has_q = {q is not None for _, _, q in demos}
        if len(has_q) > 1:
            raise InvalidInputError("fit: either every demonstration has orientations or none has")
        position = PositionDMP.fit([(t, y) for t, y, _ in demos], n_basis, checked, gains)
        if not demos or not has_q.pop():
            return cls(position)
        orientation = QuaternionDMP.fit(
            [(t, q) for t, _, q in demos if q is not None], n_basis, checked, gains
        )
        return cls(position, orientation)
