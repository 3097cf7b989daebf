"""The simulated user's kernels against the formulas they compute (seeded, to a tolerance)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lfdassist.joystick import JoystickMode
from lfdassist.spatial import Pose
from lfdassist.users import SimulatedUser, UserParams, UserTask, kernels
from lfdassist.users import _kernels as k

DT = 0.01


def _state() -> np.ndarray:
    return k.new_user_state(UserParams(), np.random.default_rng(0))


def _reference_aim(path: np.ndarray, pos: np.ndarray, lookahead: float) -> int:
    """``path`` (n, 3): the point ``lookahead`` ahead of the nearest, by NumPy."""
    nearest = int(np.argmin(np.sum((path - pos) ** 2, axis=1)))
    ahead = np.cumsum(np.linalg.norm(np.diff(path[nearest:], axis=0), axis=1))
    return nearest + int(np.searchsorted(ahead, lookahead))


def test_aim_point_is_argmin_cumsum_searchsorted_on_random_paths() -> None:
    rng = np.random.default_rng(7)
    s = np.linspace(0.0, 1.0, k.PATH_POINTS)[:, None]
    segments = np.zeros(k.PATH_POINTS - 1)
    blocks = np.zeros((k.PATH_BLOCKS, 4))
    state = _state()
    checked = 0
    for trial in range(300):
        start = rng.normal(size=3) * rng.choice([0.01, 0.3])
        goal = start + rng.normal(size=3) * rng.choice([0.0, 1e-3, 0.03, 0.3, 1.0])
        rows = start + s * (goal - start)
        if trial % 3 == 0:
            rows[:, 2] += rng.uniform(0.0, 0.2) * np.sin(np.pi * s[:, 0])
        if trial % 7 == 0:
            rows = rng.normal(size=(k.PATH_POINTS, 3))  # a tangle: pruning must not miss
        path = np.ascontiguousarray(rows.T)
        k._measure(path, segments, blocks)
        np.testing.assert_allclose(segments, np.linalg.norm(np.diff(rows, axis=0), axis=1))
        positions = [rows[i] + rng.normal(size=3) * 1e-3 for i in rng.integers(0, 201, 5)]
        positions += [rows[0].copy(), rows[-1].copy(), rng.normal(size=3)]
        for pos in positions:
            # Whatever point the search starts from (the last step's nearest point).
            state[0]["nearest"] = rng.integers(0, k.PATH_POINTS)
            want = min(_reference_aim(rows, pos, 0.04), k.PATH_POINTS - 1)
            assert k._aim(state, path, pos, segments, blocks, 0.04) == want
            checked += 1
    assert checked == 2400


def _reference_deflection(
    d: np.ndarray, magnitude: float, e: np.ndarray, gain_noise: float
) -> np.ndarray:
    noisy = d + e - (e @ d) * d
    axes = noisy / max(np.linalg.norm(noisy), 1e-9) * magnitude * max(0.0, 1.0 + gain_noise)
    peak = np.max(np.abs(axes))
    return axes / peak if peak > 1.0 else axes


def test_deflection_turns_by_the_orthogonal_noise_and_stays_in_the_unit_box() -> None:
    rng = np.random.default_rng(8)
    state = _state()

    def deflect(d: np.ndarray, magnitude: float, e: np.ndarray, gain: float) -> np.ndarray:
        state[0]["noise_direction"] = e
        state[0]["noise_magnitude"] = gain
        return np.array(k._deflect(state, d[0], d[1], d[2], magnitude, 1.0))

    clipped = 0
    for _ in range(500):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        e = rng.normal(size=3) * rng.choice([0.0, 0.05, 0.3, 2.0])
        magnitude, gain = rng.uniform(0.0, 3.0), rng.normal(0.0, 0.5)
        axes = deflect(d, magnitude, e, gain)
        np.testing.assert_allclose(
            axes, _reference_deflection(d, magnitude, e, gain), rtol=1e-12, atol=1e-15
        )
        assert np.all(np.abs(axes) <= 1.0)
        # The norm is the noisy magnitude, unless an axis had to be brought back to 1.
        size = magnitude * max(0.0, 1.0 + gain)
        if np.max(np.abs(axes)) < 1.0 - 1e-12:
            assert np.linalg.norm(axes) == pytest.approx(size, rel=1e-12, abs=1e-15)
        else:
            clipped += 1
            assert np.linalg.norm(axes) <= size * (1.0 + 1e-12)
        # Only the noise orthogonal to d turns it, and never backwards.
        along = rng.normal()
        np.testing.assert_allclose(
            deflect(d, magnitude, e + along * d, gain), axes, rtol=1e-12, atol=1e-14
        )
        assert axes @ d >= -1e-15
    assert 50 < clipped < 450
    axes = deflect(np.array([0.6, 0.0, 0.8]), 0.5, np.zeros(3), 0.0)
    np.testing.assert_allclose(axes, (0.3, 0.0, 0.4), rtol=1e-15)


def test_noise_factors_keep_the_stationary_spread_and_correlation_time() -> None:
    params = UserParams(direction_noise=0.2, magnitude_noise=0.1, noise_time=0.5)
    c = k.user_params(params, 0.02)[0]
    assert c["direction_decay"] == pytest.approx(np.exp(-0.02 / 0.5), rel=1e-15)
    assert c["magnitude_decay"] == c["direction_decay"]
    # decay^2 sigma^2 + spread^2 = sigma^2: the spread is stationary.
    for sigma, spread in ((0.2, c["direction_spread"]), (0.1, c["magnitude_spread"])):
        assert (c["direction_decay"] * sigma) ** 2 + spread**2 == pytest.approx(sigma**2)
    # A user facing a robot that never moves: the noise over 30000 steps of 10 ms.
    user = SimulatedUser(UserParams(direction_noise=0.2, noise_time=0.5, pause_rate=0.0), 3)
    pose = Pose([0.4, 0.0, 0.3], [0.0, 0.0, 0.0, 1.0])
    user.start(UserTask(Pose([0.6, 0.0, 0.3], [0.0, 0.0, 0.0, 1.0])), pose, 0.0)
    values = []
    for step in range(30000):
        user.act(step * DT, pose, 0.0, JoystickMode.TRANSLATION, DT)
        values.append(user._state[0]["noise_direction"].copy())
    noise = np.array(values)
    assert np.std(noise) == pytest.approx(0.2, rel=0.05)
    lag = 50  # one correlation time: correlation e^-1
    centred = noise - noise.mean(axis=0)
    correlation = np.mean(centred[lag:] * centred[:-lag]) / np.var(centred)
    assert correlation == pytest.approx(np.exp(-1.0), abs=0.05)


def test_the_pose_acted_on_is_the_one_reaction_delay_old() -> None:
    params = UserParams(reaction_delay=0.25)
    c = k.user_params(params, DT)
    state = _state()
    seen_t, seen_p = np.zeros(64), np.zeros((64, 7))
    times = np.arange(300) * DT
    state[0]["seen_head"], state[0]["seen_count"] = 0, 0
    for i, t in enumerate(times):
        pose = np.array([t, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
        row = k._observe(state, c, seen_t, seen_p, t, pose)
        old = times[: i + 1][times[: i + 1] <= t - 0.25]
        want = old[-1] if old.size else 0.0
        assert seen_p[row, 0] == want
        assert state[0]["seen_count"] <= 27  # 0.25 s of 10 ms steps and the one now
    full = _state()
    full[0]["seen_count"] = 64
    assert k._observe(full, c, seen_t, seen_p, 0.0, np.zeros(7)) == -1
    assert full[0]["error"] == kernels.ERROR_SEEN


def _plan(*tasks: UserTask, params: UserParams | None = None) -> tuple[np.ndarray, np.ndarray]:
    plan_f = np.zeros((len(tasks), kernels.PLAN_COLUMNS))
    plan_i = np.zeros((len(tasks), 3), dtype=np.int64)
    kernels.fill_plan(tasks, params or UserParams(), plan_f, plan_i)
    return plan_f, plan_i


def _tilt(angle: float) -> list[float]:
    return [np.sin(0.5 * angle), 0.0, 0.0, np.cos(0.5 * angle)]


@pytest.mark.parametrize(
    ("offset", "tilt", "gripper", "current", "upright", "want"),
    [
        (0.05, 0.0, 0.0, k.TRANSLATION, False, k.TRANSLATION),  # 5 cm > 1 cm off
        (0.0, 0.3, 0.0, k.TRANSLATION, False, k.ROTATION),  # 0.3 rad > 0.1 rad off
        (0.02, 0.3, 0.0, k.ROTATION, False, k.ROTATION),  # a turn is finished: 2 < 3 cm
        (0.04, 0.3, 0.0, k.ROTATION, False, k.TRANSLATION),  # unless 4 cm > 3 cm off
        (0.0, 0.05, 0.5, k.TRANSLATION, False, k.GRIPPER),  # there: close the fingers
        (0.0, 0.05, 0.96, k.GRIPPER, False, k.NO_MODE),  # closed: done
        (0.05, 0.3, 0.0, k.TRANSLATION, True, k.ROTATION),  # a tilted bottle first
        (0.05, 0.05, 0.0, k.TRANSLATION, True, k.TRANSLATION),  # an upright one not
    ],
)
def test_mode_choice(
    offset: float, tilt: float, gripper: float, current: int, upright: bool, want: int
) -> None:
    target = Pose([0.4, 0.0, 0.3], [0.0, 0.0, 0.0, 1.0])
    axis = np.array([0.0, 0.0, 1.0]) if upright else None
    task = UserTask(
        target, "close", position_tolerance=0.01, angle_tolerance=0.1, upright_axis=axis
    )
    plan_f, plan_i = _plan(task)
    state = _state()
    state[0]["task"] = 0
    pose = np.array([0.4 + offset, 0.0, 0.3, *_tilt(tilt)])
    c = k.user_params(UserParams(), DT)
    assert k._wanted_mode(state, c, plan_f, plan_i, pose, gripper, current) == want


PEOPLE_LIKE = {
    "plan_pause": 0.5,
    "rotation_speed": 0.6,
    "rotation_noise": 3.0,
    "check_every": 0.8,
    "acceptance": 0.02,
    "press_gap": 0.15,
}


def _scripted_run(people: bool = False) -> list[list[float]]:
    """A short run of a noisy user whose joystick readings move an ideal robot."""
    extra = PEOPLE_LIKE if people else {}
    user = SimulatedUser(UserParams(pause_rate=30.0, style="lift", **extra), seed=4)  # type: ignore[arg-type]
    position, angle = np.array([0.3, -0.2, 0.2]), 0.4
    plan = [
        UserTask(Pose([0.45, 0.1, 0.25], [0.0, 0.0, 0.0, 1.0]), position_tolerance=0.03),
        UserTask(Pose([0.5, 0.15, 0.1], [0.0, 0.0, 0.0, 1.0]), "close"),
    ]
    mode, grip = JoystickMode.TRANSLATION, 0.0
    user.start(plan, Pose(position, _tilt(angle)), 0.0)
    out = []
    for step in range(1500):
        t = step * DT
        action = user.act(t, Pose(position, _tilt(angle)), grip, mode, DT)
        if action.button:
            mode = mode.next()
        elif mode is JoystickMode.TRANSLATION:
            position = position + 0.2 * DT * action.axes
        elif mode is JoystickMode.ROTATION:
            angle += 0.6 * DT * action.axes[0]
        else:
            grip = min(max(grip + DT * action.axes[2], 0.0), 1.0)
        code = kernels.ACTION_NAMES.index(action.state)
        out.append([*action.axes.tolist(), float(action.button), float(code)])
    return out


@pytest.mark.slow
@pytest.mark.parametrize("people", [False, True])
def test_user_act_gives_the_same_actions_without_the_compiler(tmp_path: Path, people: bool) -> None:
    compiled = np.array(_scripted_run(people))
    script = tmp_path / "run.py"
    script.write_text(
        "import json, sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from test_user_kernels import _scripted_run\n"
        f"print(json.dumps(_scripted_run({people})))\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    result = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, check=True
    )
    interpreted = np.array(json.loads(result.stdout))
    assert interpreted.shape == compiled.shape == (1500, 5)
    states = set(compiled[:, 4].astype(int).tolist())
    assert {0, 1, 2} <= states  # moving, switching and pausing were all exercised
    np.testing.assert_allclose(interpreted, compiled, rtol=0, atol=1e-12)


def test_poses_without_orientation_or_not_3d_are_refused() -> None:
    from lfdassist.errors import InvalidInputError

    user = SimulatedUser(UserParams(), seed=0)
    task = UserTask(Pose([0.4, 0.0, 0.3], [0.0, 0.0, 0.0, 1.0]))
    with pytest.raises(InvalidInputError, match="3-D position and an orientation"):
        user.start(task, Pose([0.3, 0.0, 0.3]), 0.0)
    with pytest.raises(InvalidInputError, match="2-D target"):
        user.start(UserTask(Pose([0.4, 0.0])), Pose([0.3, 0.0, 0.3], [0, 0, 0, 1.0]), 0.0)
    user.start(task, Pose([0.3, 0.0, 0.3], [0.0, 0.0, 0.0, 1.0]), 0.0)
    with pytest.raises(InvalidInputError, match="2-D position"):
        user.act(0.0, Pose([0.3, 0.0]), 0.0, JoystickMode.TRANSLATION, DT)
