"""Compiled kernels of the DMP hot loops: rollouts, single steps and the controller's step.

The formulas are those of ``docs/dmp.md`` as the NumPy building blocks state them
(``_position.derivatives``, ``forcing``, ``_orientation.orientation_error``,
``_basis.BasisFunctions.features``; the phase, :func:`phase_of`, is only here, and
``_phase.estimate_phase`` calls it); each kernel evaluates
them per scalar, in the same order, except that the position rollout applies RK4's
linear map (see :func:`position_rollout`). ``tests/test_fast_paths.py`` holds every
kernel to the NumPy form to 1e-9. What NumPy does well stays in NumPy: the basis features
of a whole rollout are one vectorised expression (NumPy's SIMD exponential beats a scalar
one); what it does badly, a recurrence over 1000 steps or a few 3-vectors per goal and
control step, is here.

The module is imported on first use, not with the package, so that ``import lfdassist``
does not import numba; the kernels are cached on disk after their first compilation
(:mod:`lfdassist._compile`). Quaternion helpers are :mod:`lfdassist.spatial.kernels`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from lfdassist._compile import compiled, jit_disabled, kernel
from lfdassist.spatial.kernels import qexp as _qexp
from lfdassist.spatial.kernels import qmul as _qmul
from lfdassist.spatial.kernels import quat_angle as _quat_angle
from lfdassist.spatial.kernels import rotation_error as _rotation_error

_PHASE_EPS = 1e-9
"""Distances (m) and times (s) below it count as zero in the phase estimate."""


# --- the transformation systems --------------------------------------------------------------


PHASE_PROGRESS = 0
PHASE_CLOCK = 1
PHASE_LEADING = 2
PHASE_MODES = {"progress": PHASE_PROGRESS, "clock": PHASE_CLOCK, "leading": PHASE_LEADING}
"""How :func:`step_goals_into` estimates each goal's phase, by name."""


@kernel
def _rk4(
    y: float,
    z: float,
    dt: float,
    f0: float,
    fm: float,
    f1: float,
    goal: float,
    tau: float,
    alpha_z: float,
    beta_z: float,
) -> tuple[float, float]:
    """One classical RK4 step of one dimension (``_position._rk4`` with ``derivatives``)."""
    k1y = z / tau
    k1z = (alpha_z * (beta_z * (goal - y) - z) + f0) / tau
    y2, z2 = y + 0.5 * dt * k1y, z + 0.5 * dt * k1z
    k2y = z2 / tau
    k2z = (alpha_z * (beta_z * (goal - y2) - z2) + fm) / tau
    y3, z3 = y + 0.5 * dt * k2y, z + 0.5 * dt * k2z
    k3y = z3 / tau
    k3z = (alpha_z * (beta_z * (goal - y3) - z3) + fm) / tau
    y4, z4 = y + dt * k3y, z + dt * k3z
    k4y = z4 / tau
    k4z = (alpha_z * (beta_z * (goal - y4) - z4) + f1) / tau
    y_new = y + dt / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
    z_new = z + dt / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z)
    return y_new, z_new


@compiled
def position_rollout(
    y0: np.ndarray,
    z0: np.ndarray,
    goal: np.ndarray,
    f_knots: np.ndarray,
    f_mid: np.ndarray,
    tau: float,
    dt: float,
    alpha_z: float,
    beta_z: float,
    ys: np.ndarray,
    zs: np.ndarray,
) -> None:
    """RK4 rollout of a position DMP (``PositionDMP.rollout``).

    The system is linear and its forcing is known at the three stage times, so one RK4
    step is a fixed linear map of ``(y, z, f0, f_mid, f1, g)``; its coefficients are
    :func:`_rk4` applied to unit inputs. The rollout runs that map: 12 multiply-adds per
    step instead of four stages with eight divisions, with the values of RK4 to rounding
    (1e-13 relative over 1000 steps).

    Parameters
    ----------
    y0, z0, goal : numpy.ndarray, shape (d,)
        Start position (m), start scaled velocity ``tau * v`` (m) and goal (m).
    f_knots : numpy.ndarray, shape (K, d)
        Forcing at the sample times; ``f_mid`` shape (K - 1, d) at the midpoints.
    tau, dt, alpha_z, beta_z : float
    ys, zs : numpy.ndarray, shape (K, d)
        Filled with the positions and scaled velocities.
    """
    ry = _rk4(1.0, 0.0, dt, 0.0, 0.0, 0.0, 0.0, tau, alpha_z, beta_z)
    rz = _rk4(0.0, 1.0, dt, 0.0, 0.0, 0.0, 0.0, tau, alpha_z, beta_z)
    r0 = _rk4(0.0, 0.0, dt, 1.0, 0.0, 0.0, 0.0, tau, alpha_z, beta_z)
    rm = _rk4(0.0, 0.0, dt, 0.0, 1.0, 0.0, 0.0, tau, alpha_z, beta_z)
    r1 = _rk4(0.0, 0.0, dt, 0.0, 0.0, 1.0, 0.0, tau, alpha_z, beta_z)
    rg = _rk4(0.0, 0.0, dt, 0.0, 0.0, 0.0, 1.0, tau, alpha_z, beta_z)
    n, d = ys.shape[0] - 1, ys.shape[1]
    for j in range(d):
        y, z = y0[j], z0[j]
        gy, gz = rg[0] * goal[j], rg[1] * goal[j]
        ys[0, j], zs[0, j] = y, z
        for k in range(n):
            f0, fm, f1 = f_knots[k, j], f_mid[k, j], f_knots[k + 1, j]
            y, z = (
                ry[0] * y + rz[0] * z + r0[0] * f0 + rm[0] * fm + r1[0] * f1 + gy,
                ry[1] * y + rz[1] * z + r0[1] * f0 + rm[1] * fm + r1[1] * f1 + gz,
            )
            ys[k + 1, j], zs[k + 1, j] = y, z


@compiled
def _advance_orientation(
    q: np.ndarray,
    eta: np.ndarray,
    f: np.ndarray,
    goal: np.ndarray,
    dt: float,
    tau: float,
    alpha_z: float,
    beta_z: float,
) -> None:
    """Semi-implicit Euler step of ``q`` and ``eta`` in place (``QuaternionDMP._advance``)."""
    err = _rotation_error(goal, q)
    for i in range(3):
        eta[i] = eta[i] + dt * ((alpha_z * (beta_z * err[i] - eta[i]) + f[i]) / tau)
    turn = _qexp((0.5 * dt * eta[0] / tau, 0.5 * dt * eta[1] / tau, 0.5 * dt * eta[2] / tau))
    r = _qmul(turn, q)
    norm = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3])
    for i in range(4):
        q[i] = r[i] / norm


@compiled
def quaternion_rollout(
    q0: np.ndarray,
    eta0: np.ndarray,
    goal: np.ndarray,
    forces: np.ndarray,
    tau: float,
    dt: float,
    alpha_z: float,
    beta_z: float,
    qs: np.ndarray,
    etas: np.ndarray,
) -> None:
    """Rollout of a quaternion DMP (``QuaternionDMP.rollout``'s loop).

    Parameters
    ----------
    q0 : numpy.ndarray, shape (4,)
        Start orientation; ``eta0`` shape (3,) the scaled angular velocity ``tau * omega``.
    goal : numpy.ndarray, shape (4,)
    forces : numpy.ndarray, shape (K, 3)
        Forcing at the sample times (the last row is not used).
    tau, dt, alpha_z, beta_z : float
    qs : numpy.ndarray, shape (K, 4); etas : numpy.ndarray, shape (K, 3)
        Filled with the orientations and scaled angular velocities.
    """
    q, eta = q0.copy(), eta0.copy()
    qs[0], etas[0] = q, eta
    for k in range(qs.shape[0] - 1):
        _advance_orientation(q, eta, forces[k], goal, dt, tau, alpha_z, beta_z)
        qs[k + 1], etas[k + 1] = q, eta


# --- forcing and one step from an arbitrary state -----------------------------------------


@intrinsic
def _exp_intrinsic(typingctx, x):  # type: ignore[no-untyped-def]
    """The C library's ``exp`` called as a function (the same as ``math.exp``).

    ``math.exp`` compiles to LLVM's ``llvm.exp`` intrinsic, which LLVM may evaluate on
    both sides of a branch: in the compiled trial loop, ``_features`` then took the
    exponential of every logit, most of them far below the floor, each through the C
    library's underflow handling (``__kernel_standard``). A call of the library function
    may set ``errno``, so it stays inside its branch.
    """
    del typingctx, x
    sig = types.float64(types.float64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()])
        return builder.call(cgutils.get_or_insert_function(builder.module, fnty, "exp"), args)

    return sig, codegen


# Without the JIT (debugging), the intrinsic cannot be called: Python's exp is the same.
_exp_call: Callable[[float], float] = math.exp if jit_disabled() else _exp_intrinsic  # type: ignore[assignment]


@kernel
def _features(
    x: float, centers: np.ndarray, widths: np.ndarray, floor: float, out: np.ndarray
) -> None:
    """Basis features at phase ``x`` into ``out`` (``BasisFunctions.features``)."""
    n = centers.size
    top = -math.inf
    for i in range(n):
        d = x - centers[i]
        out[i] = d * d * -widths[i]
        top = max(top, out[i])
    clamped = math.exp(floor)
    total = 0.0
    for i in range(n):
        logit = out[i] - top
        out[i] = _exp_call(logit) if logit > floor else clamped
        total += out[i]
    for i in range(n):
        out[i] = out[i] * x / total


@kernel
def _forcing(
    phi: np.ndarray,
    weights: np.ndarray,
    matrix: np.ndarray,
    offset: np.ndarray,
    row: int,
    x: float,
    raw: np.ndarray,
    out: np.ndarray,
) -> None:
    """``F = matrix[row] @ (phi @ weights) + offset[row] * x`` into ``out`` (``_forcing_map``).

    The maps of every goal or row come whole and are indexed here: a view per call would
    cost a reference count taken and given back.
    """
    n, d = weights.shape
    if d == 3:
        # The three sums side by side: each adds its terms in the same order as below,
        # and the independent chains overlap instead of waiting on each other.
        acc0 = acc1 = acc2 = 0.0
        for i in range(n):
            p = phi[i]
            acc0 += p * weights[i, 0]
            acc1 += p * weights[i, 1]
            acc2 += p * weights[i, 2]
        raw[0], raw[1], raw[2] = acc0, acc1, acc2
    else:
        for j in range(d):
            acc = 0.0
            for i in range(n):
                acc += phi[i] * weights[i, j]
            raw[j] = acc
    for r in range(d):
        acc = 0.0
        for j in range(d):
            acc += matrix[row, r, j] * raw[j]
        out[r] = acc + offset[row, r] * x


@compiled
def position_steps(
    y: np.ndarray,
    v: np.ndarray,
    x: np.ndarray,
    matrix: np.ndarray,
    offset: np.ndarray,
    goal: np.ndarray,
    centers: np.ndarray,
    widths: np.ndarray,
    floor: float,
    weights: np.ndarray,
    tau: float,
    dt: float,
    alpha_z: float,
    beta_z: float,
    y_out: np.ndarray,
    v_out: np.ndarray,
) -> None:
    """One step of ``n`` position-DMP states at held phases (``PositionDMP.step``).

    Parameters
    ----------
    y, v : numpy.ndarray, shape (n, d)
        Positions (m) and velocities (m/s).
    x : numpy.ndarray, shape (n,)
        Phases.
    matrix, offset : numpy.ndarray, shapes (n, d, d), (n, d)
        Forcing maps (``PositionDMP._forcing_map``).
    goal : numpy.ndarray, shape (n, d)
    centers, widths : numpy.ndarray, shape (N,)
    floor : float
        ``_basis.LOGIT_FLOOR``.
    weights : numpy.ndarray, shape (N, d)
    tau, dt, alpha_z, beta_z : float
    y_out, v_out : numpy.ndarray, shape (n, d)
        Filled with the state after the step.
    """
    n, d = y.shape
    phi = np.empty(centers.size)
    raw = np.empty(d)
    f = np.empty(d)
    for r in range(n):
        _features(x[r], centers, widths, floor, phi)
        _forcing(phi, weights, matrix, offset, r, x[r], raw, f)
        for j in range(d):
            y_new, z_new = _rk4(
                y[r, j], tau * v[r, j], dt, f[j], f[j], f[j], goal[r, j], tau, alpha_z, beta_z
            )
            y_out[r, j] = y_new
            v_out[r, j] = z_new / tau


@compiled
def orientation_steps(
    q: np.ndarray,
    w: np.ndarray,
    x: np.ndarray,
    matrix: np.ndarray,
    offset: np.ndarray,
    goal: np.ndarray,
    centers: np.ndarray,
    widths: np.ndarray,
    floor: float,
    weights: np.ndarray,
    tau: float,
    dt: float,
    alpha_z: float,
    beta_z: float,
    q_out: np.ndarray,
    w_out: np.ndarray,
) -> None:
    """One step of ``n`` quaternion-DMP states at held phases (``QuaternionDMP.step``).

    Parameters
    ----------
    q : numpy.ndarray, shape (n, 4); w : numpy.ndarray, shape (n, 3)
        Orientations and angular velocities (rad/s).
    x : numpy.ndarray, shape (n,)
    matrix, offset : numpy.ndarray, shapes (n, 3, 3), (n, 3)
        Forcing maps (``QuaternionDMP._forcing_map``).
    goal : numpy.ndarray, shape (n, 4)
    centers, widths, floor, weights, tau, dt, alpha_z, beta_z
        As for :func:`position_steps` (``weights`` shape (N, 3)).
    q_out : numpy.ndarray, shape (n, 4); w_out : numpy.ndarray, shape (n, 3)
        Filled with the state after the step.
    """
    phi = np.empty(centers.size)
    raw = np.empty(3)
    f = np.empty(3)
    eta = np.empty(3)
    for r in range(q.shape[0]):
        _features(x[r], centers, widths, floor, phi)
        _forcing(phi, weights, matrix, offset, r, x[r], raw, f)
        q_out[r] = q[r]
        for i in range(3):
            eta[i] = tau * w[r, i]
        _advance_orientation(q_out[r], eta, f, goal[r], dt, tau, alpha_z, beta_z)
        for i in range(3):
            w_out[r, i] = eta[i] / tau


# --- the DMP controller's step: phase, forcing and one step of every goal's DMP --------------


@kernel
def _goal_phase(
    position: np.ndarray, orientation: np.ndarray, g: int, elapsed: float, duration: float,
    alpha_x: float, rho: float, phase_mode: int, start_distance: np.ndarray,
    goal_p: np.ndarray, goal_q: np.ndarray, phases: np.ndarray, distances: np.ndarray,
) -> float:  # fmt: skip
    """Goal ``g``'s pose distance and phase into ``distances[g]``, ``phases[g]``; the phase."""
    d2 = 0.0
    for j in range(goal_p.shape[1]):
        diff = position[j] - goal_p[g, j]
        d2 += diff * diff
    if orientation.size == 4:
        goal = (goal_q[g, 0], goal_q[g, 1], goal_q[g, 2], goal_q[g, 3])
        angle = rho * _quat_angle(orientation, goal)
        d2 = d2 + angle * angle
    distance = math.sqrt(d2)
    distances[g] = distance
    x = phase_of(distance, start_distance[g], elapsed, duration, alpha_x, phase_mode)
    phases[g] = x
    return x


@kernel
def phase_of(
    distance: float, d0: float, elapsed: float, duration: float, alpha_x: float, phase_mode: int
) -> float:
    """One goal's phase from the distance still to go (``dmp.estimate_phase``).

    ``distance`` and ``d0`` are the pose distances now and at the movement's start, m;
    ``elapsed`` the active time ``t_e`` and ``duration`` the skill's ``T``, s.
    """
    if d0 > _PHASE_EPS:
        ratio = distance / max(d0, _PHASE_EPS)
    else:
        ratio = 1.0 if distance > _PHASE_EPS else 0.0
    total = elapsed + min(max(ratio, 0.0), 1.0) * duration
    progress = elapsed / max(total, _PHASE_EPS) if total > _PHASE_EPS else 1.0
    if phase_mode != PHASE_PROGRESS:
        clock = elapsed / duration
        progress = clock if phase_mode == PHASE_CLOCK else max(progress, clock)
    return math.exp(-alpha_x * progress)


@kernel
def phases_into(
    distance: np.ndarray, start_distance: np.ndarray, elapsed: float, duration: float,
    alpha_x: float, phase_mode: int, phases: np.ndarray,
) -> None:  # fmt: skip
    """:func:`phase_of` of every goal into ``phases``; arrays of shape (n,)."""
    for g in range(distance.size):
        phases[g] = phase_of(distance[g], start_distance[g], elapsed, duration, alpha_x, phase_mode)


@kernel
def goal_phases_into(
    position: np.ndarray, orientation: np.ndarray, elapsed: float, duration: float,
    alpha_x: float, rho: float, phase_mode: int, start_distance: np.ndarray,
    goal_p: np.ndarray, goal_q: np.ndarray, phases: np.ndarray, distances: np.ndarray,
) -> None:  # fmt: skip
    """Every goal's pose distance and phase, as :func:`step_goals_into` estimates them.

    Without stepping the goals' DMPs, for an assistive motion that does not use their
    velocities. Arguments as :func:`step_goals_into`'s of the same names.
    """
    for g in range(goal_p.shape[0]):
        _goal_phase(
            position, orientation, g, elapsed, duration, alpha_x, rho, phase_mode,
            start_distance, goal_p, goal_q, phases, distances,
        )  # fmt: skip


@kernel
def step_goals_into(
    position: np.ndarray,
    orientation: np.ndarray,
    velocity: np.ndarray,
    elapsed: float,
    duration: float,
    alpha_x: float,
    rho: float,
    dt: float,
    phase_mode: int,
    start_distance: np.ndarray,
    goal_p: np.ndarray,
    goal_q: np.ndarray,
    matrix_p: np.ndarray,
    offset_p: np.ndarray,
    matrix_q: np.ndarray,
    offset_q: np.ndarray,
    centers_p: np.ndarray,
    widths_p: np.ndarray,
    weights_p: np.ndarray,
    gains_p: np.ndarray,
    centers_q: np.ndarray,
    widths_q: np.ndarray,
    weights_q: np.ndarray,
    gains_q: np.ndarray,
    shared_basis: bool,
    floor: float,
    scale: np.ndarray,
    phases: np.ndarray,
    assistive: np.ndarray,
    distances: np.ndarray,
    phi: np.ndarray,
    phi_q: np.ndarray,
    raw: np.ndarray,
    f: np.ndarray,
) -> None:
    """Estimate every goal's phase and step its DMP one period from the robot's pose.

    The batch behind the DMP controller's step: per goal ``g``, the pose distance to its
    goal gives the phase (:func:`phase_of`), the phase gives the forcing, and one
    step of the position DMP (RK4, constant forcing) and of the quaternion DMP from the
    robot's pose with the goal's carried twist gives its new twist (``PoseDMP.step``).
    Non-finite twists are set to zero. The twists divided by the command scale are the
    assistive commands.

    Parameters
    ----------
    position : numpy.ndarray, shape (d,)
        The robot's position, m.
    orientation : numpy.ndarray, shape (4,) or (0,)
        The robot's orientation; empty for a position-only skill.
    velocity : numpy.ndarray, shape (n, m)
        Carried twists (m/s, rad/s); replaced by the twists after the step.
    phase_mode : int
        How the phase is estimated: :data:`PHASE_PROGRESS` (the paper's eqs. 3-4, from
        the distance still to go and ``t_e``; its progress ends at 1), :data:`PHASE_CLOCK`
        (``t_e / T``: the canonical system, running while the user gives input, and on
        after ``T`` so that the forcing term vanishes) or :data:`PHASE_LEADING` (the
        later of the two).
    elapsed, duration, alpha_x, rho, dt : float
        ``t_e`` (s), ``T`` (s), the phase decay, the pose-distance weight (m/rad) and the
        period (s).
    start_distance : numpy.ndarray, shape (n,)
        ``d(y_0, g)``, m.
    goal_p : numpy.ndarray, shape (n, d); goal_q : numpy.ndarray, shape (n, 4) or (n, 0)
    matrix_p, offset_p : numpy.ndarray, shapes (n, d, d), (n, d)
        Forcing maps of the position DMP (``PoseDMP.forcing_maps``).
    matrix_q, offset_q : numpy.ndarray, shapes (n, 3, 3), (n, 3)
        Those of the quaternion DMP (unused without orientation).
    centers_p, widths_p : numpy.ndarray, shape (N,); weights_p : numpy.ndarray, (N, d)
        The position DMP's basis and weights.
    gains_p : numpy.ndarray, shape (3,)
        Its ``tau`` (s), ``alpha_z`` and ``beta_z``.
    centers_q, widths_q, weights_q, gains_q
        The same of the quaternion DMP (``weights_q`` shape (N_q, 3)).
    shared_basis : bool
        Whether both DMPs have the same basis (its features are then computed once).
    floor : float
        ``_basis.LOGIT_FLOOR``, the clamp of the logits.
    scale : numpy.ndarray, shape (m,)
        Command scale per axis (``CommandScale.vector``).
    phases : numpy.ndarray, shape (n,)
        Filled with each goal's phase.
    assistive : numpy.ndarray, shape (n, m)
        Filled with ``velocity / scale``, command space.
    distances : numpy.ndarray, shape (n,)
        Filled with the pose distance ``d(y_s, g)`` to each goal, m (rotation weighted
        by ``rho``).
    phi, phi_q : numpy.ndarray
        Scratch: one value per basis function of each DMP.
    raw, f : numpy.ndarray
        Scratch: at least ``max(d, 3)`` values.
    """
    n, d = goal_p.shape
    oriented = orientation.size == 4
    tau, alpha_z, beta_z = gains_p[0], gains_p[1], gains_p[2]
    tau_q, alpha_q, beta_q = gains_q[0], gains_q[1], gains_q[2]
    for g in range(n):
        x = _goal_phase(
            position, orientation, g, elapsed, duration, alpha_x, rho, phase_mode,
            start_distance, goal_p, goal_q, phases, distances,
        )  # fmt: skip
        _features(x, centers_p, widths_p, floor, phi)
        _forcing(phi, weights_p, matrix_p, offset_p, g, x, raw, f)
        finite = True
        for j in range(d):
            _, z = _rk4(
                position[j], tau * velocity[g, j], dt, f[j], f[j], f[j], goal_p[g, j], tau,
                alpha_z, beta_z,
            )  # fmt: skip
            velocity[g, j] = z / tau
            finite = finite and math.isfinite(velocity[g, j])
        if oriented:
            if shared_basis:
                for i in range(phi.size):
                    phi_q[i] = phi[i]
            else:
                _features(x, centers_q, widths_q, floor, phi_q)
            _forcing(phi_q, weights_q, matrix_q, offset_q, g, x, raw, f)
            goal = (goal_q[g, 0], goal_q[g, 1], goal_q[g, 2], goal_q[g, 3])
            err = _rotation_error(goal, orientation)
            for i in range(3):
                eta = tau_q * velocity[g, d + i]
                eta = eta + dt * ((alpha_q * (beta_q * err[i] - eta) + f[i]) / tau_q)
                velocity[g, d + i] = eta / tau_q
                finite = finite and math.isfinite(velocity[g, d + i])
        if not finite:
            for i in range(velocity.shape[1]):
                velocity[g, i] = 0.0
        for i in range(velocity.shape[1]):
            assistive[g, i] = velocity[g, i] / scale[i]


@kernel
def phase_clock(
    state: np.ndarray, pause_limit: float, active: bool, dt: float, restart: bool
) -> bool:
    """Algorithm 1's clock: True when this step's input ends a pause that restarts the movement.

    ``state[0]`` has ``elapsed`` (active time since the movement started, s), ``paused``
    (time since the last step with input, s) and ``operated`` (the user operated the
    device without a translation or rotation command since then: a mode switch, a
    finger command; :func:`notice_operation`). A spell without input is a pause only when
    nobody operated the device in it: a mode switch, from the release of the handle to
    the first deflection in the new mode, is the user at work. With ``restart``, the first
    step with input after a pause longer than ``pause_limit`` zeroes the active time: the
    movement starts again at this step, from the pose now (the robot stood still through
    the pause, so this is the pose at which Algorithm 1 restarts it); without it the
    clock keeps its active time through any pause. A tolerance of 1e-9 s keeps the float
    sum of the periods from deciding the exact boundary.
    """
    s = state[0]
    if not active:
        s["paused"] = s["paused"] + dt
        return False
    ended = restart and not s["operated"] and s["paused"] > pause_limit + 1e-9
    s["paused"] = 0.0
    s["operated"] = False
    s["elapsed"] = 0.0 if ended else s["elapsed"] + dt
    return ended


@kernel
def notice_operation(state: np.ndarray) -> None:
    """The user operated the device without a translation or rotation command.

    A press of the mode button or a finger command: the spell without input it falls in
    is no pause (:func:`phase_clock`).
    """
    state[0]["operated"] = True


# --- ProMP via points (``_promp.ProMP``) -------------------------------------------------------


@kernel
def promp_features(s: float, centers: np.ndarray, width: float, out: np.ndarray) -> None:
    """Normalised Gaussian features of progress ``s`` into ``out``, shape (K,)."""
    total = 0.0
    for k in range(centers.size):
        z = (s - centers[k]) / width
        out[k] = math.exp(-0.5 * z * z)
        total += out[k]
    for k in range(centers.size):
        out[k] = out[k] / total


@kernel
def promp_observe(
    offset: np.ndarray,
    s: float,
    centers: np.ndarray,
    width: float,
    transform: np.ndarray,
    mean: np.ndarray,
    cov: np.ndarray,
    noise: float,
    a: np.ndarray,
    gain: np.ndarray,
    phi: np.ndarray,
    vectors: np.ndarray,
    mats: np.ndarray,
) -> float:
    """Condition a movement's ProMP on a via point; returns the via point's log-likelihood.

    The via point ``y`` at progress ``s`` is ``offset = y - g`` from the movement's goal;
    its model is ``offset = A w + e`` with ``A = T (phi(s)^T kron I_d)`` and
    ``e ~ N(0, noise^2 I)``. Its predictive density is ``N(A mu, A Sigma A^T + noise^2 I)``;
    then ``mu += K r``, ``Sigma -= K A Sigma`` with ``K = Sigma A^T S^-1`` (the Kalman
    update of the weights).

    Parameters
    ----------
    offset : numpy.ndarray, shape (d,)
        ``y - g``, m (d <= 3).
    s : float
        Progress of the via point, in [0, 1].
    centers : numpy.ndarray, shape (K,); width : float
        The ProMP's basis.
    transform : numpy.ndarray, shape (d, d)
        ``T``: reference frame to this movement (``ProMP.transform``).
    mean : numpy.ndarray, shape (K * d,); cov : numpy.ndarray, shape (K * d, K * d)
        The weights' distribution; updated in place.
    noise : float
        Observation noise, m.
    a : numpy.ndarray, shape (d, K * d); gain : numpy.ndarray, shape (K * d, d)
    phi : numpy.ndarray, shape (K,); vectors : numpy.ndarray, shape (5, 3)
    mats : numpy.ndarray, shape (2, 3, 3)
        Scratch.

    Returns
    -------
    float
        ``log N(offset; A mu, S)``; ``-inf`` is never returned for finite input (``S`` is
        at least ``noise^2 I``).
    """
    d = offset.size
    n_basis = centers.size
    size = mean.size
    promp_features(s, centers, width, phi)
    for i in range(d):
        for k in range(n_basis):
            for j in range(d):
                a[i, k * d + j] = phi[k] * transform[i, j]
    # gain = Sigma A^T (size x d); S = A gain + noise^2 I (d x d)
    for r in range(size):
        for i in range(d):
            acc = 0.0
            for c in range(size):
                acc += cov[r, c] * a[i, c]
            gain[r, i] = acc
    innovation, white, solved, column, whitened = (
        vectors[0], vectors[1], vectors[2], vectors[3], vectors[4],
    )  # fmt: skip
    predictive, chol = mats[0], mats[1]
    for i in range(d):
        acc = 0.0
        for c in range(size):
            acc += a[i, c] * mean[c]
        innovation[i] = offset[i] - acc
        for j in range(d):
            acc = 0.0
            for c in range(size):
                acc += a[i, c] * gain[c, j]
            predictive[i, j] = acc
        predictive[i, i] += noise * noise
    # Cholesky of the (symmetrised) d x d predictive covariance.
    for i in range(3):
        for j in range(3):
            chol[i, j] = 0.0
    for i in range(d):
        for j in range(i + 1):
            acc = 0.5 * (predictive[i, j] + predictive[j, i])
            for k in range(j):
                acc -= chol[i, k] * chol[j, k]
            if i == j:
                chol[i, i] = math.sqrt(max(acc, noise * noise * 1e-6))
            else:
                chol[i, j] = acc / chol[j, j]
    # Solve S x = r (for the likelihood and the mean update) and S X = gain^T.
    for i in range(d):
        acc = innovation[i]
        for k in range(i):
            acc -= chol[i, k] * white[k]
        white[i] = acc / chol[i, i]
    quad = 0.0
    log_det = 0.0
    for i in range(d):
        quad += white[i] * white[i]
        log_det += 2.0 * math.log(chol[i, i])
    for i in range(d - 1, -1, -1):
        acc = white[i]
        for k in range(i + 1, d):
            acc -= chol[k, i] * solved[k]
        solved[i] = acc / chol[i, i]
    # mean += gain S^-1 r
    for r in range(size):
        acc = 0.0
        for i in range(d):
            acc += gain[r, i] * solved[i]
        mean[r] += acc
    # cov -= gain S^-1 gain^T, column by column of S^-1 gain^T
    for c in range(size):
        for i in range(d):
            acc = gain[c, i]
            for k in range(i):
                acc -= chol[i, k] * whitened[k]
            whitened[i] = acc / chol[i, i]
        for i in range(d - 1, -1, -1):
            acc = whitened[i]
            for k in range(i + 1, d):
                acc -= chol[k, i] * column[k]
            column[i] = acc / chol[i, i]
        for r in range(c, size):
            acc = 0.0
            for i in range(d):
                acc += gain[r, i] * column[i]
            cov[r, c] -= acc
            if r != c:
                cov[c, r] = cov[r, c]
    return -0.5 * (quad + log_det + d * math.log(2.0 * math.pi))
