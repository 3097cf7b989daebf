"""The live teleoperation loop: input device -> Kinova joystick -> controller -> world.

At 100 Hz (:data:`lfdassist.sim.DT`) a :class:`TeleopLoop` polls the device, reads the
:class:`~lfdassist.joystick.KinovaJoystick` with its axes and mode button, runs the
shared-control controller of the current subtask (reset with the subtask's candidates at
every subtask change, as in :func:`lfdassist.episode.run_episode`) and steps the world with
the executed command as a twist and the joystick's finger command.

Safety rule: the arm is stopped (``world.step(None)``, the controller not stepped) at
every step where the device reports not alive, its poll raises or returns a malformed
reading (not an :class:`InputState`, axes not three numbers), or the last good reading
would be older than ``stale_after`` s (100 ms) by the loop's clock before the next step:
a command holds for one period, so the arm never moves on a reading past its deadline and
the first zero command goes out at most ``stale_after`` after the last report. A reading
is as fresh as the moment its poll began (so a poll that blocks for the stale limit gives
a stale reading), unless the device has a ``last_input`` attribute: the clock time of the
last report it actually received (for devices fed from elsewhere, e.g. a thread or a
network link), which is used instead; a stamp that is not finite or lies in the future
(another clock) counts as stale. Each such stop is reported in :attr:`TeleopStep.fault`
and counted in :attr:`TeleopLoop.faults`; nothing a device does raises out of the loop.
Axes inside the dead zone read zero.

In real time (:meth:`TeleopLoop.run`) the periods are wall-clock ones, a step may wake up
late on a loaded machine, and a reading's deadline (a stamped report's) can fall anywhere
in a period. So there a reading must stay fresh for :data:`STOP_LEAD` (two periods) past
the step, and the loop never sleeps past the moment that fails: when it falls before the
next tick, the next step is brought forward to it. The first zero command then goes out
between ``stale_after - STOP_LEAD`` and ``stale_after`` after the last report as long as
no step wakes up more than :data:`STOP_LEAD` late; :attr:`TeleopLoop.late_wakeups` counts
those that did.

Each step that moves the arm runs the closed loop's one step body (joystick, controller,
twist, log row: :class:`lfdassist.loop.Stepper`), as the study's loops do; a stopped step
logs a row with a zero command and no prediction.

Recording: every step is appended to :attr:`TeleopLoop.log`; :meth:`TeleopLoop.save`
writes one demonstration table (the columns of :mod:`lfdassist.io`) per subtask, with
the ``target_*`` columns of that subtask's intended object's goal frame, so
``lfdassist learn`` accepts each.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import pandas as pd

from lfdassist.assist import Controller, ControlOutput
from lfdassist.command import CommandScale
from lfdassist.io import Trajectory, write_trajectory
from lfdassist.joystick import JoystickMode, JoystickOutput, KinovaJoystick
from lfdassist.loop import TELEOP_COLUMNS, Stepper, closure
from lfdassist.sim import DT, Observation, World
from lfdassist.skills import moving_span
from lfdassist.spatial import Pose
from lfdassist.teleop._input import DEAD_ZONE, InputDevice, InputState, apply_dead_zone

__all__ = [
    "RECORD_COLUMNS",
    "STALE_AFTER",
    "STOP_LEAD",
    "LiveView",
    "TeleopLoop",
    "TeleopStep",
    "closure",
]

STALE_AFTER = 0.1
"""Age of the last good reading at which the arm is stopped, s: the first zero command
goes out at most this long after the last report."""

STOP_LEAD = 2 * DT
"""In real time, how long before a reading's deadline the loop stops the arm, s: the
margin for a step that the machine wakes up late (two control periods)."""

_TIME_EPS = 1e-9
"""Rounding allowance of clock differences, s (a simulated clock sums periods)."""

_AXES = ("vx", "vy", "vz", "wx", "wy", "wz")
_POSE = ("x", "y", "z", "qx", "qy", "qz", "qw")
RECORD_COLUMNS = TELEOP_COLUMNS
"""Columns of :attr:`TeleopLoop.log` (the ``teleop`` record of :data:`lfdassist.loop.COLUMNS`):
the trial, the pose before the step, the user's twist (m/s, rad/s), finger closure (0
open, 1 holding), the finger command, the commands (user's, assistive, executed), the
blending factor and the predicted goal, the subtask, its name, its intended goal and that
goal's frame, the joystick mode, whether it switched, and whether the arm was stopped."""

_ZERO_AXES = np.zeros(3)
_STOPPED = InputState(np.zeros(3), False, False, False)


def _checked(raw: object) -> tuple[InputState | None, str]:
    """``raw`` as an :class:`InputState` with three float axes, or None and what is wrong."""
    if raw is None:
        return None, "poll() returned None"
    if isinstance(raw, (str, bytes)):
        return None, f"poll() returned a {type(raw).__name__}, expected an InputState"
    items: tuple[Any, ...]
    try:
        items = tuple(raw)  # type: ignore[arg-type]
        axes_in, mode, reset, alive = items
    except (TypeError, ValueError):
        return None, f"poll() returned a {type(raw).__name__}, expected an InputState"
    try:
        axes = np.array(axes_in, dtype=float)
    except (TypeError, ValueError):
        return None, f"axes {axes_in!r:.40} are not numbers"
    if axes.shape != (3,):
        return None, f"axes of shape {axes.shape}, expected (3,)"
    try:
        return InputState(axes, bool(mode), bool(reset), bool(alive)), ""
    except Exception as exc:  # a button whose truth value raises
        return None, f"buttons: {exc}"


@dataclass(frozen=True, eq=False)
class TeleopStep:
    """What one control step of the loop did.

    Attributes
    ----------
    obs : Observation
        The world after the step.
    reading : JoystickOutput
        The joystick's reading (zero command when stopped).
    output : ControlOutput or None
        The controller's output; None when the arm was stopped.
    stopped : bool
        Whether the safety rule stopped the arm.
    reset : bool
        Whether the reset button restarted the trial this step.
    fault : str or None
        Why the arm was stopped when the input was at fault: ``"not alive"``, ``"stale"``,
        ``"poll raised ..."``, ``"malformed reading: ..."``, ``"time stamp ..."``; None
        when the arm moved (or after a reset).
    """

    obs: Observation
    reading: JoystickOutput
    output: ControlOutput | None
    stopped: bool
    reset: bool
    fault: str | None = None


class LiveView(Protocol):
    """Something that shows the loop's progress (frames, a status line, a viewer)."""

    def update(self, step: TeleopStep, count: int) -> None:
        """Show step number ``count`` (from 0)."""
        ...

    def close(self) -> None:
        """Finish."""
        ...


class TeleopLoop:
    """Teleoperate a world with an input device through a shared-control method.

    Parameters
    ----------
    world : World
        Either backend; reset here.
    device : InputDevice
    controller_for : callable
        ``subtask name -> Controller`` (called at each subtask start).
    scale : CommandScale, optional
    views : sequence of LiveView, optional
    clock : callable, optional
        Time source for the staleness rule, s; default :func:`time.monotonic`. Tests pass
        the simulated time.
    stale_after : float, optional
        See :data:`STALE_AFTER`.
    dead_zone : float, optional
    """

    def __init__(
        self,
        world: World,
        device: InputDevice,
        controller_for: Callable[[str], Controller],
        scale: CommandScale | None = None,
        views: Sequence[LiveView] = (),
        clock: Callable[[], float] | None = None,
        stale_after: float = STALE_AFTER,
        dead_zone: float = DEAD_ZONE,
    ) -> None:
        self.world = world
        self.device = device
        self._controller_for = controller_for
        self.scale = scale or CommandScale()
        self.views = list(views)
        self._clock = clock or time.monotonic
        self.stale_after = float(stale_after)
        self.dead_zone = float(dead_zone)
        self._stepper = Stepper(self.scale)
        self.joystick: KinovaJoystick = self._stepper.joystick
        self.trial = 0
        self.count = 0
        self.late_wakeups = 0
        """Real-time steps that began more than :data:`STOP_LEAD` after their tick (a
        machine too loaded to keep the period; the stop may then be late by the excess)."""
        self.worst_lateness = 0.0
        """The latest a real-time step began after its tick, s."""
        self.faults = 0
        """Number of steps the input's fault stopped the arm (see :attr:`TeleopStep.fault`)."""
        self.last_fault: str | None = None
        """The latest of those faults."""
        self.stop_requested = False
        """Set (e.g. by a signal handler) to end :meth:`run` before its next step, so a
        step is never cut between publishing its twist and recording it."""
        self.running = False
        """True while :meth:`run` steps."""
        self._reset_down = False
        self._start_trial()

    def _start_trial(self) -> None:
        self.obs = self.world.reset()
        self.joystick.reset()
        self._subtask = -1
        self._controller: Controller | None = None
        self._last_fresh: float | None = None

    @property
    def mode(self) -> JoystickMode:
        """The joystick's active mode."""
        return self.joystick.mode

    @property
    def controller(self) -> Controller | None:
        """The controller of the current subtask (None before the first step)."""
        return self._controller

    def _read(self) -> tuple[InputState, float | None, str | None]:
        """Poll the device: the reading, its time (None: no good reading) and any fault.

        Never raises: a poll that raises or returns something malformed reads as a stopped
        device with the fault named.
        """
        before = self._clock()
        try:
            raw = self.device.poll()
        except Exception as exc:  # a device that fails to answer is a device that is not alive
            return _STOPPED, None, f"poll raised {type(exc).__name__}: {exc}"[:200]
        state, problem = _checked(raw)
        if state is None:
            return _STOPPED, None, f"malformed reading: {problem}"
        if not state.alive:
            return state, None, "not alive"
        now = self._clock()
        stamp = getattr(self.device, "last_input", None)
        if stamp is None:
            return state, before, None
        try:
            when = float(stamp)
        except (TypeError, ValueError):
            return _STOPPED, None, f"time stamp {stamp!r:.40}: not a number"
        if not math.isfinite(when):
            return _STOPPED, None, f"time stamp {when}: not finite"
        if when > now + _TIME_EPS:
            return _STOPPED, None, f"time stamp {when - now:.3g} s in the future (another clock?)"
        return state, when, None

    def step(self) -> TeleopStep:
        """Run one control period (no sleeping).

        Returns
        -------
        TeleopStep
        """
        return self._step(DT)

    def _step(self, horizon: float) -> TeleopStep:
        """One period; the reading must stay fresh for ``horizon`` s (until the next step)."""
        obs = self.obs
        if obs.subtask.index != self._subtask:
            self._subtask = obs.subtask.index
            self._controller = self._controller_for(obs.subtask.name)
            self._stepper.begin(self._controller, obs)
        state, when, fault = self._read()
        now = self._clock()
        if when is not None:
            self._last_fresh = when
        fresh = (
            fault is None
            and self._last_fresh is not None
            # The command of this step holds until the next step, ``horizon`` on.
            and now + horizon - self._last_fresh <= self.stale_after + _TIME_EPS
        )
        if fault is None and not fresh:
            fault = "stale"
        reset_pressed = bool(state.alive and state.button_reset and not self._reset_down)
        self._reset_down = bool(state.alive and state.button_reset)
        if reset_pressed:
            self.trial += 1
            self._start_trial()
            stopped_reading = JoystickOutput(np.zeros(6), 0.0, self.joystick.mode, False)
            result = TeleopStep(self.obs, stopped_reading, None, True, True)
            self._show(result)
            return result
        target = next((g.pose for g in obs.candidates if g.name == obs.intended), None)
        if not fresh:
            self.faults += 1
            self.last_fault = fault
            self._stepper(obs, _ZERO_AXES, False, "stopped", True, self.trial, target)
            reading = JoystickOutput(np.zeros(6), 0.0, self.joystick.mode, False)
            self.obs = self.world.step(None)
            result = TeleopStep(self.obs, reading, None, True, False, fault)
        else:
            axes = apply_dead_zone(state.axes, self.dead_zone)
            twist = self._stepper(obs, axes, state.button_mode, "person", False, self.trial, target)
            reading = self._stepper.reading()
            out = self._stepper.output()
            self.obs = self.world.step(twist.copy(), reading.gripper)
            result = TeleopStep(self.obs, reading, out, False, False)
        self._show(result)
        return result

    def stop_deadline(self) -> float | None:
        """Clock time at which the last good reading goes stale, s (None: no reading)."""
        return None if self._last_fresh is None else self._last_fresh + self.stale_after

    def _show(self, result: TeleopStep) -> None:
        for view in self.views:
            view.update(result, self.count)
        self.count += 1

    def run(
        self, duration: float | None = None, realtime: bool = True, until_success: bool = True
    ) -> Observation:
        """Step until ``duration`` s pass, the task succeeds, the user quits or stops.

        :attr:`stop_requested` is checked before each step.

        Parameters
        ----------
        duration : float, optional
            Simulated time to run, s; None = until success or quit.
        realtime : bool, optional
            Sleep to hold 100 Hz of wall-clock time.
        until_success : bool, optional
            Stop when every subtask is done.

        Returns
        -------
        Observation
            The world at the end.
        """
        steps = None if duration is None else round(float(duration) / DT)
        # The deadline logic needs the staleness clock to be the sleeping one.
        lead = STOP_LEAD if realtime and self._clock is time.monotonic else 0.0
        next_tick = time.monotonic()
        self.running = True
        try:
            self._run(steps, realtime, until_success, lead, next_tick)
        finally:
            self.running = False
        return self.obs

    def _run(
        self, steps: int | None, realtime: bool, until_success: bool, lead: float, next_tick: float
    ) -> None:
        k = 0
        while steps is None or k < steps:
            if self.stop_requested or getattr(self.device, "quit_requested", False):
                break
            if realtime:
                late = time.monotonic() - next_tick
                self.worst_lateness = max(self.worst_lateness, late)
                self.late_wakeups += late > STOP_LEAD
            result = self._step(max(lead, DT))
            k += 1
            if until_success and self.obs.success:
                break
            if realtime:
                next_tick += DT
                deadline = self.stop_deadline()
                if lead and deadline is not None and not result.stopped:
                    # Wake up for the step that stops the arm, not a period later.
                    next_tick = min(next_tick, deadline - lead)
                delay = next_tick - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                elif delay < -0.5:
                    next_tick = time.monotonic()

    def stop(self) -> Observation:
        """Publish a zero command now (``world.step(None)``), e.g. after an error.

        Returns
        -------
        Observation
            The world after the stop.
        """
        self.obs = self.world.step(None)
        return self.obs

    def close(self) -> None:
        """Close the views and the device."""
        for view in self.views:
            view.close()
        self.device.close()

    @property
    def log(self) -> pd.DataFrame:
        """Every step so far (columns :data:`RECORD_COLUMNS`)."""
        return self._stepper.frame("teleop")

    @property
    def step_log(self) -> pd.DataFrame:
        """Every step so far as the study's step log (:data:`lfdassist.loop.LOG_COLUMNS`).

        What :func:`lfdassist.study.trial_metrics` reads. A person's action is not known,
        so ``state`` is read off the step: ``switching`` on a mode switch, ``moving`` with
        a deflection, else ``idle``; a ``stopped`` column says where the safety rule
        stopped the arm.
        """
        frame = self._stepper.frame("episode", extra=["stopped"])
        switched = frame["switched"].to_numpy(dtype=bool)
        moving = frame["deflection"].to_numpy(dtype=float) > 0.0
        frame["state"] = np.where(switched, "switching", np.where(moving, "moving", "idle"))
        return frame

    def demonstrations(self, include_unfinished: bool = False) -> list[tuple[str, Trajectory]]:
        """One demonstration per subtask of each trial, still ends trimmed.

        Parameters
        ----------
        include_unfinished : bool, optional
            Also the subtask that was under way when the loop stopped (default: only
            subtasks the world moved past, and the last one if the task succeeded).

        Returns
        -------
        list of (str, Trajectory)
            Skill name and its demonstration (``t`` from 0, poses, twist, closure, target).
        """
        log = self.log
        out: list[tuple[str, Trajectory]] = []
        if log.empty:
            return out
        trials = log["trial"].to_numpy(dtype=int)
        subtasks = log["subtask"].to_numpy(dtype=int)
        for trial, subtask in sorted(
            {(int(a), int(b)) for a, b in zip(trials, subtasks, strict=True)}
        ):
            reached = int(subtasks[trials == trial].max())
            finished = subtask < reached or (trial == self.trial and bool(self.obs.done[subtask]))
            if not (finished or include_unfinished):
                continue
            part = log[(trials == trial) & (subtasks == subtask)]
            pos = part[["x", "y", "z"]].to_numpy(dtype=float)
            quat = part[["qx", "qy", "qz", "qw"]].to_numpy(dtype=float)
            keep = moving_span(pos, quat)
            t = part["t"].to_numpy(dtype=float)[keep]
            if t.size < 2:
                continue
            tgt = part[[f"target_{c}" for c in _POSE]].to_numpy(dtype=float)[0]
            name = str(part["name"].iloc[0])
            out.append(
                (
                    name,
                    Trajectory(
                        t - t[0],
                        pos[keep],
                        quat[keep],
                        twist=part[list(_AXES)].to_numpy(dtype=float)[keep],
                        gripper=part["gripper"].to_numpy(dtype=float)[keep],
                        target=Pose(tgt[:3], tgt[3:]) if np.all(np.isfinite(tgt)) else None,
                        source=f"teleop trial {trial + 1} {name}",
                    ),
                )
            )
        return out

    def save(self, folder: str | os.PathLike[str], include_unfinished: bool = False) -> list[Path]:
        """Write the demonstrations as ``<skill>_<k>.parquet`` in ``folder``.

        ``k`` continues after the files already there, so sessions add up; the folder
        reads back with :func:`lfdassist.skills.read_demonstrations`.

        Parameters
        ----------
        folder : path-like
        include_unfinished : bool, optional
            See :meth:`demonstrations`.

        Returns
        -------
        list of Path
            The files written.
        """
        base = Path(folder)
        base.mkdir(parents=True, exist_ok=True)
        paths = []
        for name, demo in self.demonstrations(include_unfinished):
            k = len(list(base.glob(f"{name}_*.parquet"))) + 1
            path = base / f"{name}_{k:02d}.parquet"
            while path.exists():
                k += 1
                path = base / f"{name}_{k:02d}.parquet"
            write_trajectory(demo, path)
            paths.append(path)
        return paths
