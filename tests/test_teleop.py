"""Live teleoperation without hardware: a virtual SDL joystick, a pseudo-terminal, fakes.

No test has a wall-clock bound: the loop is stepped with ``step()`` and its staleness
clock is the simulated time.
"""

from __future__ import annotations

import contextlib
import os
import pty
import signal
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from lfdassist.assist import make_controller
from lfdassist.dmp import Skill, fit_skill
from lfdassist.joystick import JoystickMode
from lfdassist.sim import DT, Observation, make_world
from lfdassist.skills import shipped_skills
from lfdassist.spatial import quat_conjugate, quat_log, quat_multiply
from lfdassist.tasks import TaskTolerances, grasp_fits, grasp_pose, pregrasp_pose
from lfdassist.teleop import (
    InputDeviceError,
    InputState,
    KeyboardInput,
    StatusLine,
    TeleopLoop,
    TeleopStep,
    apply_dead_zone,
    status_text,
)

pygame = pytest.importorskip("pygame")

SKILLS = shipped_skills()


def controllers(method: str) -> Callable[[str], object]:
    return lambda name: make_controller(method, SKILLS[name])


class FakeDevice:
    """An input device whose state the test sets."""

    def __init__(self) -> None:
        self.state = InputState(np.zeros(3), False, False, True)
        self.closed = False

    def poll(self) -> InputState:
        return self.state

    def close(self) -> None:
        self.closed = True


class SimClock:
    """The simulated time of a loop (set after the loop exists)."""

    def __init__(self) -> None:
        self.loop: TeleopLoop | None = None
        self.offset = 0.0

    def __call__(self) -> float:
        return (0.0 if self.loop is None else self.loop.count * DT) + self.offset


def make_loop(device: object, method: str = "direct", backend: str = "kinematic") -> TeleopLoop:
    clock = SimClock()
    loop = TeleopLoop(make_world(backend), device, controllers(method), clock=clock)  # type: ignore[arg-type]
    clock.loop = loop
    return loop


# -- the scripted operator: a P-law on the grasp pose, through the joystick's modes ---------


def _push(command: np.ndarray, floor: float = 0.15) -> np.ndarray:
    """Clip to [-1, 1] and lift the largest axis out of the dead zone."""
    c = np.clip(command, -1.0, 1.0)
    top = float(np.max(np.abs(c)))
    if 0.0 < top < floor:
        c = c * floor / top
    return c


def reach_and_grasp(
    loop: TeleopLoop, rotate: bool = True, limit: int = 4000
) -> Iterator[tuple[np.ndarray, bool]]:
    """Yield ``(axes, mode button)`` per step, reading ``loop.obs``: grasp the bottle.

    Closed loop: rotate (ROTATION mode) while the hand's orientation is off by more than
    0.05 rad, else translate (TRANSLATION mode) to the pre-grasp and then the grasp pose,
    else close the fingers (GRIPPER mode); switching modes with the button as needed.
    With ``rotate=False`` (for the assisted methods, whose assistance turns the hand) the
    operator only translates straight to the grasp pose, and closes once the grasp fits.
    """
    layout = loop.world.layout
    grasp = grasp_pose(layout, loop.obs.objects["bottle"].position[:2])
    above = pregrasp_pose(grasp)
    near = False
    released = True
    for _ in range(limit):
        obs = loop.obs
        if obs.done[0]:
            return
        pose = obs.ee_pose
        rot = 2.0 * quat_log(quat_multiply(grasp.quaternion, quat_conjugate(pose.quaternion)))
        near = near or not rotate or np.linalg.norm(above.position - pose.position) < 0.01
        target = grasp if near else above
        err = target.position - pose.position
        fits = grasp_fits(pose, obs.objects["bottle"], layout.bottle, TaskTolerances())
        close = fits and (not rotate or np.linalg.norm(err) < 0.01)
        if close or (fits and loop.mode is JoystickMode.GRIPPER):
            want, axes = JoystickMode.GRIPPER, np.array([0.0, 0.0, 1.0])
        elif rotate and np.linalg.norm(rot) > (0.05 if loop.mode is JoystickMode.ROTATION else 0.1):
            want, axes = JoystickMode.ROTATION, _push(2.5 * rot)
        elif np.linalg.norm(err) > (0.003 if loop.mode is JoystickMode.TRANSLATION else 0.006):
            want, axes = JoystickMode.TRANSLATION, _push(8.0 * err)
        else:
            want, axes = JoystickMode.GRIPPER, np.array([0.0, 0.0, 1.0])
        if loop.mode is not want:
            yield np.zeros(3), released
            released = not released
            continue
        released = True
        yield axes, False


# -- the virtual SDL joystick -----------------------------------------------------------------


@pytest.fixture
def virtual() -> Iterator[object]:
    from lfdassist.teleop import VirtualJoystick

    try:
        stick = VirtualJoystick()
    except InputDeviceError as exc:  # pragma: no cover - an SDL without the virtual API
        pytest.skip(str(exc))
    yield stick
    stick.detach()


def set_stick(stick: object, axes: np.ndarray, button: bool) -> None:
    # GamepadInput's default mapping: axes 0, 1 (inverted: SDL y grows downwards), 2.
    stick.set_axis(0, axes[0])  # type: ignore[attr-defined]
    stick.set_axis(1, -axes[1])  # type: ignore[attr-defined]
    stick.set_axis(2, axes[2])  # type: ignore[attr-defined]
    stick.set_button(0, button)  # type: ignore[attr-defined]


def gamepad_for(stick: object) -> object:
    from lfdassist.teleop import GamepadInput

    return GamepadInput(index=stick.index)  # type: ignore[attr-defined]


def test_gamepad_reads_the_virtual_stick_with_dead_zone(virtual: object) -> None:
    pad = gamepad_for(virtual)
    set_stick(virtual, np.array([0.5, 0.05, -0.3]), True)
    state = pad.poll()  # type: ignore[attr-defined]
    assert state.alive and state.button_mode and not state.button_reset
    np.testing.assert_allclose(state.axes, [0.5, 0.0, -0.3], atol=1e-3)


@pytest.mark.parametrize("method", ["direct", "dmp", "hindsight"])
def test_virtual_gamepad_reach_and_grasp(virtual: object, method: str) -> None:
    loop = make_loop(gamepad_for(virtual), method)
    for axes, button in reach_and_grasp(loop, rotate=method == "direct"):
        set_stick(virtual, axes, button)
        step = loop.step()
        assert not step.stopped
        if loop.obs.done[0]:
            break
    assert loop.obs.done[0], f"{method}: bottle not grasped by t = {loop.obs.t:.2f} s"
    assert loop.obs.grasped
    # The world moved on: the controller was reset with the pour candidates.
    loop.step()
    assert loop.obs.subtask.name == "pour"
    assert {g.name for g in loop.obs.candidates} == {"cup", "bowl"}


@pytest.mark.parametrize("backend", ["kinematic", "mujoco"])
def test_unplugging_the_virtual_gamepad_stops_the_arm(virtual: object, backend: str) -> None:
    loop = make_loop(gamepad_for(virtual), "direct", backend=backend)
    set_stick(virtual, np.array([0.8, 0.0, 0.0]), False)
    for _ in range(50):
        step = loop.step()
    assert step.obs.ee_velocity[0] > 0.1  # moving at ~0.16 m/s along x
    virtual.detach()  # type: ignore[attr-defined]
    speeds = []
    for _ in range(10):
        step = loop.step()
        assert step.stopped and step.output is None
        speeds.append(float(np.linalg.norm(step.obs.ee_velocity)))
    if backend == "kinematic":
        assert max(speeds) < 1e-9
    else:
        # The MuJoCo arm brakes within ~70 ms; what is left is the settling of the joints
        # under physics, about 1 mm/s (from 115 mm/s before the unplugging).
        assert max(speeds[7:]) < 2e-3, [round(v, 5) for v in speeds]
    assert "STOPPED" in status_text(step)


# -- the safety rule with a fake device -----------------------------------------------------


def test_not_alive_and_stale_input_stop_the_arm() -> None:
    device = FakeDevice()
    loop = make_loop(device)
    device.state = InputState(np.array([0.0, 0.7, 0.0]), False, False, True)
    step = loop.step()
    assert not step.stopped and step.obs.ee_velocity[1] > 0.1
    device.state = InputState(np.array([0.0, 0.7, 0.0]), False, False, False)
    step = loop.step()
    assert step.stopped and np.allclose(step.obs.ee_velocity, 0.0, atol=1e-9)
    device.state = InputState(np.array([0.0, 0.7, 0.0]), False, False, True)
    assert not loop.step().stopped
    # A device that stamps its reports: the last one is 90 ms old -> still fine; 100 ms stops.
    now = loop.count * DT
    device.last_input = now - 0.09  # type: ignore[attr-defined]
    assert not loop.step().stopped
    device.last_input = now - 0.09  # type: ignore[attr-defined]
    step = loop.step()
    assert step.stopped and np.allclose(step.obs.ee_velocity, 0.0, atol=1e-9)
    del device.last_input  # type: ignore[attr-defined]
    assert not loop.step().stopped

    def broken() -> InputState:
        raise OSError("gone")

    device.poll = broken  # type: ignore[method-assign]
    assert loop.step().stopped


class _Counting:
    """A live view that counts the steps it was shown; the signal comes from another."""

    def __init__(self, signal_at: int | None = None) -> None:
        self.seen = 0
        self.signal_at = signal_at

    def update(self, step: object, count: int) -> None:
        self.seen += 1
        if count == self.signal_at:
            os.kill(os.getpid(), signal.SIGTERM)

    def close(self) -> None:
        pass


def test_sigterm_during_a_step_ends_the_robot_loop_after_that_step() -> None:
    # A signal that lands while a step shows itself (after the world published its twist,
    # before the bag has recorded it) must not cut that step: every view sees every step,
    # and the loop's count and log agree with them. Raising KeyboardInterrupt from the
    # handler, as before, left the second view one step short.
    from lfdassist.teleop._robot import _StopOnSignal

    device = FakeDevice()
    device.state = InputState(np.array([0.0, 0.7, 0.0]), False, False, True)
    first, second = _Counting(signal_at=5), _Counting()
    loop = make_loop(device)
    loop.views = [first, second]
    handler = _StopOnSignal()
    handler.loop = loop
    previous = signal.signal(signal.SIGTERM, handler)
    try:
        with contextlib.suppress(KeyboardInterrupt):  # (what the old handler raised)
            loop.run(duration=1.0, realtime=False)
        assert not loop.running and loop.stop_requested
        with pytest.raises(KeyboardInterrupt):  # outside the loop it interrupts
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert first.seen == second.seen == loop.count == len(loop.log) == 6


def test_dead_zone_zeroes_small_axes() -> None:
    np.testing.assert_allclose(apply_dead_zone([0.09, -0.05, 0.5]), [0.0, 0.0, 0.5])
    np.testing.assert_allclose(apply_dead_zone([1.2, -1.00003, np.nan]), [1.0, -1.0, 0.0])
    device = FakeDevice()
    loop = make_loop(device)
    device.state = InputState(np.array([0.09, -0.09, 0.05]), False, False, True)
    for _ in range(5):
        step = loop.step()
    assert not step.stopped
    np.testing.assert_allclose(step.obs.ee_velocity, 0.0, atol=1e-9)


def test_reset_button_restarts_the_trial() -> None:
    device = FakeDevice()
    loop = make_loop(device)
    start = loop.obs.ee_pose.position.copy()
    device.state = InputState(np.array([0.7, 0.0, 0.0]), False, False, True)
    for _ in range(20):
        loop.step()
    assert loop.obs.ee_pose.position[0] > start[0] + 0.01
    device.state = InputState(np.zeros(3), False, True, True)
    step = loop.step()
    assert step.reset and loop.trial == 1
    np.testing.assert_allclose(loop.obs.ee_pose.position, start, atol=1e-9)
    assert not loop.step().reset  # held, not pressed again


# -- the keyboard through a pseudo-terminal -------------------------------------------------


class ManualClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_keyboard_requires_a_terminal(tmp_path: Path) -> None:
    with open(tmp_path / "f", "w") as f, pytest.raises(InputDeviceError, match="not a terminal"):
        KeyboardInput(f.fileno())


def test_keyboard_through_a_pty_moves_the_arm() -> None:
    master, slave = pty.openpty()
    clock = ManualClock()
    keys = KeyboardInput(slave, clock=clock)
    try:
        os.write(master, b"\x1b[A")  # up arrow: front-back forward = +y
        state = keys.poll()
        assert state.alive and state.axes[1] > 0.5 and state.axes[0] == 0.0
        clock.t = 0.1
        assert keys.poll().axes[1] > 0.5  # still held
        clock.t = 0.3
        assert keys.poll().axes[1] == 0.0  # released after KEY_HOLD
        os.write(master, b" ")
        assert keys.poll().button_mode
        os.write(master, b"x")
        assert keys.poll().button_reset
        clock.t = 1.0  # every key released

        loop_clock = SimClock()
        loop = TeleopLoop(make_world("kinematic"), keys, controllers("direct"), clock=loop_clock)
        loop_clock.loop = loop
        start = loop.obs.ee_pose.position.copy()
        for _ in range(30):  # 0.3 s of simulated time, key repeats every 10 ms
            clock.t += DT
            os.write(master, b"d")  # right = +x
            step = loop.step()
            assert not step.stopped
        moved = loop.obs.ee_pose.position - start
        assert moved[0] > 0.02 and abs(moved[1]) < 1e-6 and abs(moved[2]) < 1e-6
        os.write(master, b"q")
        assert not keys.poll().alive and keys.quit_requested
        assert loop.run(duration=1.0, realtime=False) is loop.obs  # quits at once
    finally:
        keys.close()
        os.close(master)
        os.close(slave)


# -- recording and learning -------------------------------------------------------------------


def test_recorded_teleop_run_learns_a_skill_for_the_dmp_controller(tmp_path: Path) -> None:
    from lfdassist.cli import main

    device = FakeDevice()
    loop = make_loop(device)
    for axes, button in reach_and_grasp(loop):
        device.state = InputState(axes, button, False, True)
        loop.step()
        if loop.obs.done[0]:
            break
    assert loop.obs.done[0]
    for _ in range(5):
        loop.step()
    assert len(loop.log) == loop.count
    paths = loop.save(tmp_path / "demos")
    assert [p.name for p in paths] == ["reach_01.parquet"]  # the pour is unfinished
    assert loop.save(tmp_path / "demos")[0].name == "reach_02.parquet"

    out = tmp_path / "reach.json"
    assert main(["learn", str(paths[0]), "--out", str(out)]) == 0
    skill = Skill.load(out)
    assert skill.goal_in_object is not None  # relative to the bottle's goal frame
    direct = fit_skill([loop.demonstrations()[0][1]], name="reach")
    np.testing.assert_allclose(direct.demo_goal.position, skill.demo_goal.position, atol=1e-9)

    world = make_world("kinematic")
    obs: Observation = world.reset()
    controller = make_controller("dmp", skill)
    controller.reset(obs.candidates, obs.ee_pose)
    for _ in range(20):
        out_ = controller.step(obs.ee_pose, np.array([0.0, 0.3, -0.2, 0.0, 0.0, 0.0]), DT)
        assert np.all(np.isfinite(out_.executed)) and abs(out_.belief.sum() - 1.0) < 1e-9
        obs = world.step(out_.executed * 0.2, 0.0)


def test_status_line_and_frames(tmp_path: Path) -> None:
    import io

    from lfdassist.render import RenderingUnavailableError
    from lfdassist.teleop import FrameWriter

    device = FakeDevice()
    loop = make_loop(device, "dmp")
    stream = io.StringIO()
    loop.views.append(StatusLine(stream, every=1))
    try:
        frames = FrameWriter(tmp_path / "frames", loop.world.layout, every=5, width=160, height=120)
    except RenderingUnavailableError:
        frames = None
    if frames is not None:
        loop.views.append(frames)
    device.state = InputState(np.array([0.0, 0.5, -0.3]), False, False, True)
    for _ in range(11):
        loop.step()
    loop.close()
    text = stream.getvalue()
    assert "mode translation" in text and "alpha" in text and "bottle" in text
    assert device.closed
    if frames is not None:
        assert [p.name for p in frames.written] == [
            "frame_000000.png",
            "frame_000005.png",
            "frame_000010.png",
        ]
        from PIL import Image

        assert Image.open(frames.written[0]).size == (160, 120)


def test_overlay_text_and_belief_markers() -> None:
    import mujoco

    from lfdassist.teleop import add_belief_markers, overlay_text

    device = FakeDevice()
    loop = make_loop(device, "dmp", backend="mujoco")
    device.state = InputState(np.array([0.0, 0.5, -0.3]), False, False, True)
    step = loop.step()
    labels, values = overlay_text(step)
    rows = dict(zip(labels.split("\n"), values.split("\n"), strict=True))
    assert rows["mode"] == "translation" and rows["subtask"].startswith("1: reach")
    assert float(rows["alpha"]) == pytest.approx(step.output.alpha, abs=0.005)  # type: ignore[union-attr]
    for goal, p in zip(step.obs.candidates, step.output.belief, strict=True):  # type: ignore[union-attr]
        value, *bar = rows[f"belief {goal.name}"].split(" ")
        assert float(value) == pytest.approx(p, abs=0.005)
        assert len("".join(bar)) == round(20 * p)
    scene = mujoco.MjvScene(loop.world.model, maxgeom=10)  # type: ignore[attr-defined]
    scene.ngeom = 5
    assert add_belief_markers(scene, step) == 3 == scene.ngeom
    stopped = TeleopStep(step.obs, step.reading, None, True, False)
    assert "STOPPED" in overlay_text(stopped)[1] and add_belief_markers(scene, stopped) == 0


class FakeViewerHandle:
    """``mujoco.viewer.Handle`` stand-in; ``set_texts`` blocks until ``release`` is set."""

    def __init__(self, model: object) -> None:
        import contextlib
        import threading

        import mujoco

        self.user_scn = mujoco.MjvScene(model, maxgeom=10)
        self.texts: list[tuple[object, ...]] = []
        self.syncs = 0
        self.called = threading.Event()
        self.release = threading.Event()
        self.received = threading.Event()
        self.closed = threading.Event()
        self.lock = contextlib.nullcontext
        self.render_thread = threading.Thread(target=self.closed.wait, daemon=True)
        self.render_thread.start()

    def is_running(self) -> bool:
        return not self.closed.is_set()

    def set_texts(self, texts: tuple[object, ...]) -> None:
        self.called.set()
        self.release.wait(timeout=10.0)
        self.texts.append(texts)
        self.received.set()

    def sync(self) -> None:
        self.syncs += 1

    def close(self) -> None:
        self.closed.set()


def test_live_viewer_shows_the_overlay_without_holding_up_the_loop(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import mujoco.viewer

    from lfdassist.teleop import MujocoViewer

    handles: list[FakeViewerHandle] = []

    def launch(model: object, data: object, **kwargs: object) -> FakeViewerHandle:
        assert kwargs == {"show_left_ui": False, "show_right_ui": False}
        handles.append(FakeViewerHandle(model))
        return handles[-1]

    monkeypatch.setattr(mujoco.viewer, "launch_passive", launch)
    device = FakeDevice()
    loop = make_loop(device, "dmp", backend="mujoco")
    viewer = MujocoViewer(loop.world)
    loop.views.append(viewer)
    handle = handles[0]
    device.state = InputState(np.array([0.0, 0.5, -0.3]), False, False, True)
    for _ in range(4):  # set_texts is blocked: the steps go on regardless
        loop.step()
    assert handle.syncs == 2 and handle.user_scn.ngeom == 3
    assert handle.called.wait(timeout=10.0) and not handle.texts
    handle.release.set()
    assert handle.received.wait(timeout=10.0), "the overlay text never reached the viewer"
    loop.close()
    assert handle.closed.is_set() and not handle.render_thread.is_alive()
    _font, corner, labels, values = handle.texts[-1]
    assert corner == mujoco.mjtGridPos.mjGRID_TOPLEFT
    assert "mode" in str(labels) and "alpha" in str(labels) and "belief cup" in str(labels)
    assert "translation" in str(values)


# -- the command ------------------------------------------------------------------------------


def test_teleop_command_rejects_bad_options() -> None:
    from lfdassist.errors import InvalidInputError
    from lfdassist.teleop.command import teleop_command

    with pytest.raises(InvalidInputError, match="--method"):
        teleop_command("nope", "keyboard", None, None, "kinematic", None)
    with pytest.raises(InvalidInputError, match="--input"):
        teleop_command("direct", "mouse", None, None, "kinematic", None)
    with pytest.raises(InvalidInputError, match="--duration"):
        teleop_command("direct", "gamepad", None, None, "kinematic", -1.0)


def test_teleop_command_headless_with_the_virtual_gamepad(
    virtual: object,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    from lfdassist.render import RenderingUnavailableError
    from lfdassist.teleop.command import teleop_command

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    set_stick(virtual, np.array([0.0, 0.5, 0.0]), False)
    frames = tmp_path / "frames"
    try:
        teleop_command("direct", "gamepad", tmp_path / "demos", frames, "kinematic", 0.2)
    except RenderingUnavailableError:
        pytest.skip("no offscreen OpenGL here")
    captured = capsys.readouterr()
    assert "no display" in captured.err and "mode translation" in captured.err
    assert "stopped at t = 0.20 s" in captured.out
    # the reach is unfinished: no demonstration, and why
    assert "recorded no demonstration" in captured.out
    assert "none was (subtasks [- - -]" in captured.out
    assert len(list(frames.glob("frame_*.png"))) == 2
