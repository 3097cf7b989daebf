"""The kernels of the task and the kinematic world against their formulas, seeded."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lfdassist.errors import InvalidInputError
from lfdassist.sim import KinematicWorld, ScriptedOperator
from lfdassist.sim import kernels as sk
from lfdassist.sim._kinematic import REACH, toppling_angle
from lfdassist.sim._mico import D1
from lfdassist.spatial import Pose, quat_exp, quat_multiply, quat_rotate
from lfdassist.tasks import PourModel, TaskConfig, paper_layout
from lfdassist.tasks import kernels as tk

G = 9.81


def _pose7(position: object, quaternion: object) -> np.ndarray:
    pose = Pose(np.asarray(position, dtype=float), np.asarray(quaternion, dtype=float))
    return np.concatenate((pose.position, pose.quaternion))


def _random_quaternion(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _records(layout=None):  # type: ignore[no-untyped-def]
    layout = layout or paper_layout()
    world = KinematicWorld(layout)
    return world, (
        world.state,
        world.params,
        world.gripper.state,
        world.gripper.params,
        world.task.state,
        world.task.params,
    )


# --- the task ------------------------------------------------------------------------------


def test_ballistic_landing_is_the_closed_form_fall() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        start = rng.uniform([-1, -1, 0.0], [1, 1, 1.0])
        velocity = rng.normal(size=3)
        z = rng.uniform(-0.5, start[2])
        # z(t) = z0 + vz t - g t^2 / 2 = z: the later root
        t = (velocity[2] + math.sqrt(velocity[2] ** 2 + 2 * G * (start[2] - z))) / G
        got = tk.ballistic(start, tuple(velocity), z, G)
        np.testing.assert_allclose(got, [*(start[:2] + velocity[:2] * t), z], atol=1e-12)
        # at that time the fall is at height z, falling
        assert start[2] + velocity[2] * t - 0.5 * G * t * t == pytest.approx(z, abs=1e-12)
        assert velocity[2] - G * t <= 0.0
    # a start below the plane lands straight there, moved by the rise and fall
    got = tk.ballistic(np.array([0.1, 0.2, 0.0]), (0.0, 0.0, 1.0), 0.5, G)
    assert got == pytest.approx((0.1, 0.2, 0.5))


def test_flow_is_the_piecewise_linear_formula() -> None:
    rng = np.random.default_rng(1)
    model = PourModel()
    full, empty = model.threshold_full, model.threshold_empty
    for tilt, fill in zip(rng.uniform(0, np.pi, 500), rng.uniform(-0.2, 1.2, 500), strict=True):
        threshold = full + (empty - full) * (1.0 - min(fill, 1.0))
        if fill <= 0 or tilt <= threshold:
            want = 0.0
        elif tilt >= threshold + model.saturation:
            want = model.max_flow
        else:
            want = model.max_flow * (tilt - threshold) / model.saturation
        assert model.flow(tilt, fill) == pytest.approx(want, abs=1e-12)
    # a full bottle starts at 40 degrees and saturates 30 degrees later
    assert model.flow(np.deg2rad(39.0), 1.0) == 0.0
    assert model.flow(np.deg2rad(55.0), 1.0) == pytest.approx(40.0)
    assert model.flow(np.deg2rad(71.0), 1.0) == pytest.approx(80.0)


def test_tilt_is_the_angle_of_the_axis_from_the_vertical() -> None:
    rng = np.random.default_rng(2)
    for _ in range(200):
        q = _random_quaternion(rng)
        axis = quat_rotate(q, [0.0, 0.0, 1.0])
        want = math.acos(float(np.clip(axis[2], -1.0, 1.0)))
        assert tk.tilt(tuple(q)) == pytest.approx(want, abs=1e-12)
        np.testing.assert_allclose(tk.axis_z(tuple(q)), axis, atol=1e-12)
        np.testing.assert_allclose(tk.axis_x(tuple(q)), quat_rotate(q, [1.0, 0, 0]), atol=1e-12)


def test_grasp_fits_on_constructed_poses() -> None:
    layout = paper_layout()
    params = tk.task_params(layout, TaskConfig())
    p = params[0]
    bottle = layout.bottle
    base = _pose7([*bottle.xy, 0.0], [0, 0, 0, 1])
    side = np.array([0.5, 0.5, 0.5, 0.5])  # approach +x, fingers closing along y
    radial, low, high = p["grasp_radial"], p["grasp_low"], p["grasp_high"]

    def fits(offset: list[float], q: np.ndarray = side, bottle7: np.ndarray = base) -> bool:
        ee = _pose7(bottle7[:3] + np.array(offset), q)
        return bool(tk.grasp_fits(params, ee, bottle7))

    h = bottle.height
    assert fits([0.0, 0.0, 0.5 * h])
    assert fits([radial - 1e-6, 0.0, 0.5 * h]) and not fits([radial + 1e-6, 0.0, 0.5 * h])
    assert fits([0.0, 0.0, low * h + 1e-6]) and not fits([0.0, 0.0, low * h - 1e-6])
    assert fits([0.0, 0.0, high * h - 1e-6]) and not fits([0.0, 0.0, high * h + 1e-6])
    # the closing direction tilted out of the horizontal plane about the approach axis
    for angle, ok in ((p["grasp_angle"] - 1e-6, True), (p["grasp_angle"] + 1e-6, False)):
        approach = quat_rotate(side, [0.0, 0.0, 1.0])
        turned = quat_multiply(quat_exp(0.5 * angle * approach), side)
        assert fits([0.0, 0.0, 0.5 * h], turned) is ok
    # the same grasp of a bottle lying on its side, in the bottle's frame
    lying = quat_exp([0.0, np.pi / 4, 0.0])
    bottle7 = _pose7([0.4, 0.0, bottle.radius], lying)
    axis = quat_rotate(lying, [0.0, 0.0, 1.0])
    hand = quat_multiply(lying, side)
    assert fits(list(0.5 * h * axis), hand, bottle7)
    assert not fits(list((0.5 * h) * axis + [0.0, radial + 1e-6, 0.0]), hand, bottle7)
    # held, the fingers meet the bottle whatever the poses; else where it fits only
    state = tk.task_state(params)
    far = _pose7([0.3, 0.0, 0.3], side)
    assert math.isnan(tk.grasp_stop(state, params, far, base))
    state[0]["grasped"] = True
    assert tk.grasp_stop(state, params, far, base) == pytest.approx(2 * bottle.radius)


def test_landing_meets_the_highest_rim_first_and_pours_into_a_rim_below_the_mouth() -> None:
    layout = paper_layout()
    p = tk.task_params(layout, TaskConfig())[0]
    rows = p["containers"]
    assert rows[:, 0].tolist() == [layout.cup.height, layout.bowl.height]
    assert p["targets"].tolist() == [tk.TARGET_CUP, tk.TARGET_BOWL]
    bowl = layout.bowl
    mouth, point = np.zeros(3), np.zeros(3)
    # the mouth below the rim, inside it: the liquid goes straight into the bowl
    inside = _pose7([bowl.xy[0] - 0.2, bowl.xy[1], 0.03], quat_exp([0, np.pi / 4, 0]))
    assert p["targets"][tk.landing(inside, 0.2, 0.3, G, rows, mouth, point)] == tk.TARGET_BOWL
    np.testing.assert_allclose(mouth, [*bowl.xy, 0.03], atol=1e-12)
    np.testing.assert_allclose(point, mouth)


def test_pouring_moves_the_flow_into_the_target() -> None:
    layout = paper_layout()
    params = tk.task_params(layout, TaskConfig())
    state = tk.task_state(params)
    state[0]["subtask"] = 1
    bowl = layout.bowl
    tilted = _pose7([bowl.xy[0] - 0.2, bowl.xy[1], 0.18], quat_exp([0, np.pi / 4, 0]))
    tk.advance_task(state, params, tilted, 0.01)
    s = state[0]
    flow = PourModel().flow(np.pi / 2, 1.0)
    assert s["liquid"] == pytest.approx([250.0 - 0.01 * flow, 0.01 * flow, 0.01 * flow, 0, 0])
    assert s["stream"] == tk.TARGET_BOWL
    # upright: nothing flows, and there is no stream
    tk.advance_task(state, params, layout.bottle.pose.as_array(), 0.01)
    assert s["stream"] == tk.NO_STREAM and s["liquid"][1] == pytest.approx(0.01 * flow)


def test_placed_on_needs_upright_resting_and_close() -> None:
    layout = paper_layout()
    params = tk.task_params(layout, TaskConfig())
    x, y = layout.bottle.xy
    up = [0.0, 0.0, 0.0, 1.0]
    assert tk.placed_on(params, _pose7([x + 0.02, y, 0.0], up))
    assert not tk.placed_on(params, _pose7([x + 0.05, y, 0.0], up))
    assert not tk.placed_on(params, _pose7([x, y, 0.02], up))
    assert not tk.placed_on(params, _pose7([x, y, 0.0], quat_exp([np.deg2rad(10), 0, 0])))
    assert tk.placed_on(params, _pose7([x, y, 0.0], quat_exp([np.deg2rad(4), 0, 0])))


# --- the kinematic world -------------------------------------------------------------------


def test_move_integrates_the_twist_and_clamps_to_the_reach() -> None:
    world, _ = _records()
    state, params = world.state, world.params
    rng = np.random.default_rng(3)
    for _ in range(50):
        before = state[0]["ee"].copy()
        twist = rng.normal(size=6) * [0.1, 0.1, 0.1, 0.5, 0.5, 0.5]
        sk.move(state, params, twist)
        after = state[0]["ee"]
        turn = quat_exp(0.5 * 0.01 * twist[3:])
        np.testing.assert_allclose(after[3:], quat_multiply(turn, before[3:]), atol=1e-12)
        np.testing.assert_allclose(after[:3], before[:3] + 0.01 * twist[:3], atol=1e-12)
    # pushed outwards the hand stays on the sphere of the reach about the shoulder
    shoulder = np.array([0.0, 0.0, D1])
    for _ in range(300):
        sk.move(state, params, np.array([0.5, 0.2, 0.1, 0.0, 0.0, 0.0]))
    ee = state[0]["ee"][:3]
    assert np.linalg.norm(ee - shoulder) == pytest.approx(REACH, abs=1e-12)
    # and down, it stops 1 cm above the table
    for _ in range(300):
        sk.move(state, params, np.array([0.0, 0.0, -0.5, 0.0, 0.0, 0.0]))
    assert state[0]["ee"][2] == pytest.approx(0.01, abs=1e-12)


def test_a_held_bottle_keeps_its_pose_in_the_hand() -> None:
    world, _ = _records()
    state, params = world.state, world.params
    s = state[0]
    s["ee"] = _pose7([0.5, 0.1, 0.15], [0.5, 0.5, 0.5, 0.5])
    s["bottle"] = _pose7([0.52, 0.12, 0.0], quat_exp([0, 0, 0.3]))
    sk.attach(state)
    hand = Pose(s["ee"][:3], s["ee"][3:])
    rel = Pose(s["bottle"][:3], s["bottle"][3:]).relative_to(hand).as_array()
    rng = np.random.default_rng(4)
    for _ in range(400):
        twist = np.concatenate([rng.normal(size=3) * 0.05 + [0, 0, 0.02], rng.normal(size=3)])
        sk.move(state, params, twist)
        hand = Pose(s["ee"][:3], s["ee"][3:])
        now = Pose(s["bottle"][:3], s["bottle"][3:]).relative_to(hand).as_array()
        np.testing.assert_allclose(now[:3], rel[:3], atol=1e-12)
        assert min(np.abs(now[3:] - rel[3:]).max(), np.abs(now[3:] + rel[3:]).max()) < 1e-12
    # pushed into the table, hand and bottle are lifted until the bottle stands on it
    for _ in range(100):
        sk.move(state, params, np.array([0.0, 0.0, -0.5, 0.0, 0.0, 0.0]))
    assert s["bottle"][2] == 0.0
    hand = Pose(s["ee"][:3], s["ee"][3:])
    now = Pose(s["bottle"][:3], s["bottle"][3:]).relative_to(hand).as_array()
    np.testing.assert_allclose(now[:3], rel[:3], atol=1e-12)


@pytest.mark.parametrize("margin, upright", [(-1e-6, True), (1e-6, False)])
def test_release_stands_or_topples_at_the_toppling_angle(margin: float, upright: bool) -> None:
    world, _ = _records()
    state, params = world.state, world.params
    layout = world.layout
    angle = toppling_angle(layout.bottle) + margin
    assert params[0]["topple"] == pytest.approx(math.atan2(0.033, 0.1))
    yaw = 0.7
    q = quat_multiply(quat_exp([0, 0, yaw / 2]), quat_exp([angle / 2, 0, 0]))
    state[0]["bottle"] = _pose7([0.4, -0.1, 0.08], q)
    state[0]["holding"] = True
    sk.release(state, params)
    bottle = state[0]["bottle"]
    assert not state[0]["holding"]
    assert bottle[:2] == pytest.approx([0.4, -0.1])
    if upright:
        # standing on the table, turned about the vertical as it was
        assert bottle[2] == 0.0 and tk.tilt(tuple(bottle[3:])) == pytest.approx(0.0, abs=1e-12)
        heading = quat_rotate(bottle[3:], [1.0, 0.0, 0.0])
    else:
        # lying on its side, its axis along the old heading
        assert bottle[2] == layout.bottle.radius
        assert tk.tilt(tuple(bottle[3:])) == pytest.approx(np.pi / 2, abs=1e-12)
        heading = quat_rotate(bottle[3:], [0.0, 0.0, 1.0])
    assert math.atan2(heading[1], heading[0]) == pytest.approx(yaw, abs=1e-12)


def test_gripper_moves_at_the_commanded_speed_and_stops_at_the_bottle() -> None:
    world, _ = _records()
    gripper, params = world.gripper.state, world.gripper.params
    p = params[0]
    speed = (p["max_opening"] - p["min_opening"]) / p["closing_time"]
    start = gripper[0]["opening"]
    assert not sk.gripper_step(gripper, params, 0.5, 0.01, math.nan)
    assert gripper[0]["opening"] == pytest.approx(start - 0.5 * speed * 0.01, abs=1e-15)
    stop = gripper[0]["opening"] - 0.002
    blocked = [sk.gripper_step(gripper, params, 1.0, 0.01, stop) for _ in range(10)]
    assert blocked[-1] and gripper[0]["opening"] == stop
    # opening is never blocked, and ends fully open
    for _ in range(200):
        assert not sk.gripper_step(gripper, params, -1.0, 0.01, stop)
    assert gripper[0]["opening"] == p["max_opening"]


def test_bad_commands_change_nothing() -> None:
    _, records = _records()
    before = [r.copy() for r in records]
    bad = np.zeros(6)
    bad[2] = np.nan
    assert sk.kinematic_step(*records, bad, 0.0) == sk.BAD_TWIST
    assert sk.kinematic_step(*records, np.zeros(6), 1.5) == sk.BAD_GRIPPER
    assert sk.kinematic_step(*records, np.zeros(6), math.inf) == sk.BAD_GRIPPER
    # finite, but too large to move by: its squares overflow
    assert sk.kinematic_step(*records, np.full(6, 1e200), 0.0) == sk.BAD_TWIST
    for a, b in zip(before, records, strict=True):
        assert a.tobytes() == b.tobytes()
    with pytest.raises(InvalidInputError, match="finite sum"):
        KinematicWorld().step(np.full(6, 1e200))


_REPLAY = """
import sys
import numpy as np
from lfdassist.sim import KinematicWorld
from lfdassist.sim import kernels as sk

commands = np.load(sys.argv[1])
world = KinematicWorld()
records = (world.state, world.params, world.gripper.state, world.gripper.params,
           world.task.state, world.task.params)
rows = []
for command in commands:
    assert sk.kinematic_step(*records, command[:6].copy(), float(command[6])) == sk.STEP_OK
    s, g, t = world.state[0], world.gripper.state[0], world.task.state[0]
    rows.append(np.concatenate([[s["t"]], s["ee"], s["bottle"], s["held"], [s["holding"]],
        [g["opening"], t["grasped"], t["subtask"]], t["done"], t["liquid"], [t["stream"]]]))
np.save(sys.argv[2], np.array(rows))
"""


@pytest.mark.slow
def test_kinematic_step_is_the_same_without_the_compiler(tmp_path: Path) -> None:
    # the commands of a scripted run through grasp, pour and release
    world = KinematicWorld()
    obs = world.reset()
    operator = ScriptedOperator(world.layout)
    commands = []
    while not obs.success and len(commands) < 3000:
        twist, gripper = operator.act(obs)
        commands.append([*twist, gripper])
        obs = world.step(twist, gripper)
    assert obs.success
    np.save(tmp_path / "commands.npy", np.array(commands))
    results = {}
    for jit in ("0", "1"):
        env = dict(os.environ, NUMBA_DISABLE_JIT=jit)
        out = tmp_path / f"states{jit}.npy"
        args = [sys.executable, "-c", _REPLAY, str(tmp_path / "commands.npy"), str(out)]
        proc = subprocess.run(args, env=env, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr
        results[jit] = np.load(out)
    compiled, python = results["0"], results["1"]
    assert compiled.shape == python.shape == (len(commands), 35)
    np.testing.assert_allclose(python, compiled, rtol=0, atol=1e-12)
    # the replay is the run itself: all three subtasks done, over 200 ml in the bowl
    assert compiled[-1, 26:29].tolist() == [1, 1, 1] and compiled[-1, 31] > 200.0
