"""Running the trials of a study: in parallel processes, resumable, atomic per trial."""

from __future__ import annotations

import ctypes
import os
import signal
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from lfdassist.errors import InvalidInputError
from lfdassist.io import write_table
from lfdassist.study._protocol import TrialSpec

__all__ = [
    "TrialResult",
    "completed_keys",
    "remove_partial_writes",
    "run_trials",
]


@dataclass(frozen=True, eq=False)
class TrialResult:
    """What one trial produced.

    Attributes
    ----------
    spec : TrialSpec
    metrics : dict
        The trial's measures (one row of the trials table).
    log : pandas.DataFrame
        The step log.
    """

    spec: TrialSpec
    metrics: dict[str, object]
    log: pd.DataFrame


def _paths(out: Path, spec: TrialSpec) -> tuple[Path, Path]:
    return out / "trials" / f"{spec.key}.parquet", out / "logs" / f"{spec.key}.parquet"


def completed_keys(out: Path) -> set[str]:
    """Keys of the trials whose result file exists in ``out`` (finished trials).

    A hidden file (the temporary file of an atomic write, ``.<name>.<token>.tmp.parquet``)
    is never a finished trial.
    """
    folder = out / "trials"
    if not folder.is_dir():
        return set()
    return {p.stem for p in folder.glob("*.parquet") if not p.name.startswith(".")}


def remove_partial_writes(out: Path) -> list[Path]:
    """Delete the temporary files of writes that a killed run left in ``out``; them.

    Only the hidden temporary files of atomic writes in ``trials/`` and ``logs/``
    (``.<name>.<token>.tmp.parquet``); a finished trial's files are never touched.
    """
    removed = []
    for sub in ("trials", "logs"):
        for path in sorted((out / sub).glob(".*.tmp.parquet")):
            path.unlink(missing_ok=True)
            removed.append(path)
    return removed


def _die_with_parent() -> None:
    """A worker's first act: ask the kernel to kill it when the study's process ends.

    Without it a SIGKILL of the study leaves its workers running and writing trials
    (Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)``; elsewhere nothing).
    """
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() == 1:  # the parent ended before the call
        os._exit(1)


_PR_SET_PDEATHSIG = 1


def _save(out: Path, result: TrialResult) -> None:
    """Write the log first, then the trial row: a trial row means a finished trial."""
    trial_path, log_path = _paths(out, result.spec)
    write_table(result.log, log_path)
    spec = result.spec
    row = {
        "key": spec.key,
        "population": spec.population,
        "user": spec.user,
        "method": spec.method,
        "label": spec.label,
        "trial": spec.trial,
        "order": spec.order,
        "seed": spec.seed,
        **result.metrics,
    }
    write_table(pd.DataFrame([row]), trial_path)


def _run_and_save(
    run_one: Callable[[TrialSpec], TrialResult], folder: Path, spec: TrialSpec
) -> str:
    """Run one trial and write it (in a worker process); its key."""
    _save(folder, run_one(spec))
    return spec.key


def run_trials(
    plan: Sequence[TrialSpec],
    run_one: Callable[[TrialSpec], TrialResult],
    out: str | os.PathLike[str],
    workers: int = 1,
    resume: bool = False,
    progress: bool = True,
) -> list[str]:
    """Run the trials of ``plan`` that are not finished yet, writing each as it ends.

    Parameters
    ----------
    plan : sequence of TrialSpec
    run_one : callable
        ``TrialSpec -> TrialResult``; must be picklable (a module-level function or a
        :func:`functools.partial` of one) when ``workers > 1``.
    out : path-like
        Study folder; ``trials/`` and ``logs/`` are written inside.
    workers : int, optional
        Parallel processes (1 runs in this process).
    resume : bool, optional
        Keep finished trials of an earlier run and run only the others. Without it,
        finished trials of an earlier run are an error (nothing is overwritten).
    progress : bool, optional
        Show a progress bar.

    Returns
    -------
    list of str
        Keys of the trials run now.
    """
    folder = Path(out)
    done = completed_keys(folder)
    if done and not resume:
        raise InvalidInputError(
            f"{folder}: holds {len(done)} finished trials of an earlier study; "
            "use --resume to continue it or choose another --out"
        )
    todo = [s for s in plan if s.key not in done]
    columns = [TimeElapsedColumn(), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn()]
    ran: list[str] = []
    with Progress(*columns, disable=not progress, transient=False) as bar:
        task = bar.add_task("trials", total=len(plan), completed=len(plan) - len(todo))
        if workers <= 1:
            for spec in todo:
                _save(folder, run_one(spec))
                ran.append(spec.key)
                bar.advance(task)
        else:
            with ProcessPoolExecutor(max_workers=workers, initializer=_die_with_parent) as pool:
                # Each worker writes its own trials: only the keys come back, not the
                # logs (a trial's log is megabytes; this process would write them all).
                futures = [pool.submit(_run_and_save, run_one, folder, spec) for spec in todo]
                for future in as_completed(futures):
                    ran.append(future.result())
                    bar.advance(task)
    return ran
