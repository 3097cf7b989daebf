"""Running one trial or practice block of a session, and its measures.

Three runners, one interface (:class:`TrialRunner`):

- :class:`DeviceRunner`: the participant's own input device (a gamepad through SDL, or the
  keyboard of the server's terminal) through :class:`lfdassist.teleop.TeleopLoop` in real
  time on a simulated world; its log is the closed loop's step log
  (``TeleopLoop.step_log``: the study's step-log columns that
  :func:`lfdassist.study.trial_metrics` reads).
- :class:`RobotRunner`: the same loop on a real arm, through the robot bridge of
  ``lfdassist teleop --robot`` (:func:`lfdassist.teleop.robot_loop`: the same targets,
  safety limits, watchdogs and dry run); the world's pose is the robot's.
- :class:`SimulatedRunner`: a simulated participant of a population
  (:mod:`lfdassist.users`) through the study's own trial runner
  (:func:`lfdassist.study.run_study_trial`), for demonstrations and tests.

A run shares a :class:`TrialControl` with the app: the experimenter's stop request, what
the run is doing (its stage, for the error line) and the arm's live state (stopped by a
dead input or a lost robot state). Whatever fails is raised as a :class:`TrialError`
naming the stage: ``opening the input device``, ``connecting to the robot``, ``building
the controller for <subtask>``, ...
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import pandas as pd

from lfdassist.assist import Controller, make_controller
from lfdassist.errors import InvalidInputError, LfdassistError
from lfdassist.sim import DT, Observation, make_world
from lfdassist.skills import shipped_skills
from lfdassist.study import StudyConfig, TrialSpec, run_study_trial, trial_metrics

__all__ = [
    "DeviceRunner",
    "RobotRunner",
    "SimulatedRunner",
    "TrialControl",
    "TrialError",
    "TrialOutcome",
    "TrialRunner",
]


def one_line(exc: BaseException) -> str:
    """An exception on one line: its message (an lfdassist error's), else ``Type: message``."""
    text = " ".join(str(exc).split())
    if isinstance(exc, LfdassistError) and text:
        return text
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class TrialError(LfdassistError):
    """A trial that could not run: the stage that failed and why.

    Attributes
    ----------
    stage : str
        What the run was doing, e.g. ``"opening the input device"``.
    cause : BaseException
        The error itself.
    """

    def __init__(self, stage: str, cause: BaseException) -> None:
        self.stage = stage
        self.cause = cause
        super().__init__(f"{stage} failed: {one_line(cause)}")


@dataclass(frozen=True, eq=False)
class TrialOutcome:
    """What a run produced: the step log, the trial's measures and how it ended.

    Attributes
    ----------
    log : pandas.DataFrame
        The step log.
    metrics : dict
        The trial's measures (:func:`lfdassist.study.trial_metrics`).
    stopped : str or None
        Why the experimenter's stop ended it (``"stopped by the experimenter at t =
        12.30 s"``); None when it ran to success or its time.
    note : str
        What the experimenter should know (the arm stopped by the input or by a lost
        robot state, how often); empty when nothing happened.
    """

    log: pd.DataFrame
    metrics: dict[str, object]
    stopped: str | None = None
    note: str = ""


@dataclass(eq=False)
class TrialControl:
    """What the app and a running trial share (one per run).

    A :class:`lfdassist.teleop.LiveView` of the loop: each step updates the trial's time
    and whether the arm is stopped now and why (the input, the robot's state), and counts
    the times it was stopped. :meth:`request_stop` ends the run at its next step through
    the loop's own stop request (``TeleopLoop.stop_requested``, as a signal ends teleop's
    loop); the arm is then stopped with zero twists, as teleop's quit does.

    Attributes
    ----------
    stage : str
        What the run is doing now (named by a :class:`TrialError`).
    t : float
        The trial's time, s.
    arm_stopped : str or None
        Why the arm is stopped now (``"no input (stale)"``, ``"no robot state"``), or None.
    input_stops, state_stops : int
        How many times a dead or silent input, or a lost robot state, stopped the arm.
    bag : Path or None
        Where the run records its MCAP bag (a new folder; a robot trial with ``--bags``),
        or None: no bag.
    """

    stage: str = "preparing the trial"
    t: float = 0.0
    arm_stopped: str | None = None
    input_stops: int = 0
    state_stops: int = 0
    bag: Path | None = None
    world: Any = None
    _loop: Any = None
    _stop: threading.Event = field(default_factory=threading.Event)
    _stopped_by: str = "the experimenter"

    def set_stage(self, stage: str) -> None:
        """Say what the run does next."""
        self.stage = stage

    def request_stop(self, by: str = "the experimenter") -> None:
        """Ask the run to end at its next step (the arm is stopped); ``by`` whom, for its reason.

        Before the loop runs (connecting, opening the device) the request waits for it:
        the loop then ends before its first step; a robot trial's wait for the arm's first
        pose ends at once (:attr:`stop_event`).
        """
        if not self._stop.is_set():
            self._stopped_by = by
        self._stop.set()  # before reading the loop: see :meth:`attach`
        if self._loop is not None:
            self._loop.stop_requested = True

    def attach(self, loop: Any) -> None:
        """Take the run's :class:`lfdassist.teleop.TeleopLoop` (a stop request reaches it)."""
        self._loop = loop  # before reading the request: see :meth:`request_stop`
        if self._stop.is_set():
            loop.stop_requested = True

    @property
    def stop_requested(self) -> bool:
        """Whether :meth:`request_stop` was called."""
        return self._stop.is_set()

    @property
    def stop_event(self) -> threading.Event:
        """Set by :meth:`request_stop`, for the waits before the loop runs.

        The robot's first pose: a stop ends that wait at once instead of at its timeout.
        """
        return self._stop

    @property
    def stopped_by(self) -> str:
        """Who asked the run to stop (``"the experimenter"``, the server's shutdown)."""
        return self._stopped_by

    def update(self, step: Any, count: int) -> None:
        """Take one :class:`lfdassist.teleop.TeleopStep` of the loop."""
        self.t = float(step.obs.t)
        lost = bool(getattr(self.world, "stale", False))
        if lost:
            reason: str | None = "no robot state"
        elif step.stopped and step.fault is not None:
            reason = f"no input ({step.fault})"
        else:
            reason = None
        if reason is not None and reason != self.arm_stopped:
            if lost:
                self.state_stops += 1
            else:
                self.input_stops += 1
        self.arm_stopped = reason

    def close(self) -> None:
        """Nothing to release."""

    def note(self) -> str:
        """What the experimenter should know about the run ("" when nothing happened)."""
        parts = []
        if self.input_stops:
            parts.append(f"a dead or silent input stopped the arm {self.input_stops} time(s)")
        if self.state_stops:
            parts.append(f"a lost robot state stopped the arm {self.state_stops} time(s)")
        return "; ".join(parts)

    def status(self) -> str:
        """One line for the experimenter's page while the run goes on."""
        if self.stage != "running the trial":
            return f"{self.stage} ..."
        text = f"t = {self.t:.1f} s"
        if self.arm_stopped is not None:
            text += f", arm stopped: {self.arm_stopped}"
        return text


class TrialRunner(Protocol):
    """Runs one trial (or a practice block) of one method."""

    bags: bool
    """Whether each run records an MCAP bag into ``control.bag`` (the app names it)."""

    def run(
        self,
        method: str,
        position: int,
        index: int,
        duration: float,
        backend: str,
        practice: bool,
        participants: int = 1,
        control: TrialControl | None = None,
    ) -> TrialOutcome:
        """Run ``method`` for at most ``duration`` s (practice: for ``duration`` s).

        ``position`` is the participant's enrolment position (from 0), ``index`` the
        trial's number within the method, ``participants`` the study's planned count;
        ``control`` is shared with the app (stop request, stage, live state).

        Raises
        ------
        TrialError
            Naming the stage that failed.
        """
        ...


def _controllers(method: str, control: TrialControl) -> Callable[[str], Controller]:
    """``subtask name -> Controller`` of ``method``; a failure names the subtask."""
    skills = shipped_skills()

    def build(name: str) -> Controller:
        try:
            return make_controller(method, skills[name])
        except Exception as exc:
            raise TrialError(f"building the {method} controller for {name}", exc) from exc

    control.set_stage("building the controllers")
    return build


def _run_loop(
    loop: Any, control: TrialControl, duration: float, practice: bool, realtime: bool
) -> Observation:
    """Run the teleop loop until success (a trial), ``duration`` or the experimenter's stop."""
    loop.views.append(control)
    control.attach(loop)
    control.set_stage("running the trial")
    final: Observation = loop.run(duration, realtime=realtime, until_success=not practice)
    return final


def _outcome(
    loop: Any, final: Observation, method: str, duration: float, control: TrialControl
) -> TrialOutcome:
    """The step log, the measures and how the run ended."""
    log = loop.step_log
    if log.empty:
        why = "the trial ended before its first step"
        if control.stop_requested:
            why = f"stopped by {control.stopped_by} before its first step"
        raise TrialError(control.stage, InvalidInputError(why))
    metrics = trial_metrics(
        log,
        DT,
        success=bool(final.success),
        spill=float(final.spilled),
        poured=float(final.in_bowl),
        assisted=method != "direct",
        time_limit=duration,
    )
    stopped = None
    if control.stop_requested:
        stopped = f"stopped by {control.stopped_by} at t = {final.t:.2f} s"
    return TrialOutcome(log, dict(metrics.as_dict()), stopped, control.note())


def _failing(control: TrialControl, body: Callable[[], TrialOutcome]) -> TrialOutcome:
    """``body()``, any error raised as a :class:`TrialError` of the stage it was in."""
    try:
        return body()
    except TrialError:
        raise
    except Exception as exc:
        raise TrialError(control.stage, exc) from exc


class DeviceRunner:
    """Trials with a real input device through the live teleoperation loop.

    Parameters
    ----------
    input : {"gamepad", "keyboard"}
    device_factory : callable, optional
        Makes the device (default: :class:`lfdassist.teleop.GamepadInput` or
        :class:`lfdassist.teleop.KeyboardInput`).
    realtime : bool, optional
        Hold 100 Hz of wall-clock time (default True: a person is in the loop).
    """

    bags = False

    def __init__(
        self,
        input: str = "gamepad",
        device_factory: Callable[[], object] | None = None,
        realtime: bool = True,
    ) -> None:
        if input not in ("gamepad", "keyboard"):
            raise InvalidInputError(
                f"--input: expected gamepad or keyboard (joy needs --robot), got {input!r}"
            )
        self.input = input
        self._factory = device_factory
        self.realtime = realtime

    def describe(self, backend: str) -> str:
        """Where the trials run, for the experimenter's page."""
        return f"the simulated arm (backend {backend}), input {self.input}"

    def _device(self) -> object:
        if self._factory is not None:
            return self._factory()
        from lfdassist.teleop import GamepadInput, KeyboardInput

        return GamepadInput() if self.input == "gamepad" else KeyboardInput()

    def run(
        self,
        method: str,
        position: int,
        index: int,
        duration: float,
        backend: str,
        practice: bool,
        participants: int = 1,
        control: TrialControl | None = None,
    ) -> TrialOutcome:
        """Run one trial (until success or ``duration``) or practice (``duration``)."""
        from lfdassist.teleop import TeleopLoop

        ctl = control or TrialControl()

        def body() -> TrialOutcome:
            controllers = _controllers(method, ctl)
            ctl.set_stage(f"building the {backend} world")
            world = make_world(backend)
            world.reset()
            ctl.set_stage("opening the input device")
            device = self._device()
            ctl.set_stage("starting the trial")
            try:
                loop = TeleopLoop(world, device, controllers)  # type: ignore[arg-type]
            except BaseException:
                device.close()  # type: ignore[attr-defined]
                raise
            try:
                final = _run_loop(loop, ctl, duration, practice, self.realtime)
            finally:
                loop.stop()
                loop.close()
            return _outcome(loop, final, method, duration, ctl)

        return _failing(ctl, body)


class RobotRunner:
    """Trials on a real arm: the teleop loop through ``lfdassist teleop --robot``'s bridge.

    Each trial connects to the robot (:func:`lfdassist.teleop.robot_loop`), opens the input
    device, runs the loop until success, its time or the experimenter's stop, and then
    stops the arm (zero twists) and releases the bridge, whatever ended it. The world is
    the robot's (:class:`lfdassist.robot.RobotWorld`); the study's simulation backend is
    not used.

    With ``bags`` each run records teleop's MCAP bag (the commands it published, the
    states it used, the ``/joy`` messages) into the new folder ``control.bag`` that the
    app names (:class:`TrialControl`).

    Parameters
    ----------
    options : lfdassist.teleop.RobotOptions
        Checked here (a bad robot name, goals file, ``--home`` with ROS 2: one line); its
        ``bag`` must be None (a run's bag is ``control.bag``).
    realtime : bool, optional
        Hold 100 Hz of wall-clock time (default True).
    bags : bool, optional
        Record a bag per run (needs the ``rosbags`` package).
    """

    def __init__(self, options: Any, realtime: bool = True, bags: bool = False) -> None:
        if options.input not in ("gamepad", "keyboard", "joy"):
            raise InvalidInputError(
                f"--input: expected one of gamepad, keyboard, joy, got {options.input!r}"
            )
        if options.bag is not None:
            raise InvalidInputError("--bag: one bag per run; session serve takes --bags")
        if bags:
            import importlib.util

            if importlib.util.find_spec("rosbags") is None:
                raise InvalidInputError(
                    "--bags needs the rosbags package: pip install 'lfdassist[ros2]'"
                )
        options.check()
        self.options = options
        self.realtime = realtime
        self.bags = bool(bags)

    def describe(self, backend: str) -> str:
        """Where the trials run, for the experimenter's page."""
        dry = " (dry run: nothing is published)" if self.options.dry_run else ""
        bags = ", a bag per trial" if self.bags else ""
        return f"the robot {self.options.robot}{dry}, input {self.options.input}{bags}"

    def run(
        self,
        method: str,
        position: int,
        index: int,
        duration: float,
        backend: str,
        practice: bool,
        participants: int = 1,
        control: TrialControl | None = None,
    ) -> TrialOutcome:
        """Run one trial (until success or ``duration``) or practice (``duration``) on the arm."""
        from lfdassist.teleop import robot_loop

        ctl = control or TrialControl()

        def body() -> TrialOutcome:
            controllers = _controllers(method, ctl)
            options = self.options
            if self.bags:
                if ctl.bag is None:
                    raise InvalidInputError("a robot trial with bags needs control.bag")
                options = replace(options, bag=ctl.bag)
            with robot_loop(
                options, controllers, on_stage=ctl.set_stage, cancel=ctl.stop_event
            ) as run:
                ctl.world = run.world
                final = _run_loop(run.loop, ctl, duration, practice, self.realtime)
            return _outcome(run.loop, final, method, duration, ctl)

        return _failing(ctl, body)


class SimulatedRunner:
    """Trials of a simulated participant, through the study's trial runner.

    Parameters
    ----------
    population : str
        A population of :mod:`lfdassist.users` (``demo-like``, ``direct``, ``axis``).
    seed : int, optional

    The population has the study's planned number of participants; participant
    ``position`` is its user ``position mod participants``.
    """

    bags = False

    def __init__(self, population: str, seed: int = 0) -> None:
        from lfdassist.users import POPULATIONS

        if population not in POPULATIONS:
            raise InvalidInputError(
                f"--simulated: unknown population {population!r}; expected one of "
                f"{', '.join(POPULATIONS)}"
            )
        self.population = population
        self.seed = int(seed)

    def describe(self, backend: str) -> str:
        """Where the trials run, for the experimenter's page."""
        return f"simulated participants ({self.population}), backend {backend}"

    def run(
        self,
        method: str,
        position: int,
        index: int,
        duration: float,
        backend: str,
        practice: bool,
        participants: int = 1,
        control: TrialControl | None = None,
    ) -> TrialOutcome:
        """Run one trial of the simulated participant (practice: a trial of ``duration``)."""
        participants = max(1, int(participants))
        config = StudyConfig(
            users=participants,
            trials=1,
            methods=(method,),
            populations=(self.population,),
            backend=backend,
            seed=self.seed,
            max_time=float(duration),
        )
        user = position % participants
        seed = (
            self.seed * 1_000_003 + user * 10_007 + index * 101 + (7 if practice else 0)
        ) % 2**32
        spec = TrialSpec(user, method, 1, index, 0, seed, self.population)
        result = run_study_trial(spec, config, engine="python")
        return TrialOutcome(result.log, dict(result.metrics))
