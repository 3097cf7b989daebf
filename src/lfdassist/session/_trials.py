"""Running one trial or practice block of a session, and its measures.

Two runners, one interface (:class:`TrialRunner`):

- :class:`DeviceRunner`: the participant's own input device (a gamepad through SDL, or the
  keyboard of the server's terminal) through :class:`lfdassist.teleop.TeleopLoop` in real
  time; its log is the closed loop's step log (``TeleopLoop.step_log``: the study's
  step-log columns that :func:`lfdassist.study.trial_metrics` reads).
- :class:`SimulatedRunner`: a simulated participant of a population
  (:mod:`lfdassist.users`) through the study's own trial runner
  (:func:`lfdassist.study.run_study_trial`), for demonstrations and tests.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import pandas as pd

from lfdassist.assist import make_controller
from lfdassist.errors import InvalidInputError
from lfdassist.sim import DT, make_world
from lfdassist.skills import shipped_skills
from lfdassist.study import StudyConfig, TrialSpec, run_study_trial, trial_metrics

__all__ = ["DeviceRunner", "SimulatedRunner", "TrialOutcome", "TrialRunner"]


@dataclass(frozen=True, eq=False)
class TrialOutcome:
    """What a run produced: the step log and the trial's measures."""

    log: pd.DataFrame
    metrics: dict[str, object]


class TrialRunner(Protocol):
    """Runs one trial (or a practice block) of one method."""

    def run(
        self,
        method: str,
        position: int,
        index: int,
        duration: float,
        backend: str,
        practice: bool,
        participants: int = 1,
    ) -> TrialOutcome:
        """Run ``method`` for at most ``duration`` s (practice: for ``duration`` s).

        ``position`` is the participant's enrolment position (from 0), ``index`` the
        trial's number within the method, ``participants`` the study's planned count.
        """
        ...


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

    def __init__(
        self,
        input: str = "gamepad",
        device_factory: Callable[[], object] | None = None,
        realtime: bool = True,
    ) -> None:
        if input not in ("gamepad", "keyboard"):
            raise InvalidInputError(f"--input: expected gamepad or keyboard, got {input!r}")
        self.input = input
        self._factory = device_factory
        self.realtime = realtime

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
    ) -> TrialOutcome:
        """Run one trial (until success or ``duration``) or practice (``duration``)."""
        from lfdassist.teleop import TeleopLoop

        skills = shipped_skills()
        world = make_world(backend)
        world.reset()
        device = self._device()
        loop = TeleopLoop(
            world,
            device,  # type: ignore[arg-type]
            lambda name: make_controller(method, skills[name]),
        )
        try:
            final = loop.run(duration, realtime=self.realtime, until_success=not practice)
        finally:
            loop.stop()
            loop.close()
        log = loop.step_log
        if log.empty:
            raise InvalidInputError("the trial ended before its first step")
        metrics = trial_metrics(
            log,
            DT,
            success=bool(final.success),
            spill=float(final.spilled),
            poured=float(final.in_bowl),
            assisted=method != "direct",
            time_limit=duration,
        )
        return TrialOutcome(log, dict(metrics.as_dict()))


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

    def __init__(self, population: str, seed: int = 0) -> None:
        from lfdassist.users import POPULATIONS

        if population not in POPULATIONS:
            raise InvalidInputError(
                f"--simulated: unknown population {population!r}; expected one of "
                f"{', '.join(POPULATIONS)}"
            )
        self.population = population
        self.seed = int(seed)

    def run(
        self,
        method: str,
        position: int,
        index: int,
        duration: float,
        backend: str,
        practice: bool,
        participants: int = 1,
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
