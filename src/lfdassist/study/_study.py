"""The whole simulated study: plan, trials, tables, statistics, figures and report.

:func:`run_study` is what ``lfdassist study`` runs. The study folder holds

- ``study.json``: the settings (a resumed study must use the same ones),
- ``trials/<key>.parquet`` and ``logs/<key>.parquet``: one row of measures and the step
  log of every finished trial, each written atomically when the trial ends,
- ``trials.parquet``: all trial rows in one table,
- ``summary.csv``, ``users.csv``, ``stats.json``, ``figures/*.png`` and ``report.md``
  (:func:`lfdassist.study.write_report`).

``study.json`` also records the code that ran the study (``code``: the lfdassist
version and git commit, :func:`lfdassist.study.code_version`) and, when a study was
resumed by other code, the earlier versions (``code_earlier``); neither counts as a
setting when a study is resumed.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
import pandas as pd

from lfdassist.assist import CONTROLLERS, make_controller
from lfdassist.engine import warm_up
from lfdassist.errors import InvalidInputError
from lfdassist.io import read_table, write_table, write_text_atomic
from lfdassist.sim import BACKENDS
from lfdassist.study._executor import Executor, LocalExecutor
from lfdassist.study._figures import belief_plot
from lfdassist.study._lock import study_lock
from lfdassist.study._metrics import TrialMetrics
from lfdassist.study._protocol import TrialSpec, trial_plan
from lfdassist.study._report import summary_table, write_report
from lfdassist.study._runner import (
    LOGS,
    SPEC_COLUMNS,
    TrialJob,
    completed_keys,
    remove_partial_writes,
    run_jobs,
    set_aside_damaged,
)
from lfdassist.study._stats import FriedmanResult
from lfdassist.study._trial import (
    StudyConfig,
    compiled_methods,
    load_skills,
    run_study_trial,
    study_task,
    warm_methods,
)
from lfdassist.study._version import code_version
from lfdassist.users import POPULATIONS, with_overrides
from lfdassist.users import population as draw_population

__all__ = [
    "MAX_SEED",
    "MAX_STUDY_TRIALS",
    "MAX_TRIALS",
    "MAX_USERS",
    "OpenStudy",
    "StudyOutcome",
    "check_config",
    "open_study",
    "run_study",
    "study_plan",
]

MAX_USERS = 10_000
"""Most simulated users per population a study may draw."""
MAX_TRIALS = 1_000
"""Most trials per user and method."""
MAX_STUDY_TRIALS = 1_000_000
"""Most trials of one study (users x trials x methods x populations)."""
MAX_SEED = 2**32 - 1
"""Largest study seed (seeds are 0 to this; each trial's seed derives from it)."""

_OUTPUTS = (
    *("trials", "logs", "figures", "damaged"),
    *("trials.parquet", "summary.csv", "users.csv", "stats.json"),
)
_OUTPUTS_TEXT = ("report.md", "study.json")


@dataclass(frozen=True, eq=False)
class StudyOutcome:
    """What a finished study produced.

    Attributes
    ----------
    out : pathlib.Path
        The study folder.
    trials : pandas.DataFrame
        One row per trial (the ``trials.parquet`` table).
    summary : pandas.DataFrame
        The Table I layout per population and method (``summary.csv``).
    stats : dict
        Friedman and Conover results per population and metric.
    ran : list of str
        Keys of the trials run by this call (the others were resumed).
    """

    out: Path
    trials: pd.DataFrame
    summary: pd.DataFrame
    stats: dict[str, dict[str, FriedmanResult]]
    ran: list[str]


def check_config(config: StudyConfig) -> None:
    """Refuse settings that cannot run, naming the one that is wrong.

    Sizes are bounded (:data:`MAX_USERS`, :data:`MAX_TRIALS`, :data:`MAX_STUDY_TRIALS`)
    and the seed is 0 to :data:`MAX_SEED`, before anything is drawn or allocated.
    """
    if config.users < 1 or config.trials < 1:
        raise InvalidInputError(
            f"study: need >= 1 user and >= 1 trial, got users={config.users}, "
            f"trials={config.trials}"
        )
    if config.users > MAX_USERS:
        raise InvalidInputError(f"--users: expected at most {MAX_USERS}, got {config.users}")
    if config.trials > MAX_TRIALS:
        raise InvalidInputError(f"--trials: expected at most {MAX_TRIALS}, got {config.trials}")
    if not 0 <= config.seed <= MAX_SEED:
        raise InvalidInputError(f"--seed: expected 0 to {MAX_SEED}, got {config.seed}")
    total = config.users * config.trials * len(config.methods) * len(config.populations)
    if total > MAX_STUDY_TRIALS:
        raise InvalidInputError(
            f"study: {total} trials (users x trials x methods x populations); expected at "
            f"most {MAX_STUDY_TRIALS}, run fewer users or trials"
        )
    if not config.methods or len(set(config.methods)) != len(config.methods):
        raise InvalidInputError(f"--methods: expected distinct names, got {list(config.methods)}")
    for m in config.methods:
        if m not in CONTROLLERS:
            raise InvalidInputError(
                f"--methods: unknown method {m!r}; expected some of {', '.join(CONTROLLERS)}"
            )
    if not config.populations or len(set(config.populations)) != len(config.populations):
        raise InvalidInputError(
            f"--population: expected distinct names, got {list(config.populations)}"
        )
    for p in config.populations:
        if p not in POPULATIONS:
            raise InvalidInputError(
                f"--population: unknown population {p!r}; expected some of {', '.join(POPULATIONS)}"
            )
    if config.backend not in BACKENDS:
        raise InvalidInputError(
            f"--backend: expected one of {', '.join(BACKENDS)}, got {config.backend!r}"
        )
    task = study_task(config.task)  # a bad file: one line naming the file and the key
    if config.layout not in task.layout_names:
        raise InvalidInputError(
            f"--layout: expected one of {', '.join(task.layout_names)} (the layouts of the "
            f"task {task.name}), got {config.layout!r}"
        )
    skills = load_skills(config.skills)
    missing = [s.name for s in task.subtasks if s.name not in skills]
    needing = [m for m in config.methods if m != "direct"]
    if missing and needing:
        raise InvalidInputError(
            f"--task {config.task}: {', '.join(needing)} take each subtask's skill by its "
            f"name, and there is none for {', '.join(repr(m) for m in missing)} (the "
            f"skills: {', '.join(skills)})"
        )
    if not (np.isfinite(config.max_time) and config.max_time > 0):
        raise InvalidInputError(f"--max-time: expected > 0 s, got {config.max_time}")
    if config.user:
        for name in config.populations:  # every drawn user must stay valid
            for drawn in draw_population(name, config.users, seed=config.seed):
                try:
                    with_overrides(drawn, config.user)
                except InvalidInputError as exc:
                    raise InvalidInputError(f"--user: {exc}") from None
    if config.skills is not None:
        load_skills(config.skills)  # a folder that does not hold the skills: refused here
    for method, params in config.params.items():
        if method not in config.methods:
            raise InvalidInputError(
                f"--param: method {method!r} is not among --methods {list(config.methods)}"
            )
        skills = load_skills(config.skills)
        make_controller(method, skills["reach"], params, config.scale)


def study_plan(config: StudyConfig) -> list[TrialSpec]:
    """Every trial of the study: per population, the counterbalanced protocol."""
    plan: list[TrialSpec] = []
    for population in config.populations:
        plan += trial_plan(
            config.users, config.trials, config.methods, config.seed, population=population
        )
    return plan


def _settings(config: StudyConfig) -> dict[str, object]:
    settings = asdict(config)
    if config.task == "pour":  # the study.json of folders from before there was a choice
        del settings["task"]
    settings["methods"] = list(config.methods)
    settings["populations"] = list(config.populations)
    settings["params"] = {m: dict(v) for m, v in config.params.items()}
    settings["user"] = dict(config.user)
    return settings


def _prepare(out: Path, config: StudyConfig, resume: bool, overwrite: bool) -> None:
    """Check ``out`` against the settings; clear an earlier study when asked to.

    Called while this process holds the folder (:func:`study_lock`): the temporary files
    of a write that a killed run left are removed here.
    """
    remove_partial_writes(out)
    code = code_version()
    earlier: list[dict[str, object]] = []
    if resume:
        expected = set(SPEC_COLUMNS) | {f.name for f in fields(TrialMetrics)}
        for key, why in set_aside_damaged(out, expected):
            print(
                f"lfdassist: trial {key}: {why}; moved to {out / 'damaged'}, it runs again",
                file=sys.stderr,
            )
    settings = _settings(config)
    saved_path = out / "study.json"
    if overwrite:
        found = [n for n in (*_OUTPUTS, *_OUTPUTS_TEXT) if (out / n).exists()]
        if found and not saved_path.exists():
            raise InvalidInputError(
                f"{out}: --overwrite refused, the folder holds {', '.join(found)} but no "
                "study.json, so it is not a study folder; choose another --out"
            )
        for name in found:
            path = out / name
            if path.is_dir():
                shutil.rmtree(path)
            elif path.exists():
                path.unlink()
    elif (finished := completed_keys(out)) and not resume:
        raise InvalidInputError(
            f"{out}: holds {len(finished)} finished trials of an earlier study; "
            "use --resume to continue it, --overwrite to replace it, or another --out"
        )
    elif not saved_path.exists() and finished:
        raise InvalidInputError(
            f"{out}: --resume refused, the folder holds {len(finished)} finished trials but "
            "no study.json, so their settings are unknown; choose another --out"
        )
    elif finished:
        saved = json.loads(saved_path.read_text(encoding="utf-8"))
        earlier = [c for c in saved.pop("code_earlier", []) if isinstance(c, dict)]
        before = saved.pop("code", None)
        if isinstance(before, dict) and before != json.loads(json.dumps(code)):
            earlier = [c for c in earlier if c != before] + [before]
        if saved != json.loads(json.dumps(settings)):
            changed = sorted(k for k in settings if saved.get(k) != settings[k])
            raise InvalidInputError(
                f"{out}: --resume with other settings than the study there "
                f"(differs in {', '.join(changed) or 'format'}); use the same ones or "
                "another --out"
            )
    out.mkdir(parents=True, exist_ok=True)
    record: dict[str, object] = {**settings, "code": code}
    if earlier:
        record["code_earlier"] = earlier
    write_text_atomic(saved_path, json.dumps(record, indent=1) + "\n")


def _trials_table(out: Path, plan: list[TrialSpec]) -> pd.DataFrame:
    """The rows of the planned trials, in plan order."""
    rows = [read_table(out / "trials" / f"{spec.key}.parquet") for spec in plan]
    return pd.concat(rows, ignore_index=True)


def _belief_figures(
    out: Path, plan: list[TrialSpec], methods: tuple[str, ...]
) -> list[tuple[str, str]]:
    """Belief over time in the first trial of user 0 with each assisted method."""
    from lfdassist.episode import GOAL_NAMES

    figures = []
    first = [s for s in plan if s.user == 0 and s.trial == 0 and s.method != "direct"]
    order = {m: i for i, m in enumerate(methods)}
    for spec in sorted(first, key=lambda s: (s.population, order[s.method])):
        log = read_table(out / "logs" / f"{spec.key}.parquet")
        columns = [f"p_{n}" for n in GOAL_NAMES]
        if log.empty or not set(columns) <= set(log.columns):
            continue
        name = f"figures/belief_{spec.population}_{spec.method}.png"
        # Named as its files are: the trial index from 0 (``..._t00``), the log's key.
        title = f"{spec.method}, {spec.population} user 0, trial 0 ({spec.key})"
        belief_plot(
            log["t"].to_numpy(),
            log[columns].to_numpy(float),
            GOAL_NAMES,
            out / name,
            title,
            subtask=log["subtask"].to_numpy(),
            intended=log["intended"].to_numpy() if "intended" in log else None,
        )
        figures.append((f"Belief over time: {title}", name))
    return figures


@dataclass(frozen=True, eq=False)
class OpenStudy:
    """A study whose folder this process holds and has checked: ready to run its trials.

    Attributes
    ----------
    config : StudyConfig
    folder : pathlib.Path
    plan : list of TrialSpec
        Every trial of the study, finished or not.
    engine : str
    """

    config: StudyConfig
    folder: Path
    plan: list[TrialSpec]
    engine: str = "auto"
    logs: str = "full"

    def jobs(self) -> list[TrialJob]:
        """The trials not finished yet, as jobs for an executor."""
        done = completed_keys(self.folder)
        run_one = functools.partial(run_study_trial, config=self.config, engine=self.engine)
        return [
            TrialJob(run_one, self.folder, s, self.logs) for s in self.plan if s.key not in done
        ]

    def finish(self, ran: list[str]) -> StudyOutcome:
        """Write the trials table and the report once every trial is finished.

        The temporary files of writes that a killed worker left (its trial ran again) are
        removed first: no trial of the study is running any more.
        """
        config, folder, plan = self.config, self.folder, self.plan
        remove_partial_writes(folder)
        trials = _trials_table(folder, plan)
        write_table(trials, folder / "trials.parquet")
        settings: dict[str, object] = {
            "users per population": config.users,
            "trials per method": config.trials,
            "methods": ", ".join(config.methods),
            "populations": ", ".join(config.populations),
            "backend": config.backend,
            "seed": config.seed,
            "max time (s)": config.max_time,
            "skills": config.skills or "shipped",
            "layout": f"{config.layout} (the distractor {_DISTRACTOR[config.layout]})"
            if config.layout in _DISTRACTOR and config.task == "pour"
            else config.layout,
        }
        if config.task != "pour":
            settings["task"] = config.task
        if config.params:
            settings["params"] = json.dumps({m: dict(v) for m, v in config.params.items()})
        figures = _belief_figures(folder, plan, config.methods)
        record = json.loads((folder / "study.json").read_text(encoding="utf-8"))
        stats = write_report(
            trials,
            config.methods,
            folder,
            settings,
            figures,
            code=record.get("code"),
            code_earlier=record.get("code_earlier", []),
        )
        summary = summary_table(trials, config.methods)
        return StudyOutcome(folder, trials, summary, stats, ran)


_DISTRACTOR = {"paper": "on the carry path", "clear": "off every path"}


@contextmanager
def open_study(
    config: StudyConfig,
    out: str | os.PathLike[str],
    resume: bool = False,
    overwrite: bool = False,
    engine: str = "auto",
    verbose: bool = False,
    logs: str = "full",
) -> Iterator[OpenStudy]:
    """Check the settings, hold the study folder and check it, for as long as the block runs.

    What :func:`run_study` does before and after running the trials, for a caller that
    runs the trials of several studies on one executor (:mod:`lfdassist.sweep`).
    Parameters as :func:`run_study`'s.

    Yields
    ------
    OpenStudy

    With ``verbose``, the loading (the first time: the compiling) of the compiled loop is
    announced on stderr with its duration.
    """
    check_config(config)
    compiled = compiled_methods(config, engine)
    if logs not in LOGS:
        raise InvalidInputError(f"--logs: expected one of {', '.join(LOGS)}, got {logs!r}")
    if resume and overwrite:
        raise InvalidInputError("--resume and --overwrite: choose one")
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise InvalidInputError(f"{folder}: --out is a file; expected a study folder")
    with study_lock(folder):
        _prepare(folder, config, resume, overwrite)
        if compiled:
            # Load (or, the first time, compile) the loop here, once: the workers are
            # forked from this process and find it ready.
            _say(verbose, COMPILE_NOTE)
            started = time.perf_counter()
            warm_up()
            _say(
                verbose, f"  the simulation's loop is ready ({time.perf_counter() - started:.1f} s)"
            )
        plan = study_plan(config)
        # The kernels the trials call outside the loop, likewise (the controllers').
        _say(verbose, WARM_NOTE)
        started = time.perf_counter()
        done = completed_keys(folder)
        warm_methods([s for s in plan if s.key not in done], config, engine)
        _say(verbose, f"  the controllers are ready ({time.perf_counter() - started:.1f} s)")
        yield OpenStudy(config, folder, plan, engine, logs)


def run_study(
    config: StudyConfig,
    out: str | os.PathLike[str],
    workers: int = 1,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    engine: str = "auto",
    executor: Executor | None = None,
    logs: str = "full",
) -> StudyOutcome:
    """Run the study of ``config`` into ``out`` and write its report.

    Parameters
    ----------
    config : StudyConfig
    out : path-like
        Study folder.
    workers : int, optional
        Parallel processes for the trials.
    resume : bool, optional
        Continue a study in ``out`` that was stopped: its finished trials are kept and
        only the others run (the settings must be the same).
    overwrite : bool, optional
        Delete the outputs of an earlier study in ``out`` first.
    progress : bool, optional
        Show a progress bar over the trials.
    engine : {"auto", "python"}, optional
        Where the trials run (:data:`lfdassist.study.ENGINES`), for debugging: ``auto``
        runs the kinematic trials of the ``dmp``, ``hindsight`` and ``direct`` methods in
        the compiled loop of :mod:`lfdassist.engine`, ``python`` every trial in
        :func:`lfdassist.episode.run_episode`; both give the same trials.
    executor : Executor, optional
        Where the trials run (default: ``LocalExecutor(workers)``; see
        :class:`lfdassist.study.RayExecutor`). The same settings give the same trials on
        any executor.
    logs : {"full", "compact", "none"}, optional
        What to keep of each trial's step log (:data:`lfdassist.study.LOGS`); the trial
        rows, the measures and the report's tables are the same with each.

    Returns
    -------
    StudyOutcome
    """
    check_config(config)
    if workers < 1:
        raise InvalidInputError(f"--workers: expected >= 1, got {workers}")
    with open_study(config, out, resume, overwrite, engine, progress, logs) as study:
        jobs = study.jobs()
        _say(
            progress,
            f"running {len(jobs)} of {len(study.plan)} trials on {workers} process(es)",
        )
        started = time.perf_counter()
        ended = run_jobs(jobs, executor or LocalExecutor(workers), progress, len(study.plan))
        _say(progress, f"  trials done ({time.perf_counter() - started:.1f} s); writing the report")
        started = time.perf_counter()
        outcome = study.finish([job.spec.key for job in ended])
        _say(progress, f"  report written ({time.perf_counter() - started:.1f} s)")
        return outcome


COMPILE_NOTE = (
    "loading the simulation's compiled loop (the first time on a machine: compiling it, "
    "50-95 s on a shared 2-core machine, by its load; cached on disk afterwards)"
)
"""What a study says before it loads its compiled loop."""

WARM_NOTE = (
    "loading the controllers' kernels: a tenth of a second of one trial per method (the "
    "first time on a machine: compiling them, 8-25 s here)"
)
"""What a study says before it warms the controllers (:func:`warm_methods`)."""


def _say(verbose: bool, text: str) -> None:
    """Print a stage of the study on stderr when ``verbose``."""
    if verbose:
        print(text, file=sys.stderr, flush=True)
