"""NumPy oracles of the published equations, for the tests of the compiled kernels.

The package computes each formula once, in a compiled kernel (``predict.kernels``,
``dmp.kernels``); its NumPy functions (``angle_costs``, ``estimate_phase``,
``HindsightModel.evaluate``) call those kernels. The forms below are written from the
equations as the docs state them (docs/prediction.md, docs/dmp.md, docs/baselines.md),
vectorised over goals and targets, and the tests compare the kernels with them to a
tolerance. They are not a copy of the kernels: they take whole arrays, use NumPy's
reductions and ``where``, and have no scratch arrays or loops over scalars.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lfdassist.predict import HindsightParams
from lfdassist.spatial import Pose, quat_conjugate, quat_exp, quat_log, quat_multiply

ZERO = 1e-9
"""Norms (of commands), distances (m) and times (s) below this count as zero."""


def angle_costs(
    command: np.ndarray,
    assistive: np.ndarray,
    mask: np.ndarray | None = None,
    zero_cost: float = np.pi / 2,
) -> np.ndarray:
    """``C_g = arccos(cos(u_h, u_a(g)))`` over the masked components (paper eq. 5).

    A goal whose masked assistive command, or a command whose masked part, is zero costs
    ``zero_cost``. Shapes: ``command`` (m,), ``assistive`` (n, m), result (n,).
    """
    u = command if mask is None else command[mask]
    a = assistive if mask is None else assistive[:, mask]
    nu = np.linalg.norm(u)
    na = np.linalg.norm(a, axis=1)
    ok = (na > ZERO) & (nu > ZERO)
    cos = np.where(ok, (a @ u) / np.maximum(na * nu, ZERO), 0.0)
    return np.where(ok, np.arccos(np.clip(cos, -1.0, 1.0)), zero_cost)


def estimate_phase(
    distance: np.ndarray,
    start_distance: np.ndarray,
    elapsed: float,
    duration: float,
    alpha_x: float,
    mode: str = "progress",
) -> np.ndarray:
    """The phase of each goal's DMP (paper eqs. 3-4 and the modes of docs/dmp.md).

    ``r_g = clip(d / d0, 0, 1)`` (1 when the start is at the goal and the robot is not,
    0 when both are there), ``t_togo = r_g T``, ``s_g = t_e / (t_e + t_togo)`` (1 when
    both are 0); ``clock`` uses ``t_e / T``, ``leading`` the larger of the two;
    ``x_g = exp(-alpha_x s_g)``.
    """
    d = np.asarray(distance, dtype=float)
    d0 = np.asarray(start_distance, dtype=float)
    ratio = np.where(d0 > ZERO, d / np.maximum(d0, ZERO), np.where(d > ZERO, 1.0, 0.0))
    total = elapsed + np.clip(ratio, 0.0, 1.0) * duration
    progress = np.where(total > ZERO, elapsed / np.maximum(total, ZERO), 1.0)
    clock = elapsed / duration
    if mode == "clock":
        progress = np.full_like(progress, clock)
    elif mode == "leading":
        progress = np.maximum(progress, clock)
    return np.exp(-alpha_x * progress)


def huber_value(d: np.ndarray, linear: float, delta: float, constant: float) -> np.ndarray:
    """``H(d) = L/(2 delta) d^2 + c d`` for ``d <= delta``, ``(L + c) d - L delta / 2`` beyond."""
    d = np.asarray(d, dtype=float)
    near = linear / (2.0 * delta) * d * d + constant * d
    far = (linear + constant) * d - 0.5 * linear * delta
    return np.where(d <= delta, near, far)


def huber_slope(d: np.ndarray, linear: float, delta: float, constant: float) -> np.ndarray:
    """``H'(d) = L/delta d + c`` for ``d <= delta``, ``L + c`` beyond."""
    d = np.asarray(d, dtype=float)
    return np.where(d <= delta, linear / delta * d + constant, linear + constant)


def clip_top_belief(log_belief: np.ndarray, max_belief: float) -> np.ndarray:
    """Cap the top belief at ``max_belief``, the excess spread evenly over the others."""
    lb = np.array(log_belief, dtype=float)
    top = int(np.argmax(lb))
    if lb.size <= 1 or lb[top] <= np.log(max_belief):
        return lb
    share = (np.exp(lb[top]) - max_belief) / (lb.size - 1)
    lb = np.logaddexp(lb, np.log(share)) if share > 0 else lb
    lb[top] = np.log(max_belief)
    return lb


def hindsight_evaluate(
    targets: Sequence[Sequence[Pose]], pose: Pose, twist: np.ndarray, params: HindsightParams
) -> dict[str, np.ndarray]:
    """``V``, ``Q``, the selected target and the assistance of every goal (docs/baselines.md).

    Per target: ``V = H(d) + w_r H(theta)``, ``C = dt_user (H'(d) + w_r H'(theta))``,
    ``Q = C(x) + V(x')`` with ``x'`` the pose moved by the twist for ``dt_user``; the
    assistance is ``-grad V(x')`` over the robot cost multipliers, tapered linearly
    within ``taper_distance`` and ``taper_angle``. A goal uses its target of least
    ``V(x)``; ``w_r`` is 0 for a target without orientation or a pose without one.

    Returns
    -------
    dict
        ``value``, ``qvalue`` (n,), ``target`` (n,) int, ``assistance`` (n, m).
    """
    p = params
    trans = (p.translation_linear, p.translation_delta, p.translation_constant)
    rot = (p.rotation_linear, p.rotation_delta, p.rotation_constant)
    oriented = pose.orientation is not None
    out: dict[str, list[object]] = {"value": [], "qvalue": [], "target": [], "assistance": []}
    x_next = pose.position + p.dt_user * twist[: pose.dim]
    q_next = (
        quat_multiply(quat_exp(0.5 * p.dt_user * twist[3:]), pose.quaternion) if oriented else None
    )
    for goal_targets in targets:
        position = np.array([t.position for t in goal_targets])
        d_now = np.linalg.norm(pose.position - position, axis=1)
        diff_next = x_next - position
        d_next = np.linalg.norm(diff_next, axis=1)
        value_now = huber_value(d_now, *trans)
        value_next = huber_value(d_next, *trans)
        cost = p.dt_user * huber_slope(d_now, *trans)
        assist = -(huber_slope(d_next, *trans) / p.robot_translation_cost)[:, None] * (
            diff_next / np.maximum(d_next, p.taper_distance)[:, None]
        )
        if oriented:
            assert q_next is not None
            w = np.array([p.rotation_weight if t.has_orientation else 0.0 for t in goal_targets])
            quats = np.array([t.quaternion for t in goal_targets])
            r_now = 2.0 * quat_log(quat_multiply(quats, quat_conjugate(pose.quaternion)))
            r_next = 2.0 * quat_log(quat_multiply(quats, quat_conjugate(q_next)))
            a_now = np.linalg.norm(r_now, axis=1)
            a_next = np.linalg.norm(r_next, axis=1)
            value_now = value_now + w * huber_value(a_now, *rot)
            value_next = value_next + w * huber_value(a_next, *rot)
            cost = cost + w * p.dt_user * huber_slope(a_now, *rot)
            turn = (w * huber_slope(a_next, *rot) / p.robot_rotation_cost)[:, None] * (
                r_next / np.maximum(a_next, p.taper_angle)[:, None]
            )
            assist = np.concatenate([assist, turn], axis=1)
        best = int(np.argmin(value_now))
        out["value"].append(value_now[best])
        out["qvalue"].append((cost + value_next)[best])
        out["target"].append(best)
        out["assistance"].append(assist[best])
    return {name: np.array(values) for name, values in out.items()}
