"""The teleop safety stop: latency from the last report, faulty devices, the command's errors.

The latency tests measure when the first zero command reaches the world after the last
report of the input, over 24 runs each, in simulated time (the loop's clock is the world's
time) and in real time (the loop's own ``run`` at 100 Hz, stamped with
:func:`time.monotonic`). Asserting that latency is the behaviour the safety rule promises,
not a benchmark: the loop's deadline logic (the step that stops the arm is brought forward
to the deadline less one period) is what keeps it, so a loaded machine only has to wake a
sleeping thread within 10 ms.
"""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lfdassist.assist import make_controller
from lfdassist.sim import DT, Observation, make_world
from lfdassist.skills import shipped_skills
from lfdassist.teleop import STALE_AFTER, STOP_LEAD, InputDeviceError, InputState, TeleopLoop

SKILLS = shipped_skills()
PUSH = InputState(np.array([0.0, 0.7, 0.0]), False, False, True)


def controllers(method: str = "direct") -> Callable[[str], object]:
    return lambda name: make_controller(method, SKILLS[name])


class StampedDevice:
    """A device fed from elsewhere: ``last_input`` is the clock time of its last report."""

    def __init__(self) -> None:
        self.state = PUSH
        self.last_input: float | None = None
        self.closed = False

    def poll(self) -> InputState:
        return self.state

    def close(self) -> None:
        self.closed = True


class ScriptedDevice:
    """A device whose ``poll`` runs the test's function (returns anything, raises, blocks)."""

    def __init__(self, poll: Callable[[], Any]) -> None:
        self._poll = poll

    def poll(self) -> Any:
        return self._poll()

    def close(self) -> None:
        pass


class SimClock:
    """The simulated time of a loop, plus an offset a test may add (a poll that blocks)."""

    def __init__(self) -> None:
        self.loop: TeleopLoop | None = None
        self.offset = 0.0

    def __call__(self) -> float:
        return (0.0 if self.loop is None else self.loop.count * DT) + self.offset


class RecordingWorld:
    """A world that stamps every command it receives with ``clock`` (zero = ``None``)."""

    def __init__(self, world: Any, clock: Callable[[], float]) -> None:
        self._world = world
        self._clock = clock
        self.commands: list[tuple[float, bool]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self._world, name)

    def reset(self) -> Observation:
        self.commands.clear()
        return self._world.reset()  # type: ignore[no-any-return]

    def step(self, twist: Any = None, gripper: float = 0.0) -> Observation:
        self.commands.append((self._clock(), twist is None))
        return self._world.step(twist, gripper)  # type: ignore[no-any-return]


def sim_loop(device: object) -> tuple[TeleopLoop, SimClock, RecordingWorld]:
    clock = SimClock()
    world = RecordingWorld(make_world("kinematic"), clock)
    loop = TeleopLoop(world, device, controllers(), clock=clock)  # type: ignore[arg-type]
    clock.loop = loop
    return loop, clock, world


def first_stop_after(commands: list[tuple[float, bool]], last_report: float) -> float:
    """Time from ``last_report`` to the first zero command at or after it, s."""
    stops = [t for t, zero in commands if zero and t >= last_report]
    assert stops, "the arm was never stopped"
    return stops[0] - last_report


# -- latency -----------------------------------------------------------------------------------


def test_stale_input_stops_within_100_ms_in_simulated_time() -> None:
    rng = np.random.default_rng(14)
    latencies = []
    for run in range(24):
        device = StampedDevice()
        loop, clock, world = sim_loop(device)
        reports = 5 + run
        for _ in range(reports):
            # The report arrived at some moment of the last period.
            device.last_input = clock() - float(rng.uniform(0.0, DT))
            assert not loop.step().stopped
        last = device.last_input
        assert last is not None
        for _ in range(int(2 * STALE_AFTER / DT)):
            loop.step()
        # The arm moves while its command ends by the deadline, and is stopped from then on.
        assert all(zero == (t + DT > last + STALE_AFTER + 1e-9) for t, zero in world.commands)
        latencies.append(first_stop_after(world.commands, last))
    lat = np.array(latencies)
    assert lat.max() <= STALE_AFTER + 1e-9
    # Not stopped early either: the last step whose command would outlast the deadline.
    assert lat.min() >= STALE_AFTER - DT - 1e-9


def test_a_report_exactly_100_ms_old_stops_the_arm() -> None:
    device = StampedDevice()
    loop, _, world = sim_loop(device)
    device.last_input = 0.0
    steps = [loop.step() for _ in range(12)]
    stopped = [s.stopped for s in steps]
    assert stopped == [False] * 10 + [True] * 2  # steps at 0.00 .. 0.09 s move, 0.10 s stops
    assert steps[10].fault == "stale" and world.commands[10] == (pytest.approx(0.1), True)


class Feeder(threading.Thread):
    """Reports to a device from another thread every 1-4 ms for ``span`` s, then goes silent."""

    def __init__(self, device: StampedDevice, span: float, seed: int) -> None:
        super().__init__(daemon=True)
        self.device = device
        self.span = span
        self.rng = np.random.default_rng(seed)
        self.last: float | None = None

    def run(self) -> None:
        end = time.monotonic() + self.span
        while True:
            now = time.monotonic()
            if now >= end:
                return
            self.device.last_input = now
            self.last = now
            time.sleep(float(self.rng.uniform(0.001, 0.004)))


@pytest.mark.realtime
def test_stale_input_stops_within_100_ms_in_real_time() -> None:
    latencies = []
    disturbed = []  # runs in which the machine woke a step more than STOP_LEAD late
    moved = []
    run = 0
    while len(latencies) < 24 and run < 100:
        device = StampedDevice()
        world = RecordingWorld(make_world("kinematic"), time.monotonic)
        loop = TeleopLoop(world, device, controllers())  # type: ignore[arg-type]
        device.last_input = time.monotonic()
        feeder = Feeder(device, span=0.05 + 0.005 * (run % 24), seed=run)
        feeder.start()
        loop.run(duration=0.1 + 0.005 * (run % 24) + 2 * STALE_AFTER, realtime=True)
        feeder.join()
        run += 1
        assert feeder.last is not None
        latency = first_stop_after(world.commands, feeder.last)
        if loop.late_wakeups:
            # A run in which the machine woke a step late is left out: its latency holds
            # the machine's delay, which the loop cannot bound (the feeder thread and the
            # loop share the interpreter too).
            disturbed.append(latency)
            continue
        moved.append(sum(1 for t, zero in world.commands if not zero and t <= feeder.last))
        latencies.append(latency)
    assert len(latencies) >= 20, f"{len(disturbed)} of {run} runs disturbed by the machine"
    lat = np.array(latencies)
    assert min(moved) >= 3  # the arm moved while the reports came
    assert lat.max() <= STALE_AFTER
    assert lat.min() >= STALE_AFTER - STOP_LEAD  # stopped by the stale rule, not by chance


# -- faulty devices -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("reading", "fault"),
    [
        (None, "poll() returned None"),
        (InputState(np.zeros(2), False, False, True), "axes of shape (2,), expected (3,)"),
        (InputState(np.zeros((3, 1)), False, False, True), "axes of shape (3, 1)"),
        (InputState(["a", "b", "c"], False, False, True), "are not numbers"),  # type: ignore[arg-type]
        ("junk", "expected an InputState"),
        (42, "expected an InputState"),
    ],
)
def test_a_malformed_reading_stops_the_arm_and_is_reported(reading: object, fault: str) -> None:
    current: list[object] = [PUSH]
    loop, _, world = sim_loop(ScriptedDevice(lambda: current[0]))
    assert not loop.step().stopped
    current[0] = reading
    step = loop.step()  # does not raise
    assert step.stopped and step.fault is not None and fault in step.fault
    assert step.fault.startswith("malformed reading")
    assert world.commands[-1][1] and np.allclose(step.obs.ee_velocity, 0.0, atol=1e-9)
    assert loop.faults == 1 and loop.last_fault == step.fault
    current[0] = PUSH
    assert not loop.step().stopped  # a good reading moves the arm again


@pytest.mark.parametrize(
    ("stamp", "fault"),
    [
        (float("inf"), "not finite"),
        (float("nan"), "not finite"),
        ("soon", "not a number"),
        (5.0, "in the future"),
        (1e9, "in the future"),
    ],
)
def test_a_time_stamp_of_inf_or_from_the_future_is_stale(stamp: object, fault: str) -> None:
    device = StampedDevice()
    loop, clock, _ = sim_loop(device)
    device.last_input = clock()
    assert not loop.step().stopped
    device.last_input = stamp  # type: ignore[assignment]
    for _ in range(3):
        step = loop.step()
        assert step.stopped and step.fault is not None and fault in step.fault
    device.last_input = clock()
    assert not loop.step().stopped


def test_a_poll_that_blocks_for_the_stale_limit_is_stale() -> None:
    clock_box: list[SimClock] = []
    block = [0.0]

    def poll() -> InputState:
        clock_box[0].offset += block[0]  # the simulated time that passes inside poll()
        return PUSH

    loop, clock, _ = sim_loop(ScriptedDevice(poll))
    clock_box.append(clock)
    assert not loop.step().stopped
    block[0] = 0.05
    assert not loop.step().stopped
    block[0] = STALE_AFTER
    step = loop.step()
    assert step.stopped and step.fault == "stale"
    block[0] = 0.0
    assert not loop.step().stopped


def test_a_poll_that_blocks_in_real_time_is_stale() -> None:
    def poll() -> InputState:
        time.sleep(STALE_AFTER + 0.02)
        return PUSH

    world = RecordingWorld(make_world("kinematic"), time.monotonic)
    loop = TeleopLoop(world, ScriptedDevice(poll), controllers())  # type: ignore[arg-type]
    steps = [loop.step() for _ in range(3)]
    assert all(s.stopped and s.fault == "stale" for s in steps)
    assert all(zero for _, zero in world.commands)


def test_a_poll_that_raises_stops_the_arm_and_names_the_error() -> None:
    def poll() -> InputState:
        raise OSError("device gone")

    loop, _, _ = sim_loop(ScriptedDevice(poll))
    step = loop.step()
    assert step.stopped and step.fault == "poll raised OSError: device gone"


# -- the command -------------------------------------------------------------------------------


@pytest.fixture
def virtual() -> Iterator[object]:
    pytest.importorskip("pygame")
    from lfdassist.teleop import VirtualJoystick

    try:
        stick = VirtualJoystick()
    except InputDeviceError as exc:  # pragma: no cover - an SDL without the virtual API
        pytest.skip(str(exc))
    yield stick
    stick.detach()


class BoomError(RuntimeError):
    pass


def test_teleop_command_stops_the_arm_and_exits_with_one_line_on_any_error(
    virtual: object,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    import lfdassist.assist as assist
    from lfdassist.cli import main
    from lfdassist.teleop._loop import TeleopLoop as Loop

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    real_make = assist.make_controller
    steps = [0]

    def failing_controller(method: str, skill: object, *args: object) -> object:
        controller = real_make(method, skill, *args)  # type: ignore[arg-type]
        real_step = controller.step

        def step(*a: object, **k: object) -> object:
            steps[0] += 1
            if steps[0] == 5:
                raise BoomError("controller failed\non two lines")
            return real_step(*a, **k)  # type: ignore[arg-type]

        controller.step = step  # type: ignore[method-assign]
        return controller

    stops: list[float] = []
    real_stop = Loop.stop

    def stop(self: TeleopLoop) -> Observation:
        obs = real_stop(self)
        stops.append(obs.t)
        return obs

    monkeypatch.setattr(assist, "make_controller", failing_controller)
    monkeypatch.setattr(Loop, "stop", stop)
    virtual.set_axis(1, -0.5)  # type: ignore[attr-defined]
    code = main(
        ["teleop", "--method", "direct", "--input", "gamepad", "--backend", "kinematic"]
        + ["--duration", "1", "--record", str(tmp_path / "demos")]
    )
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if "error" in line.lower()]
    assert code == 2
    assert errors == [
        "lfdassist: error: teleop: stopped the arm after an error at t = 0.04 s: "
        "BoomError: controller failed on two lines"
    ]
    assert "Traceback" not in err
    assert stops == [pytest.approx(0.05)]  # one zero command published after the failure
    assert not (tmp_path / "demos").exists()
