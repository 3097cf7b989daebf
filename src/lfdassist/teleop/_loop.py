"""The live teleoperation loop: input device -> Kinova joystick -> controller -> world.

At 100 Hz (:data:`lfdassist.sim.DT`) a :class:`TeleopLoop` polls the device, reads the
:class:`~lfdassist.joystick.KinovaJoystick` with its axes and mode button, runs the
shared-control controller of the current subtask (reset with the subtask's candidates at
every subtask change, as in :func:`lfdassist.episode.run_episode`) and steps the world with
the executed command as a twist and the joystick's finger command.

Safety rule: when the device reports not alive (or its poll raises), or no fresh reading
has arrived for ``stale_after`` s (100 ms) by the loop's clock, the arm is stopped
(``world.step(None)``) and the controller is not stepped; axes inside the dead zone read
zero. A reading is as fresh as the poll that returned it, unless the device has a
``last_input`` attribute: the clock time of the last report it actually received (for
devices fed from elsewhere, e.g. a thread or a network link), which is used instead.

Recording: every step is appended to :attr:`TeleopLoop.log`; :meth:`TeleopLoop.save`
writes one demonstration table (the columns of :mod:`lfdassist.io`) per subtask, with
the ``target_*`` columns of that subtask's intended object's goal frame, so
``lfdassist learn`` accepts each.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
import pandas as pd

from lfdassist.assist import Controller, ControlOutput, notice_input
from lfdassist.command import CommandScale
from lfdassist.io import Trajectory, write_trajectory
from lfdassist.joystick import JoystickMode, JoystickOutput, KinovaJoystick
from lfdassist.sim import DT, Observation, World, gripper_opening
from lfdassist.skills import moving_span
from lfdassist.spatial import Pose
from lfdassist.teleop._input import DEAD_ZONE, InputDevice, InputState, apply_dead_zone

__all__ = ["RECORD_COLUMNS", "STALE_AFTER", "LiveView", "TeleopLoop", "TeleopStep"]

STALE_AFTER = 0.1
"""Longest time without a fresh reading before the arm is stopped, s."""

_AXES = ("vx", "vy", "vz", "wx", "wy", "wz")
_POSE = ("x", "y", "z", "qx", "qy", "qz", "qw")
RECORD_COLUMNS = (
    ["trial", "t", *_POSE, *_AXES, "gripper", "gripper_cmd", "mode", "stopped"]
    + ["subtask", "name", "intended", *[f"target_{c}" for c in _POSE]]
    + ["alpha", "goal"]
)
"""Columns of :attr:`TeleopLoop.log`: the pose before the step, the user's twist (m/s,
rad/s), finger closure (0 open, 1 holding), the finger command, the joystick mode, whether
the arm was stopped, the subtask, its intended goal and that goal's frame, the blending
factor and the predicted goal."""

_OPEN = gripper_opening(0.0)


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
    """

    obs: Observation
    reading: JoystickOutput
    output: ControlOutput | None
    stopped: bool
    reset: bool


class LiveView(Protocol):
    """Something that shows the loop's progress (frames, a status line, a viewer)."""

    def update(self, step: TeleopStep, count: int) -> None:
        """Show step number ``count`` (from 0)."""
        ...

    def close(self) -> None:
        """Finish."""
        ...


def closure(obs: Observation) -> float:
    """Finger closure: 1 holding the bottle, 0 fully open."""
    return 1.0 if obs.grasped else float(np.clip(1.0 - obs.gripper / _OPEN, 0.0, 1.0))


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
        self.joystick = KinovaJoystick()
        self._rows: dict[str, list[object]] = {k: [] for k in RECORD_COLUMNS}
        self.trial = 0
        self.count = 0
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

    def _read(self) -> InputState:
        try:
            state = self.device.poll()
        except Exception:  # a device that fails to answer is a device that is not alive
            return InputState(np.zeros(3), False, False, False)
        return state

    def step(self) -> TeleopStep:
        """Run one control period (no sleeping).

        Returns
        -------
        TeleopStep
        """
        obs = self.obs
        if obs.subtask.index != self._subtask:
            self._subtask = obs.subtask.index
            self._controller = self._controller_for(obs.subtask.name)
            self._controller.reset(obs.candidates, obs.ee_pose)
        state = self._read()
        now = self._clock()
        if state.alive:
            stamp = getattr(self.device, "last_input", None)
            self._last_fresh = now if stamp is None else float(stamp)
        fresh = self._last_fresh is not None and now - self._last_fresh <= self.stale_after
        reset_pressed = bool(state.alive and state.button_reset and not self._reset_down)
        self._reset_down = bool(state.alive and state.button_reset)
        if reset_pressed:
            self.trial += 1
            self._start_trial()
            stopped_reading = JoystickOutput(np.zeros(6), 0.0, self.joystick.mode, False)
            result = TeleopStep(self.obs, stopped_reading, None, True, True)
            self._show(result)
            return result
        if not (state.alive and fresh):
            reading = JoystickOutput(np.zeros(6), 0.0, self.joystick.mode, False)
            self._record(obs, reading, None, True)
            self.obs = self.world.step(None)
            result = TeleopStep(self.obs, reading, None, True, False)
        else:
            axes = apply_dead_zone(state.axes, self.dead_zone)
            reading = self.joystick.read(axes, state.button_mode)
            assert self._controller is not None
            if reading.switched:
                notice_input(self._controller)
            out = self._controller.step(obs.ee_pose, reading.command, DT)
            self._record(obs, reading, out, False)
            self.obs = self.world.step(self.scale.to_twist(out.executed), reading.gripper)
            result = TeleopStep(self.obs, reading, out, False, False)
        self._show(result)
        return result

    def _show(self, result: TeleopStep) -> None:
        for view in self.views:
            view.update(result, self.count)
        self.count += 1

    def run(
        self, duration: float | None = None, realtime: bool = True, until_success: bool = True
    ) -> Observation:
        """Step until ``duration`` s have passed, the task succeeds or the user quits.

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
        k = 0
        next_tick = time.monotonic()
        while steps is None or k < steps:
            if getattr(self.device, "quit_requested", False):
                break
            self.step()
            k += 1
            if until_success and self.obs.success:
                break
            if realtime:
                next_tick += DT
                delay = next_tick - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                elif delay < -0.5:
                    next_tick = time.monotonic()
        return self.obs

    def close(self) -> None:
        """Close the views and the device."""
        for view in self.views:
            view.close()
        self.device.close()

    def _record(
        self, obs: Observation, reading: JoystickOutput, out: ControlOutput | None, stopped: bool
    ) -> None:
        pose = obs.ee_pose
        target = next((g.pose for g in obs.candidates if g.name == obs.intended), None)
        tq = target.quaternion if target is not None else np.full(4, np.nan)
        tp = target.position if target is not None else np.full(3, np.nan)
        values: list[object] = [self.trial, obs.t, *pose.position, *pose.quaternion]
        values += [*self.scale.to_twist(reading.command), closure(obs), reading.gripper]
        values += [reading.mode.name.lower(), stopped, obs.subtask.index, obs.subtask.name]
        values += [obs.intended, *tp, *tq]
        values += [out.alpha if out else 0.0, out.goal_name if out else ""]
        for key, value in zip(RECORD_COLUMNS, values, strict=True):
            self._rows[key].append(value)

    @property
    def log(self) -> pd.DataFrame:
        """Every step so far (columns :data:`RECORD_COLUMNS`)."""
        return pd.DataFrame(self._rows)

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
