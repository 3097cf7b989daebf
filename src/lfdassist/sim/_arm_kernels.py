"""The arm's joint-space control per step as compiled kernels: differential IK, servo ramp.

:class:`lfdassist.sim.DifferentialIK` and :class:`lfdassist.sim.MujocoWorld` call them:

- :func:`joint_velocities`: damped least squares whose damping only switches on near a
  singularity; joints that would cross a position limit within the period are frozen and
  the rest solved again; the result scaled down uniformly until every joint respects its
  speed limit;
- :func:`servo_targets`: the velocity command ramped at most by ``max_step`` per period
  (all joints scaled together, so the direction is kept) and the position references
  pulled back to within ``max_lag`` of the joints;
- :func:`arm_command`: both on MuJoCo's arrays, for :class:`~lfdassist.sim.MujocoWorld`.

They allocate (the SVD), so they compile with numba's runtime (``_compile.compiled``).
"""

from __future__ import annotations

import numpy as np

from lfdassist._compile import compiled

__all__ = ["arm_command", "joint_velocities", "servo_targets"]


@compiled
def _solve(
    jacobian: np.ndarray, twist: np.ndarray, threshold: float, max_damping: float
) -> np.ndarray:
    """Damped least-squares ``J^+ twist``; damping grows as ``s_min`` falls below threshold."""
    u, s, vt = np.linalg.svd(jacobian, full_matrices=False)
    ratio = min(s[-1] / threshold, 1.0)
    damping2 = (1.0 - ratio * ratio) * max_damping * max_damping
    gain = s / (s * s + damping2 + 1e-12)
    return vt.T @ (gain * (u.T @ twist))


@compiled
def joint_velocities(
    jacobian: np.ndarray,
    twist: np.ndarray,
    joints: np.ndarray,
    dt: float,
    lower: np.ndarray,
    upper: np.ndarray,
    speed_limits: np.ndarray,
    threshold: float,
    max_damping: float,
    margin: float,
) -> np.ndarray:
    """Joint velocities, rad/s, shape (n,), that realise ``twist`` as far as the limits allow.

    Parameters
    ----------
    jacobian : numpy.ndarray, shape (6, n)
        Geometric Jacobian at the end-effector origin, base frame.
    twist : numpy.ndarray, shape (6,)
        m/s and rad/s, base frame.
    joints : numpy.ndarray, shape (n,)
        Joint angles, rad.
    dt : float
        Control period, s (how far ahead the position limits are checked).
    lower, upper, speed_limits : numpy.ndarray, shape (n,)
        Position limits (rad) and speed limits (rad/s).
    threshold, max_damping, margin : float
        Smallest singular value without damping, the damping at a singularity, the
        distance to a position limit at which a joint moving towards it is frozen (rad).
    """
    n = jacobian.shape[1]
    jac = np.ascontiguousarray(jacobian)
    free = np.ones(n, dtype=np.bool_)
    qd = np.zeros(n)
    settled = False
    for _ in range(n):
        count = 0
        for j in range(n):
            if free[j]:
                count += 1
        qd = np.zeros(n)
        if count == 0:
            settled = True
            break
        if count == n:
            qd = _solve(jac, twist, threshold, max_damping)
        else:
            sub = np.empty((jac.shape[0], count))
            c = 0
            for j in range(n):
                if free[j]:
                    sub[:, c] = jac[:, j]
                    c += 1
            part = _solve(sub, twist, threshold, max_damping)
            c = 0
            for j in range(n):
                if free[j]:
                    qd[j] = part[c]
                    c += 1
        blocked = False
        for j in range(n):
            ahead = joints[j] + qd[j] * dt
            if free[j] and (
                (ahead > upper[j] - margin and qd[j] > 0)
                or (ahead < lower[j] + margin and qd[j] < 0)
            ):
                free[j] = False
                blocked = True
        if not blocked:
            settled = True
            break
    if not settled:
        for j in range(n):
            if not free[j]:
                qd[j] = 0.0
    peak = 0.0
    for j in range(n):
        peak = max(peak, abs(qd[j]) / speed_limits[j])
    if peak > 1.0:
        for j in range(n):
            qd[j] = qd[j] / peak
    return qd


@compiled
def servo_targets(
    qd: np.ndarray,
    previous: np.ndarray,
    references: np.ndarray,
    joints: np.ndarray,
    max_step: float,
    max_lag: float,
) -> None:
    """Ramp the velocity command and pull back the position references, in place.

    Parameters
    ----------
    qd : numpy.ndarray, shape (n,)
        The joint velocities wanted, rad/s; replaced by the ramped command.
    previous : numpy.ndarray, shape (n,)
        The last period's command, rad/s.
    references : numpy.ndarray, shape (n,)
        The servos' position references, rad; each kept within ``max_lag`` of its joint.
    joints : numpy.ndarray, shape (n,)
        Joint angles, rad.
    max_step, max_lag : float
        Largest change of the command in one period (rad/s, the largest joint's), and
        largest distance of a reference from its joint (rad).
    """
    n = qd.size
    peak = 0.0
    for j in range(n):
        peak = max(peak, abs(qd[j] - previous[j]))
    peak = peak / max_step
    for j in range(n):
        change = qd[j] - previous[j]
        qd[j] = previous[j] + (change / peak if peak > 1.0 else change)
    for j in range(n):
        lag = references[j] - joints[j]
        references[j] = joints[j] + min(max(lag, -max_lag), max_lag)


@compiled
def arm_command(
    jacobian: np.ndarray,
    twist: np.ndarray,
    qpos: np.ndarray,
    qadr: np.ndarray,
    act: np.ndarray,
    act_adr: np.ndarray,
    ctrl: np.ndarray,
    ctrl_adr: np.ndarray,
    vel_adr: np.ndarray,
    previous: np.ndarray,
    limits: tuple[np.ndarray, np.ndarray, np.ndarray],
    gains: tuple[float, float, float],
    dt: float,
    max_step: float,
    max_lag: float,
) -> None:
    """One period's arm command into MuJoCo's arrays: IK, ramp, servo references.

    Parameters
    ----------
    jacobian, twist, dt
        As :func:`joint_velocities`.
    qpos, act, ctrl : numpy.ndarray
        MuJoCo's joint positions, actuator activations and controls (``MjData``'s arrays).
    qadr, act_adr, ctrl_adr, vel_adr : numpy.ndarray of int, shape (n,)
        The arm joints' addresses in them: positions, the position servos' activations,
        their controls and the velocity servos' controls.
    previous : numpy.ndarray, shape (n,)
        The last period's velocity command, rad/s; replaced by this one's.
    limits : tuple of numpy.ndarray, shape (n,)
        Lower and upper position limits (rad) and speed limits (rad/s).
    gains : tuple of float
        The IK's singular-value threshold, damping at a singularity and limit margin.
    max_step, max_lag : float
        As :func:`servo_targets`.
    """
    n = qadr.size
    joints = np.empty(n)
    references = np.empty(n)
    for j in range(n):
        joints[j] = qpos[qadr[j]]
        references[j] = act[act_adr[j]]
    lower, upper, speed = limits
    threshold, max_damping, margin = gains
    qd = joint_velocities(
        jacobian, twist, joints, dt, lower, upper, speed, threshold, max_damping, margin
    )
    servo_targets(qd, previous, references, joints, max_step, max_lag)
    for j in range(n):
        previous[j] = qd[j]
        ctrl[ctrl_adr[j]] = qd[j]
        ctrl[vel_adr[j]] = qd[j]
        act[act_adr[j]] = references[j]
