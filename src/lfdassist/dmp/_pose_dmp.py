"""Pose DMP: a position DMP and, for 6-DoF skills, a quaternion DMP sharing one phase."""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lfdassist.dmp._basis import BasisFunctions, rollout_phases, rollout_times
from lfdassist.dmp._gains import DMPGains
from lfdassist.dmp._generalisation import check_mode
from lfdassist.dmp._orientation import QuaternionDMP
from lfdassist.dmp._position import PositionDMP, fit_forcing_weights
from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose, normalize_quaternion

__all__ = ["PoseDMP", "PoseRollout"]

_FEATURES: weakref.WeakKeyDictionary[BasisFunctions, dict[tuple[float, ...], np.ndarray]] = (
    weakref.WeakKeyDictionary()
)
"""Per basis, the features of the last rollouts' phases, by ``(tau, dt, alpha_x, K)``."""

_FEATURES_KEPT = 4
"""Phase sequences whose features are kept per basis."""


def _rollout_features(
    basis: BasisFunctions, tau: float, dt: float, alpha_x: float, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The phases of a rollout at ``t`` and at the midpoints, and their features.

    They are the same for every start and goal (a controller rolls its skill out to each
    of its goals from each new start), so the features are computed once and kept,
    read-only. Shapes (K,), (K - 1,), (2K - 1, N).
    """
    x_knots, x_mid = rollout_phases(t, tau, dt, alpha_x)
    kept = _FEATURES.setdefault(basis, {})
    key = (tau, dt, alpha_x, float(t.size))
    features = kept.get(key)
    if features is None:
        features = basis.features(np.concatenate([x_knots, x_mid]))
        features.flags.writeable = False
        if len(kept) >= _FEATURES_KEPT:
            del kept[next(iter(kept))]
        kept[key] = features
    return x_knots, x_mid, features


_FORCING: weakref.WeakKeyDictionary[
    PoseDMP,
    dict[
        tuple[float, ...], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]
    ],
] = weakref.WeakKeyDictionary()
"""Per pose DMP, the learned forcing of the last rollouts' phases, by the key of
:data:`_FEATURES`: the features it was computed from, the phases at the knots and at the
midpoints, then the position's and the orientation's ``features @ weights``."""


def _rollout_forcing(
    dmp: PoseDMP, tau: float, dt: float, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """The phases of a rollout at ``t`` and at the midpoints, and the learned forcing there.

    The phases and the learned forcing ``features @ weights`` of a rollout depend on the
    skill alone (a controller rolls its skill out to each of its goals at each reset), so
    they are computed once and kept, read-only, as long as the features they were
    computed from are (:func:`_rollout_features`). Shapes (K,), (K - 1,), (2K - 1, d)
    (the knots' rows, then the midpoints'), and (K, 3) for the orientation (None without
    one).
    """
    pos, ori = dmp.position, dmp.orientation
    key = (tau, dt, pos.gains.alpha_x, float(t.size))
    kept = _FORCING.setdefault(dmp, {})
    entry = kept.get(key)
    basis_kept = _FEATURES.get(pos.basis)
    if entry is None or basis_kept is None or basis_kept.get(key) is not entry[0]:
        x_knots, x_mid, features = _rollout_features(pos.basis, tau, dt, pos.gains.alpha_x, t)
        raw_p = features @ pos.weights
        raw_q = None if ori is None else features[: t.size] @ ori.weights
        for array in (x_knots, x_mid, raw_p, raw_q):
            if array is not None:
                array.flags.writeable = False
        if key not in kept and len(kept) >= _FEATURES_KEPT:
            del kept[next(iter(kept))]
        entry = kept[key] = (features, x_knots, x_mid, raw_p, raw_q)
    return entry[1], entry[2], entry[3], entry[4]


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

    def forcing_maps(
        self,
        start_position: np.ndarray,
        goal_position: np.ndarray,
        start_orientation: np.ndarray | None = None,
        goal_orientation: np.ndarray | None = None,
        transforms: tuple[np.ndarray, np.ndarray | None] | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Forcing of ``n`` movements as ``F(x) = A @ (features(x) @ weights) + b * x``.

        The form of :meth:`transforms` that the compiled step takes: every generalisation
        mode is a matrix ``A`` (the transform; ``K I`` for ``hoffmann``) and an offset
        ``b`` (zero; ``-K (g - y0)`` for ``hoffmann``).

        Parameters
        ----------
        start_position, goal_position : numpy.ndarray, shape (n, d)
        start_orientation, goal_orientation : numpy.ndarray, shape (n, 4), optional
        transforms : tuple of numpy.ndarray, optional
            :meth:`transforms` of these starts and goals, if already computed (a
            controller that also rolls the movements out computes them once).

        Returns
        -------
        A_position : numpy.ndarray, shape (n, d, d)
        b_position : numpy.ndarray, shape (n, d)
        A_orientation : numpy.ndarray, shape (n, 3, 3)
        b_orientation : numpy.ndarray, shape (n, 3)
            Zeros when the DMP or the movements have no orientation.
        """
        t_p, t_q = (None, None) if transforms is None else transforms
        a_p, b_p = self.position._forcing_map(start_position, goal_position, t_p)
        n = start_position.shape[0]
        if self.orientation is None or start_orientation is None or goal_orientation is None:
            return a_p, b_p, np.zeros((n, 3, 3)), np.zeros((n, 3))
        a_q, b_q = self.orientation._forcing_map(start_orientation, goal_orientation, t_q)
        return a_p, b_p, a_q, b_q

    def rollout(
        self,
        start: Pose,
        goal: Pose,
        duration: float | None = None,
        dt: float = 0.01,
        start_velocity: np.ndarray | None = None,
        transforms: tuple[np.ndarray, np.ndarray | None] | None = None,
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
        transforms : tuple of numpy.ndarray, optional
            The forcing transforms of this start and goal, (d, d) and (3, 3) or None
            (a row of :meth:`transforms`), if already computed. The orientation's is
            used where normalising the start's and the goal's quaternion changes
            neither (the rollout's transform is that of the normalised ones).

        Returns
        -------
        PoseRollout

        Raises
        ------
        InvalidInputError
            If a pose does not fit the DMP, the duration or period is out of range (see
            :func:`lfdassist.dmp.check_rollout`), or the trajectory overflows (a start or
            goal of 1e300 m) or is otherwise not finite.
        """
        self._check(start, "start")
        self._check(goal, "goal")
        try:
            with np.errstate(over="raise", divide="raise", invalid="raise"):
                result = self._rollout(start, goal, duration, dt, start_velocity, transforms)
        except (FloatingPointError, OverflowError) as exc:
            raise InvalidInputError(
                f"rollout: the trajectory overflows ({exc}); expected start and goal "
                "positions in m within reach"
            ) from exc
        parts = [result.position, result.velocity]
        if result.orientation is not None:
            parts.append(result.orientation)
        if not all(np.isfinite(a).all() for a in parts):
            raise InvalidInputError(
                "rollout: the trajectory is not finite; expected start and goal positions "
                "in m within reach"
            )
        return result

    def _rollout(
        self,
        start: Pose,
        goal: Pose,
        duration: float | None,
        dt: float,
        start_velocity: np.ndarray | None,
        transforms: tuple[np.ndarray, np.ndarray | None] | None = None,
    ) -> PoseRollout:
        n = self.dim
        v0 = None if start_velocity is None else np.asarray(start_velocity, dtype=float)
        pos, ori = self.position, self.orientation
        if ori is not None and not self._shares_phase(duration):
            t, y, v = pos.rollout(
                start.position, goal.position, duration, dt, None if v0 is None else v0[:n]
            )
            _, q, w = ori.rollout(
                start.quaternion, goal.quaternion, duration, dt, None if v0 is None else v0[n:]
            )
            return PoseRollout(t, y, q, np.concatenate([v, w], axis=1))
        # One phase drives both parts: their features at the sample times are the same,
        # and so is their learned forcing for every start and goal (kept).
        tau, t = rollout_times(duration, pos.tau, dt, pos.basis.size)
        x_knots, x_mid, raw_p, raw_q = _rollout_forcing(self, tau, dt, t)
        t_p, t_q = (None, None) if transforms is None else transforms
        v0 = np.zeros(self.velocity_size) if v0 is None else v0
        y, z = pos._rollout(
            np.array(start.position), np.array(goal.position), tau * v0[:n], tau, dt,
            x_knots, x_mid, raw_p, t_p,
        )  # fmt: skip
        if ori is None or raw_q is None:
            return PoseRollout(t, y, None, z / tau)
        q0, q1 = normalize_quaternion(start.quaternion), normalize_quaternion(goal.quaternion)
        if t_q is not None and not (
            np.array_equal(q0, start.quaternion) and np.array_equal(q1, goal.quaternion)
        ):
            t_q = None  # given for the quaternions before normalising
        q, eta = ori._rollout(q0, q1, tau * v0[n:], tau, dt, x_knots, raw_q, t_q)
        return PoseRollout(t, y, q, np.concatenate([z, eta], axis=1) / tau)

    def _shares_phase(self, duration: float | None) -> bool:
        """Whether both parts roll out on the same times, phase and basis."""
        pos, ori = self.position, self.orientation
        assert ori is not None
        return (
            (duration is not None or pos.tau == ori.tau)
            and pos.gains.alpha_x == ori.gains.alpha_x
            and (
                pos.basis is ori.basis
                or (
                    np.array_equal(pos.basis.centers, ori.basis.centers)
                    and np.array_equal(pos.basis.widths, ori.basis.widths)
                )
            )
        )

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
        if not demos or not has_q.pop():
            return cls(PositionDMP.fit([(t, y) for t, y, _ in demos], n_basis, checked, gains))
        gains = DMPGains() if gains is None else gains
        pos = PositionDMP.forcing_targets([(t, y) for t, y, _ in demos], checked, gains)
        ori = QuaternionDMP.forcing_targets(
            [(t, q) for t, _, q in demos if q is not None], checked, gains
        )
        # Both parts are regressed on the same phases, hence the same features and normal
        # matrix: one solve for the six columns.
        basis = BasisFunctions.make(n_basis, gains.alpha_x)
        targets = [
            np.concatenate([a, b], axis=1) for a, b in zip(pos.targets, ori.targets, strict=True)
        ]
        weights = fit_forcing_weights(pos.phases, targets, basis)
        w_p, w_q = np.ascontiguousarray(weights[:, :3]), np.ascontiguousarray(weights[:, 3:])
        return cls(
            PositionDMP(w_p, basis, pos.tau, pos.ref_start, pos.ref_goal, checked, gains),
            QuaternionDMP(w_q, basis, ori.tau, ori.ref_start, ori.ref_goal, checked, gains),
        )
