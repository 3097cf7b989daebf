"""The DMP controller's control step as compiled kernels: the one implementation.

:class:`lfdassist.assist.DMPController` holds the arrays below and calls these kernels;
the compiled study loop calls the same kernels on the controller's own arrays
(:meth:`~lfdassist.assist.DMPController.kernel_arrays`). Python keeps what happens a few
times per movement: the reset and the restart after a pause (the forcing maps of each
goal's DMP, ``PoseDMP.forcing_maps``).

Per control step, with the user's command ``u`` (command space, shape (m,)):

1. :func:`advance_phase`: the phase estimator's clock (active time ``t_e``, the pause
   timer); True when a pause longer than the limit has just ended the movement (the
   caller then restarts every goal's DMP from the current pose).
2. :func:`update`: with ``velocity_state="robot"`` each goal's carried twist becomes the
   robot's measured twist; on a step with input, every goal's DMP is stepped from the
   robot's pose (``dmp.kernels.step_goals_into``: the phase from the progress, one DMP
   step, ``u_a(g)`` in command space); with the ``pursuit`` motion the phases alone are
   estimated (``dmp.kernels.goal_phases_into``) and ``u_a(g)`` is the pursuit of goal
   ``g``'s rollout from the robot's pose (:func:`pursue`); the
   predicted goal's hand-over is decided, and,
   unless handed over, the belief takes the observation of the configured predictor
   (``predict.kernels``: ``cosine_update``, the paper's; ``trajectory_update``,
   ``cost_to_go_update``; or a ProMP via point, ``dmp.kernels.promp_observe``).
3. :func:`execute`: ``alpha`` from the top belief (:func:`transfer`), capped at
   ``alpha_max`` and, with ``speed_weight``, scaled by the DMP's speed relative to the
   user's, and the blend of ``u`` with the top goal's ``u_a`` (``assist._blend``), or
   ``u`` itself on hand-over.

:func:`step` is 2 and 3 for the arbitrations :func:`transfer` knows (linear, sigmoid);
:func:`control_step` is ``DMPController.step`` in one call: the check of the step's
inputs, 1, the pose copied in, 2 and 3, and the step's output copied out.

Records (one-row structured arrays):

- :data:`DMP_STATE`: ``elapsed`` and ``paused`` (s, the phase clock), ``top`` (the
  predicted goal), ``handover``, ``has_previous`` (a pose measured at the last step),
  ``next_via`` (s of active time: the ProMP predictor's next via point), ``operated``
  (the device operated since the last input, ``dmp.kernels.notice_operation``);
- :data:`DMP_CONSTANTS`: the skill's ``duration`` and ``alpha_x``, ``rho``,
  ``pause_limit``, ``goal_tolerance``, ``phase_mode`` (``dmp.kernels.PHASE_MODES``), the
  arbitration (``transfer`` code and its two parameters, ``alpha_max``,
  ``speed_weight``), ``zero_cost``, the belief ``floor`` (``inf``: none), ``logit_floor``,
  the options as flags, ``blend_axes`` (:data:`BLEND_AXES`), the assistive ``motion``
  (:data:`MOTIONS`) and its ``lookahead`` (a share of ``duration``), and the predictor:
  its code (:data:`PREDICTORS`), ``rationality``, the ``evidence`` weight
  (:data:`EVIDENCE`), ``path_scale``, ``nearest``, ``path_resolution`` and
  ``path_lookahead`` (s; trajectory), ``via_interval``, ``promp_width`` and
  ``promp_noise`` (ProMP);

Arrays: ``skill`` = ``(centers_p, widths_p, weights_p, gains_p, centers_q, widths_q,
weights_q, gains_q)``; ``movement`` = ``(start_distance, goal_p, goal_q, matrix_p,
offset_p, matrix_q, offset_q)`` (shapes as ``step_goals_into``); ``goals`` =
``(velocity, assistive, phases, distances, log_belief, belief, costs, predictor)`` (n
goals), ``predictor`` being the predictors' arrays ``(prior, reference_p, reference_q,
promp_mean, promp_cov, promp_transform, promp_centers, *promp_scratch, path_length)``
(the cost-to-go prior, shape (n,); each goal's rollout samples, (n, K, d) and (n, K, 4
or 0); each goal's ProMP weight mean and covariance, (n, D) and (n, D, D), its transform
(n, d, d), the basis centres and ``dmp.kernels.promp_scratch``; each rollout's length
from its start to each sample, (n, K); stand-ins of size 1 or 2 for the predictors and
motions not in use);
``pose`` = ``(position, orientation, previous_position, previous_orientation)``
(orientation arrays empty for a position-only skill); ``scratch`` = ``(phi, phi_q, raw,
f, within)``.
"""

from __future__ import annotations

import math

import numpy as np

from lfdassist._compile import kernel
from lfdassist.assist._blend import _compiled
from lfdassist.assist._dmp_arrays import DMPBundle
from lfdassist.assist._dmp_options import codes
from lfdassist.dmp.kernels import (
    PHASE_MODES,
    goal_phases_into,
    phase_clock,
    promp_observe,
    step_goals_into,
)
from lfdassist.goals import _MAX_AXIS
from lfdassist.predict.kernels import (
    cosine_update,
    cost_to_go,
    cost_to_go_update,
    nearest_on_path,
    normalise_into,
    trajectory_update,
)
from lfdassist.spatial.kernels import qconj, qexp, qlog, qmul, rotation_error

__all__ = [
    "BAD_COMMAND",
    "BAD_POSE",
    "BLEND_ACTIVE",
    "BLEND_ALL",
    "BLEND_AXES",
    "BLEND_HYBRID",
    "COSINE",
    "COST_TO_GO",
    "DMP_CONSTANTS",
    "DMP_STATE",
    "EVIDENCE",
    "LINEAR",
    "MOTIONS",
    "PREDICTORS",
    "PROMP",
    "RESTART",
    "SIGMOID",
    "TRAJECTORY",
    "advance_phase",
    "control_step",
    "execute",
    "pursue",
    "pursue_goals",
    "start_prior",
    "step",
    "transfer",
    "update",
]

LINEAR = 0
SIGMOID = 1

# The codes of the options' choices: assist/_dmp_options.py's table (a choice's position
# in its Literal).
PREDICTORS = codes("predictor")
"""The goal predictors the step kernel runs, by name (``DMPAssistConfig.predictor``)."""
COSINE = PREDICTORS["cosine"]
TRAJECTORY = PREDICTORS["trajectory"]
COST_TO_GO = PREDICTORS["cost-to-go"]
PROMP = PREDICTORS["promp"]

MOTIONS = codes("motion")
"""The assistive motions, by name (``DMPAssistConfig.motion``)."""
ROLLOUT = MOTIONS["rollout"]
PURSUIT = MOTIONS["pursuit"]

BLEND_AXES = codes("blend_axes")
"""The components of ``u_a`` blended, by name (``DMPAssistConfig.blend_axes``)."""
BLEND_ALL = BLEND_AXES["all"]
BLEND_ACTIVE = BLEND_AXES["active"]
BLEND_HYBRID = BLEND_AXES["hybrid"]

EVIDENCE = codes("evidence")
"""The weights of a step's evidence, by name (``DMPAssistConfig.evidence``)."""
PER_STEP = EVIDENCE["step"]
PER_SECOND = EVIDENCE["second"]
PER_DEFLECTION = EVIDENCE["deflection"]

if codes("phase") != PHASE_MODES:
    raise AssertionError("the phase option's codes differ from dmp.kernels.PHASE_MODES")

RESTART = -1.0
""":func:`control_step`: a pause has just ended the movement (step 1 said so); the caller
restarts it from the pose and calls again with ``advance`` False."""
BAD_POSE = -2.0
""":func:`control_step`: the pose is not of the skill's kind (its position's size, or no
orientation for a skill with one)."""
BAD_COMMAND = -3.0
""":func:`control_step`: the command is not of the skill's size, not finite or leaves
``[-1, 1]`` (``goals.validate_step``'s bounds), or ``dt`` is not a positive finite period."""

DMP_STATE = np.dtype(
    [
        ("elapsed", np.float64),
        ("paused", np.float64),
        ("top", np.int64),
        ("handover", np.bool_),
        ("has_previous", np.bool_),
        ("next_via", np.float64),
        ("operated", np.bool_),
        ("pursued_top", np.bool_),
    ]
)

DMP_CONSTANTS = np.dtype(
    [
        ("duration", np.float64),
        ("alpha_x", np.float64),
        ("rho", np.float64),
        ("pause_limit", np.float64),
        ("goal_tolerance", np.float64),
        ("transfer", np.int64),
        ("transfer_a", np.float64),
        ("transfer_b", np.float64),
        ("zero_cost", np.float64),
        ("floor", np.float64),
        ("logit_floor", np.float64),
        ("restart_on_pause", np.bool_),
        ("handover_at_goal", np.bool_),
        ("measure_velocity", np.bool_),
        ("blend_axes", np.int64),
        ("by_mode", np.bool_),
        ("direction", np.bool_),
        ("shared_basis", np.bool_),
        ("predictor", np.int64),
        ("rationality", np.float64),
        ("evidence", np.int64),
        ("path_scale", np.float64),
        ("nearest", np.bool_),
        ("path_resolution", np.float64),
        ("path_lookahead", np.float64),
        ("via_interval", np.float64),
        ("promp_width", np.float64),
        ("promp_noise", np.float64),
        ("alpha_max", np.float64),
        ("speed_weight", np.bool_),
        ("phase_mode", np.int64),
        ("motion", np.int64),
        ("lookahead", np.float64),
    ]
)

_blend = _compiled()


@kernel
def start_prior(
    constants: np.ndarray,
    movement: tuple[np.ndarray, ...],
    pose: tuple[np.ndarray, ...],
    log_belief: np.ndarray,
    prior: np.ndarray,
) -> None:
    """The cost-to-go predictor's ``prior`` at a movement's start from ``pose``.

    ``prior(g) = log b(g) + rationality * V_g(start)`` (``predict.kernels.cost_to_go``).
    """
    c = constants[0]
    goal_p, goal_q = movement[1], movement[2]
    for g in range(goal_p.shape[0]):
        prior[g] = log_belief[g] + c["rationality"] * cost_to_go(
            pose[0], pose[1], goal_p, goal_q, g, c["rho"]
        )


@kernel
def transfer(kind: int, confidence: float, a: float, b: float) -> float:
    """The arbitration's blending factor for the top belief ``confidence``.

    ``LINEAR`` (paper eq. 11): ``clip((p - a) / (b - a), 0, 1)`` with ``a = p_min``,
    ``b = p_max``; ``SIGMOID``: ``1 / (1 + exp(-b (p - a)))`` with ``a`` the centre and
    ``b`` the steepness.
    """
    if kind == LINEAR:
        return min(max((confidence - a) / (b - a), 0.0), 1.0)
    return 1.0 / (1.0 + math.exp(-b * (confidence - a)))


@kernel
def advance_phase(state: np.ndarray, constants: np.ndarray, u: np.ndarray, dt: float) -> bool:
    """Step 1: the phase clock on this step's command; True when the movement must restart.

    True on the first step with input after a pause longer than ``pause_limit`` in which
    the device was not operated (``dmp.kernels.notice_operation``), and only with
    ``restart_on_pause``;
    without it a pause keeps the active time and the movement goes on from where it was.
    """
    active = False
    for j in range(u.size):
        active = active or u[j] != 0.0
    c = constants[0]
    return phase_clock(state, c["pause_limit"], active, dt, c["restart_on_pause"])


@kernel
def pursue(
    position: np.ndarray,
    orientation: np.ndarray,
    reference_p: np.ndarray,
    reference_q: np.ndarray,
    path_length: np.ndarray,
    g: int,
    lookahead: float,
    duration: float,
    rho: float,
    scale: np.ndarray,
    out: np.ndarray,
) -> None:
    """The closed-loop assistive motion of goal ``g``: pursuit of its rollout, command space.

    From the robot's pose, the point of goal ``g``'s rollout path nearest to it (by the
    pose distance with ``rho``; ``predict.kernels.nearest_on_path``), at progress ``s``,
    and the robot's offset from that point. The target is the rollout at progress
    ``min(s + lookahead, 1)`` (``lookahead`` a share of the skill's duration), shifted by
    the offset less the share ``c`` of it that the path's length from ``s`` to the
    target is of its length from ``s`` to the end: the offset is closed in proportion to
    the progress along the path, so that it is gone at the goal, and a robot beside the
    path moves along the demonstrated shape, not across to it. The motion is the twist
    that reaches the target in ``h = lookahead * duration``: ``(p_target - p) / h`` and
    the rotation vector to the target's orientation over ``h``. On the path this is the
    demonstration's mean velocity over the next ``h``, at whatever phase the robot is;
    past ``1 - lookahead`` it is a proportional pull to the goal that vanishes there.

    Parameters
    ----------
    position : numpy.ndarray, shape (d,)
        The robot's position, m.
    orientation : numpy.ndarray, shape (4,) or (0,)
        Its orientation; empty for a position-only skill.
    reference_p : numpy.ndarray, shape (n, K, d)
        Each goal's rollout positions at progress ``k / (K - 1)``, m.
    reference_q : numpy.ndarray, shape (n, K, 4) or (n, K, 0)
        Their orientations.
    path_length : numpy.ndarray, shape (n, K)
        Each path's pose-distance length (``rho``) from its start to each sample, m.
    g : int
        The goal.
    lookahead : float
        Share of the skill's duration in ``(0, 1]``.
    duration : float
        The skill's duration ``T``, s.
    rho : float
        Rotation weight of the nearest-point search and of the path's length, m/rad.
    scale : numpy.ndarray, shape (m,)
        Command scale per axis.
    out : numpy.ndarray, shape (n, m)
        Row ``g`` filled with the command (command space).
    """
    samples, d = reference_p.shape[1], reference_p.shape[2]
    oriented = orientation.size == 4 and reference_q.shape[2] == 4
    k, w = nearest_on_path(position, orientation, reference_p, reference_q, g, rho)
    ahead = min((k + w) / (samples - 1) + lookahead, 1.0) * (samples - 1)
    i = min(int(ahead), samples - 2)
    f = ahead - i
    # The path's length from the nearest point to the target, and to the end.
    length = path_length[g]
    near_length = length[k] + w * (length[k + 1] - length[k])
    to_target = length[i] + f * (length[i + 1] - length[i]) - near_length
    rest = length[samples - 1] - near_length
    closed = min(max(to_target / rest, 0.0), 1.0) if rest > 1e-12 else 1.0
    keep = 1.0 - closed
    horizon = lookahead * duration
    for j in range(d):
        near = reference_p[g, k, j] + w * (reference_p[g, k + 1, j] - reference_p[g, k, j])
        target = (1.0 - f) * reference_p[g, i, j] + f * reference_p[g, i + 1, j]
        target += keep * (position[j] - near)
        out[g, j] = (target - position[j]) / horizon / scale[j]
    if oriented:
        q_near = reference_q[g, k + 1] if w >= 0.5 else reference_q[g, k]
        q_ahead = reference_q[g, i + 1] if f >= 0.5 else reference_q[g, i]
        # The robot's rotation offset from the path, the share keep of it carried on.
        ox, oy, oz = qlog(qmul(orientation, qconj((q_near[0], q_near[1], q_near[2], q_near[3]))))
        offset = qexp((keep * ox, keep * oy, keep * oz))
        q = qmul(offset, (q_ahead[0], q_ahead[1], q_ahead[2], q_ahead[3]))
        rx, ry, rz = rotation_error(q, orientation)
        out[g, d] = rx / horizon / scale[d]
        out[g, d + 1] = ry / horizon / scale[d + 1]
        out[g, d + 2] = rz / horizon / scale[d + 2]


@kernel
def pursue_goals(B: DMPBundle, assistive: np.ndarray) -> None:
    """Every goal's pursuit from the pose of the last step with input, into ``assistive``.

    ``B`` is the controller's ``DMPBundle``; what a step that pursued only the predicted
    goal (``state["pursued_top"]``) leaves out, the same numbers it would have given.
    """
    c = B.constants[0]
    arrays = B.goals.predictor
    position, orientation = B.pose.active_position, B.pose.active_orientation
    for g in range(assistive.shape[0]):
        pursue(
            position, orientation, arrays.reference_p, arrays.reference_q,
            arrays.path_length, g, c["lookahead"], c["duration"], c["rho"], B.scale,
            assistive,
        )  # fmt: skip


@kernel
def update(
    state: np.ndarray,
    constants: np.ndarray,
    skill: tuple[np.ndarray, ...],
    movement: tuple[np.ndarray, ...],
    goals: tuple[np.ndarray, ...],
    pose: tuple[np.ndarray, ...],
    scale: np.ndarray,
    all_axes: np.ndarray,
    u: np.ndarray,
    dt: float,
    scratch: tuple[np.ndarray, ...],
) -> None:
    """Step 2: measured velocity, every goal's DMP step, hand-over and belief."""
    s, c = state[0], constants[0]
    velocity, assistive, phases, distances, _, _, _, arrays = goals
    position, orientation, previous_p, previous_q = pose[0], pose[1], pose[2], pose[3]
    c_p, w_p, weights_p, gains_p, c_q, w_q, weights_q, gains_q = skill
    start_distance, goal_p, goal_q, a_p, b_p, a_q, b_q = movement
    phi, phi_q, raw, f, _ = scratch
    d = position.size
    oriented = orientation.size == 4
    if c["measure_velocity"]:
        if s["has_previous"]:
            finite = True
            for j in range(d):
                raw[j] = (position[j] - previous_p[j]) / dt
                finite = finite and math.isfinite(raw[j])
            if oriented:
                wx, wy, wz = qlog(qmul(orientation, qconj(previous_q)))
                f[0], f[1], f[2] = 2.0 * wx / dt, 2.0 * wy / dt, 2.0 * wz / dt
                finite = finite and math.isfinite(f[0] + f[1] + f[2])
            if finite:
                for g in range(velocity.shape[0]):
                    for j in range(d):
                        velocity[g, j] = raw[j]
                    if oriented:
                        for j in range(3):
                            velocity[g, d + j] = f[j]
        for j in range(d):
            previous_p[j] = position[j]
        for j in range(previous_q.size):
            previous_q[j] = orientation[j]
        s["has_previous"] = True
    active = False
    for j in range(u.size):
        active = active or u[j] != 0.0
    s["handover"] = False
    if not active:
        return
    reference_p, reference_q = arrays[1], arrays[2]
    pursuit = c["motion"] == PURSUIT
    # The cosine predictor compares every goal's u_a; the other predictors do not, and the
    # step executes the predicted goal's alone: then only that goal is pursued (the
    # others' are computed when asked for, from the same pose: pursue_goals).
    top_only = pursuit and c["predictor"] != COSINE
    s["pursued_top"] = top_only
    if pursuit:
        # The goals' DMPs are not stepped: their velocities would not be used.
        goal_phases_into(
            position, orientation, s["elapsed"], c["duration"], c["alpha_x"], c["rho"],
            c["phase_mode"], start_distance, goal_p, goal_q, phases, distances,
        )  # fmt: skip
        active_p, active_q = pose[4], pose[5]
        for j in range(d):
            active_p[j] = position[j]
        for j in range(active_q.size):
            active_q[j] = orientation[j]
        if not top_only:
            for g in range(goal_p.shape[0]):
                pursue(
                    position, orientation, reference_p, reference_q, arrays[12], g,
                    c["lookahead"], c["duration"], c["rho"], scale, assistive,
                )  # fmt: skip
    else:
        step_goals_into(
            position, orientation, velocity, s["elapsed"], c["duration"], c["alpha_x"],
            c["rho"], dt, c["phase_mode"], start_distance, goal_p, goal_q, a_p, b_p, a_q, b_q,
            c_p, w_p, weights_p, gains_p, c_q, w_q, weights_q, gains_q, c["shared_basis"],
            c["logit_floor"], scale, phases, assistive, distances, phi, phi_q, raw, f,
        )  # fmt: skip
    s["handover"] = c["handover_at_goal"] and distances[s["top"]] < c["goal_tolerance"]
    if not s["handover"]:
        _observe(state, constants, movement, goals, pose, scale, all_axes, u, dt, scratch)
    if top_only:
        pursue(
            position, orientation, reference_p, reference_q, arrays[12], s["top"],
            c["lookahead"], c["duration"], c["rho"], scale, assistive,
        )  # fmt: skip


@kernel
def _observe(
    state: np.ndarray,
    constants: np.ndarray,
    movement: tuple[np.ndarray, ...],
    goals: tuple[np.ndarray, ...],
    pose: tuple[np.ndarray, ...],
    scale: np.ndarray,
    all_axes: np.ndarray,
    u: np.ndarray,
    dt: float,
    scratch: tuple[np.ndarray, ...],
) -> None:
    """The belief's observation of this step, by the configured predictor."""
    s, c = state[0], constants[0]
    _, assistive, phases, _, log_belief, belief, costs, arrays = goals
    position, orientation = pose[0], pose[1]
    goal_p, goal_q = movement[1], movement[2]
    raw = scratch[2]
    d = position.size
    prior, reference_p, reference_q = arrays[0], arrays[1], arrays[2]
    rate = c["rationality"]
    if c["evidence"] >= PER_SECOND:
        rate = rate * dt
    if c["evidence"] == PER_DEFLECTION:
        deflection = 0.0
        for j in range(u.size):
            deflection += u[j] * u[j]
        rate = rate * math.sqrt(deflection)
    if c["predictor"] == TRAJECTORY:
        # Where the user's command leads within the look-ahead (the robot's position
        # with 0): the evidence then follows the user's input, not only the motion that
        # the assistance itself produces.
        ahead = raw[:d]
        for j in range(d):
            ahead[j] = position[j] + c["path_lookahead"] * u[j] * scale[j]
        s["top"] = trajectory_update(
            ahead, orientation, reference_p, reference_q, phases, c["alpha_x"], c["rho"],
            rate / (c["path_scale"] * c["path_scale"]), c["nearest"], c["path_resolution"],
            log_belief, c["floor"], costs, belief,
        )  # fmt: skip
    elif c["predictor"] == PROMP:
        if s["elapsed"] + 1e-9 < s["next_via"]:
            return
        s["next_via"] = s["elapsed"] + c["via_interval"]
        mean, cov, transform, centers, a, gain, phi_v, vectors, mats = arrays[3:12]
        offset = raw[:d]
        for g in range(goal_p.shape[0]):
            x = phases[g]
            progress = min(max(-math.log(x) / c["alpha_x"], 0.0), 1.0) if x > 0.0 else 1.0
            for j in range(d):
                offset[j] = position[j] - goal_p[g, j]
            costs[g] = -promp_observe(
                offset, progress, centers, c["promp_width"], transform[g], mean[g], cov[g],
                c["promp_noise"], a, gain, phi_v, vectors, mats,
            )  # fmt: skip
            log_belief[g] = log_belief[g] - c["rationality"] * costs[g]
        s["top"] = normalise_into(log_belief, c["floor"], belief)
    elif c["predictor"] == COST_TO_GO:
        s["top"] = cost_to_go_update(
            position, orientation, goal_p, goal_q, c["rho"], prior, c["rationality"],
            log_belief, c["floor"], costs, belief,
        )  # fmt: skip
    else:
        s["top"] = cosine_update(
            u, assistive, all_axes, c["by_mode"], c["zero_cost"], log_belief, c["floor"],
            costs, belief, rate,
        )  # fmt: skip


@kernel
def execute(
    state: np.ndarray,
    constants: np.ndarray,
    assistive: np.ndarray,
    u: np.ndarray,
    alpha: float,
    d: int,
    within: np.ndarray,
    executed: np.ndarray,
) -> float:
    """Step 3 with ``alpha`` given: the executed command; returns the alpha applied.

    On hand-over the user's command itself (alpha 0). The components of the top goal's
    ``u_a`` blended (the first ``d`` = translation, the rest = rotation) are, by
    ``blend_axes``: all (``BLEND_ALL``, the paper's 6-D blend); those of the joystick
    mode in use, whichever part of ``u`` is non-zero (``BLEND_ACTIVE``); or all while
    ``u`` translates and the rotation ones while it only rotates (``BLEND_HYBRID``: the
    assistance turns the wrist while the user translates, and a rotation command is
    never executed as a translation).
    The alpha applied is ``min(alpha, alpha_max)``, times ``min(1, |u_a| / |u|)`` (over
    the blended components) with ``speed_weight``: a DMP that moves slower than the user
    asks gets a share of the command in proportion, so that its direction is not executed
    at the user's speed when its own speed is near zero.
    """
    s, c = state[0], constants[0]
    top = s["top"]
    m = u.size
    if s["handover"]:
        for j in range(m):
            executed[j] = u[j]
        return 0.0
    translating = False
    rotating = False
    for j in range(m):
        if u[j] != 0.0:
            if j < d:
                translating = True
            else:
                rotating = True
    assist_square = 0.0
    user_square = 0.0
    for j in range(m):
        axes = c["blend_axes"]
        if axes == BLEND_ALL:
            keep = True
        elif axes == BLEND_ACTIVE:
            keep = translating if j < d else rotating
        else:
            keep = translating or j >= d
        within[j] = assistive[top, j] if keep else 0.0
        assist_square += within[j] * within[j]
        user_square += u[j] * u[j]
    alpha = min(alpha, c["alpha_max"])
    if c["speed_weight"] and user_square > 0.0:
        alpha = alpha * min(1.0, math.sqrt(assist_square / user_square))
    _blend(u, within, alpha, c["direction"], executed)
    return alpha


@kernel
def step(
    state: np.ndarray,
    constants: np.ndarray,
    skill: tuple[np.ndarray, ...],
    movement: tuple[np.ndarray, ...],
    goals: tuple[np.ndarray, ...],
    pose: tuple[np.ndarray, ...],
    scale: np.ndarray,
    all_axes: np.ndarray,
    u: np.ndarray,
    dt: float,
    scratch: tuple[np.ndarray, ...],
    executed: np.ndarray,
) -> float:
    """Steps 2 and 3 with the arbitration of ``constants``; returns alpha."""
    update(state, constants, skill, movement, goals, pose, scale, all_axes, u, dt, scratch)
    c = constants[0]
    belief = goals[5]
    alpha = transfer(c["transfer"], belief[state[0]["top"]], c["transfer_a"], c["transfer_b"])
    return execute(state, constants, goals[1], u, alpha, pose[0].size, scratch[4], executed)


@kernel
def control_step(
    B: DMPBundle,
    position: np.ndarray,
    orientation: np.ndarray,
    u: np.ndarray,
    dt: float,
    advance: bool,
    executed: np.ndarray,
    top_assistive: np.ndarray,
    belief: np.ndarray,
) -> float:
    """``DMPController.step`` in one call: the checks, steps 1 to 3 and the output.

    Refuses a pose or a command that the step cannot take, before anything changes
    (returns :data:`BAD_POSE` or :data:`BAD_COMMAND`; the caller raises the error that
    names what is wrong); with ``advance``, step 1 (:func:`advance_phase`), returning
    :data:`RESTART` when a pause has just ended the movement (the pose is not copied in
    then: the caller restarts the movement and calls again with ``advance`` False); then
    the pose copied into ``B.pose``, steps 2 and 3 (:func:`step`), and the predicted goal's
    ``u_a`` and the belief copied out.

    Parameters
    ----------
    B : DMPBundle
        The controller's arrays (``DMPController.kernel_arrays``).
    position : numpy.ndarray, shape (d,)
        The robot's position, m.
    orientation : numpy.ndarray, shape (4,) or (0,)
        Its orientation (xyzw); empty for a pose without one (ignored by a position-only
        skill).
    u : numpy.ndarray, shape (m,)
        The user's command, command space.
    dt : float
        Control period, s.
    advance : bool
        Whether to run step 1 (False on the call after a restart).
    executed : numpy.ndarray, shape (m,)
        Filled with the command executed (command space).
    top_assistive : numpy.ndarray, shape (m,)
        Filled with the predicted goal's ``u_a``.
    belief : numpy.ndarray, shape (n,)
        Filled with the belief.

    Returns
    -------
    float
        The blending factor alpha in ``[0, 1]``, or one of the negative codes above.
    """
    pose = B.pose
    d = pose.position.size
    oriented = pose.orientation.size == 4
    if position.size != d or (oriented and orientation.size != 4):
        return BAD_POSE
    m = B.scale.size
    if u.size != m or not 0.0 < dt < math.inf:
        return BAD_COMMAND
    for j in range(m):
        if not abs(u[j]) <= _MAX_AXIS:  # NaN too
            return BAD_COMMAND
    if advance and advance_phase(B.state, B.constants, u, dt):
        return RESTART
    for j in range(d):
        pose.position[j] = position[j]
    if oriented:
        for j in range(4):
            pose.orientation[j] = orientation[j]
    alpha = step(
        B.state, B.constants, B.skill, B.movement, B.goals,  # type: ignore[arg-type]
        pose, B.scale, B.all_axes, u, dt, B.scratch, executed,
    )  # fmt: skip
    top = B.state[0]["top"]
    for j in range(m):
        top_assistive[j] = B.goals.assistive[top, j]
    for g in range(belief.size):
        belief[g] = B.goals.belief[g]
    return alpha
