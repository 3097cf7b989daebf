"""The closed loop's package: its one step log, its registry, and the teleop loop on it.

The step log's table is the only statement of the columns: the compiled slots, the study's
record and the teleop loop's record come from it. The teleop loop runs the same step body
as ``run_episode``: replayed on a scripted device, it drives the world through the same
states with the same commands.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from lfdassist.assist import DMPController, make_controller
from lfdassist.command import CommandScale
from lfdassist.errors import InvalidInputError
from lfdassist.loop import (
    COLUMNS,
    LOG_COLUMNS,
    REGISTRY,
    TELEOP_COLUMNS,
    ControllerSlot,
    _log,
    compiled_kind,
    run_episode,
)
from lfdassist.sim import DT, make_world
from lfdassist.study._trial import load_skills
from lfdassist.tasks import paper_layout
from lfdassist.teleop import InputState, TeleopLoop
from lfdassist.users import SimulatedUser, UserAction, population

SCALE = CommandScale()


def test_the_compiled_slots_come_from_the_table() -> None:
    floats = [c.name for c in COLUMNS if c.buffer == "f"]
    assert len(floats) == _log.N_LOG
    assert floats[_log.L_POSE : _log.L_POSE + 7] == ["x", "y", "z", "qx", "qy", "qz", "qw"]
    assert floats[_log.L_EXEC] == "exec_vx" and floats[_log.L_ALPHA] == "alpha"
    assert floats[_log.L_BELIEF : _log.L_BELIEF + 6] == [f"p_{n}" for n in _log.GOAL_NAMES]
    # Every column in a record; the teleop record shares the study's step columns.
    assert set(LOG_COLUMNS) | set(TELEOP_COLUMNS) == {c.name for c in COLUMNS}
    shared = [n for n in LOG_COLUMNS if n in TELEOP_COLUMNS]
    assert {"t", "x", "cmd_vx", "assist_vx", "exec_vx", "alpha", "goal", "mode"} <= set(shared)


def test_a_row_holds_what_it_was_given() -> None:
    """write_row into the buffers, log_frame out: each column is its value, by name."""
    LF, LI = np.zeros((2, _log.N_LOG)), np.zeros((2, _log.N_LOG_INT), dtype=np.int64)
    step = np.zeros(1, _log.STEP)
    step[0]["t"], step[0]["ee"], step[0]["subtask"], step[0]["action"] = 1.5, np.arange(7), 1, 2
    step[0]["target"] = np.nan
    from lfdassist.joystick.kernels import JOYSTICK_STATE

    joystick = np.zeros(1, JOYSTICK_STATE)
    joystick[0]["mode"], joystick[0]["gripper"] = 2, -0.5
    u, top_a, executed = np.full(6, 0.5), np.full(6, 0.25), np.full(6, 0.125)
    shown = np.array([0.7, 0.3])
    axes = np.array([0.6, 0.8, 0.0])
    _log.write_row(
        LF, LI, 0, step, joystick, axes, u, top_a, executed, shown, 0.4, 1, True, 0.2, 0.4
    )
    subtasks = {1: _log.Subtask("pour", "bowl", ("bowl", "cup"))}
    frame = _log.log_frame(LF[:1], LI[:1], subtasks, "episode", ["a", "b", "c"])
    row = frame.iloc[0]
    assert list(frame.columns) == LOG_COLUMNS
    assert row["t"] == 1.5 and row["qw"] == 6.0 and row["gripper_cmd"] == -0.5
    assert row["vx"] == pytest.approx(0.1) and row["wx"] == pytest.approx(0.2)
    assert row["deflection"] == pytest.approx(1.0)
    assert (row["cmd_vy"], row["assist_vy"], row["exec_vy"], row["alpha"]) == (
        0.5,
        0.25,
        0.125,
        0.4,
    )
    assert row["goal"] == "cup" and row["intended"] == "bowl" and row["state"] == "c"
    assert row["p_bowl"] == 0.7 and row["p_cup"] == 0.3 and np.isnan(row["p_bottle"])
    assert row["mode"] == 2 and bool(row["restart"])


def test_the_registry_runs_what_it_can_and_python_the_rest() -> None:
    skills = load_skills(None)
    assert [e.name for e in REGISTRY] == ["direct", "dmp", "hindsight"]
    assert compiled_kind(make_controller("dmp", skills["reach"])) is not None
    # A controller with a goal predictor, a replaced step: no entry runs them.
    assert compiled_kind(make_controller("distance")) is None
    odd = make_controller("direct")
    odd.step = odd.step  # type: ignore[method-assign]
    assert compiled_kind(odd) is None
    slot = ControllerSlot()
    layout = paper_layout()
    world = make_world("kinematic", layout)
    obs = world.reset(layout)
    dmp = make_controller("dmp", skills["reach"])
    assert isinstance(dmp, DMPController)
    slot.take(dmp, obs.candidates, obs.ee_pose)
    # The slot holds the controller's own arrays: the kernels step them.
    assert slot.bundles.dmp.state is dmp.kernel_arrays().state
    slot.take(dmp, obs.candidates, obs.ee_pose, kernels="never")
    assert slot.kind == 0


class _Recording:
    """An operator that records what it does (to replay it on a device)."""

    def __init__(self, user: SimulatedUser) -> None:
        self.user = user
        self.actions: list[UserAction] = []

    def start(self, plan, pose, t):  # type: ignore[no-untyped-def]
        self.user.start(plan, pose, t)

    def act(self, t, pose, gripper, mode, dt):  # type: ignore[no-untyped-def]
        action = self.user.act(t, pose, gripper, mode, dt)
        self.actions.append(action)
        return action


class _Replay:
    """A device that plays back recorded actions, then reports not alive."""

    def __init__(self, actions: list[UserAction]) -> None:
        self.actions = list(actions)
        self.count = 0

    def poll(self) -> InputState:
        if self.count >= len(self.actions):
            return InputState(np.zeros(3), False, False, False)
        action = self.actions[self.count]
        self.count += 1
        return InputState(np.asarray(action.axes, dtype=float), bool(action.button), False, True)

    def close(self) -> None:
        pass


@pytest.mark.slow
@pytest.mark.parametrize("method", ["dmp", "hindsight", "direct"])
def test_the_teleop_loop_replays_run_episode(method: str) -> None:
    """The operator's readings of a run_episode trial, replayed on a device in the teleop
    loop: the same poses, commands, predictions and modes, step for step."""
    skills = load_skills(None)
    layout = paper_layout()
    world = make_world("kinematic", layout)
    world.reset(layout)
    operator = _Recording(SimulatedUser(population("demo-like", 3, seed=0)[1], seed=5))

    def controller_for(subtask: str):  # type: ignore[no-untyped-def]
        return make_controller(method, skills[subtask], None, SCALE)

    episode = run_episode(world, layout, operator, controller_for, 30.0, SCALE)
    reference = episode.log
    assert len(reference) > 1000 and reference["switched"].any()
    teleop_world = make_world("kinematic", layout)
    teleop_world.reset(layout)
    loop = TeleopLoop(
        teleop_world,
        _Replay(operator.actions),
        controller_for,
        SCALE,
        clock=lambda: 0.0,
        dead_zone=0.0,
    )
    # run_episode's first world step is a zero one: the teleop loop starts a step earlier.
    loop.run(duration=len(reference) * DT, realtime=False, until_success=False)
    log = loop.log
    assert len(log) == len(reference)
    assert not log["stopped"].any()
    shared = [c for c in LOG_COLUMNS if c in log.columns and c != "t"]
    pd.testing.assert_frame_equal(
        log[shared].reset_index(drop=True), reference[shared], check_exact=True
    )
    np.testing.assert_allclose(log["t"] + DT, reference["t"], rtol=0, atol=1e-9)


class _Failing:
    """Direct control whose command turns NaN after ``after`` steps."""

    def __init__(self, after: int) -> None:
        self.inner = make_controller("direct")
        self.after = after
        self.steps = 0

    def reset(self, goals, pose):  # type: ignore[no-untyped-def]
        self.inner.reset(goals, pose)

    def step(self, pose, command, dt):  # type: ignore[no-untyped-def]
        out = self.inner.step(pose, command, dt)
        self.steps += 1
        if self.steps > self.after:
            out.executed[1] = np.nan
        return out


class _Pushing:
    """A device that pushes the handle forward, always alive."""

    def poll(self) -> InputState:
        return InputState(np.array([0.0, 0.8, 0.0]), False, False, True)

    def close(self) -> None:
        pass


def test_a_non_finite_command_never_reaches_the_world_in_any_driver() -> None:
    """The step body refuses it: run_episode and the teleop loop raise, the world unmoved."""
    layout = paper_layout()
    world = make_world("kinematic", layout)
    world.reset(layout)
    user = SimulatedUser(population("demo-like", 1, seed=0)[0], seed=0)
    steps: list[float] = []
    real_step = world.step

    def counting(twist, command=0.0):  # type: ignore[no-untyped-def]
        if twist is not None:
            assert np.all(np.isfinite(twist))
        steps.append(world.state[0]["t"])
        return real_step(twist, command)

    world.step = counting  # type: ignore[method-assign]
    with pytest.raises(InvalidInputError, match="executed command: not finite"):
        run_episode(world, layout, user, lambda s: _Failing(30), 10.0, SCALE)
    # The zero step, then 30 steps with a command: the 31st never reached the world.
    assert len(steps) == 31
    teleop_world = make_world("kinematic", layout)
    loop = TeleopLoop(teleop_world, _Pushing(), lambda s: _Failing(5), SCALE, clock=lambda: 0.0)
    for _ in range(5):
        loop.step()
    before = teleop_world.state.copy()
    with pytest.raises(InvalidInputError, match="executed command: not finite"):
        loop.step()
    assert teleop_world.state.tobytes() == before.tobytes()
    assert len(loop.log) == 5
