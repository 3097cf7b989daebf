"""Compiled kernels of the goal predictors' per-step updates.

Each formula is here once: ``angle_costs`` and ``HindsightModel.evaluate`` call these
kernels. ``tests/test_fast_paths.py`` holds them to NumPy oracles of the published
equations (``tests/oracles.py``) to 1e-9 on random inputs. A control step with a
handful of goals is a few hundred floating-point operations; in NumPy it is some fifty
small calls, each costing more than its arithmetic, here one call.

The module is imported on first use, not with the package, so that ``import lfdassist``
does not import numba; the kernels are cached on disk after their first compilation
(:mod:`lfdassist._compile`). Quaternion helpers are :mod:`lfdassist.spatial.kernels`.
"""

from __future__ import annotations

import math

import numpy as np

from lfdassist._compile import compiled, kernel
from lfdassist.spatial.kernels import qexp as _qexp
from lfdassist.spatial.kernels import qmul as _qmul
from lfdassist.spatial.kernels import quat_angle as _quat_angle
from lfdassist.spatial.kernels import rotation_error as _rotation_error

_COSINE_EPS = 1e-9
"""Norms of commands below it count as zero."""

_LOG2 = math.log(2.0)

_BRACKET = 1e-12
"""``nearest_on_path``: relative widening of a score's bracket (rounding is ~1e-15)."""


# --- log-space beliefs (LogBelief) ----------------------------------------------------------


@kernel
def _normalise(log_belief: np.ndarray, floor: float) -> None:
    """Log-sum-exp normalisation in place, with the floor (``LogBelief._normalise``).

    ``floor`` is ``inf`` for no floor.
    """
    n = log_belief.size
    top = log_belief[0]
    for i in range(1, n):
        top = max(top, log_belief[i])
    total = 0.0
    for i in range(n):
        log_belief[i] = max(log_belief[i] - top, -floor)
        total += math.exp(log_belief[i])
    shift = math.log(total)
    for i in range(n):
        log_belief[i] = log_belief[i] - shift


@kernel
def _probabilities(log_belief: np.ndarray, out: np.ndarray) -> int:
    """Beliefs into ``out`` (``LogBelief.probabilities``); returns the index of the top one."""
    total = 0.0
    for i in range(log_belief.size):
        out[i] = math.exp(log_belief[i])
        total += out[i]
    top = 0
    for i in range(out.size):
        out[i] = out[i] / total
        if out[i] > out[top]:
            top = i
    return top


@kernel
def normalise_into(log_belief: np.ndarray, floor: float, belief: np.ndarray) -> int:
    """Normalise log-beliefs in place (with the floor) and fill ``belief``; the top index.

    For predictors whose likelihoods are computed elsewhere (the ProMP via points).
    """
    _normalise(log_belief, floor)
    return _probabilities(log_belief, belief)


# --- the DMP-cosine belief (paper eqs. 5-8) --------------------------------------------------


@kernel
def cosine_update(
    command: np.ndarray,
    assistive: np.ndarray,
    mask: np.ndarray,
    by_mode: bool,
    zero_cost: float,
    log_belief: np.ndarray,
    floor: float,
    costs: np.ndarray,
    belief: np.ndarray,
    weight: float,
) -> int:
    """One observation of the DMP-cosine predictor (``DMPCosinePredictor._update``).

    ``log b(g) -= weight * C_g^2``: ``weight`` is 1 in the paper's per-step form, and
    ``rationality * dt`` in the per-second form (evidence independent of the rate).

    Parameters
    ----------
    command : numpy.ndarray, shape (m,)
        User command, command space, not all zero.
    assistive : numpy.ndarray, shape (n, m)
        Each goal's assistive command, command space.
    mask : numpy.ndarray of bool, shape (m,)
        Components compared.
    by_mode : bool
        Compare, instead of ``mask``, the translational and the rotational half of a
        6-axis command where it is non-zero (the controller's ``compare="active"``).
    zero_cost : float
        Cost of a goal whose compared assistive command is zero, rad.
    log_belief : numpy.ndarray, shape (n,)
        Normalised log-beliefs; updated in place.
    floor : float
        Log-belief floor, nats (``inf``: none).
    costs : numpy.ndarray, shape (n,)
        Filled with ``C_g`` (``angle_costs``).
    belief : numpy.ndarray, shape (n,)
        Filled with the beliefs after the update.
    weight : float
        Weight of this step's evidence (>= 0).

    Returns
    -------
    int
        Index of the top belief (the first one of equal tops).
    """
    m = command.size
    # The components compared: ``mask``, or by mode the halves where the command is
    # non-zero (decided here per component, without an array to allocate).
    halves = by_mode and m == 6
    moving = halves and (command[0] != 0.0 or command[1] != 0.0 or command[2] != 0.0)
    turning = halves and (command[3] != 0.0 or command[4] != 0.0 or command[5] != 0.0)
    uu = 0.0
    for i in range(m):
        if (moving if i < 3 else turning) if halves else mask[i]:
            uu += command[i] * command[i]
    nu = math.sqrt(uu)
    for g in range(assistive.shape[0]):
        aa = 0.0
        au = 0.0
        for i in range(m):
            if (moving if i < 3 else turning) if halves else mask[i]:
                aa += assistive[g, i] * assistive[g, i]
                au += assistive[g, i] * command[i]
        na = math.sqrt(aa)
        if na > _COSINE_EPS and nu > _COSINE_EPS:
            cos = au / max(na * nu, _COSINE_EPS)
            costs[g] = math.acos(min(max(cos, -1.0), 1.0))
        else:
            costs[g] = zero_cost
        log_belief[g] = log_belief[g] - weight * (costs[g] * costs[g])
    _normalise(log_belief, floor)
    return _probabilities(log_belief, belief)


# --- the DMP trajectory predictor -------------------------------------------------------------


@kernel
def trajectory_update(
    position: np.ndarray,
    orientation: np.ndarray,
    reference_p: np.ndarray,
    reference_q: np.ndarray,
    phases: np.ndarray,
    alpha_x: float,
    rho: float,
    weight: float,
    nearest: bool,
    resolution: float,
    log_belief: np.ndarray,
    floor: float,
    costs: np.ndarray,
    belief: np.ndarray,
) -> int:
    """One observation of the DMP trajectory predictor.

    ``log b(g) -= weight * (e_g^2 - min_h e_h^2)`` with ``e_g`` the pose distance (m,
    rotation weighted by ``rho``) from the robot to goal ``g``'s rollout at the goal's
    estimated progress ``s_g = -ln(x_g) / alpha_x`` or, with ``nearest``, at the point of
    the rollout's path nearest to the robot's position; a difference of at most
    ``resolution^2`` counts as none. (Subtracting the smallest cost leaves the normalised
    belief as it is.)

    Parameters
    ----------
    position : numpy.ndarray, shape (d,)
        The robot's position, m.
    orientation : numpy.ndarray, shape (4,) or (0,)
        Its orientation; empty for a position-only skill.
    reference_p : numpy.ndarray, shape (n, K, d)
        Each goal's rollout positions at progress ``k / (K - 1)``, m (K >= 2).
    reference_q : numpy.ndarray, shape (n, K, 4) or (n, K, 0)
        Their orientations (empty without orientation).
    phases : numpy.ndarray, shape (n,)
        Each goal's estimated phase ``x_g`` this step.
    alpha_x : float
        The phase decay (``x = exp(-alpha_x * s)``).
    rho : float
        Rotation weight, m/rad.
    weight : float
        Weight of this step's evidence, 1/m^2 (``rationality * dt / path_scale^2``).
    nearest : bool
        Compare with the nearest point of the path instead of the point at the phase.
    resolution : float
        Deviation resolution, m.
    log_belief : numpy.ndarray, shape (n,)
        Normalised log-beliefs; updated in place.
    floor : float
        Log-belief floor, nats (``inf``: none).
    costs : numpy.ndarray, shape (n,)
        Filled with ``e_g``, m.
    belief : numpy.ndarray, shape (n,)
        Filled with the beliefs after the update.

    Returns
    -------
    int
        Index of the top belief.
    """
    n, samples, d = reference_p.shape
    oriented = orientation.size == 4 and reference_q.shape[2] == 4
    for g in range(n):
        if nearest:
            k, w = nearest_on_path(position, orientation, reference_p, reference_q, g, 0.0)
        else:
            x = phases[g]
            s = -math.log(x) / alpha_x if x > 0.0 else 1.0
            s = min(max(s, 0.0), 1.0) * (samples - 1)
            k = min(int(s), samples - 2)
            w = s - k
        e2 = 0.0
        for j in range(d):
            r = (1.0 - w) * reference_p[g, k, j] + w * reference_p[g, k + 1, j]
            diff = position[j] - r
            e2 += diff * diff
        if oriented:
            near = k if w < 0.5 else k + 1
            q = reference_q[g, near]
            angle = rho * _quat_angle(orientation, (q[0], q[1], q[2], q[3]))
            e2 += angle * angle
        costs[g] = e2
    # Differences of squared deviation below resolution^2 are no evidence: goals whose
    # paths coincide so far (within the resolution) keep exactly equal beliefs.
    least = costs[0]
    for g in range(1, n):
        least = min(least, costs[g])
    for g in range(n):
        excess = costs[g] - least
        if excess > resolution * resolution:
            log_belief[g] = log_belief[g] - weight * excess
        costs[g] = math.sqrt(costs[g])
    _normalise(log_belief, floor)
    return _probabilities(log_belief, belief)


@kernel
def nearest_on_path(
    position: np.ndarray,
    orientation: np.ndarray,
    path_p: np.ndarray,
    path_q: np.ndarray,
    g: int,
    rho: float,
) -> tuple[int, float]:
    """The segment ``k`` and fraction ``w`` of goal ``g``'s path nearest to a pose.

    Over the polyline of ``path_p[g]`` (shape (K, d), m): on each segment the point
    nearest to ``position`` (the fraction ``w`` in [0, 1] along it), scored by its
    squared distance ``e2`` plus, with ``rho > 0`` and orientations (``orientation``
    shape (4,), ``path_q`` shape (n, K, 4)), the squared ``rho``-weighted angle to the
    orientation of the segment's nearer end, ``(rho 2 acos |q . q_k|)^2``. With
    ``rho = 0`` the nearest point by position alone. Returns the segment of least score,
    the first of equal ones.

    The angle's ``acos`` is taken only where the ranking needs it: a segment's score is
    first bracketed from ``acos x = 2 asin h``, ``h = sqrt((1 - x) / 2)``, and
    ``h + 0.16 h^3 <= asin h <= h + 0.34 h^3`` (asin's series, ``h^2 <= 1/2``), widened
    by far more than the rounding of either form; a segment whose bracket lies wholly
    below or above the best one's is ranked by it, the others by their scores. A 3-D
    path's sums are written out, the same terms in the same order as the loop of other
    dimensions, and a fraction clamped to 0 or 1 is found without the division.
    """
    samples, d = path_p.shape[1], path_p.shape[2]
    oriented = rho > 0.0 and orientation.size == 4 and path_q.shape[2] == 4
    # The best so far: its score lies in [best_lo, best_hi] (equal once computed).
    best_lo, best_hi, best_k, best_w, best_e2, best_q = math.inf, math.inf, 0, 0.0, 0.0, 0
    ax = ay = az = sx = sy = sz = 0.0
    for k in range(samples - 1):
        if d == 3:
            # The sums below, written out: the same terms in the same order.
            ax, ay, az = path_p[g, k, 0], path_p[g, k, 1], path_p[g, k, 2]
            sx, sy, sz = (
                path_p[g, k + 1, 0] - ax,
                path_p[g, k + 1, 1] - ay,
                path_p[g, k + 1, 2] - az,
            )
            along = 0.0 + (position[0] - ax) * sx + (position[1] - ay) * sy
            along += (position[2] - az) * sz
            length2 = 0.0 + sx * sx + sy * sy + sz * sz
        else:
            along = 0.0
            length2 = 0.0
            for j in range(d):
                seg = path_p[g, k + 1, j] - path_p[g, k, j]
                along += (position[j] - path_p[g, k, j]) * seg
                length2 += seg * seg
        # min(max(along / length2, 0), 1), without the division where it is 0 or 1 (a
        # quotient that could round to -0 is divided).
        if along * 1e300 < -length2:
            w = 0.0
        elif along >= length2 and length2 > 0.0:
            w = 1.0
        else:
            w = min(max(along / length2, 0.0), 1.0) if length2 > 0.0 else 0.0
        if d == 3:
            dx = position[0] - (ax + w * sx)
            dy = position[1] - (ay + w * sy)
            dz = position[2] - (az + w * sz)
            e2 = 0.0 + dx * dx + dy * dy + dz * dz
        else:
            e2 = 0.0
            for j in range(d):
                diff = position[j] - (path_p[g, k, j] + w * (path_p[g, k + 1, j] - path_p[g, k, j]))
                e2 += diff * diff
        if not e2 < best_hi:
            continue  # its score is at least e2: not below the best one's
        if not oriented:
            best_lo, best_hi, best_k, best_w = e2, e2, k, w
            continue
        near = k if w < 0.5 else k + 1
        dot = 0.0
        for j in range(4):
            dot += orientation[j] * path_q[g, near, j]
        x = min(abs(dot), 1.0)
        h = math.sqrt(0.5 * (1.0 - x))
        h3 = h * h * h
        a_lo, a_hi = 4.0 * rho * (h + 0.16 * h3), 4.0 * rho * (h + 0.34 * h3)
        lo = (e2 + a_lo * a_lo) * (1.0 - _BRACKET) - 1e-300
        hi = (e2 + a_hi * a_hi) * (1.0 + _BRACKET) + 1e-300
        if hi < best_lo:
            best_lo, best_hi, best_k, best_w, best_e2, best_q = lo, hi, k, w, e2, near
        elif not lo > best_hi:
            score = e2 + _angle_term(orientation, path_q, g, near, rho)
            if best_lo != best_hi:
                best_lo = best_hi = best_e2 + _angle_term(orientation, path_q, g, best_q, rho)
            if score < best_hi:
                best_lo, best_hi, best_k, best_w, best_e2, best_q = score, score, k, w, e2, near
    return best_k, best_w


@kernel
def _angle_term(orientation: np.ndarray, path_q: np.ndarray, g: int, k: int, rho: float) -> float:
    """``(rho 2 acos |q . path_q[g, k]|)^2``: :func:`nearest_on_path`'s angle term, m^2."""
    # The angle from the quaternions' dot product: cheaper than the product's log, and
    # exact enough to rank the segments.
    dot = 0.0
    for j in range(4):
        dot += orientation[j] * path_q[g, k, j]
    angle = rho * 2.0 * math.acos(min(abs(dot), 1.0))
    return angle * angle


# --- the maximum-entropy cost-to-go predictor (Dragan and Srinivasa) ---------------------------


@kernel
def cost_to_go_update(
    position: np.ndarray,
    orientation: np.ndarray,
    goal_p: np.ndarray,
    goal_q: np.ndarray,
    rho: float,
    prior: np.ndarray,
    rationality: float,
    log_belief: np.ndarray,
    floor: float,
    costs: np.ndarray,
    belief: np.ndarray,
) -> int:
    """The maximum-entropy goal posterior with a path-length cost, from the movement's start.

    ``log b(g) = prior(g) - rationality * V_g(now)`` with the cost-to-go ``V_g`` the
    distance to the goal plus ``rho`` times the angle to its orientation (the cost of the
    shortest path, translation and rotation added). With the cost of the path driven so
    far the same for every goal, it cancels (Dragan and Srinivasa 2013); ``prior`` holds
    the belief at the movement's start plus ``rationality * V_g(start)``
    (:func:`cost_to_go`).

    Parameters
    ----------
    position : numpy.ndarray, shape (d,); orientation : numpy.ndarray, shape (4,) or (0,)
        The robot's pose.
    goal_p : numpy.ndarray, shape (n, d); goal_q : numpy.ndarray, shape (n, 4) or (n, 0)
        The goals' poses.
    rho : float
        Rotation weight, m/rad.
    prior : numpy.ndarray, shape (n,)
        As above.
    rationality : float
        ``beta``, 1/m.
    log_belief : numpy.ndarray, shape (n,)
        Replaced by the normalised posterior.
    floor : float
        Log-belief floor, nats (``inf``: none).
    costs : numpy.ndarray, shape (n,)
        Filled with ``V_g``, m.
    belief : numpy.ndarray, shape (n,)
        Filled with the beliefs.

    Returns
    -------
    int
        Index of the top belief.
    """
    for g in range(goal_p.shape[0]):
        costs[g] = cost_to_go(position, orientation, goal_p, goal_q, g, rho)
        log_belief[g] = prior[g] - rationality * costs[g]
    _normalise(log_belief, floor)
    return _probabilities(log_belief, belief)


@kernel
def cost_to_go(
    position: np.ndarray,
    orientation: np.ndarray,
    goal_p: np.ndarray,
    goal_q: np.ndarray,
    g: int,
    rho: float,
) -> float:
    """``V_g``: distance to goal ``g`` plus ``rho`` times the angle to its orientation, m."""
    d2 = 0.0
    for j in range(position.size):
        diff = position[j] - goal_p[g, j]
        d2 += diff * diff
    value = math.sqrt(d2)
    if orientation.size == 4 and goal_q.shape[1] == 4:
        q = (goal_q[g, 0], goal_q[g, 1], goal_q[g, 2], goal_q[g, 3])
        value += rho * _quat_angle(orientation, q)
    return value


# --- the hindsight-optimization model and belief ---------------------------------------------


@kernel
def _huber(d: float, linear: float, delta: float, constant: float) -> tuple[float, float]:
    """Value and slope of the Huber-like function (``docs/baselines.md``)."""
    if d <= delta:
        return linear / (2.0 * delta) * d * d + constant * d, linear / delta * d + constant
    return (linear + constant) * d - 0.5 * linear * delta, linear + constant


@kernel
def _logaddexp(a: float, b: float) -> float:
    """``numpy.logaddexp`` for finite numbers."""
    if a == b:
        return a + _LOG2
    diff = a - b
    if diff > 0.0:
        return a + math.log1p(math.exp(-diff))
    return b + math.log1p(math.exp(diff))


@compiled
def hindsight_update(
    position: np.ndarray,
    orientation: np.ndarray,
    twist: np.ndarray,
    target_p: np.ndarray,
    target_q: np.ndarray,
    valid: np.ndarray,
    oriented: np.ndarray,
    params: np.ndarray,
    log_belief: np.ndarray,
    value: np.ndarray,
    qvalue: np.ndarray,
    target: np.ndarray,
    assistance: np.ndarray,
    belief: np.ndarray,
) -> bool:
    """Evaluate every goal and update the belief by one tick (``HindsightPredictor.update``).

    Parameters
    ----------
    position : numpy.ndarray, shape (d,)
        The robot's position, m.
    orientation : numpy.ndarray, shape (4,) or (0,)
        The robot's orientation; empty when the model has no rotation terms.
    twist : numpy.ndarray, shape (m,)
        The user's twist, m/s and rad/s.
    target_p : numpy.ndarray, shape (n, T, d); target_q : numpy.ndarray, shape (n, T, 4)
        Target poses, padded to ``T`` per goal.
    valid, oriented : numpy.ndarray of bool, shape (n, T)
        Real (not padding) targets, and those whose orientation counts.
    params : numpy.ndarray, shape (13,)
        ``L, delta, c, L_r, delta_r, c_r, w_r, K_t, K_r, dt_user, taper_distance,
        taper_angle, max_belief`` (``HindsightParams``).
    log_belief : numpy.ndarray, shape (n,)
        Normalised log-beliefs; updated in place unless the update is not finite.
    value, qvalue : numpy.ndarray, shape (n,); target : numpy.ndarray of int, shape (n,)
    assistance : numpy.ndarray, shape (n, m); belief : numpy.ndarray, shape (n,)
        Filled with the :class:`HindsightEvaluation` fields and the beliefs after the
        update.

    Returns
    -------
    bool
        False when the updated log-belief would not be finite; nothing is updated then
        (the caller raises the error).
    """
    n, _, d = target_p.shape
    return hindsight_update_into(
        position, orientation, twist, target_p, target_q, valid, oriented, params,
        log_belief, value, qvalue, target, assistance, belief, np.empty(d), np.empty(n),
    )  # fmt: skip


@kernel
def hindsight_update_into(
    position: np.ndarray,
    orientation: np.ndarray,
    twist: np.ndarray,
    target_p: np.ndarray,
    target_q: np.ndarray,
    valid: np.ndarray,
    oriented: np.ndarray,
    params: np.ndarray,
    log_belief: np.ndarray,
    value: np.ndarray,
    qvalue: np.ndarray,
    target: np.ndarray,
    assistance: np.ndarray,
    belief: np.ndarray,
    x_next: np.ndarray,
    updated: np.ndarray,
) -> bool:
    """:func:`hindsight_update` with its scratch given: ``x_next`` (d,), ``updated`` (n,)."""
    lin, delta, const = params[0], params[1], params[2]
    lin_r, delta_r, const_r, weight_r = params[3], params[4], params[5], params[6]
    cost_t, cost_r, dt_user = params[7], params[8], params[9]
    taper_d, taper_a, max_belief = params[10], params[11], params[12]
    n, n_targets, d = target_p.shape
    rotation = orientation.size == 4
    if rotation:
        half = (
            0.5 * dt_user * twist[d],
            0.5 * dt_user * twist[d + 1],
            0.5 * dt_user * twist[d + 2],
        )
        q_next = _qmul(_qexp(half), orientation)
    else:
        q_next = (0.0, 0.0, 0.0, 1.0)
    for j in range(d):
        x_next[j] = position[j] + dt_user * twist[j]
    for g in range(n):
        best = -1
        for k in range(n_targets):
            if not valid[g, k]:
                continue
            d_now2 = 0.0
            for j in range(d):
                diff = position[j] - target_p[g, k, j]
                d_now2 += diff * diff
            v_now, slope_now = _huber(math.sqrt(d_now2), lin, delta, const)
            w = 0.0
            if rotation:
                w = weight_r if oriented[g, k] else 0.0
                r_now = _rotation_error(target_q[g, k], orientation)
                a_now = math.sqrt(r_now[0] * r_now[0] + r_now[1] * r_now[1] + r_now[2] * r_now[2])
                v_rot, s_rot = _huber(a_now, lin_r, delta_r, const_r)
                v_now = v_now + w * v_rot
                cost = dt_user * slope_now + w * (dt_user * s_rot)
            else:
                cost = dt_user * slope_now
            if best >= 0 and not v_now < value[g]:
                continue
            best = k
            value[g] = v_now
            d_next2 = 0.0
            for j in range(d):
                diff = x_next[j] - target_p[g, k, j]
                d_next2 += diff * diff
            d_next = math.sqrt(d_next2)
            v_next, slope = _huber(d_next, lin, delta, const)
            gain, reach = -(slope / cost_t), max(d_next, taper_d)
            for j in range(d):
                assistance[g, j] = gain * ((x_next[j] - target_p[g, k, j]) / reach)
            if rotation:
                r_next = _rotation_error(target_q[g, k], q_next)
                a_next = math.sqrt(
                    r_next[0] * r_next[0] + r_next[1] * r_next[1] + r_next[2] * r_next[2]
                )
                v_rot, s_rot = _huber(a_next, lin_r, delta_r, const_r)
                v_next = v_next + w * v_rot
                gain, reach = w * s_rot / cost_r, max(a_next, taper_a)
                for i in range(3):
                    assistance[g, d + i] = gain * (r_next[i] / reach)
            qvalue[g] = cost + v_next
        target[g] = best
    for g in range(n):
        updated[g] = log_belief[g] - (qvalue[g] - value[g])
        if not math.isfinite(updated[g]):
            return False
    _normalise(updated, math.inf)
    top = 0
    for g in range(1, n):
        if updated[g] > updated[top]:
            top = g
    cap = math.log(max_belief)
    if n > 1 and updated[top] > cap:
        share = (math.exp(updated[top]) - max_belief) / (n - 1)
        if share > 0.0:
            log_share = math.log(share)
            for g in range(n):
                updated[g] = _logaddexp(updated[g], log_share)
        updated[top] = cap
    _normalise(updated, math.inf)
    for g in range(n):
        log_belief[g] = updated[g]
    _probabilities(log_belief, belief)
    return True
