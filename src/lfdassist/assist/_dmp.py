"""The paper's DMP-based assistive controller (its Algorithm 1).

Per candidate goal, a DMP is stepped from the robot's current pose with its own carried
velocity and the phase estimated from the robot's progress; its velocity, in command
space, is that goal's assistive command ``u_a(g)``. The angle between the user's command
and each ``u_a(g)`` drives the goal belief, the top belief sets the blending factor, and
the blend of the user's command with the top goal's ``u_a`` is executed with the norm of
the user's command.

The control step is the kernels of ``assist/_dmp_step.py`` over the arrays this
controller holds (:meth:`DMPController.kernel_arrays`); Python does the reset and the
restart of the movements after a pause.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Sequence
from contextlib import suppress
from dataclasses import dataclass, field
from functools import cache
from types import ModuleType

import numpy as np

from lfdassist._compile import entry_for
from lfdassist._validation import FLOAT64
from lfdassist.assist._arbitration import Arbitration, LinearArbitration, SigmoidArbitration
from lfdassist.assist._base import ControlOutput, owned_output
from lfdassist.assist._blend import BlendMode
from lfdassist.assist._dmp_arrays import (
    DMPBundle,
    DMPGoals,
    DMPMovement,
    DMPPose,
    DMPPredictor,
    DMPScratch,
    DMPSkill,
)
from lfdassist.assist._dmp_options import (
    DEFAULTS,
    OPTIONS,
    BlendAxes,
    CompareMode,
    Evidence,
    Motion,
    PathAlignment,
    PhaseMode,
    PredictorName,
    VelocityState,
    check_options,
    fill_constants,
)
from lfdassist.command import CommandScale
from lfdassist.dmp import LOGIT_FLOOR, BasisFunctions, QuaternionDMP, Skill
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal, refuse_step, validate_step
from lfdassist.predict import DMPCosinePredictor
from lfdassist.spatial import Pose, pose_distances

__all__ = [
    "BlendAxes",
    "CompareMode",
    "DMPAssistConfig",
    "DMPController",
    "Evidence",
    "Motion",
    "PathAlignment",
    "PredictorName",
    "VelocityState",
]


DEFAULT_RATIONALITY: dict[str, float] = {
    "cosine": 100.0,
    "trajectory": 1.0,
    "cost-to-go": 20.0,
    "promp": 1.0,
}
"""Each predictor's default ``rationality`` (see :class:`DMPAssistConfig`)."""

REFERENCE_SAMPLES = 51
"""Samples of each goal's rollout that the trajectory predictor compares with, over the
progress 0..1."""

_NO_ORIENTATION_DMP = QuaternionDMP(
    np.zeros((2, 3)), BasisFunctions.make(2), 1.0, np.zeros(4), np.zeros(4)
)
"""Stands in for the orientation DMP of a position-only skill (never stepped)."""


@dataclass(frozen=True)
class DMPAssistConfig:
    """Options of the DMP controller.

    The defaults are the paper's method where the study found it sound, and the
    measured improvements where it did not (docs/study.md, "The DMP method's
    arbitration"): the blend limited to the active mode's axes, weighted by the DMP's
    speed, and the leading phase estimate, besides the trajectory predictor
    (docs/prediction.md). ``lfdassist.assist.DMP_PRESETS["paper"]`` (``--param
    dmp.preset=paper``) gives back Algorithm 1's arbitration; the paper's cosine
    predictor is ``predictor="cosine", evidence="step"``.

    Parameters
    ----------
    arbitration : Arbitration, optional
        Transfer from top belief to blending factor; default the paper's linear ramp
        (``p_min = 0.2``, ``p_max = 0.9``).
    alpha_max : float, optional
        Cap of the blending factor in ``(0, 1]`` (default 1, the paper's): with a cap
        below 1 the user's command always keeps a share ``1 - alpha_max`` of the
        executed direction.
    speed_weight : bool, optional
        Scale the blending factor by ``min(1, |u_a| / |u_h|)``, the DMP's speed relative to
        the user's over the blended components (default True; False is the paper's). The paper's
        direction blend executes the DMP's direction at the user's speed whatever the
        DMP's own speed; where the DMP has (nearly) stopped, a short residual velocity
        then steers the robot at full speed. With the weight, a DMP that goes half as
        fast as the user asks steers half as much.
    blend : {"direction", "literal"}, optional
        ``direction`` scales ``u_a`` to ``|u_h|`` before blending (default); ``literal``
        is the paper's eq. 9 as written. Both rescale the result to ``|u_h|``.
    blend_axes : {"hybrid", "active", "all"}, optional
        Components of ``u_a`` blended into the command. ``all`` (the paper's 6-DoF
        blend): the assistance also moves the axes of the other joystick mode
        (e.g. turns the wrist while the user translates), and at full assistance a
        rotation command is executed along the DMP's direction, which may be a pure
        translation. ``active``: only the components of the mode the user is in, so a
        rotation command always rotates, and the wrist never turns while the user
        translates. ``hybrid`` (default): all six while the user translates (the paper's
        blend: the wrist turns towards the goal's orientation on its own), the rotation
        components only while the user rotates (a rotation command always rotates).
    motion : {"pursuit", "rollout"}, optional
        The assistive motion ``u_a(g)`` of each goal. ``rollout`` (the paper's): the
        velocity of goal ``g``'s DMP stepped from the robot's pose at the estimated
        phase; it follows the demonstration's timing, not where the robot is, so with a
        user slower than the demonstrations or beside their path it points wherever the
        demonstration was going at that phase. ``pursuit`` (default): closed loop from
        the robot's pose, the twist that reaches, in ``lookahead`` of the skill's
        duration, the point of goal ``g``'s DMP rollout (from the movement's start) that
        lies ``lookahead`` ahead of the rollout's point nearest to the robot: the
        demonstrated shape, from wherever the user has held the robot.
    lookahead : float, optional
        The look-ahead of ``pursuit``, a share of the skill's duration in ``(0, 1]``
        (default 0.1: 0.7 s of the shipped reach, 2 s of the pour).
    compare : {"active", "full"}, optional
        Components of ``u_a`` compared with ``u_h`` in the likelihood. ``active``
        (default) compares within the joystick mode the user is in (translation and/or
        rotation, whichever part of ``u_h`` is non-zero), since a 3-axis joystick can only
        express one mode at a time; ``full`` compares all six components as the paper's
        eq. 6 literally does, which lowers every goal's cosine by its DMP's motion in the
        other mode.
    pause_limit : float, optional
        Zero input longer than this (s) restarts the movement from the current pose (1 s).
    phase : {"leading", "progress", "clock"}, optional
        How each goal's phase is estimated. ``progress``: the paper's eqs. 3-4,
        ``s = t_e / (t_e + r T)`` with ``r`` the fraction of the pose distance still to
        go; it assumes that the distance falls steadily, and where a skill's
        demonstrations do not (a lift that first takes the hand away from the goal, a
        rotation that comes before any translation), a user who goes along can hold the
        phase where the skill moves away, so that the movement never ends. ``clock``:
        ``s = t_e / T``, the canonical system running while the user gives input, not
        stopped at 1. ``leading`` (default): the later of the two, so that the phase keeps
        up with the user and, after ``T`` of input, goes on decaying: the forcing term,
        which the paper's progress holds at its value at the demonstrations' end, then
        vanishes and each goal's DMP is its point attractor (with the shipped return
        skill the paper's estimate held the hand 3-7 cm from the goal).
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
        The velocity each goal's DMP steps from. ``dmp`` (default, the paper's reading): its own
        carried velocity, as if the DMP ran alongside the robot. ``robot``: the robot's
        measured twist (the pose difference over the last control period), so that the
        DMP's acceleration steers the motion the robot actually has.
    predictor : {"trajectory", "cosine", "promp", "cost-to-go"}, optional
        The goal predictor (docs/prediction.md has the equations and the measurements
        that chose the default). ``trajectory`` (default): ``log b(g) -= w e_g^2 /
        path_scale^2`` with ``e_g`` the pose distance from where the user's command
        leads (``path_lookahead``) to goal ``g``'s DMP rollout from the movement's start
        (``path_alignment``). ``cosine``: the paper's eqs. 5-8, ``log b(g) -= w C_g^2``
        with ``C_g`` the angle between the user's command and goal ``g``'s DMP command;
        with ``evidence="step"`` it is the paper's form. ``promp``: the likelihood of the
        via points under each goal's ProMP (the skill's ``promp``). ``cost-to-go``: the
        maximum-entropy posterior with a path-length cost, ``log b(g) = prior(g) -
        rationality V_g`` (Dragan and Srinivasa), the prior holding the belief and the
        cost-to-go at the movement's start.
    evidence : {"second", "deflection", "step"}, optional
        Weight ``w`` of a step's evidence for ``cosine`` and ``trajectory``. ``second``
        (default): ``w = rationality * dt``, evidence per second. ``deflection``:
        ``w = rationality * dt * |u|``, per second at full deflection, which makes the
        cosine's belief after a motion independent of the control rate. ``step``:
        ``w = rationality`` per control step, the paper's form (with ``rationality =
        1``), which sharpens 2.5 times faster at 100 Hz than at 40 Hz.
    rationality : float or None, optional
        The predictor's rationality coefficient (>= 0): 1/s for ``cosine`` and
        ``trajectory`` with ``evidence="second"`` (per step with ``"step"``), 1/m for
        ``cost-to-go``. Default (None) :data:`DEFAULT_RATIONALITY`: 100/s for ``cosine``,
        which is the paper's per-step weight of 1 at the study's 100 Hz.
    path_scale : float, optional
        ``trajectory``: the deviation from the rollout (m) that costs ``rationality``
        nats per second (default 0.05 m).
    path_alignment : {"phase", "nearest"}, optional
        ``trajectory``: the point of each goal's rollout compared with: the nearest point
        of the rollout's path (``nearest``, default: a user slower or faster than the
        demonstrations is not penalised for it) or the point at the goal's estimated
        progress (``phase``).
    path_resolution : float, optional
        ``trajectory``: goals whose squared deviations differ by less than this squared
        (m, default 1 mm) get the same evidence, so that goals whose rollouts coincide
        over the path so far (a shared lift) keep exactly equal beliefs instead of
        trading the top place on sub-millimetre differences.
    path_lookahead : float, optional
        ``trajectory``: compare the point the user's command leads to in this share of
        the skill's duration (in ``[0, 1]``; 0: the robot's position) instead of the
        robot's position. Relative to the skill, so that the user's command does not
        lead far past a short movement's end (docs/prediction.md has the measurement
        behind the default, 0.05). With assistance
        the robot's motion is partly the assistance's own; the look-ahead keeps the
        user's input in the evidence (without it, a robot assisted to a wrong goal's
        path stays predicted there whatever the user commands).
    via_interval : float, optional
        ``promp``: active time between two via points (s, default 0.1): each via point
        adds ``rationality`` times its log-likelihood under each goal's ProMP, then
        conditions that ProMP on it.
    scale : CommandScale, optional
        Command-space scale of twists.
    """

    arbitration: Arbitration = field(default_factory=LinearArbitration)
    alpha_max: float = DEFAULTS["alpha_max"]
    speed_weight: bool = DEFAULTS["speed_weight"]
    blend: BlendMode = DEFAULTS["blend"]
    blend_axes: BlendAxes = DEFAULTS["blend_axes"]
    motion: Motion = DEFAULTS["motion"]
    lookahead: float = DEFAULTS["lookahead"]
    compare: CompareMode = DEFAULTS["compare"]
    pause_limit: float = DEFAULTS["pause_limit"]
    phase: PhaseMode = DEFAULTS["phase"]
    restart_on_pause: bool = DEFAULTS["restart_on_pause"]
    keep_belief_on_pause: bool = DEFAULTS["keep_belief_on_pause"]
    belief_floor: float | None = DEFAULTS["belief_floor"]
    zero_assist_cost: float = DEFAULTS["zero_assist_cost"]
    goal_tolerance: float = DEFAULTS["goal_tolerance"]
    rho: float = DEFAULTS["rho"]
    handover_at_goal: bool = DEFAULTS["handover_at_goal"]
    velocity_state: VelocityState = DEFAULTS["velocity_state"]
    predictor: PredictorName = DEFAULTS["predictor"]
    evidence: Evidence = DEFAULTS["evidence"]
    rationality: float | None = DEFAULTS["rationality"]
    path_scale: float = DEFAULTS["path_scale"]
    path_alignment: PathAlignment = DEFAULTS["path_alignment"]
    path_resolution: float = DEFAULTS["path_resolution"]
    path_lookahead: float = DEFAULTS["path_lookahead"]
    via_interval: float = DEFAULTS["via_interval"]
    scale: CommandScale = field(default_factory=CommandScale)

    def __post_init__(self) -> None:
        # Every option's choices or bounds: assist/_dmp_options.py's table. A study makes
        # two configurations per controller, of the same values every time: values that
        # passed once (by type and value) are not checked again.
        values = {name: getattr(self, name) for name in OPTIONS}
        key: tuple[object, ...] | None = tuple((type(v), v) for v in values.values())
        try:
            if key in _CHECKED:
                return
        except TypeError:  # an unhashable value: checked every time
            key = None
        check_options(values)
        if key is not None and len(_CHECKED) < CHECKED_KEPT:
            _CHECKED.add(key)

    @property
    def beta(self) -> float:
        """The rationality in use: :attr:`rationality`, or the predictor's default."""
        if self.rationality is not None:
            return float(self.rationality)
        return DEFAULT_RATIONALITY[self.predictor] if self.evidence != "step" else 1.0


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
        config = self.config
        k = _kernels()
        dmp = skill.dmp
        if config.predictor == "promp" and skill.promp is None:
            raise InvalidInputError(
                f"predictor 'promp': the skill {skill.name!r} has no ProMP; learn the skill "
                "again from its demonstrations (lfdassist learn) to fit one"
            )
        if skill.promp is not None and skill.promp.dim != dmp.dim:
            raise InvalidInputError(
                f"skill {skill.name!r}: its ProMP is {skill.promp.dim}-D, its DMP {dmp.dim}-D"
            )
        self._size = dmp.velocity_size
        self._dim = dmp.dim
        self._needs_orientation = dmp.orientation is not None
        self._needs_reference = config.predictor == "trajectory" or config.motion == "pursuit"
        self._goals: list[Goal] = []
        self._targets: list[Pose] = []
        self._predictor = DMPCosinePredictor(1, config.zero_assist_cost, config.belief_floor)
        self._scale_vector = config.scale.vector(self._size)
        self._all_axes = np.ones(self._size, dtype=bool)
        self._skill_arrays = _skill_arrays(skill)
        self._state = np.zeros(1, k.DMP_STATE)
        self._constants = np.zeros(1, k.DMP_CONSTANTS)
        self._top = self._state["top"]  # a view: the predicted goal, read without a record
        self._arbitrate = _transfer_code(config.arbitration)
        transfer, a, b = self._arbitrate or (-1, 0.0, 0.0)
        pos, ori = dmp.position, dmp.orientation or _NO_ORIENTATION_DMP
        shared = bool(
            np.array_equal(pos.basis.centers, ori.basis.centers)
            and np.array_equal(pos.basis.widths, ori.basis.widths)
        )
        # The options' fields, by name (assist/_dmp_options.py), then the skill's, the
        # arbitration's and the predictor's.
        fill_constants(
            self._constants, {name: getattr(config, name) for name in OPTIONS},
            float(skill.duration),
        )  # fmt: skip
        record = self._constants[0]
        record["duration"], record["alpha_x"] = float(skill.duration), pos.gains.alpha_x
        record["transfer"], record["transfer_a"], record["transfer_b"] = transfer, a, b
        record["floor"] = self._predictor.belief.floor_value
        record["logit_floor"] = LOGIT_FLOOR
        record["shared_basis"] = shared
        record["rationality"] = config.beta
        record["promp_width"] = skill.promp.width if skill.promp else 1.0
        record["promp_noise"] = skill.promp.noise if skill.promp else 1.0
        q = 4 if self._needs_orientation else 0
        # The pose now, at the last step, and at the last step with input.
        self._pose = DMPPose(*(np.zeros(n) for _ in range(3) for n in (self._dim, q)))
        sizes = (pos.basis.size, ori.basis.size, max(self._dim, 3), max(self._dim, 3))
        phi, phi_q, raw, f = (np.zeros(n) for n in sizes)
        self._scratch = DMPScratch(phi, phi_q, raw, f, np.zeros(self._size))
        self._set_goal_arrays(0)
        self._restarts = 0
        self._advance: Callable[..., bool] | None = None
        self._step: Callable[..., float] = _kernels().control_step
        self._step_bundle: DMPBundle | None = None
        self._movement = DMPMovement(
            np.zeros(0), np.zeros((0, self._dim)), np.zeros((0, q)),
            np.zeros((0, self._dim, self._dim)), np.zeros((0, self._dim)),
            np.zeros((0, 3, 3)), np.zeros((0, 3)),
        )  # fmt: skip

    def _set_goal_arrays(self, n: int) -> None:
        """Per-goal arrays for ``n`` goals (the belief's taken from the predictor)."""
        self._bundle: DMPBundle | None = None
        self._velocity = np.zeros((n, self._size))
        self._assistive = np.zeros((n, self._size))
        self._phases = np.ones(n)
        self._distances = np.zeros(n)
        self._belief = np.full(n, 1.0 / max(n, 1))
        self._costs = np.zeros(n)
        self._prior = np.zeros(n)
        samples = REFERENCE_SAMPLES if self._needs_reference else 2
        q = 4 if self._needs_orientation else 0
        self._reference_p = np.zeros((n, samples, self._dim))
        self._reference_q = np.zeros((n, samples, q))
        promp = self.skill.promp if self.config.predictor == "promp" else None
        d = self._dim
        if promp is None:
            model: tuple[np.ndarray, ...] = (
                np.zeros((n, 1)), np.zeros((n, 1, 1)), np.zeros((n, d, d)), np.zeros(2),
                np.zeros((d, 1)), np.zeros((1, d)), np.zeros(2), np.zeros((5, 3)),
                np.zeros((2, 3, 3)),
            )  # fmt: skip
        else:
            from lfdassist.dmp.kernels import promp_scratch

            size = promp.mean.size
            model = (
                np.zeros((n, size)), np.zeros((n, size, size)), np.zeros((n, d, d)),
                np.ascontiguousarray(promp.centers), *promp_scratch(promp.n_basis, d),
            )  # fmt: skip
        self._path_length = np.zeros((n, samples))
        self._arrays = DMPPredictor(  # type: ignore[call-arg]
            self._prior, self._reference_p, self._reference_q, *model, self._path_length
        )  # fmt: skip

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
    def assistive(self) -> np.ndarray:
        """Each goal's assistive command ``u_a(g)`` at the last step with input, (n, m)."""
        k = _kernels()
        if self._state[0]["pursued_top"]:
            # The step pursued the predicted goal only (the one it executes); the others'
            # from the same pose, now that they are asked for.
            k.pursue_goals(self.kernel_arrays(), self._assistive)
        return self._assistive.copy()

    @property
    def restarts(self) -> int:
        """Movements restarted by a pause since the last :meth:`reset`."""
        return self._restarts

    @property
    def elapsed(self) -> float:
        """``t_e``: active input time since the movement (re)started, s."""
        return float(self._state[0]["elapsed"])

    @property
    def belief(self) -> np.ndarray:
        """Belief per goal, shape (n,)."""
        return self._belief.copy()

    def kernel_arrays(self) -> DMPBundle:
        """The arrays the step kernels work on, live (for a compiled loop that steps it).

        A :class:`~lfdassist.assist.kernels.DMPBundle` (its fields are described there
        and in ``assist/_dmp_step.py``). Some are replaced at :meth:`reset` and after a
        pause's restart: take the bundle again then.
        """
        bundle = self._bundle
        if bundle is None:  # none yet, or an array replaced (by a reset or a restart)
            goals = DMPGoals(
                self._velocity, self._assistive, self._phases, self._distances,
                self._predictor.belief.array, self._belief, self._costs, self._arrays,
            )  # fmt: skip
            bundle = DMPBundle(
                self._state, self._constants, self._skill_arrays, self._movement, goals,
                self._scale_vector, self._all_axes, self._pose, self._scratch,
            )  # fmt: skip
            self._bundle = bundle
        return bundle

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
        key = _plan_key(self.skill, self.config, self._goals, pose)
        plan = _PLANS.get(key)
        if plan is not None and plan.skill is not self.skill:
            plan = None  # another skill at the same address
        self._targets = (
            list(plan.targets) if plan else [self.skill.goal_for(g.pose) for g in self._goals]
        )
        self._set_goal_arrays(len(self._goals))
        self._reset_belief()
        if plan is None:
            transforms = self._restart(pose)
            assert transforms is not None
            if self._needs_reference:
                self._roll_out(pose, transforms)
            _remember(key, _Plan.of(self))
        else:
            with suppress(KeyError):  # forgotten since, by a reset in another thread
                _PLANS.move_to_end(key)
            self._restart(pose, plan.movement)
            if self._needs_reference:
                self._reference_p[:] = plan.reference_p
                self._reference_q[:] = plan.reference_q
                self._path_length[:] = plan.path_length
        self._restarts = 0

    def _check_pose(self, pose: Pose) -> None:
        if pose.position.size != self._dim or (
            self._needs_orientation and pose.orientation is None
        ):
            dmp = self.skill.dmp
            kind = f"{dmp.dim}-D position" + (" and an orientation" if dmp.orientation else "")
            raise InvalidInputError(f"pose: the skill {self.skill.name!r} needs a {kind}")

    def restart(self, pose: Pose) -> None:
        """Make ``pose`` the start of every goal's movement, at rest (after a long pause).

        Each goal's DMP starts again from ``pose`` at phase 0 (Algorithm 1). Each goal's
        rollout path (the pursuit's and the trajectory predictor's) stays the one from the
        subtask's start: the skill's shape is that of a movement from where the
        demonstrations started, and a rollout from a via point (the skill's lift again
        above an object, say) would lead away from the goal. Resets the belief too unless
        ``keep_belief_on_pause``; :meth:`step` calls it when a pause ends the movement, a
        compiled loop on the kernels' signal.
        """
        self._restart(pose)
        self._restarts += 1
        if not self.config.keep_belief_on_pause:
            self._reset_belief()
            self._start_prior(pose)

    def _restart(
        self, pose: Pose, movement: DMPMovement | None = None
    ) -> tuple[np.ndarray, np.ndarray | None] | None:
        """Each goal's movement from ``pose``, at rest; returns the forcing transforms.

        The transforms (``PoseDMP.transforms`` of ``pose`` and each goal pose, (n, d, d)
        and (n, 3, 3) or None) are computed once: the forcing maps are made of them, and
        a reset's rollouts take them too. ``movement``: the movement of this pose and
        these goals, computed before (a reset's :class:`_Plan`); copied, and None returned.
        """
        transforms = None
        if movement is None:
            movement, transforms = self._movement_from(pose)
        else:
            movement = DMPMovement(*(np.array(a) for a in movement))
        self._bundle = None
        self._movement = movement
        self._velocity[:] = 0.0
        self._start_prior(pose)
        if self.config.predictor == "promp":
            self._condition_on_start(pose)
        state = self._state[0]
        state["next_via"] = self.config.via_interval
        state["elapsed"] = 0.0
        state["paused"] = 0.0
        state["operated"] = False
        state["has_previous"] = False
        return transforms

    def _movement_from(
        self, pose: Pose
    ) -> tuple[DMPMovement, tuple[np.ndarray, np.ndarray | None]]:
        """Each goal's movement from ``pose`` (its start distance, goal and forcing maps).

        Returns it and the forcing transforms it is made of (see :meth:`_restart`).
        """
        n = len(self._goals)
        dmp = self.skill.dmp
        start_p = np.tile(pose.position, (n, 1))
        goal_p = np.ascontiguousarray([g.position for g in self._targets], dtype=float)
        has_q = dmp.orientation is not None
        start_q = np.tile(pose.quaternion, (n, 1)) if has_q else None
        goal_q = np.array([g.quaternion for g in self._targets]) if has_q else None
        transforms = dmp.transforms(start_p, goal_p, start_q, goal_q)
        maps = dmp.forcing_maps(start_p, goal_p, start_q, goal_q, transforms)
        start_distance = pose_distances(start_p, goal_p, start_q, goal_q, self.config.rho)
        movement = DMPMovement(
            np.ascontiguousarray(start_distance, dtype=float),
            goal_p,
            np.zeros((n, 0)) if goal_q is None else np.ascontiguousarray(goal_q),
            *(np.ascontiguousarray(m, dtype=float) for m in maps),
        )
        return movement, transforms

    def _roll_out(self, pose: Pose, transforms: tuple[np.ndarray, np.ndarray | None]) -> None:
        """Each goal's rollout from ``pose``, sampled at even progress (pursuit, trajectory).

        ``transforms`` are the forcing transforms of ``pose`` and each goal pose
        (:meth:`_restart`'s).
        """
        dmp = self.skill.dmp
        samples = self._reference_p.shape[1]
        progress = np.linspace(0.0, 1.0, samples)
        t_p, t_q = transforms
        for g, target in enumerate(self._targets):
            row = (t_p[g], None if t_q is None else t_q[g])
            roll = dmp.rollout(pose, target, dt=_ROLLOUT_DT, transforms=row)
            s = roll.t / roll.t[-1]
            for j in range(self._dim):
                self._reference_p[g, :, j] = np.interp(progress, s, roll.position[:, j])
            if roll.orientation is not None and self._reference_q.shape[2] == 4:
                nearest = np.clip(np.searchsorted(s, progress), 0, s.size - 1)
                self._reference_q[g] = roll.orientation[nearest]
        if not np.all(np.isfinite(self._reference_p)):
            raise InvalidInputError(
                f"skill {self.skill.name!r}: its rollout from the current pose is not finite"
            )
        # Each path's length from its start to each sample (the pursuit's progress).
        q = self._reference_q
        steps = pose_distances(
            self._reference_p[:, 1:], self._reference_p[:, :-1],
            q[:, 1:] if q.shape[2] == 4 else None, q[:, :-1] if q.shape[2] == 4 else None,
            self.config.rho,
        )  # fmt: skip
        self._path_length[:, 0] = 0.0
        self._path_length[:, 1:] = np.cumsum(steps, axis=1)

    def _start_prior(self, pose: Pose) -> None:
        """The cost-to-go predictor's prior for a movement from ``pose`` (the kernel's)."""
        position, orientation = self._pose[0], self._pose[1]
        position[:] = pose.position
        if orientation.size:
            orientation[:] = pose.quaternion
        _kernels().start_prior(
            self._constants, self._movement, self._pose, self._predictor.belief.array,
            self._prior,
        )  # fmt: skip

    def _condition_on_start(self, pose: Pose) -> None:
        """Each goal's ProMP for the movement from ``pose``, conditioned on that start."""
        promp = self.skill.promp
        assert promp is not None
        mean, cov, transform = self._arrays[3], self._arrays[4], self._arrays[5]
        for g, target in enumerate(self._targets):
            mean[g], cov[g] = promp.conditioned(pose.position, target.position)
            transform[g] = promp.transform(pose.position, target.position)

    def _reset_belief(self) -> None:
        """Uniform belief over the current goals."""
        self._predictor.reset(len(self._goals))
        self._bundle = None  # the log-belief is a new array
        self._belief[:] = self._predictor.probabilities
        self._state[0]["top"] = int(np.argmax(self._belief))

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
            Its arrays are the step's own (changing them changes nothing here).
        """
        if not self._goals:
            raise InvalidInputError("step: call reset(goals, pose) first")
        if self._arbitrate is None:
            return self._step_in_parts(pose, command, dt)
        u = command
        if type(u) is not np.ndarray or u.dtype is not FLOAT64 or u.ndim != 1:
            # Not a float array: checked and converted here (the kernel checks the rest).
            self._check_pose(pose)
            u = validate_step(pose, command, dt, self._size)
        orientation = pose.orientation
        if orientation is None:
            orientation = _NO_ORIENTATION
        bundle = self._bundle
        if bundle is None:
            bundle = self.kernel_arrays()
        size = self._size
        executed, assistive, belief = np.empty(size), np.empty(size), np.empty(len(self._goals))
        if self._step_bundle is not bundle:
            self._take_step_entry(bundle, executed, assistive, belief)
        # One call: the checks, the phase clock, the pose copied in, the step, the output.
        alpha = self._step(
            bundle, pose.position, orientation, u, dt, True, executed, assistive, belief
        )
        if alpha < 0.0:
            alpha = self._refuse_or_restart(
                alpha, pose, orientation, command, u, dt, executed, assistive, belief
            )
        top = self._top.item()
        return owned_output(executed, assistive, belief, alpha, top, self._goals[top].name)

    def _take_step_entry(
        self, bundle: DMPBundle, executed: np.ndarray, assistive: np.ndarray, belief: np.ndarray
    ) -> None:
        """The compiled code of ``control_step`` for this bundle's types, without the dispatch.

        The pose's and the command's arrays are typed as any float vector (strided,
        read-only), so that any 1-D float64 array can be passed to the compiled code.
        """
        args = (
            bundle,
            _ANY_VECTOR,
            _ANY_VECTOR,
            _ANY_VECTOR,
            0.01,
            True,
            executed,
            assistive,
            belief,
        )
        self._step, self._step_bundle = entry_for(_kernels().control_step, args), bundle

    def _refuse_or_restart(
        self,
        code: float,
        pose: Pose,
        orientation: np.ndarray,
        command: np.ndarray,
        u: np.ndarray,
        dt: float,
        executed: np.ndarray,
        assistive: np.ndarray,
        belief: np.ndarray,
    ) -> float:
        """After ``control_step`` returned ``code``: the error, or the restart and the step."""
        k = _kernels()
        if code == k.BAD_POSE:
            self._check_pose(pose)
            raise InvalidInputError(f"pose: refused by the skill {self.skill.name!r}")
        if code == k.BAD_COMMAND:
            refuse_step(command, dt, self._size)
        # A pause has just ended the movement: it starts again from this pose.
        self.restart(pose)
        bundle = self.kernel_arrays()
        self._take_step_entry(bundle, executed, assistive, belief)
        alpha: float = self._step(
            bundle, pose.position, orientation, u, dt, False, executed, assistive, belief
        )
        return alpha

    def _step_in_parts(self, pose: Pose, command: np.ndarray, dt: float) -> ControlOutput:
        """:meth:`step` with an arbitration that the kernels do not know (called here)."""
        self._check_pose(pose)
        u = validate_step(pose, command, dt, self._size)
        dt = float(dt)
        k = _kernels()
        if self._advance is None:
            self._advance = entry_for(k.advance_phase, (self._state, self._constants, u, dt))
        if self._advance(self._state, self._constants, u, dt):
            self.restart(pose)
        position, orientation = self._pose[0], self._pose[1]
        position[:] = pose.position
        if orientation.size:
            orientation[:] = pose.quaternion
        state, constants, skill, movement, goals, scale, axes, _, _ = self.kernel_arrays()
        k.update(
            state, constants, skill, movement, goals, self._pose, scale, axes, u, dt,
            self._scratch,
        )  # fmt: skip
        confidence = float(self._belief[self._state[0]["top"]])
        executed = np.empty(self._size)
        alpha = k.execute(
            state, constants, self._assistive, u, float(self.config.arbitration(confidence)),
            self._dim, self._scratch[4], executed,
        )  # fmt: skip
        top = self._top.item()
        return owned_output(
            executed, self._assistive[top].copy(), self._belief.copy(), float(alpha), top,
            self._goals[top].name,
        )  # fmt: skip

    def notice_input(self) -> None:
        """The user operated the joystick without a translation or rotation command.

        A mode switch or a finger command is not a pause: a spell without input in which
        the user operated the device (a mode switch, from the release of the handle to
        the first deflection in the new mode) never restarts the movement; only a pause
        of ``pause_limit`` with no operation does (Algorithm 1).
        """
        from lfdassist.dmp.kernels import notice_operation

        notice_operation(self._state)

    def at_goal(self, pose: Pose) -> bool:
        """Whether ``pose`` is within ``goal_tolerance`` of the predicted goal's pose."""
        target = self._targets[int(np.argmax(self._predictor.probabilities))]
        d = pose_distances(
            pose.position, target.position, pose.orientation, target.orientation, self.config.rho
        )
        return bool(d < self.config.goal_tolerance)


_NO_ORIENTATION = np.zeros(0)
"""The orientation passed to the step kernel for a pose without one."""
_NO_ORIENTATION.flags.writeable = False

_ANY_VECTOR = np.zeros(4)[::2]
"""A strided read-only float vector: the type of the step kernel's pose and command (two
elements apart: numpy counts a view of one element as contiguous)."""
_ANY_VECTOR.flags.writeable = False

_ROLLOUT_DT = 0.02
"""Time step of the trajectory predictor's rollouts, s."""


_CHECKED: set[tuple[object, ...]] = set()
"""The options' values (each with its type) that passed ``check_options`` in this process."""

CHECKED_KEPT = 256
"""At most this many sets of options' values are remembered as checked."""


@dataclass(frozen=True)
class _Plan:
    """What a reset works out from the skill, the options, the goals and the pose alone.

    The goals' end-effector poses, each goal's movement from the pose (the forcing maps of
    its transforms, its start distance) and, for the pursuit and the trajectory predictor,
    each goal's rollout path and its length: copies, taken after a reset computed them.
    A study's every trial starts its first subtask from the same pose with the same
    goals, so that the reset of its first controller is the same every time.
    """

    skill: Skill
    targets: tuple[Pose, ...]
    movement: DMPMovement
    reference_p: np.ndarray
    reference_q: np.ndarray
    path_length: np.ndarray

    @classmethod
    def of(cls, controller: DMPController) -> _Plan:
        """The plan of ``controller`` just after its reset (copies of its arrays)."""
        c = controller
        return cls(
            c.skill, tuple(c._targets), DMPMovement(*(np.array(a) for a in c._movement)),
            c._reference_p.copy(), c._reference_q.copy(), c._path_length.copy(),
        )  # fmt: skip


_PLANS: OrderedDict[tuple[object, ...], _Plan] = OrderedDict()
"""The latest resets' plans, the least recently used first (at most :data:`PLANS_KEPT`)."""

PLANS_KEPT = 16
"""Plans kept per process: a study trial makes three (its subtasks), the first the same
in every trial."""


def _pose_key(pose: Pose) -> tuple[bytes, bytes | None]:
    """A pose's position and orientation, bit for bit."""
    orientation = pose.orientation
    return pose.position.tobytes(), None if orientation is None else orientation.tobytes()


def _plan_key(
    skill: Skill, config: DMPAssistConfig, goals: Sequence[Goal], pose: Pose
) -> tuple[object, ...]:
    """What a reset's :class:`_Plan` depends on: the skill, the options, the poses."""
    return (id(skill), config, _pose_key(pose), tuple(_pose_key(g.pose) for g in goals))


def _remember(key: tuple[object, ...], plan: _Plan) -> None:
    """Keep ``plan`` under ``key``, forgetting the least recently used beyond the limit."""
    _PLANS[key] = plan
    while len(_PLANS) > PLANS_KEPT:
        _PLANS.popitem(last=False)


def _transfer_code(arbitration: Arbitration) -> tuple[int, float, float] | None:
    """The step kernel's code and parameters of ``arbitration``; None for another kind."""
    k = _kernels()
    if type(arbitration) is LinearArbitration:
        return k.LINEAR, arbitration.p_min, arbitration.p_max
    if type(arbitration) is SigmoidArbitration:
        return k.SIGMOID, arbitration.center, arbitration.steepness
    return None


def _skill_arrays(skill: Skill) -> DMPSkill:
    """The skill's bases, weights and gains in the form the step kernels take."""
    dmp = skill.dmp
    pos = dmp.position
    ori = dmp.orientation if dmp.orientation is not None else _NO_ORIENTATION_DMP
    arrays: list[np.ndarray] = []
    for part, k in ((pos, dmp.dim), (ori, 3)):
        basis = part.basis
        if part.weights.shape != (basis.size, k) or basis.widths.shape != basis.centers.shape:
            raise InvalidInputError(
                f"skill {skill.name!r}: DMP weights of shape {part.weights.shape} do not "
                f"fit {basis.size} bases and {k} dimensions"
            )
        arrays += [
            np.ascontiguousarray(basis.centers, dtype=float),
            np.ascontiguousarray(basis.widths, dtype=float),
            np.ascontiguousarray(part.weights, dtype=float),
            np.array([part.tau, part.gains.alpha_z, part.gains.beta_z], dtype=float),
        ]
    return DMPSkill(*arrays)


@cache
def _kernels() -> ModuleType:
    """The step kernels, imported on first use (numba loads with them)."""
    from lfdassist.assist import _dmp_step

    return _dmp_step
