"""The paper's DMP-based assistive controller (Algorithm 1, DESIGN §4-5).

Per candidate goal, a DMP is stepped from the robot's current pose with its own carried
velocity and the phase estimated from the robot's progress; its velocity, in command
space, is that goal's assistive command ``u_a(g)``. The angle between the user's command
and each ``u_a(g)`` drives the goal belief, the top belief sets the blending factor, and
the blend of the user's command with the top goal's ``u_a`` is executed with the norm of
the user's command.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from lfdassist.assist._arbitration import Arbitration, LinearArbitration
from lfdassist.assist._base import ControlOutput
from lfdassist.assist._blend import BlendMode, blend
from lfdassist.command import CommandScale
from lfdassist.dmp import LOGIT_FLOOR, BasisFunctions, PhaseEstimator, QuaternionDMP, Skill
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal, validate_step
from lfdassist.predict import DEFAULT_ZERO_ASSIST_COST, DMPCosinePredictor
from lfdassist.spatial import DEFAULT_RHO, Pose, pose_distances, pose_velocity

__all__ = ["BlendAxes", "CompareMode", "DMPAssistConfig", "DMPController", "VelocityState"]

CompareMode = Literal["active", "full"]
VelocityState = Literal["dmp", "robot"]
BlendAxes = Literal["all", "active"]


_NO_ORIENTATION = np.zeros(0)
_NO_ORIENTATION.flags.writeable = False

_NO_ORIENTATION_DMP = QuaternionDMP(
    np.zeros((2, 3)), BasisFunctions.make(2), 1.0, np.zeros(4), np.zeros(4)
)
"""Stands in for the orientation DMP of a position-only skill (never stepped)."""


@dataclass(frozen=True)
class DMPAssistConfig:
    """Options of the DMP controller; the defaults are the paper's method.

    Parameters
    ----------
    arbitration : Arbitration, optional
        Transfer from top belief to blending factor; default the paper's linear ramp
        (``p_min = 0.2``, ``p_max = 0.9``).
    blend : {"direction", "literal"}, optional
        ``direction`` scales ``u_a`` to ``|u_h|`` before blending (default); ``literal``
        is the paper's eq. 9 as written. Both rescale the result to ``|u_h|``.
    blend_axes : {"all", "active"}, optional
        Components of ``u_a`` blended into the command. ``all`` (default, the paper's
        6-DoF blend): the assistance also moves the axes of the other joystick mode
        (e.g. turns the wrist while the user translates), and at full assistance a
        rotation command is executed along the DMP's direction, which may be a pure
        translation. ``active``: only the components of the mode the user is in, so a
        rotation command always rotates.
    compare : {"active", "full"}, optional
        Components of ``u_a`` compared with ``u_h`` in the likelihood. ``active``
        (default) compares within the joystick mode the user is in (translation and/or
        rotation, whichever part of ``u_h`` is non-zero), since a 3-axis joystick can only
        express one mode at a time; ``full`` compares all six components as the paper's
        eq. 6 literally does, which lowers every goal's cosine by its DMP's motion in the
        other mode.
    pause_limit : float, optional
        Zero input longer than this (s) restarts the movement from the current pose (1 s).
    restart_on_pause : bool, optional
        Whether a long pause restarts the movement (Algorithm 1; default True).
    keep_belief_on_pause : bool, optional
        Whether the goal belief survives a long pause (default True); it is always reset
        by :meth:`DMPController.reset` (new subtask).
    belief_floor : float or None, optional
        Log-belief floor in nats (see :class:`lfdassist.predict.LogBelief`): no goal's
        log-belief stays more than this below the top one. Default 20: a belief below
        ``e^-20`` of the top one changes alpha by less than 1e-8, yet it can recover within
        a fraction of a second when the user changes goal, where the unbounded sum would
        need as long as the user had driven elsewhere (any floating-point implementation
        of eq. 7 has a floor, near ``e^-745``). ``None`` is the paper's unbounded form.
    zero_assist_cost : float, optional
        Angle cost of a goal whose ``u_a`` is zero (rad; default pi/2).
    goal_tolerance : float, optional
        ``delta_dmp``: pose distance (m) under which the predicted goal counts as
        reached (default 0.02 m).
    rho : float, optional
        Rotation weight of the pose distance, m/rad.
    handover_at_goal : bool, optional
        Within ``goal_tolerance`` of the predicted goal's pose the DMP has finished its
        movement; the controller then executes the user's command unchanged (alpha 0)
        and does not update the belief, so the user does the last millimetres (a grasp,
        the pour's final tilt, a placement) alone. Without it (False, the paper's
        literal form) the direction blend scales the DMP's vanishing velocity at its goal
        up to the user's speed, so the robot moves in whatever direction the residual
        points. Default True.
    velocity_state : {"dmp", "robot"}, optional
        The velocity each goal's DMP steps from. ``dmp`` (default, DESIGN §5): its own
        carried velocity, as if the DMP ran alongside the robot. ``robot``: the robot's
        measured twist (the pose difference over the last control period), so that the
        DMP's acceleration steers the motion the robot actually has.
    scale : CommandScale, optional
        Command-space scale of twists.
    """

    arbitration: Arbitration = field(default_factory=LinearArbitration)
    blend: BlendMode = "direction"
    blend_axes: BlendAxes = "all"
    compare: CompareMode = "active"
    pause_limit: float = 1.0
    restart_on_pause: bool = True
    keep_belief_on_pause: bool = True
    belief_floor: float | None = 20.0
    zero_assist_cost: float = DEFAULT_ZERO_ASSIST_COST
    goal_tolerance: float = 0.02
    rho: float = DEFAULT_RHO
    handover_at_goal: bool = True
    velocity_state: VelocityState = "dmp"
    scale: CommandScale = field(default_factory=CommandScale)

    def __post_init__(self) -> None:
        if self.velocity_state not in ("dmp", "robot"):
            raise InvalidInputError(
                f"velocity_state: expected 'dmp' or 'robot', got {self.velocity_state!r}"
            )
        if self.blend not in ("direction", "literal"):
            raise InvalidInputError(f"blend: expected 'direction' or 'literal', got {self.blend!r}")
        if self.blend_axes not in ("all", "active"):
            raise InvalidInputError(
                f"blend_axes: expected 'all' or 'active', got {self.blend_axes!r}"
            )
        if self.compare not in ("active", "full"):
            raise InvalidInputError(f"compare: expected 'active' or 'full', got {self.compare!r}")
        if not (np.isfinite(self.goal_tolerance) and self.goal_tolerance > 0):
            raise InvalidInputError(f"goal_tolerance: expected > 0 m, got {self.goal_tolerance}")
        if not (np.isfinite(self.rho) and self.rho >= 0):
            raise InvalidInputError(f"rho: expected >= 0 m/rad, got {self.rho}")


class DMPController:
    """DMP-based goal prediction and blended assistance behind the controller interface.

    Parameters
    ----------
    skill : Skill
        The skill of the current subtask (reach, pour, return); applied to each candidate
        goal's pose to give that goal's end-effector goal pose.
    config : DMPAssistConfig, optional
    """

    def __init__(self, skill: Skill, config: DMPAssistConfig | None = None) -> None:
        self.skill = skill
        self.config = DMPAssistConfig() if config is None else config
        self._goals: list[Goal] = []
        self._targets: list[Pose] = []
        self._starts: list[Pose] = []
        self._velocity = np.zeros((0, skill.dmp.velocity_size))
        self._assistive = np.zeros((0, skill.dmp.velocity_size))
        self._phases = np.zeros(0)
        self._distances = np.zeros(0)
        self._phase = PhaseEstimator(
            skill.duration, skill.dmp.position.gains.alpha_x, self.config.pause_limit
        )
        self._predictor = DMPCosinePredictor(
            1, self.config.zero_assist_cost, self.config.belief_floor
        )
        self._scale_vector = self.config.scale.vector(skill.dmp.velocity_size)
        self._start_p = self._goal_p = np.zeros((0, skill.dmp.dim))
        self._start_q: np.ndarray | None = None
        self._goal_q: np.ndarray | None = None
        self._start_distance = np.zeros(0)
        self._belief = np.zeros(0)
        self._top = 0
        self._kernel = _StepKernel(skill)
        # Read once per step: looked up here, not through the skill and the config.
        self._size = skill.dmp.velocity_size
        self._dim = skill.dmp.dim
        self._needs_orientation = skill.dmp.orientation is not None
        self._by_mode = self.config.compare == "active"
        self._measure = self.config.velocity_state == "robot"
        self._active_axes_only = self.config.blend_axes == "active"
        self._previous: Pose | None = None

    @property
    def goals(self) -> list[Goal]:
        """The current candidate goals."""
        return list(self._goals)

    @property
    def goal_poses(self) -> list[Pose]:
        """End-effector goal pose of each candidate (the skill applied to it)."""
        return list(self._targets)

    @property
    def phases(self) -> np.ndarray:
        """Phase of each goal's DMP at the last active step, shape (n,)."""
        return self._phases.copy()

    @property
    def elapsed(self) -> float:
        """``t_e``: active input time since the movement (re)started, s."""
        return self._phase.elapsed

    @property
    def belief(self) -> np.ndarray:
        """Belief per goal, shape (n,)."""
        return self._predictor.probabilities

    def reset(self, goals: Sequence[Goal], pose: Pose) -> None:
        """Start a subtask: uniform belief, each goal's movement starting at ``pose``.

        Parameters
        ----------
        goals : sequence of Goal
            Candidate goals (objects); at least one.
        pose : Pose
            The robot's current pose.
        """
        if not goals:
            raise InvalidInputError("reset: expected at least one candidate goal")
        self._check_pose(pose)
        self._goals = list(goals)
        self._targets = [self.skill.goal_for(g.pose) for g in self._goals]
        n = len(self._goals)
        self._reset_belief()
        self._assistive = np.zeros((n, self.skill.dmp.velocity_size))
        self._phases = np.ones(n)
        self._restart(pose)

    def _check_pose(self, pose: Pose) -> None:
        if pose.position.size != self._dim or (
            self._needs_orientation and pose.orientation is None
        ):
            dmp = self.skill.dmp
            kind = f"{dmp.dim}-D position" + (" and an orientation" if dmp.orientation else "")
            raise InvalidInputError(f"pose: the skill {self.skill.name!r} needs a {kind}")

    def _restart(self, pose: Pose) -> None:
        """Make ``pose`` the start of every goal's movement, at rest."""
        n = len(self._goals)
        dmp = self.skill.dmp
        self._starts = [pose] * n
        self._start_p = np.tile(pose.position, (n, 1))
        self._goal_p = np.array([g.position for g in self._targets])
        has_q = dmp.orientation is not None
        self._start_q = np.tile(pose.quaternion, (n, 1)) if has_q else None
        self._goal_q = np.array([g.quaternion for g in self._targets]) if has_q else None
        self._kernel.restart(
            dmp.forcing_maps(self._start_p, self._goal_p, self._start_q, self._goal_q),
            self._goal_p,
            self._goal_q,
        )
        rho = self.config.rho
        self._start_distance = pose_distances(
            self._start_p, self._goal_p, self._start_q, self._goal_q, rho
        )
        self._velocity = np.zeros((n, dmp.velocity_size))
        self._phase.reset()
        self._previous = None

    def _reset_belief(self) -> None:
        """Uniform belief over the current goals."""
        self._predictor.reset(len(self._goals))
        self._belief = self._predictor.probabilities
        self._top = int(np.argmax(self._belief))

    def step(self, pose: Pose, command: np.ndarray, dt: float) -> ControlOutput:
        """One control step (Algorithm 1's loop body).

        Parameters
        ----------
        pose : Pose
            The robot's current end-effector pose.
        command : numpy.ndarray, shape (m,)
            User command, command space.
        dt : float
            Control period, s.

        Returns
        -------
        ControlOutput
        """
        if not self._goals:
            raise InvalidInputError("step: call reset(goals, pose) first")
        self._check_pose(pose)
        user = validate_step(pose, command, dt, self._size)
        peak = max(map(abs, user.tolist()), default=0.0)
        active = peak > 0.0
        config = self.config
        if self._phase.advance(active, dt) and config.restart_on_pause:
            self._restart(pose)
            if not config.keep_belief_on_pause:
                self._reset_belief()
        if self._measure:
            self._measure_velocity(pose, dt)
        handover = False
        if active:
            self._assist(pose, dt)
            # The step just measured every goal's pose distance from this pose.
            handover = config.handover_at_goal and bool(
                self._distances[self._top] < config.goal_tolerance
            )
        if active and not handover:
            belief = np.empty(len(self._goals))
            self._top = self._predictor._observe(
                user, self._assistive, self._kernel.all_axes, self._by_mode,
                self._kernel.costs, belief,
            )  # fmt: skip
            self._belief = belief
        top = self._top
        belief = self._belief.copy()
        assistive = self._assistive[top].copy()
        if handover:
            return ControlOutput(user.copy(), assistive, belief, 0.0, top, self._goals[top].name)
        alpha = config.arbitration(float(belief[top]))
        if self._active_axes_only:
            executed = blend(user, self._within_mode(user, assistive), alpha, config.blend)
        else:
            executed = blend(user, assistive, alpha, config.blend)
        return ControlOutput(executed, assistive, belief, alpha, top, self._goals[top].name)

    def _within_mode(self, user: np.ndarray, assistive: np.ndarray) -> np.ndarray:
        """``assistive`` without the components of the joystick mode not in use."""
        kept = assistive.copy()
        d = self._dim
        if not np.any(user[:d]):
            kept[:d] = 0.0
        if not np.any(user[d:]):
            kept[d:] = 0.0
        return kept

    def notice_input(self) -> None:
        """The user operated the joystick without deflecting it (pressed the mode button).

        A mode switch is not a pause: the pause of Algorithm 1 (``pause_limit`` without
        input) counts from the last deflection or button press.
        """
        self._phase.paused = 0.0

    def _measure_velocity(self, pose: Pose, dt: float) -> None:
        """Seed every goal's DMP velocity with the robot's twist over the last period."""
        previous, self._previous = self._previous, pose
        if previous is None:
            return
        if self._needs_orientation:
            twist = pose_velocity(previous, pose, dt)
        else:
            twist = (pose.position - previous.position) / dt
        if np.all(np.isfinite(twist)):
            self._velocity[:] = twist

    def _assist(self, pose: Pose, dt: float) -> None:
        """Step every goal's DMP from ``pose`` and store ``u_a(g)`` in command space.

        One compiled call (``dmp._kernels.step_goals``): the phase of each goal
        (:meth:`PhaseEstimator.phases`), then one step of its pose DMP
        (:meth:`PoseDMP.step_velocities`); non-finite twists count as zero.
        """
        q = pose.orientation if self._goal_q is not None else None
        self._phases = np.empty(len(self._goals))
        self._assistive = np.empty_like(self._velocity)
        self._distances = np.empty(len(self._goals))
        self._kernel.step(
            pose.position,
            _NO_ORIENTATION if q is None else q,
            self._velocity,
            self._phase.elapsed,
            self.config.rho,
            self._start_distance,
            dt,
            self._scale_vector,
            self._phases,
            self._assistive,
            self._distances,
        )

    def at_goal(self, pose: Pose) -> bool:
        """Whether ``pose`` is within ``goal_tolerance`` of the predicted goal's pose."""
        target = self._targets[int(np.argmax(self._predictor.probabilities))]
        d = pose_distances(
            pose.position, target.position, pose.orientation, target.orientation, self.config.rho
        )
        return bool(d < self.config.goal_tolerance)


class _StepKernel:
    """A skill's arrays in the form the compiled batch step takes, and the call itself.

    Parameters
    ----------
    skill : Skill
    """

    def __init__(self, skill: Skill) -> None:
        from lfdassist.dmp import kernels as _kernels

        self._kernel = _kernels.step_goals
        dmp = skill.dmp
        pos = dmp.position
        ori = dmp.orientation if dmp.orientation is not None else _NO_ORIENTATION_DMP
        self._constants = (
            float(skill.duration),
            pos.gains.alpha_x,
        )
        self._parts = []
        for part, k in ((pos, dmp.dim), (ori, 3)):
            basis = part.basis
            if part.weights.shape != (basis.size, k) or basis.widths.shape != basis.centers.shape:
                raise InvalidInputError(
                    f"skill {skill.name!r}: DMP weights of shape {part.weights.shape} do not "
                    f"fit {basis.size} bases and {k} dimensions"
                )
            self._parts.append(
                (
                    np.ascontiguousarray(basis.centers, dtype=float),
                    np.ascontiguousarray(basis.widths, dtype=float),
                    np.ascontiguousarray(part.weights, dtype=float),
                    np.array([part.tau, part.gains.alpha_z, part.gains.beta_z], dtype=float),
                )
            )
        self._shared_basis = bool(
            np.array_equal(pos.basis.centers, ori.basis.centers)
            and np.array_equal(pos.basis.widths, ori.basis.widths)
        )
        self.all_axes = np.ones(dmp.velocity_size, dtype=bool)
        self.costs = np.zeros(0)
        self._maps = [np.zeros((0, 1, 1)), np.zeros((0, 1)), np.zeros((0, 3, 3)), np.zeros((0, 3))]
        self._goal_p = np.zeros((0, dmp.dim))
        self._goal_q = np.zeros((0, 0))

    def restart(
        self,
        maps: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        goal_p: np.ndarray,
        goal_q: np.ndarray | None,
    ) -> None:
        """Take the forcing maps (``PoseDMP.forcing_maps``) and goals of a new movement."""
        self._maps = [np.ascontiguousarray(m, dtype=float) for m in maps]
        self._goal_p = np.ascontiguousarray(goal_p, dtype=float)
        n = goal_p.shape[0]
        self._goal_q = np.zeros((n, 0)) if goal_q is None else np.ascontiguousarray(goal_q)
        self.costs = np.zeros(n)

    def step(
        self,
        position: np.ndarray,
        orientation: np.ndarray,
        velocity: np.ndarray,
        elapsed: float,
        rho: float,
        start_distance: np.ndarray,
        dt: float,
        scale: np.ndarray,
        phases: np.ndarray,
        assistive: np.ndarray,
        distances: np.ndarray,
    ) -> None:
        """Update each goal's twist in ``velocity``; fill phases, assistive, distances."""
        duration, alpha_x = self._constants
        a_p, b_p, a_q, b_q = self._maps
        (c_p, w_p, weights_p, gains_p), (c_q, w_q, weights_q, gains_q) = self._parts
        self._kernel(
            position, orientation, velocity, elapsed, duration, alpha_x, rho, float(dt),
            start_distance, self._goal_p, self._goal_q, a_p, b_p, a_q, b_q,
            c_p, w_p, weights_p, gains_p, c_q, w_q, weights_q, gains_q, self._shared_basis,
            LOGIT_FLOOR,
            scale, phases, assistive, distances,
        )  # fmt: skip
