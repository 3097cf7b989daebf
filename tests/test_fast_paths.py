"""The compiled and shortcut forms agree with the plain NumPy formulas they replace.

Each reference below is the formula as the docs state it, written with the library's
NumPy building blocks (``derivatives``, ``forcing``, ``orientation_error``, ``LogBelief``)
and the oracles of ``tests/oracles.py`` for what exists in the package only as a kernel
(the phase estimate, the angle costs, the hindsight model and its clip). Inputs are
random (seeded); agreement is to 1e-9.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pytest

import oracles
from lfdassist._validation import finite_array
from lfdassist.assist import DMPAssistConfig, DMPController, Goal, HindsightController, blend
from lfdassist.command import CommandScale, limit_to_unit_box
from lfdassist.demo import demo_scene, learn_demo_skill, synthetic_reach
from lfdassist.dmp import (
    BasisFunctions,
    DMPGains,
    PoseDMP,
    PositionDMP,
    QuaternionDMP,
    Skill,
    estimate_phase,
)
from lfdassist.dmp._orientation import orientation_error
from lfdassist.dmp._position import derivatives
from lfdassist.errors import InvalidInputError
from lfdassist.predict import LogBelief, angle_costs
from lfdassist.predict._hindsight import HindsightParams, HindsightPredictor
from lfdassist.spatial import (
    Pose,
    normalize_quaternion,
    pose_distances,
    quat_exp,
    quat_multiply,
)

TOL = 1e-9
MODES = ("ijspeert", "hoffmann", "similarity", "planar")


def _close(fast: np.ndarray, slow: np.ndarray) -> None:
    np.testing.assert_allclose(fast, slow, rtol=TOL, atol=TOL)


def _unit(rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    q = rng.normal(size=(4,) if n is None else (n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


# --- references ------------------------------------------------------------------------------


def reference_features(basis: BasisFunctions, x: np.ndarray) -> np.ndarray:
    """``psi_i x / sum psi`` with ``psi_i = exp(-h_i (x - c_i)^2)``, normalised by the max."""
    x = np.asarray(x, dtype=float)[..., None]
    logits = -basis.widths * (x - basis.centers) ** 2
    psi = np.exp(logits - np.max(logits, axis=-1, keepdims=True))
    return psi * x / np.sum(psi, axis=-1, keepdims=True)


def reference_position_step(
    dmp: PositionDMP,
    y: np.ndarray,
    v: np.ndarray,
    x: np.ndarray | float,
    dt: float,
    start: np.ndarray,
    goal: np.ndarray,
    transform: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Classical RK4 of ``derivatives`` with the forcing held over the step."""
    transform = dmp.transform(start, goal) if transform is None else transform
    f = dmp.forcing(x, start, goal, transform)
    tau, g = dmp.tau, dmp.gains
    z = tau * v
    k1y, k1z = derivatives(y, z, f, goal, tau, g)
    k2y, k2z = derivatives(y + 0.5 * dt * k1y, z + 0.5 * dt * k1z, f, goal, tau, g)
    k3y, k3z = derivatives(y + 0.5 * dt * k2y, z + 0.5 * dt * k2z, f, goal, tau, g)
    k4y, k4z = derivatives(y + dt * k3y, z + dt * k3z, f, goal, tau, g)
    y_new = y + dt / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
    z_new = z + dt / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z)
    return y_new, z_new / tau


def reference_orientation_advance(
    dmp: QuaternionDMP, q: np.ndarray, eta: np.ndarray, f: np.ndarray, goal: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Semi-implicit Euler on the group: ``eta`` first, then ``q`` by the exponential map."""
    g, tau = dmp.gains, dmp.tau
    eta_dot = (g.alpha_z * (g.beta_z * orientation_error(goal, q) - eta) + f) / tau
    eta = eta + dt * eta_dot
    q = quat_multiply(quat_exp(0.5 * dt * eta / tau), q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True), eta


def reference_orientation_step(
    dmp: QuaternionDMP,
    q: np.ndarray,
    w: np.ndarray,
    x: np.ndarray | float,
    dt: float,
    start: np.ndarray,
    goal: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    f = dmp.forcing(x, start, goal, dmp.transform(start, goal))
    q_new, eta = reference_orientation_advance(dmp, q, dmp.tau * w, f, goal, dt)
    return q_new, eta / dmp.tau


def reference_position_rollout(
    dmp: PositionDMP, start: np.ndarray, goal: np.ndarray, dt: float, v0: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """RK4 with the analytic phase at the start, middle and end of every step."""
    tau, a = dmp.tau, dmp.gains.alpha_x
    t = np.arange(round(tau / dt) + 1) * dt
    transform = dmp.transform(start, goal)
    f_knots = dmp.forcing(np.exp(-a * t / tau), start, goal, transform)
    f_mid = dmp.forcing(np.exp(-a * (t[:-1] + 0.5 * dt) / tau), start, goal, transform)
    g = dmp.gains
    ys, zs = [start], [tau * v0]
    for k in range(t.size - 1):
        y, z = ys[-1], zs[-1]
        k1y, k1z = derivatives(y, z, f_knots[k], goal, tau, g)
        k2y, k2z = derivatives(y + 0.5 * dt * k1y, z + 0.5 * dt * k1z, f_mid[k], goal, tau, g)
        k3y, k3z = derivatives(y + 0.5 * dt * k2y, z + 0.5 * dt * k2z, f_mid[k], goal, tau, g)
        k4y, k4z = derivatives(y + dt * k3y, z + dt * k3z, f_knots[k + 1], goal, tau, g)
        ys.append(y + dt / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y))
        zs.append(z + dt / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z))
    return np.array(ys), np.array(zs) / tau


def reference_orientation_rollout(
    dmp: QuaternionDMP, start: np.ndarray, goal: np.ndarray, dt: float, w0: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    tau = dmp.tau
    t = np.arange(round(tau / dt) + 1) * dt
    x = np.exp(-dmp.gains.alpha_x * t / tau)
    forces = dmp.forcing(x, start, goal, dmp.transform(start, goal))
    qs, etas = [start], [tau * w0]
    for k in range(t.size - 1):
        q, eta = reference_orientation_advance(dmp, qs[-1], etas[-1], forces[k], goal, dt)
        qs.append(q)
        etas.append(eta)
    return np.array(qs), np.array(etas) / tau


def reference_blend(user: np.ndarray, assistive: np.ndarray, alpha: float, mode: str) -> np.ndarray:
    """Paper eq. 9 with the rescale to ``|u_h|`` (docs/dmp.md), in NumPy."""
    norm_u = float(np.linalg.norm(user))
    if norm_u < 1e-12:
        return np.zeros_like(user)
    a = assistive
    norm_a = float(np.linalg.norm(a))
    if mode == "direction" and norm_a > 1e-12:
        a = a * (norm_u / norm_a)
    mixed = (1.0 - alpha) * user + alpha * a
    norm_m = float(np.linalg.norm(mixed))
    if norm_m < 1e-12 * max(1.0, norm_u):
        return limit_to_unit_box(user.copy())
    return limit_to_unit_box(mixed * (norm_u / norm_m))


class ReferenceDMPController:
    """Algorithm 1 with the rollout motion (docs/dmp.md), from the NumPy oracles.

    Per step: the clock of active time and pauses (a step of input after more than
    ``pause_limit`` s without any restarts the movements from the pose now), each goal's
    phase from its distance still to go (:func:`oracles.estimate_phase`, eqs. 3-4 or the
    ``phase`` mode), one step of each goal's DMP from the robot's pose at that phase
    (position RK4 and the quaternion group step), the angle costs (:func:`oracles.angle_costs`,
    eq. 5, within the joystick mode in use with ``compare="active"``) folded into the
    log-belief (eqs. 6-8), then arbitration (eq. 11, capped, speed-weighted) and the blend
    (eq. 9) over the blended axes. The pursuit motion is held to its mechanism in
    ``tests/test_dmp_pursuit.py``.
    """

    def __init__(self, skill: Skill, config: DMPAssistConfig) -> None:
        self.skill, self.config = skill, config
        self.scale = config.scale.vector(skill.dmp.velocity_size)
        self.alpha_x = skill.dmp.position.gains.alpha_x

    def reset(self, goals: Sequence[Goal], pose: Pose) -> None:
        self.goals = list(goals)
        self.targets = [self.skill.goal_for(g.pose) for g in self.goals]
        self.belief = LogBelief(len(self.goals), self.config.belief_floor)
        self.assistive = np.zeros((len(self.goals), self.skill.dmp.velocity_size))
        self.restart(pose)

    def restart(self, pose: Pose) -> None:
        """Every goal's movement starts at ``pose``, at rest; the clock from zero."""
        n, dmp = len(self.goals), self.skill.dmp
        self.start_p = np.tile(pose.position, (n, 1))
        self.goal_p = np.array([g.position for g in self.targets])
        oriented = dmp.orientation is not None
        self.start_q = np.tile(pose.quaternion, (n, 1)) if oriented else None
        self.goal_q = np.array([g.quaternion for g in self.targets]) if oriented else None
        self.transforms = dmp.transforms(self.start_p, self.goal_p, self.start_q, self.goal_q)
        self.start_distance = pose_distances(
            self.start_p, self.goal_p, self.start_q, self.goal_q, self.config.rho
        )
        self.velocity = np.zeros((n, dmp.velocity_size))
        self.elapsed, self.paused = 0.0, 0.0

    def _clock(self, active: bool, dt: float) -> bool:
        """Algorithm 1's pause rule; True when this step restarts the movements."""
        if not active:
            self.paused += dt
            return False
        ended = self.config.restart_on_pause and self.paused > self.config.pause_limit + 1e-9
        self.paused = 0.0
        self.elapsed = 0.0 if ended else self.elapsed + dt
        return ended

    def step(self, pose: Pose, command: np.ndarray, dt: float) -> dict[str, object]:
        config, dmp, d = self.config, self.skill.dmp, self.skill.dmp.dim
        user = np.asarray(command, dtype=float)
        active = bool(np.any(user != 0.0))
        if self._clock(active, dt):
            self.restart(pose)
            if not config.keep_belief_on_pause:
                self.belief = LogBelief(len(self.goals), config.belief_floor)
        moving, turning = bool(np.any(user[:3] != 0.0)), bool(np.any(user[3:] != 0.0))
        if active:
            q = pose.orientation if self.goal_q is not None else None
            distance = pose_distances(pose.position, self.goal_p, q, self.goal_q, config.rho)
            phases = oracles.estimate_phase(
                distance, self.start_distance, self.elapsed, self.skill.duration,
                self.alpha_x, config.phase,
            )  # fmt: skip
            _, v = reference_position_step(
                dmp.position, pose.position, self.velocity[:, :d], phases, dt,
                self.start_p, self.goal_p, self.transforms[0],
            )  # fmt: skip
            if q is not None:
                assert dmp.orientation is not None and self.goal_q is not None
                ori = dmp.orientation
                f = ori.forcing(phases, self.start_q, self.goal_q, self.transforms[1])
                _, eta = reference_orientation_advance(
                    ori, q, ori.tau * self.velocity[:, d:], f, self.goal_q, dt
                )
                v = np.concatenate([v, eta / ori.tau], axis=1)
            v[~np.all(np.isfinite(v), axis=1)] = 0.0
            self.velocity, self.assistive, self.phases = v, v / self.scale, phases
            mask = None
            if config.compare == "active" and user.size == 6:
                mask = np.repeat([moving, turning], 3)
            costs = oracles.angle_costs(user, self.assistive, mask, config.zero_assist_cost)
            self.belief.update(-(costs**2))
        belief = self.belief.probabilities
        top = int(np.argmax(belief))
        alpha = min(config.arbitration(float(belief[top])), config.alpha_max)
        assistive = self.assistive[top].copy()
        within = assistive.copy()
        if config.blend_axes == "active" and user.size == 6:
            within[np.repeat([not moving, not turning], 3)] = 0.0
        elif config.blend_axes == "hybrid" and user.size == 6 and not moving:
            within[:3] = 0.0
        elif config.blend_axes != "all" and not active:
            within[:] = 0.0
        norm_u = float(np.linalg.norm(user))
        if config.speed_weight and norm_u > 0.0:
            alpha *= min(1.0, float(np.linalg.norm(within)) / norm_u)
        executed = reference_blend(user, within, alpha, config.blend)
        return {"executed": executed, "assistive": assistive, "belief": belief, "alpha": alpha}


def reference_hindsight_update(
    targets: Sequence[Sequence[Pose]],
    belief: LogBelief,
    params: HindsightParams,
    pose: Pose,
    twist: np.ndarray,
) -> np.ndarray:
    """``log b -= Q - V``, normalised, top belief capped (docs/baselines.md)."""
    ev = oracles.hindsight_evaluate(targets, pose, twist, params)
    belief.set_log(belief.log - (ev["qvalue"] - ev["value"]))
    belief.set_log(oracles.clip_top_belief(belief.log, params.max_belief))
    return belief.probabilities


# --- basis features, steps, rollouts ---------------------------------------------------------


@pytest.mark.parametrize("n_basis", [2, 10, 30, 50, 200])
def test_features_match_the_formula(n_basis: int) -> None:
    rng = np.random.default_rng(n_basis)
    basis = BasisFunctions.make(n_basis)
    along = np.exp(-np.log(100) * np.linspace(0, 2, 501))
    x = np.concatenate([rng.uniform(1e-4, 1.5, 500), along])
    _close(basis.features(x), reference_features(basis, x))
    _close(basis.features(0.37), reference_features(basis, 0.37))
    grid = x[:1000].reshape(2, 500)
    _close(basis.features(grid), reference_features(basis, grid))
    assert basis.features(grid).shape == (2, 500, n_basis)


def _random_position_dmp(rng: np.random.Generator, d: int, mode: str) -> PositionDMP:
    n = int(rng.integers(5, 40))
    basis = BasisFunctions.make(n)
    return PositionDMP(
        rng.normal(0.0, 50.0, (n, d)),
        basis,
        float(rng.uniform(0.5, 4.0)),
        rng.normal(size=d),
        rng.normal(size=d),
        mode,  # type: ignore[arg-type]
        DMPGains(alpha_z=float(rng.uniform(10, 40))),
    )


def _random_quaternion_dmp(rng: np.random.Generator, mode: str) -> QuaternionDMP:
    n = int(rng.integers(5, 40))
    return QuaternionDMP(
        rng.normal(0.0, 20.0, (n, 3)),
        BasisFunctions.make(n),
        float(rng.uniform(0.5, 4.0)),
        _unit(rng),
        _unit(rng),
        mode,  # type: ignore[arg-type]
    )


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("d", [1, 2, 3, 6])
def test_position_step_matches_rk4(mode: str, d: int) -> None:
    rng = np.random.default_rng(d * 10 + MODES.index(mode))
    for _ in range(20):
        dmp = _random_position_dmp(rng, d, mode)
        y, v, s, g = (rng.normal(size=d) for _ in range(4))
        x, dt = float(rng.uniform(0.005, 1.0)), float(rng.uniform(0.001, 0.05))
        for fast, slow in zip(
            dmp.step(y, v, x, dt, s, g),
            reference_position_step(dmp, y, v, x, dt, s, g),
            strict=True,
        ):
            _close(fast, slow)
        # A batch of movements: per-row states, phases, starts and goals.
        n = 5
        ys, vs, ss, gs = (rng.normal(size=(n, d)) for _ in range(4))
        xs = rng.uniform(0.005, 1.0, n)
        transform = dmp.transform(ss, gs)
        fast_b = dmp.step(ys, vs, xs, dt, ss, gs, transform=transform)
        slow_b = reference_position_step(dmp, ys, vs, xs, dt, ss, gs, transform)
        for fast, slow in zip(fast_b, slow_b, strict=True):
            _close(fast, slow)
        # One start and goal for a batch of states (the memo of the forcing map).
        for fast, slow in zip(
            dmp.step(ys, vs, xs, dt, s, g), reference_position_step(dmp, ys, vs, xs, dt, s, g),
            strict=True,
        ):  # fmt: skip
            _close(fast, slow)


@pytest.mark.parametrize("mode", MODES)
def test_quaternion_step_matches_the_group_euler_step(mode: str) -> None:
    rng = np.random.default_rng(MODES.index(mode))
    for _ in range(20):
        dmp = _random_quaternion_dmp(rng, mode)
        q, s, g = _unit(rng), _unit(rng), _unit(rng)
        w = rng.normal(size=3)
        x, dt = float(rng.uniform(0.005, 1.0)), float(rng.uniform(0.001, 0.05))
        for fast, slow in zip(
            dmp.step(q, w, x, dt, s, g), reference_orientation_step(dmp, q, w, x, dt, s, g),
            strict=True,
        ):  # fmt: skip
            _close(fast, slow)
        qs, ws, xs = _unit(rng, 4), rng.normal(size=(4, 3)), rng.uniform(0.01, 1, 4)
        ss, gs = _unit(rng, 4), _unit(rng, 4)
        for fast, slow in zip(
            dmp.step(qs, ws, xs, dt, ss, gs),
            reference_orientation_step(dmp, qs, ws, xs, dt, ss, gs),
            strict=True,
        ):
            _close(fast, slow)


def test_step_refuses_vectors_of_the_wrong_size() -> None:
    dmp = _random_position_dmp(np.random.default_rng(0), 3, "planar")
    with pytest.raises(InvalidInputError, match="length 3"):
        dmp.step(np.zeros(2), np.zeros(3), 0.5, 0.01, np.zeros(3), np.ones(3))


@pytest.mark.parametrize("mode", MODES)
def test_rollouts_match_the_python_loops(mode: str) -> None:
    rng = np.random.default_rng(7 + MODES.index(mode))
    for d in (2, 3, 6):
        dmp = _random_position_dmp(rng, d, mode)
        s, g, v0 = rng.normal(size=d), rng.normal(size=d), rng.normal(size=d)
        _, y, v = dmp.rollout(s, g, dt=0.01, start_velocity=v0)
        y_ref, v_ref = reference_position_rollout(dmp, s, g, 0.01, v0)
        _close(y, y_ref)
        _close(v, v_ref)
    ori = _random_quaternion_dmp(rng, mode)
    s, g, w0 = _unit(rng), _unit(rng), rng.normal(size=3)
    _, q, w = ori.rollout(s, g, dt=0.01, start_velocity=w0)
    q_ref, w_ref = reference_orientation_rollout(ori, s, g, 0.01, w0)
    _close(q, q_ref)
    _close(w, w_ref)


def _pose_demos(
    rng: np.random.Generator, n: int
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    start, goals = demo_scene()
    demos = []
    for k in range(n):
        s = Pose(start.position + rng.uniform(-0.05, 0.05, 3), start.quaternion)
        d = synthetic_reach(s, goals[k % 3].pose, duration=3.0 + 0.4 * k)
        assert d.orientation is not None
        demos.append((d.t, d.position, d.orientation))
    return demos


@pytest.mark.parametrize("mode", MODES)
def test_pose_fit_and_rollout_share_their_features_exactly(mode: str) -> None:
    """One solve for six columns equals two fits; the shared rollout equals both parts'."""
    demos = _pose_demos(np.random.default_rng(3), 3)
    dmp = PoseDMP.fit(demos, n_basis=40, mode=mode)
    pos = PositionDMP.fit([(t, y) for t, y, _ in demos], n_basis=40, mode=mode)
    ori = QuaternionDMP.fit([(t, q) for t, _, q in demos], n_basis=40, mode=mode)
    _close(dmp.position.weights, pos.weights)
    _close(dmp.orientation.weights, ori.weights)  # type: ignore[union-attr]
    start = Pose(demos[0][1][0], demos[0][2][0])
    goal = Pose([0.5, 0.1, 0.1], [0.1, 0.2, 0.0, 0.97])
    v0 = np.array([0.1, 0.0, -0.1, 0.2, 0.0, 0.1])
    roll = dmp.rollout(start, goal, dt=0.01, start_velocity=v0)
    _, y, v = pos.rollout(start.position, goal.position, dt=0.01, start_velocity=v0[:3])
    _, q, w = ori.rollout(start.quaternion, goal.quaternion, dt=0.01, start_velocity=v0[3:])
    _close(roll.position, y)
    _close(roll.orientation, q)  # type: ignore[arg-type]
    _close(roll.velocity, np.concatenate([v, w], axis=1))


# --- the controllers -------------------------------------------------------------------------


def _drive_both(
    fast: DMPController,
    slow: ReferenceDMPController,
    goals: list[Goal],
    start: Pose,
    rng: np.random.Generator,
    steps: int,
) -> None:
    """Feed both the same poses and commands (with pauses); compare every output."""
    fast.reset(goals, start)
    slow.reset(goals, start)
    scale = CommandScale()
    pose = start
    size = fast.skill.dmp.velocity_size
    target = fast.goal_poses[int(rng.integers(len(goals)))].position
    for k in range(steps):
        command = np.zeros(size)
        if (k // 60) % 3 != 2:  # drive for 1.2 s, then let go for 0.6 s
            direction = target - pose.position + rng.normal(0.0, 0.05, pose.dim)
            command[: pose.dim] = 0.7 * direction / np.linalg.norm(direction)
            if size == 6 and k % 7 == 0:
                command[3:] = rng.uniform(-0.3, 0.3, 3)
        out = fast.step(pose, command, 0.02)
        ref = slow.step(pose, command, 0.02)
        for name in ("assistive", "belief"):
            np.testing.assert_allclose(getattr(out, name), ref[name], rtol=0, atol=TOL)
        assert out.alpha == pytest.approx(ref["alpha"], abs=TOL)
        np.testing.assert_allclose(out.executed, ref["executed"], rtol=0, atol=TOL)
        if command.any():
            np.testing.assert_allclose(fast.phases, slow.phases, rtol=0, atol=TOL)
        twist = scale.to_twist(out.executed)
        if size == 6:
            turn = quat_exp(0.5 * 0.02 * twist[3:])
            pose = Pose(pose.position + 0.02 * twist[:3], quat_multiply(turn, pose.quaternion))
        else:
            pose = Pose(pose.position + 0.02 * twist)


@pytest.mark.parametrize(
    "config",
    [
        DMPAssistConfig(
            motion="rollout",
            predictor="cosine",
            evidence="step",
            blend_axes="all",
            speed_weight=False,
            phase="progress",
        ),
        DMPAssistConfig(
            motion="rollout",
            predictor="cosine",
            evidence="step",
            compare="full",
            blend="literal",
            belief_floor=None,
        ),
        DMPAssistConfig(
            motion="rollout",
            predictor="cosine",
            evidence="step",
            keep_belief_on_pause=False,
            pause_limit=0.5,
            rho=0.3,
        ),
        DMPAssistConfig(
            motion="rollout",
            predictor="cosine",
            evidence="step",
            restart_on_pause=False,
            zero_assist_cost=1.0,
        ),
        DMPAssistConfig(
            motion="rollout",
            predictor="cosine",
            evidence="step",
            blend_axes="active",
            speed_weight=True,
            phase="leading",
        ),
        DMPAssistConfig(
            motion="rollout",
            predictor="cosine",
            evidence="step",
            phase="clock",
            alpha_max=0.6,
            speed_weight=True,
        ),
    ],
    ids=["paper", "full-literal-nofloor", "reset-on-pause", "no-restart", "sound", "clock-capped"],
)
def test_dmp_controller_matches_the_numpy_composition(config: DMPAssistConfig) -> None:
    rng = np.random.default_rng(11)
    skill = learn_demo_skill()
    start, goals = demo_scene()
    extra = [Goal(f"g{k}", Pose([0.3 + 0.1 * k, 0.2, 0.05], _unit(rng))) for k in range(4)]
    _drive_both(
        DMPController(skill, config), ReferenceDMPController(skill, config),
        goals + extra, start, rng, 400,
    )  # fmt: skip


@pytest.mark.parametrize("mode", MODES)
def test_dmp_controller_matches_for_every_mode_and_position_only(mode: str) -> None:
    rng = np.random.default_rng(5)
    demos = _pose_demos(rng, 2)
    start, goals = demo_scene()
    skill = Skill(PoseDMP.fit(demos, n_basis=25, mode=mode), None, start, goals[0].pose)
    config = DMPAssistConfig(motion="rollout", predictor="cosine", evidence="step")
    _drive_both(
        DMPController(skill, config), ReferenceDMPController(skill, config), goals, start, rng, 200
    )
    t = np.linspace(0.0, 2.0, 201)
    path = np.stack([np.sin(t), t * t], axis=1)
    flat = Skill(
        PoseDMP(PositionDMP.fit([(t, path)], n_basis=20, mode=mode)),
        None,
        Pose(path[0]),
        Pose(path[-1]),
    )
    flat_goals = [Goal(f"g{k}", Pose(path[-1] + rng.normal(0, 0.3, 2))) for k in range(3)]
    _drive_both(
        DMPController(flat, config), ReferenceDMPController(flat, config),
        flat_goals, Pose(path[0]), rng, 200,
    )  # fmt: skip


def test_dmp_controller_matches_with_parts_of_different_bases_and_gains() -> None:
    rng = np.random.default_rng(8)
    demos = _pose_demos(rng, 2)
    start, goals = demo_scene()
    pos = PositionDMP.fit([(t, y) for t, y, _ in demos], n_basis=25)
    gains = DMPGains(alpha_z=18.0)
    ori = QuaternionDMP.fit([(t, q) for t, _, q in demos], n_basis=12, gains=gains)
    ori = QuaternionDMP(
        ori.weights, ori.basis, 1.3 * ori.tau, ori.ref_start, ori.ref_goal, ori.mode, gains
    )
    skill = Skill(PoseDMP(pos, ori), None, start, goals[0].pose)
    config = DMPAssistConfig(motion="rollout", predictor="cosine", evidence="step")
    _drive_both(
        DMPController(skill, config), ReferenceDMPController(skill, config), goals, start, rng, 200
    )


def _hindsight_scene(
    rng: np.random.Generator, oriented: bool, n_goals: int
) -> tuple[list[Goal], Pose, dict[str, list[Pose]]]:
    goals, targets = [], {}
    for k in range(n_goals):
        centre = rng.uniform(-0.5, 0.5, 3)
        poses = [
            Pose(centre + rng.normal(0, 0.05, 3), _unit(rng) if oriented and j % 3 else None)
            for j in range(int(rng.integers(1, 31)))
        ]
        goals.append(Goal(f"g{k}", poses[0]))
        targets[f"g{k}"] = poses
    pose = Pose(rng.uniform(-0.5, 0.5, 3), _unit(rng) if oriented else None)
    return goals, pose, targets


def _lookup(table: dict[str, list[Pose]]) -> Callable[[Goal], list[Pose]]:
    return lambda goal: table[goal.name]


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["additive", "fixed-magnitude"])
@pytest.mark.parametrize("oriented", [True, False])
def test_hindsight_beliefs_match_the_slow_formula(preset: str, oriented: bool) -> None:
    """Same beliefs (and V, Q, targets, assistance) as the NumPy model, to 1e-9."""
    rng = np.random.default_rng(1 if oriented else 2)
    params = HindsightParams.preset(preset)  # type: ignore[arg-type]
    scale = CommandScale()
    for _ in range(6):
        goals, pose, table = _hindsight_scene(rng, oriented, int(rng.integers(1, 6)))
        predictor = HindsightPredictor(params, targets=_lookup(table))
        predictor.reset(goals, pose)
        targets = [table[g.name] for g in goals]
        belief = LogBelief(len(goals))
        size = 6 if oriented else 3
        for k in range(120):
            command = rng.uniform(-1, 1, size) * (k % 10 != 0)
            if k % 17 == 0:  # exactly at a target
                t = table[goals[0].name][0]
                pose = Pose(t.position, pose.orientation if t.orientation is None else t.quaternion)
            fast = predictor.update(pose, command, 0.025)
            twist = scale.to_twist(command)
            slow = reference_hindsight_update(targets, belief, params, pose, twist)
            np.testing.assert_allclose(fast, slow, rtol=0, atol=TOL)
            ev = predictor.evaluation
            ref = oracles.hindsight_evaluate(targets, pose, twist, params)
            assert ev is not None
            np.testing.assert_array_equal(ev.target, ref["target"])
            for name in ("value", "qvalue", "assistance"):
                _close(getattr(ev, name), ref[name])
            # The model's own evaluation is the same kernel's.
            assert predictor.model is not None
            own = predictor.model.evaluate(pose, twist)
            for name in ("value", "qvalue", "target", "assistance"):
                np.testing.assert_array_equal(getattr(own, name), getattr(ev, name))
            q = pose.orientation
            if q is not None:
                q = quat_multiply(quat_exp(0.5 * 0.025 * twist[3:]), q)
            pose = Pose(pose.position + 0.025 * twist[:3], q)


@pytest.mark.parametrize("policy", ["hindsight", "blend"])
@pytest.mark.parametrize("preset", ["additive", "fixed-magnitude"])
def test_hindsight_controller_matches_the_numpy_action(policy: str, preset: str) -> None:
    rng = np.random.default_rng(3)
    params = HindsightParams.preset(preset)  # type: ignore[arg-type]
    scale = CommandScale().vector(6)
    for _ in range(5):
        goals, pose, table = _hindsight_scene(rng, True, int(rng.integers(1, 5)))
        ctrl = HindsightController(params, policy, targets=_lookup(table))  # type: ignore[arg-type]
        ctrl.reset(goals, pose)
        for k in range(80):
            command = rng.uniform(-1, 1, 6) * (k % 9 != 0)
            out = ctrl.step(pose, command, 0.025)
            ev = ctrl.predictor.evaluation
            assert ev is not None
            belief = out.belief
            top = int(np.argmax(belief))
            if policy == "hindsight":
                u_a, applied = (belief @ ev.assistance) / scale, True
            else:
                ranked = np.sort(belief)
                u_a = ev.assistance[top] / scale
                applied = belief.size == 1 or bool(ranked[-1] - ranked[-2] > params.blend_margin)
            n_h, n_a = float(np.linalg.norm(command)), float(np.linalg.norm(u_a))
            if n_h == 0.0:
                executed, alpha = np.zeros(6), 0.0
            elif not applied:
                executed, alpha = command, 0.0
            else:
                total = command + u_a
                if params.fix_magnitude:
                    n_t = float(np.linalg.norm(total))
                    total = total * (n_h / n_t) if n_t > 0 else np.zeros(6)
                executed, alpha = limit_to_unit_box(total), n_a / (n_h + n_a)
            _close(out.assistive, u_a)
            _close(out.executed, executed)
            assert out.alpha == pytest.approx(alpha, abs=TOL)
            assert out.goal == top
            pose = Pose(pose.position + rng.normal(0, 0.01, 3), pose.orientation)


# --- small shortcuts -------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["progress", "clock", "leading"])
def test_estimate_phase_is_eqs_3_4_and_the_phase_modes(mode: str) -> None:
    rng = np.random.default_rng(["progress", "clock", "leading"].index(mode))
    for _ in range(200):
        n = int(rng.integers(1, 8))
        d0 = rng.uniform(0.0, 0.5, n) * (rng.uniform(size=n) > 0.2)  # some starts at the goal
        d = rng.uniform(0.0, 0.7, n) * (rng.uniform(size=n) > 0.2)
        elapsed, duration = float(rng.uniform(0.0, 6.0)) * (rng.uniform() > 0.1), 3.0
        alpha_x = float(rng.uniform(1.0, 6.0))
        fast = estimate_phase(d, d0, elapsed, duration, alpha_x, mode)
        _close(fast, oracles.estimate_phase(d, d0, elapsed, duration, alpha_x, mode))
    # The one-shot estimate is the controller's: it broadcasts one start distance.
    _close(
        estimate_phase([0.1, 0.2], 0.3, 1.0, 2.0, 4.0, mode),
        oracles.estimate_phase(np.array([0.1, 0.2]), np.array([0.3, 0.3]), 1.0, 2.0, 4.0, mode),
    )
    with pytest.raises(InvalidInputError, match="phase mode"):
        estimate_phase([0.1], [0.2], 1.0, 2.0, 4.0, "later")


def test_angle_costs_are_eq_5() -> None:
    rng = np.random.default_rng(4)
    for _ in range(300):
        m, n = int(rng.choice([2, 3, 6])), int(rng.integers(1, 6))
        user = rng.uniform(-1, 1, m) * (rng.uniform(size=m) > 0.3)
        assistive = rng.normal(0, 1, (n, m)) * (rng.uniform(size=(n, 1)) > 0.2)
        mask = rng.uniform(size=m) > 0.4 if rng.uniform() > 0.5 else None
        cost = float(rng.uniform(0.5, 2.0))
        fast = angle_costs(user, assistive, mask, cost)
        _close(fast, oracles.angle_costs(user, assistive, mask, cost))
    with pytest.raises(InvalidInputError, match="mask"):
        angle_costs(np.ones(3), np.ones((2, 3)), np.ones(2, dtype=bool))


def test_blend_matches_the_numpy_form() -> None:
    rng = np.random.default_rng(0)
    cases = [
        (np.zeros(6), rng.normal(size=6)),
        (np.array([0.5, 0, 0]), np.array([-0.5, 0, 0])),  # cancels at alpha 0.5
        (np.array([1.0, 1.0, 0]), np.array([1.0, 0, 0])),  # leaves the unit box
        (np.array([0.3, 0.0]), np.zeros(2)),
    ]
    cases += [(rng.uniform(-1, 1, m), rng.normal(0, 2, m)) for m in (2, 3, 6) for _ in range(50)]
    for user, assistive in cases:
        for alpha in (0.0, 0.5, 1.0, float(rng.uniform())):
            for mode in ("direction", "literal"):
                fast = blend(user, assistive, alpha, mode)  # type: ignore[arg-type]
                _close(fast, reference_blend(user, assistive, alpha, mode))


def test_pose_fast_path_equals_the_checked_construction() -> None:
    rng = np.random.default_rng(0)
    for _ in range(2000):
        p = rng.normal(0, 10, 3)
        q = rng.normal(size=4) * 10.0 ** rng.uniform(-3, 3)
        pose = Pose(p, q)
        expected = normalize_quaternion(finite_array(q, "q", (4,)))
        assert np.array_equal(pose.position, p)
        assert np.array_equal(pose.orientation, expected)  # bit for bit
        assert not pose.position.flags.writeable and not pose.orientation.flags.writeable  # type: ignore[union-attr]
    assert Pose([1, 2]).position.dtype == np.float64
    for bad, match in [
        (([0.0, np.nan, 0.0], None), "NaN or Inf"),
        (([0.0, 0.0, np.inf], None), "NaN or Inf"),
        (([], None), "at least one coordinate"),
        (([[0.0, 0.0, 0.0]], None), "shape"),
        ((["a", 0.0, 0.0], None), "expected numbers"),
        (([0.0, 0.0], [0, 0, 0, 1]), "3-D position"),
        (([0.0, 0.0, 0.0], [0, 0, 0, 0]), "zero norm"),
        (([0.0, 0.0, 0.0], [0, 0, np.nan, 1]), "NaN or Inf"),
        (([0.0, 0.0, 0.0], [0, 0, 1]), "shape"),
    ]:
        with pytest.raises(InvalidInputError, match=match):
            Pose(*bad)  # type: ignore[arg-type]
    # Finite but huge: the fast check overflows, the checked path accepts it as before.
    assert Pose([1e200, 1e200, 0.0]).position[0] == 1e200


def test_command_checks_refuse_what_validate_step_refuses(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    dmp_ctrl = DMPController(reach_skill)
    dmp_ctrl.reset(goals, start)
    hs_ctrl = HindsightController()
    hs_ctrl.reset(goals, start)
    for ctrl in (dmp_ctrl, hs_ctrl):
        ctrl.step(start, np.array([1.0 + 1e-10, 0, 0, 0, 0, 0]), 0.01)
        for bad, match in [
            (np.array([0.9, np.nan, 0, 0, 0, 0]), "NaN or Inf"),  # after a larger axis
            (np.array([np.nan, 0.9, 0, 0, 0, 0]), "NaN or Inf"),
            (np.array([0.1, 0, -np.inf, 0, 0, 0]), "NaN or Inf"),
            (np.array([1.0 + 1e-8, 0, 0, 0, 0, 0]), r"\[-1, 1\]"),
            (np.zeros(3), "shape"),
            (["x"] * 6, "expected numbers"),
        ]:
            with pytest.raises(InvalidInputError, match=match):
                ctrl.step(start, bad, 0.01)  # type: ignore[arg-type]
        for dt in (0.0, -0.01, np.nan, np.inf):
            with pytest.raises(InvalidInputError, match="dt"):
                ctrl.step(start, np.zeros(6), dt)
