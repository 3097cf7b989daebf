"""One trial in the compiled loop: the same episode as ``run_episode``, bit for bit, faster.

:func:`run_compiled_episode` takes what :func:`lfdassist.episode.run_episode` takes, for
the combination the compiled loop (``engine._kernels``) implements: a freshly reset
:class:`~lfdassist.sim.KinematicWorld`, a fresh :class:`~lfdassist.users.SimulatedUser`,
and controllers that :func:`compiled_kind` accepts (the DMP controller with a position
and quaternion skill and the linear arbitration, the hindsight controller, direct control
without a predictor). What happens a few times per trial stays here, in the Python
objects it belongs to: the plan of each subtask, the controller's reset, the restart of
the DMP controller's movements after a pause.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from lfdassist.assist import (
    Controller,
    DirectController,
    DMPController,
    HindsightController,
    LinearArbitration,
)
from lfdassist.command import AXES, CommandScale
from lfdassist.dmp import LOGIT_FLOOR
from lfdassist.engine import _kernels as k
from lfdassist.episode import GOAL_NAMES, LOG_COLUMNS, Episode, plan_subtask
from lfdassist.errors import InvalidInputError
from lfdassist.sim import (
    D1,
    DT,
    PAD_CLEARANCE,
    REACH,
    KinematicWorld,
    Observation,
    gripper_opening,
    toppling_angle,
)
from lfdassist.spatial import Pose, pose_velocity
from lfdassist.tasks import (
    GRAVITY,
    SUBTASKS,
    LiquidState,
    SceneLayout,
    StreamLanding,
    candidate_goals,
)
from lfdassist.users import (
    FINISH_MARGIN,
    LIFT_FULL,
    LIFT_START,
    STUCK_TIME,
    SimulatedUser,
    UserTask,
)
from lfdassist.users._user import _LOOKAHEAD

__all__ = ["compiled_kind", "run_compiled_episode", "warm_up"]

_STATES = ("moving", "switching", "pausing", "gripping", "done")
"""User states by code (``engine._kernels.MOVING`` ... ``IDLE``)."""
_TARGETS = ("table", "cup", "bowl")
"""Stream targets by code."""
_MAX_PLAN = 16
"""Most steps of one plan."""
_SEEN = 512
"""Most poses the user's reaction delay holds (5 s of them)."""
_PATH = np.linspace(0.0, 1.0, 201)
"""The path parameter of ``SimulatedUser._begin`` (its ``s``)."""
_SIN_PATH = np.sin(np.pi * _PATH)
"""``sin(pi s)``, the shape of its lift."""


@functools.cache
def _dot_mode() -> float:
    """1.0 when NumPy's ``dot`` of 2- and 3-vectors is the fused chain of ``_kernels._dot3``.

    That is what OpenBLAS's ``ddot`` computes on CPUs with fused multiply-add; elsewhere
    (0.0) the compiled loop calls BLAS itself, the same numbers, slower.
    """
    rng = np.random.default_rng(0)
    for size in (2, 3):
        a = rng.normal(size=(256, size)) * rng.choice([1e-6, 1.0, 1e6], (256, 1))
        b = rng.normal(size=(256, size))
        fused = np.empty(256)
        k.probe_dot(a, b, fused)
        if not all(float(x.dot(y)) == f for x, y, f in zip(a, b, fused, strict=True)):
            return 0.0
    return 1.0


def compiled_kind(controller: Controller) -> int | None:
    """The loop's code for ``controller`` (``KIND_DMP``, ``KIND_HINDSIGHT``, ``KIND_DIRECT``).

    None if the compiled loop does not run it.

    Supported: a :class:`DMPController` whose skill has a 3-D position and a quaternion
    orientation and whose arbitration is :class:`LinearArbitration`, a
    :class:`HindsightController` (on 3-D poses with orientation, checked at its reset)
    and a :class:`DirectController` without a predictor.
    """
    if type(controller) is DirectController and controller.predictor is None:
        return k.KIND_DIRECT
    if type(controller) is HindsightController:
        return k.KIND_HINDSIGHT
    if type(controller) is DMPController:
        dmp = controller.skill.dmp
        if (
            dmp.dim == 3
            and dmp.orientation is not None
            and type(controller.config.arbitration) is LinearArbitration
        ):
            return k.KIND_DMP
    return None


def _exact_pose(values: np.ndarray) -> Pose:
    """A :class:`Pose` holding exactly ``values`` (position, unit quaternion), unrenormalised.

    The loop's poses are normalised as :class:`Pose` does it; normalising again could move
    the last bit.
    """
    position = np.array(values[:3])
    position.flags.writeable = False
    quaternion = np.array(values[3:7])
    quaternion.flags.writeable = False
    pose = object.__new__(Pose)
    pose.__dict__["position"] = position
    pose.__dict__["orientation"] = quaternion
    return pose


_POOL = threading.local()
"""Per thread, the log buffers of the last finished trial (``_POOL.free``)."""


def _log_buffers(rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Log buffers of at least ``rows`` rows: the last trial's in this thread, or new ones.

    Reusing them keeps their pages mapped (new ones cost a page fault per 4 KiB written).
    A trial borrows them for as long as it runs (:func:`_give_back`), so trials running
    at the same time, in other threads or inside one another, never share them; and
    :meth:`_Loop.log` copies what a trial wrote.
    """
    free = getattr(_POOL, "free", None)
    if free is not None and free[0].shape[0] >= rows:
        _POOL.free = None
        buffers: tuple[np.ndarray, np.ndarray] = free
        return buffers
    return np.empty((rows, k.N_LOG)), np.empty((rows, k.N_LOG_INT), dtype=np.int64)


def _give_back(buffers: tuple[np.ndarray, np.ndarray]) -> None:
    """Return a finished trial's log buffers to this thread's pool (the larger are kept)."""
    free = getattr(_POOL, "free", None)
    if free is None or free[0].shape[0] < buffers[0].shape[0]:
        _POOL.free = buffers


@functools.cache
def _str_dtype() -> Any:
    """The dtype pandas gives a column of Python strings (``str`` in pandas 3)."""
    return pd.DataFrame({"s": ["a"]})["s"].dtype


def _strings(codes: np.ndarray, names: Sequence[str]) -> Any:
    """The column ``[names[c] for c in codes]``, of the dtype pandas infers for strings.

    Through a pyarrow dictionary where pandas stores strings in pyarrow (a quarter of the
    time of converting Python strings), else from an object array.
    """
    dtype = _str_dtype()
    if getattr(dtype, "storage", None) == "pyarrow":
        import pyarrow as pa

        dictionary = pa.DictionaryArray.from_arrays(
            pa.array(codes.astype(np.int32)), pa.array(list(names), type=pa.large_string())
        )
        return pd.array(dictionary.cast(pa.large_string()), dtype=dtype)
    return np.array(list(names), dtype=object)[codes]


class _Loop:
    """The arrays of one compiled trial and the Python side of its events."""

    def __init__(
        self,
        world: KinematicWorld,
        user: SimulatedUser,
        controller_for: Callable[[str], Controller],
        max_time: float,
        scale: CommandScale,
        replan_after: float,
        goal_names: Mapping[str, str] | None,
    ) -> None:
        if type(world) is not KinematicWorld:
            raise InvalidInputError(
                f"compiled episode: expected a KinematicWorld, got {type(world).__name__}"
            )
        if world._t != 0.0 or world.episode.subtask.index != 0:
            raise InvalidInputError("compiled episode: the world must be freshly reset")
        if type(user) is not SimulatedUser or user.task is not None:
            raise InvalidInputError("compiled episode: expected a SimulatedUser not yet started")
        self.world = world
        self.layout: SceneLayout = world.layout
        self.user = user
        self.controller_for = controller_for
        self.scale = scale
        self.goal_names = goal_names
        self.hand_in_bottle: Pose | None = None
        self.controller: Controller | None = None
        self.candidates: dict[int, tuple[str, ...]] = {}
        self.starts: list[float] = []
        self.F = np.zeros(k.N_FLOAT)
        self.I = np.zeros(k.N_INT, dtype=np.int64)
        self.S = np.zeros((3, 3))
        self.S[2, 0] = _dot_mode()
        # scratch of the compiled step: user command, top assistive, within-mode, executed,
        # twist; position, orientation; the pose the user acts on
        self.scratch = [np.zeros(n) for n in (6, 6, 6, 6, 6, 3, 4, 7)]
        self.LF, self.LI = _log_buffers(int(max_time / DT) + 16)
        self._world_constants(max_time, replan_after)
        self._user_constants()
        self._controller_arrays(k.KIND_DIRECT, 1)

    # --- set-up ------------------------------------------------------------------------------

    def _world_constants(self, max_time: float, replan_after: float) -> None:
        world, layout = self.world, self.layout
        config = world._config
        tol, pour, bottle = config.tolerances, config.pour, layout.bottle
        gripper = world._gripper
        W = np.zeros(k.N_W)
        W[k.W_DT], W[k.W_MAX_TIME], W[k.W_REPLAN] = DT, max_time, replan_after
        W[k.W_RADIUS], W[k.W_HEIGHT], W[k.W_LIQUID] = bottle.radius, bottle.height, bottle.liquid
        W[k.W_HOME : k.W_HOME + 7] = bottle.pose.as_array()
        W[k.W_GRASP_RADIAL], W[k.W_GRASP_LOW] = tol.grasp_radial, tol.grasp_low
        W[k.W_GRASP_HIGH], W[k.W_GRASP_ANGLE] = tol.grasp_high, tol.grasp_angle
        W[k.W_RELEASE], W[k.W_PLACE] = tol.release_margin, tol.place_distance
        W[k.W_UPRIGHT], W[k.W_RESTING] = tol.upright, tol.resting_height
        W[k.W_THRESHOLD_FULL], W[k.W_THRESHOLD_EMPTY] = pour.threshold_full, pour.threshold_empty
        W[k.W_SATURATION], W[k.W_MAX_FLOW] = pour.saturation, pour.max_flow
        W[k.W_EXIT_SPEED], W[k.W_POUR_TARGET] = pour.exit_speed, config.pour_target
        W[k.W_CLOSING_TIME] = gripper.closing_time
        W[k.W_MAX_OPENING], W[k.W_MIN_OPENING] = gripper.max_opening, gripper.min_opening
        W[k.W_REACH], W[k.W_D1], W[k.W_PAD] = REACH, D1, PAD_CLEARANCE
        W[k.W_TOPPLE] = toppling_angle(bottle)
        W[k.W_OPEN] = gripper_opening(0.0)
        W[k.W_LINEAR], W[k.W_ANGULAR] = self.scale.linear, self.scale.angular
        W[k.W_GRAVITY] = GRAVITY
        self.W = W
        # PourModel.landing: containers by falling rim height (a stable sort, as there)
        containers = {"cup": layout.cup, "bowl": layout.bowl}
        ordered = sorted(containers.items(), key=lambda kv: -kv[1].height)
        self.boxes = np.array(
            [
                [box.height, box.xy[0], box.xy[1], box.radius, _TARGETS.index(name)]
                for name, box in ordered
            ]
        )
        F, I = self.F, self.I
        F[k.EE : k.EE + 7] = world._ee.as_array()
        F[k.BOTTLE : k.BOTTLE + 7] = world._bottle.as_array()
        F[k.OPENING] = gripper.opening
        liquid = world.episode.liquid
        F[k.LIQUID : k.LIQUID + 5] = (
            liquid.in_bottle, liquid.poured, liquid.in_bowl, liquid.in_cup, liquid.spilled,
        )  # fmt: skip
        I[k.STREAM] = -1
        I[k.LOOP_SUBTASK] = -1
        I[k.MODE] = k.TRANSLATION

    def _user_constants(self) -> None:
        user = self.user
        p = user.params
        U = np.zeros(k.N_U)
        U[k.U_SPEED], U[k.U_MIN_SPEED] = p.speed, p.min_speed
        U[k.U_FINE_RADIUS], U[k.U_FINE_ANGLE] = p.fine_radius, p.fine_angle
        U[k.U_DELAY], U[k.U_DWELL] = p.reaction_delay, p.switch_dwell
        U[k.U_PAUSE_RATE], U[k.U_PAUSE_LOG_MEAN] = p.pause_rate, float(np.log(p.pause_mean))
        U[k.U_PATIENCE], U[k.U_LIFT] = p.patience, p.lift
        U[k.U_DIR_DECAY], U[k.U_DIR_SPREAD] = user._direction.factors(DT)
        U[k.U_MAG_DECAY], U[k.U_MAG_SPREAD] = user._magnitude.factors(DT)
        U[k.U_LOOKAHEAD], U[k.U_FINISH_MARGIN], U[k.U_STUCK_TIME] = (
            _LOOKAHEAD, FINISH_MARGIN, STUCK_TIME,
        )  # fmt: skip
        U[k.U_LIFT_START], U[k.U_LIFT_FULL] = LIFT_START, LIFT_FULL
        self.U = U
        styles = {"lift": k.STYLE_LIFT, "straight": k.STYLE_STRAIGHT, "axis": k.STYLE_AXIS}
        self.style = styles[p.style]
        F, I = self.F, self.I
        F[k.NOISE_DIR : k.NOISE_DIR + 3] = user._direction.value
        F[k.NOISE_MAG] = float(user._magnitude.value[0])
        F[k.SWITCH_UNTIL], F[k.PRESS_AT] = user._switch_until, user._press_at
        F[k.PAUSE_UNTIL], F[k.AVOID_UNTIL] = user._pause_until, user._avoid_until
        I[k.PRESS_PENDING] = int(user._press_pending)
        I[k.AVOIDED] = user._avoided.value
        I[k.AXIS] = user._axis
        self.plan_f = np.zeros((_MAX_PLAN, k.N_PLAN))
        self.plan_i = np.zeros((_MAX_PLAN, 3), dtype=np.int64)
        self.path = np.zeros((3, _PATH.size))
        self.segments = np.zeros(_PATH.size - 1)
        self.blocks = np.zeros((-(-_PATH.size // k._BLOCK), 4))
        self.seen_t = np.zeros(_SEEN)
        self.seen_p = np.zeros((_SEEN, 7))

    def _controller_arrays(self, kind: int, n: int) -> None:
        """Arrays of a controller of ``kind`` over ``n`` goals, empty of a DMP's skill."""
        self.C = np.zeros(k.N_C)
        self.CI = np.zeros(k.N_CI, dtype=np.int64)
        self.CI[k.CI_KIND] = kind
        self.velocity = np.zeros((n, 6))
        self.assistive = np.zeros((n, 6))
        self.phases = np.zeros(n)
        self.distances = np.zeros(n)
        self.log_belief = np.zeros(n)
        self.belief = np.full(n, 1.0 / n)
        self.costs = np.zeros(n)
        self.start_distance = np.zeros(n)
        self.goal_p = np.zeros((n, 3))
        self.goal_q = np.zeros((n, 4))
        self.maps = [np.zeros((n, 3, 3)), np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3))]
        empty = (np.zeros(1), np.ones(1), np.zeros((1, 3)), np.ones(3))
        self.parts = [empty, empty]
        self.Z = tuple(np.zeros(n) for n in (1, 1, 3, 3))
        self.scale_vec = np.ones(6)
        self.all_axes = np.ones(6, dtype=np.bool_)
        self.H = self._hindsight_arrays(
            (np.zeros((n, 1, 3)), np.zeros((n, 1, 4)), np.ones((n, 1), dtype=np.bool_),
             np.ones((n, 1), dtype=np.bool_)),
            np.zeros(13),
        )  # fmt: skip

    @staticmethod
    def _hindsight_arrays(
        model: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], params: np.ndarray
    ) -> tuple[np.ndarray, ...]:
        """``engine._kernels._hindsight``'s tuple: the model's arrays and scratch."""
        n = model[0].shape[0]
        target_p, target_q, valid, oriented = (np.ascontiguousarray(a) for a in model)
        return (
            target_p, target_q, valid, oriented, params, np.zeros(n), np.zeros(n),
            np.zeros(n, dtype=np.int64), np.zeros(6), np.zeros(3), np.zeros(n),
        )  # fmt: skip

    # --- events ------------------------------------------------------------------------------

    def observation(self) -> Observation:
        """The world now, as :class:`~lfdassist.sim.KinematicWorld` would show it."""
        F, I, layout = self.F, self.I, self.layout
        ee = _exact_pose(F[k.EE : k.EE + 7])
        bottle = _exact_pose(F[k.BOTTLE : k.BOTTLE + 7])
        objects = {"bottle": bottle, "cup": layout.cup.pose, "bowl": layout.bowl.pose}
        subtask = SUBTASKS[int(I[k.SUBTASK])]
        velocity = (
            pose_velocity(_exact_pose(F[k.LAST_EE : k.LAST_EE + 7]), ee, DT)
            if I[k.HAS_LAST_EE]
            else np.zeros(6)
        )
        stream = None
        if I[k.STREAM] >= 0:
            stream = StreamLanding(
                F[k.MOUTH : k.MOUTH + 3].copy(),
                F[k.POINT : k.POINT + 3].copy(),
                _TARGETS[int(I[k.STREAM])],
            )
        return Observation(
            t=float(F[k.T]),
            ee_pose=ee,
            ee_velocity=velocity,
            joints=None,
            gripper=float(F[k.OPENING]),
            grasped=bool(I[k.GRASPED]),
            objects=objects,
            subtask=subtask,
            candidates=candidate_goals(subtask, objects, layout),
            intended=subtask.intended,
            done=tuple(bool(d) for d in I[k.DONE : k.DONE + 3]),
            liquid=LiquidState(*(float(v) for v in F[k.LIQUID : k.LIQUID + 5])),
            stream=stream,
            lost=bool(k.lost(F, I, self.W)),
        )

    def start_user(self, obs: Observation) -> None:
        """``SimulatedUser.start`` with the plan of the subtask of ``obs``."""
        plan, self.hand_in_bottle = plan_subtask(
            obs, self.layout, self.hand_in_bottle, self.goal_names
        )
        if len(plan) > _MAX_PLAN:
            raise InvalidInputError(f"compiled episode: a plan of {len(plan)} steps is too long")
        self._write_plan(plan)
        k.user_start(
            self.F, self.I, self.U, self.style, self.plan_f, len(plan), self.path,
            self.segments, self.blocks, _PATH, _SIN_PATH, self.seen_t, self.seen_p,
        )  # fmt: skip

    def _write_plan(self, plan: Sequence[UserTask]) -> None:
        p = self.user.params
        for i, task in enumerate(plan):
            target = task.target
            row = self.plan_f[i]
            row[:3] = target.position
            row[3:7] = target.quaternion
            row[k.P_TOL] = task.position_tolerance or p.position_tolerance
            row[k.P_ANGLE_TOL] = task.angle_tolerance or p.angle_tolerance
            upright = task.upright_axis
            if upright is not None:
                if not (type(upright) is np.ndarray and upright.shape == (3,)):
                    raise InvalidInputError("compiled episode: upright_axis must have shape (3,)")
                row[k.P_UPRIGHT : k.P_UPRIGHT + 3] = upright
            gripper = {None: 0, "close": k.CLOSE, "open": k.OPEN}[task.gripper]
            self.plan_i[i] = (target.orientation is not None, gripper, upright is not None)

    def start_subtask(self) -> None:
        """A new subtask: the user's plan, a new controller, reset at the pose now."""
        obs = self.observation()
        self.starts.append(obs.t)
        self.start_user(obs)
        controller = self.controller_for(obs.subtask.name)
        kind = compiled_kind(controller)
        if kind is None:
            raise InvalidInputError(
                f"compiled episode: controller {type(controller).__name__} is not supported "
                "(see lfdassist.engine.compiled_kind)"
            )
        controller.reset(obs.candidates, obs.ee_pose)
        self.controller = controller
        self.candidates[obs.subtask.index] = tuple(g.name for g in obs.candidates)
        n = len(obs.candidates)
        self._controller_arrays(kind, n)
        if isinstance(controller, DMPController):
            self._take_dmp(controller, everything=True)
        elif isinstance(controller, HindsightController):
            self._take_hindsight(controller)
        self.F[k.ELAPSED] = 0.0
        self.F[k.PAUSED] = 0.0
        self.I[k.HAS_PREVIOUS] = 0

    def _take_dmp(self, c: DMPController, everything: bool, belief: bool = True) -> None:
        """Read the DMP controller's arrays (after a reset or a restart, and its belief)."""
        kernel = c._kernel
        self.velocity = c._velocity
        self.start_distance = c._start_distance
        self.goal_p = kernel._goal_p
        self.goal_q = kernel._goal_q
        self.maps = kernel._maps
        self.costs = kernel.costs
        if belief:
            self.log_belief = c._predictor.belief._log
            self.C[k.C_FLOOR] = c._predictor.belief._floor_value
            self.belief = c._belief.copy()
            self.I[k.TOP] = c._top
        if not everything:
            return
        config = c.config
        arbitration = config.arbitration
        assert isinstance(arbitration, LinearArbitration)
        duration, alpha_x = kernel._constants
        C, CI = self.C, self.CI
        C[k.C_DURATION], C[k.C_ALPHA_X], C[k.C_RHO] = duration, alpha_x, config.rho
        C[k.C_PAUSE_LIMIT], C[k.C_GOAL_TOLERANCE] = config.pause_limit, config.goal_tolerance
        C[k.C_P_MIN], C[k.C_P_MAX] = arbitration.p_min, arbitration.p_max
        C[k.C_ZERO_COST], C[k.C_LOGIT_FLOOR] = config.zero_assist_cost, LOGIT_FLOOR
        CI[k.CI_RESTART] = config.restart_on_pause
        CI[k.CI_HANDOVER] = config.handover_at_goal
        CI[k.CI_MEASURE] = config.velocity_state == "robot"
        CI[k.CI_ACTIVE_AXES] = config.blend_axes == "active"
        CI[k.CI_BY_MODE] = config.compare == "active"
        CI[k.CI_DIRECTION] = config.blend == "direction"
        CI[k.CI_SHARED_BASIS] = kernel._shared_basis
        self.parts = kernel._parts
        # step_goals_into's scratch: features of each DMP, the raw and mapped forcing
        sizes = (kernel._parts[0][0].size, kernel._parts[1][0].size, 3, 3)
        self.Z = tuple(np.zeros(n) for n in sizes)
        self.scale_vec = c._scale_vector
        self.all_axes = kernel.all_axes

    def _take_hindsight(self, c: HindsightController) -> None:
        """Read the hindsight controller's model, belief and constants (after its reset)."""
        predictor = c.predictor
        model, belief = predictor._require()
        if model.dim != 3 or not model.rotation:
            raise InvalidInputError(
                "compiled episode: the hindsight controller needs 3-D poses with orientation"
            )
        self.H = self._hindsight_arrays(model._arrays, predictor._params)
        self.log_belief = belief._log
        self.scale_vec = predictor._scale_vector
        self.C[k.C_BLEND_MARGIN] = c.params.blend_margin
        self.CI[k.CI_BLEND_POLICY] = c.policy == "blend"
        self.CI[k.CI_FIX_MAGNITUDE] = c.params.fix_magnitude

    def restart(self) -> None:
        """``DMPController._restart`` at the pose now, after a pause."""
        c = self.controller
        assert isinstance(c, DMPController)
        c._restart(_exact_pose(self.F[k.EE : k.EE + 7]))
        reset = not c.config.keep_belief_on_pause
        if reset:
            c._reset_belief()
        self._take_dmp(c, everything=False, belief=reset)
        self.I[k.HAS_PREVIOUS] = 0

    def run(self) -> None:
        """Run the loop to the end of the trial."""
        z = np.zeros(6)
        k.world_step(self.F, self.I, self.W, self.boxes, z, 0.0, self.S)
        while True:
            (c_p, w_p, weights_p, gains_p), (c_q, w_q, weights_q, gains_q) = self.parts
            a_p, b_p, a_q, b_q = self.maps
            u, top_a, within, executed, twist, position, orientation, seen = self.scratch
            phi, phi_q, raw, f = self.Z
            event = k.advance(
                self.F, self.I, self.W, self.boxes, self.U, self.style, self.plan_f,
                self.plan_i, self.path, self.segments, self.blocks, _PATH, _SIN_PATH,
                self.seen_t, self.seen_p, self.user._rng, self.C, self.CI, self.velocity,
                self.assistive, self.phases, self.distances, self.log_belief, self.belief,
                self.costs, self.start_distance, self.goal_p, self.goal_q, a_p, b_p, a_q,
                b_q, c_p, w_p, weights_p, gains_p, c_q, w_q, weights_q, gains_q,
                self.scale_vec, self.all_axes, u, top_a, within, executed, twist, position,
                orientation, seen, phi, phi_q, raw, f, self.H, self.S, self.LF, self.LI,
            )  # fmt: skip
            if event == k.EV_END:
                return
            if event == k.EV_SUBTASK:
                self.start_subtask()
            elif event == k.EV_REPLAN:
                self.start_user(self.observation())
            elif event == k.EV_RESTART:
                self.restart()
            else:
                raise InvalidInputError(
                    _ERRORS.get(int(self.I[k.ERROR]), "compiled episode failed")
                )

    # --- results -----------------------------------------------------------------------------

    def log(self) -> pd.DataFrame:
        """The step log, the same frame as ``run_episode``'s."""
        rows = int(self.I[k.ROWS])
        LF, LI = self.LF[:rows], self.LI[:rows]
        subtask = np.ascontiguousarray(LI[:, k.LI_SUBTASK])
        # The predicted goal's name: the candidates differ by subtask; one code per
        # (subtask, candidate) pair.
        names: list[str] = []
        goal = np.zeros(rows, dtype=np.int64)
        beliefs = {name: np.full(rows, np.nan) for name in GOAL_NAMES}
        for index, candidates in sorted(self.candidates.items()):
            mask = subtask == index
            goal[mask] = LI[mask, k.LI_GOAL] + len(names)
            names += candidates
            for slot, name in enumerate(candidates):
                beliefs[name][mask] = LF[mask, k.L_BELIEF + slot]
        columns: dict[str, Any] = {}
        for i, name in enumerate(["t", "x", "y", "z", "qx", "qy", "qz", "qw", *AXES]):
            columns[name] = LF[:, i]
        columns["gripper"] = LF[:, k.L_CLOSURE]
        columns["gripper_cmd"] = LF[:, k.L_GRIPPER_CMD]
        columns["deflection"] = LF[:, k.L_DEFLECTION]
        for offset, prefix in ((k.L_CMD, "cmd"), (k.L_ASSIST, "assist"), (k.L_EXEC, "exec")):
            for i, axis in enumerate(AXES):
                columns[f"{prefix}_{axis}"] = LF[:, offset + i]
        columns["alpha"] = LF[:, k.L_ALPHA]
        columns["goal"] = _strings(goal, names or [""])
        for name in GOAL_NAMES:
            columns[f"p_{name}"] = beliefs[name]
        columns["subtask"] = subtask
        columns["intended"] = _strings(subtask, [s.intended for s in SUBTASKS])
        columns["mode"] = LI[:, k.LI_MODE]
        columns["switched"] = LI[:, k.LI_SWITCHED].astype(bool)
        columns["state"] = _strings(LI[:, k.LI_STATE], _STATES)
        columns["in_bowl"] = LF[:, k.L_IN_BOWL]
        columns["spilled"] = LF[:, k.L_SPILLED]
        if list(columns) != LOG_COLUMNS:
            raise AssertionError("compiled episode: log columns out of order")
        # Every column its own contiguous copy (the buffers are reused), kept as it is.
        frame = {
            name: np.ascontiguousarray(v) if isinstance(v, np.ndarray) else v
            for name, v in columns.items()
        }
        return pd.DataFrame(frame, copy=False)


_ERRORS = {
    k.ERR_TWIST: "twist: the executed command is not finite",
    k.ERR_SEEN: "compiled episode: the user's reaction delay holds too many poses",
    k.ERR_POSE: "compiled episode: a pose became non-finite",
    k.ERR_ROWS: "compiled episode: more steps than max_time allows",
    k.ERR_BELIEF: "log-belief: contains NaN or Inf; expected finite numbers",
}


def run_compiled_episode(
    world: KinematicWorld,
    layout: SceneLayout,
    operator: SimulatedUser,
    controller_for: Callable[[str], Controller],
    max_time: float = 240.0,
    scale: CommandScale | None = None,
    replan_after: float = 1.5,
    goal_names: Mapping[str, str] | None = None,
) -> Episode:
    """:func:`lfdassist.episode.run_episode` in the compiled loop (same arguments, same result).

    Parameters
    ----------
    world : KinematicWorld
        A world just reset (with ``layout``).
    layout : SceneLayout
        Its layout.
    operator : SimulatedUser
        A user not yet started; its noise generator is advanced as ``run_episode`` would.
    controller_for : callable
        ``subtask name -> Controller``; each controller must be one that
        :func:`compiled_kind` accepts.
    max_time : float, optional
        Give up after this time, s.
    scale : CommandScale, optional
    replan_after : float, optional
        See ``run_episode``.
    goal_names : mapping, optional
        See ``run_episode``.

    Returns
    -------
    Episode
        The same log, final observation, subtask starts and outcome as ``run_episode``.

    Raises
    ------
    InvalidInputError
        If the world, the user or a controller is not one the compiled loop runs, or the
        run goes wrong where ``run_episode`` would raise (a non-finite command).
    """
    if layout is not world.layout:
        raise InvalidInputError("compiled episode: the layout must be the world's")
    loop = _Loop(
        world, operator, controller_for, max_time, scale or CommandScale(), replan_after,
        goal_names,
    )  # fmt: skip
    try:
        loop.run()
        final = loop.observation()
        log = loop.log()
    finally:
        _give_back((loop.LF, loop.LI))
    outcome = "success" if final.success else ("liquid lost" if final.lost else "timeout")
    return Episode(log, final, loop.starts, outcome)


def warm_up() -> None:
    """Load the compiled loop (compiling it the first time, some 30 s, then cached on disk).

    A tenth of a second of a trial with direct control; a study calls it before it forks
    its workers, so that they find the loop ready.
    """
    from lfdassist.tasks import paper_layout
    from lfdassist.users import population

    layout = paper_layout()
    world = KinematicWorld(layout)
    user = SimulatedUser(population("demo-like", 1, seed=0)[0], seed=0)
    run_compiled_episode(world, layout, user, lambda subtask: DirectController(), 0.1)
