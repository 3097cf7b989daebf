"""Running the trials of a study on an executor: resumable, each trial written atomically.

The job of one trial (:class:`TrialJob`, :class:`TrialResult`, how a trial is written) is
``_job``; this module re-exports it.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path

from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from lfdassist.errors import InvalidInputError
from lfdassist.study._executor import Executor, LocalExecutor
from lfdassist.study._job import LOGS, SPEC_COLUMNS, TrialJob, TrialResult, compact_log
from lfdassist.study._protocol import TrialSpec

__all__ = [
    "LOGS",
    "SPEC_COLUMNS",
    "TrialJob",
    "TrialResult",
    "compact_log",
    "completed_keys",
    "remove_partial_writes",
    "run_jobs",
    "run_trials",
]


def completed_keys(out: Path) -> set[str]:
    """Keys of the trials whose result file exists in ``out`` (finished trials).

    A hidden file (the temporary file of an atomic write, ``.<name>.<token>.tmp.parquet``)
    is never a finished trial.
    """
    folder = out / "trials"
    if not folder.is_dir():
        return set()
    return {p.stem for p in folder.glob("*.parquet") if not p.name.startswith(".")}


def set_aside_damaged(out: Path, columns: set[str]) -> list[tuple[str, str]]:
    """Move finished trials whose files are damaged to ``out/damaged``; ``(key, why)`` each.

    A trial row must be one readable row with exactly ``columns`` and its own key, and its
    step log a readable Parquet file. A trial moved aside counts as not finished, so
    ``--resume`` runs it again.
    """
    import pyarrow.parquet as pq

    damaged: list[tuple[str, str]] = []
    for key in sorted(completed_keys(out)):
        trial, log = out / "trials" / f"{key}.parquet", out / "logs" / f"{key}.parquet"
        why = None
        try:
            row = pq.read_table(trial)
        except Exception:  # any defect of the file: pyarrow raises several kinds
            why = "its trial row is not a readable Parquet file"
        else:
            if set(row.column_names) != columns:
                why = (
                    "its trial row has other columns than this study's (a trial of "
                    "another version of lfdassist?)"
                )
            elif row.num_rows != 1 or row.column("key").to_pylist() != [key]:
                why = "its trial row is not one row of its own key"
        if why is None:
            if not log.is_file():
                why = "its step log is missing"
            else:
                try:
                    pq.read_schema(log)
                except Exception:
                    why = "its step log is not a readable Parquet file"
        if why is not None:
            aside = out / "damaged"
            for sub, path in (("trials", trial), ("logs", log)):
                if path.exists():
                    (aside / sub).mkdir(parents=True, exist_ok=True)
                    path.replace(aside / sub / path.name)
            damaged.append((key, why))
    return damaged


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


def run_jobs(
    jobs: Sequence[TrialJob],
    executor: Executor,
    progress: bool = True,
    total: int | None = None,
) -> list[TrialJob]:
    """Run ``jobs`` on ``executor`` with one progress bar; the jobs in the order they ended.

    Parameters
    ----------
    jobs : sequence of TrialJob
        The trials to run now (of one study, or of every study of a sweep).
    executor : Executor
    progress : bool, optional
        Show a progress bar.
    total : int, optional
        All trials the bar counts, finished ones included (default: ``len(jobs)``).
    """
    total = len(jobs) if total is None else total
    columns = [TimeElapsedColumn(), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn()]
    ended: list[TrialJob] = []
    with Progress(*columns, disable=not progress, transient=False) as bar:
        task = bar.add_task("trials", total=total, completed=total - len(jobs))
        for job in executor.run(jobs):
            ended.append(job)
            bar.advance(task)
    return ended


def run_trials(
    plan: Sequence[TrialSpec],
    run_one: Callable[[TrialSpec], TrialResult],
    out: str | os.PathLike[str],
    workers: int = 1,
    resume: bool = False,
    progress: bool = True,
    executor: Executor | None = None,
) -> list[str]:
    """Run the trials of ``plan`` that are not finished yet, writing each as it ends.

    Parameters
    ----------
    plan : sequence of TrialSpec
    run_one : callable
        ``TrialSpec -> TrialResult``; must be picklable (a module-level function or a
        :func:`functools.partial` of one) unless it runs in this process.
    out : path-like
        Study folder; ``trials/`` and ``logs/`` are written inside.
    workers : int, optional
        Parallel processes (1 runs in this process) of the default executor.
    resume : bool, optional
        Keep finished trials of an earlier run and run only the others. Without it,
        finished trials of an earlier run are an error (nothing is overwritten).
    progress : bool, optional
        Show a progress bar.
    executor : Executor, optional
        Where the trials run (default: ``LocalExecutor(workers)``).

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
    todo = [TrialJob(run_one, folder, s) for s in plan if s.key not in done]
    ended = run_jobs(todo, executor or LocalExecutor(workers), progress, total=len(plan))
    return [job.spec.key for job in ended]
