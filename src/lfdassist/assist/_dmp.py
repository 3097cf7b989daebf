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
from lfdassist.assist._base import ControlOutput, Goal, validate_step
from lfdassist.assist._blend import BlendMode, blend
from lfdassist.command import CommandScale
from lfdassist.dmp import PhaseEstimator, Skill
from lfdassist.errors import InvalidInputError
from lfdassist.predict._dmp_cosine import DEFAULT_ZERO_ASSIST_COST, DMPCosinePredictor
from lfdassist.spatial import DEFAULT_RHO, Pose, pose_distances

__all__ = ["CompareMode", "DMPAssistConfig", "DMPController"]

CompareMode = Literal["active", "full"]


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
    scale : CommandScale, optional
        Command-space scale of twists.
    """

    arbitration: Arbitration = field(default_factory=LinearArbitration)
    blend: BlendMode = "direction"
    compare: CompareMode = "active"
    pause_limit: float = 1.0
    restart_on_pause: bool = True
    keep_belief_on_pause: bool = True
    belief_floor: float | None = 20.0
    zero_assist_cost: float = DEFAULT_ZERO_ASSIST_COST
    goal_tolerance: float = 0.02
    rho: float = DEFAULT_RHO
    scale: CommandScale = field(default_factory=CommandScale)

    def __post_init__(self) -> None:
        if self.blend not in ("direction", "literal"):
            raise InvalidInputError(f"blend: expected 'direction' or 'literal', got {self.blend!r}")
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
        self._transforms: tuple[np.ndarray, np.ndarray | None] = (np.zeros((0, 1, 1)), None)
        self._start_distance = np.zeros(0)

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
        self._predictor.reset(n)
        self._assistive = np.zeros((n, self.skill.dmp.velocity_size))
        self._phases = np.ones(n)
        self._restart(pose)

    def _check_pose(self, pose: Pose) -> None:
        dmp = self.skill.dmp
        if pose.dim != dmp.dim or (dmp.orientation is not None and not pose.has_orientation):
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
        self._transforms = dmp.transforms(self._start_p, self._goal_p, self._start_q, self._goal_q)
        rho = self.config.rho
        self._start_distance = pose_distances(
            self._start_p, self._goal_p, self._start_q, self._goal_q, rho
        )
        self._velocity = np.zeros((n, dmp.velocity_size))
        self._phase.reset()

    def _compare_mask(self, command: np.ndarray) -> np.ndarray | None:
        if self.config.compare == "full" or command.size != 6:
            return None
        groups = [np.any(command[:3] != 0.0), np.any(command[3:] != 0.0)]
        return np.repeat(groups, 3)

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
        size = self.skill.dmp.velocity_size
        user = validate_step(pose, command, dt, size)
        active = bool(np.any(user != 0.0))
        if self._phase.advance(active, dt) and self.config.restart_on_pause:
            self._restart(pose)
            if not self.config.keep_belief_on_pause:
                self._predictor.reset(len(self._goals))
        if active:
            self._assist(pose, dt)
            self._predictor._update(user, self._assistive, self._compare_mask(user))
        belief = self._predictor.probabilities
        top = int(np.argmax(belief))
        alpha = self.config.arbitration(float(belief[top]))
        assistive = self._assistive[top].copy()
        executed = blend(user, assistive, alpha, self.config.blend)
        return ControlOutput(executed, assistive, belief, alpha, top, self._goals[top].name)

    def _assist(self, pose: Pose, dt: float) -> None:
        """Step every goal's DMP from ``pose`` and store ``u_a(g)`` in command space."""
        q = pose.orientation if self._goal_q is not None else None
        distance = pose_distances(pose.position, self._goal_p, q, self._goal_q, self.config.rho)
        self._phases = self._phase.phases(distance, self._start_distance)
        velocity = self.skill.dmp.step_velocities(
            pose.position,
            q,
            self._velocity,
            self._phases,
            dt,
            self._start_p,
            self._goal_p,
            self._start_q,
            self._goal_q,
            self._transforms,
        )
        velocity[~np.all(np.isfinite(velocity), axis=1)] = 0.0
        self._velocity = velocity
        self._assistive = velocity / self._scale_vector

    def at_goal(self, pose: Pose) -> bool:
        """Whether ``pose`` is within ``goal_tolerance`` of the predicted goal's pose."""
        top = int(np.argmax(self._predictor.probabilities))
        target = self._targets[top]
        d = pose_distances(
            pose.position, target.position, pose.orientation, target.orientation, self.config.rho
        )
        return bool(d < self.config.goal_tolerance)
