"""The calibration of a user population against people, on direct control only.

:func:`calibrate_users` runs direct-control trials of a population (the study's own
trials: the default scene, the study's measures) and compares each measure with its
human target (:data:`CALIBRATION_TARGETS`). No assisted condition enters: the
population's parameters are set on direct control alone, and the assisted methods meet
users who were never tuned to them. ``lfdassist users calibrate`` prints the result.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from scipy import stats

from lfdassist.errors import InvalidInputError
from lfdassist.study._protocol import trial_plan
from lfdassist.study._trial import StudyConfig, run_study_trial
from lfdassist.users import PEOPLE_SOURCES

__all__ = [
    "CALIBRATION_TARGETS",
    "CalibrationRow",
    "CalibrationTarget",
    "UserCalibration",
    "calibrate_users",
    "format_calibration",
]


@dataclass(frozen=True)
class CalibrationTarget:
    """A human measure of direct control that a population is fitted to.

    Attributes
    ----------
    measure : str
        The study's per-trial measure (a column of the trials table).
    label : str
        What it is, with its unit.
    value : float
        The people's value.
    tolerance : float
        How far the population's mean may be from it for the fit to hold (same unit).
    source : str
        Where the value comes from.
    """

    measure: str
    label: str
    value: float
    tolerance: float
    source: str


CALIBRATION_TARGETS = (
    CalibrationTarget(
        "time",
        "completion time, s",
        103.0,
        10.3,
        "the paper's Table I, direct control (6 people x 5 trials, mean)",
    ),
    CalibrationTarget(
        "inputs",
        "total joystick input (deflection summed at 100 Hz)",
        2612.0,
        261.2,
        "the paper's Table I, direct control; its rate is not given (docs/users.md)",
    ),
    CalibrationTarget(
        "switching_share",
        "share of time switching modes",
        0.174,
        0.03,
        "Herlant, Holladay and Srinivasa, HRI 2016: able-bodied users of a JACO arm",
    ),
)
"""The human targets of the ``people`` population; tolerances 10 % (time, inputs) and
3 percentage points (switching share) of the population's mean."""


@dataclass(frozen=True)
class CalibrationRow:
    """One target against the population's trials.

    Attributes
    ----------
    target : CalibrationTarget
    mean, sd : float
        Mean and standard deviation over the trials.
    low, high : float
        95 % confidence interval of the mean (Student's t over the trials).
    holds : bool
        Whether the mean is within the target's tolerance.
    """

    target: CalibrationTarget
    mean: float
    sd: float
    low: float
    high: float
    holds: bool


@dataclass(frozen=True, eq=False)
class UserCalibration:
    """What :func:`calibrate_users` found.

    Attributes
    ----------
    population : str
    users, trials : int
        Users drawn, direct-control trials per user.
    rows : tuple of CalibrationRow
        One per target, in the order of :data:`CALIBRATION_TARGETS`.
    success : float
        Share of the trials that finished the task.
    values : dict of str to numpy.ndarray
        Per measure, the value of every trial (user-major).
    sources : dict of str to str
        Per parameter of the population, where its value comes from.
    user : dict
        The user-parameter overrides the trials ran with.
    """

    population: str
    users: int
    trials: int
    rows: tuple[CalibrationRow, ...]
    success: float
    values: dict[str, np.ndarray]
    sources: dict[str, str]
    user: dict[str, object]

    @property
    def holds(self) -> bool:
        """Whether every target's fit holds."""
        return all(r.holds for r in self.rows)


def calibrate_users(
    population: str = "people",
    users: int = 24,
    trials: int = 1,
    seed: int = 0,
    backend: str = "kinematic",
    max_time: float = 180.0,
    user: Mapping[str, object] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> UserCalibration:
    """Run direct-control trials of a population and compare them with people.

    Parameters
    ----------
    population : str, optional
        The population (default the people-calibrated one).
    users : int, optional
        Users drawn (the study's draw for ``users`` users and ``seed``).
    trials : int, optional
        Direct-control trials per user, each with its own seed as in the study.
    seed : int, optional
    backend : {"kinematic", "mujoco"}, optional
    max_time : float, optional
        A trial not done by then fails and counts with this time, s (as in the study).
    user : mapping, optional
        User-parameter overrides (:func:`lfdassist.users.with_overrides`).
    progress : callable, optional
        Called as ``progress(done, total)`` after each trial.

    Returns
    -------
    UserCalibration
    """
    from lfdassist.study._study import check_config

    config = StudyConfig(
        users=users,
        trials=trials,
        methods=("direct",),
        populations=(population,),
        backend=backend,
        seed=seed,
        max_time=max_time,
        user=dict(user or {}),
    )
    check_config(config)
    specs = trial_plan(users, trials, ("direct",), seed, population=population)
    measures = [t.measure for t in CALIBRATION_TARGETS]
    rows: dict[str, list[float]] = {m: [] for m in (*measures, "success")}
    for done, spec in enumerate(specs, start=1):
        metrics = run_study_trial(spec, config).metrics
        for m in rows:
            rows[m].append(float(metrics[m]))  # type: ignore[arg-type]
        if progress is not None:
            progress(done, len(specs))
    values = {m: np.asarray(v) for m, v in rows.items()}
    out = []
    for target in CALIBRATION_TARGETS:
        x = values[target.measure]
        mean = float(np.mean(x))
        sd = float(np.std(x, ddof=1)) if x.size > 1 else 0.0
        half = float(stats.t.ppf(0.975, x.size - 1) * sd / np.sqrt(x.size)) if x.size > 1 else 0.0
        holds = abs(mean - target.value) <= target.tolerance
        out.append(CalibrationRow(target, mean, sd, mean - half, mean + half, holds))
    sources = dict(PEOPLE_SOURCES) if population == "people" else {}
    return UserCalibration(
        population,
        users,
        trials,
        tuple(out),
        float(np.mean(values["success"])),
        values,
        sources,
        dict(config.user),
    )


def _shown(value: float, measure: str) -> str:
    if measure == "switching_share":
        return f"{100 * value:.1f} %"
    return f"{value:.0f}" if measure == "inputs" else f"{value:.1f}"


def format_calibration(result: UserCalibration) -> str:
    """The calibration as text: each target, its value, the simulated one, the sources.

    Parameters
    ----------
    result : UserCalibration

    Returns
    -------
    str
    """
    if not result.rows:
        raise InvalidInputError("calibration: no targets")
    n = result.users * result.trials
    lines = [
        f"population {result.population}: {result.users} users x {result.trials} "
        f"direct-control trials ({n}), success {100 * result.success:.0f} %"
        + (f", overrides {result.user}" if result.user else ""),
        "",
        f"{'target':<52} {'people':>9} {'simulated (sd) [95 % CI]':>34} {'fit':>8}",
    ]
    for r in result.rows:
        t = r.target
        m = t.measure
        sim = f"{_shown(r.mean, m)} ({_shown(r.sd, m)}) [{_shown(r.low, m)}, {_shown(r.high, m)}]"
        fit = f"{'ok' if r.holds else 'OFF'} ±{_shown(t.tolerance, m)}"
        lines.append(f"{t.label:<52} {_shown(t.value, m):>9} {sim:>34} {fit:>8}")
        lines.append(f"    {m}: {t.source}")
    lines.append("")
    lines.append("fit holds" if result.holds else "fit does not hold")
    if result.sources:
        lines.append("")
        lines.append("parameter sources (docs/users.md):")
        width = max(len(k) for k in result.sources)
        lines += [f"  {k:<{width}}  {v}" for k, v in result.sources.items()]
    return "\n".join(lines)
