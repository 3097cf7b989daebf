"""Where trials run: the executor protocol and the local process pool.

An executor takes trial jobs (:class:`lfdassist.study.TrialJob`: run one trial, write it
atomically into its study folder) and yields each job as it finishes, in any order. The
runner (:func:`lfdassist.study.run_jobs`) shows the progress and collects the keys; the
executor only decides where the jobs run. :class:`LocalExecutor`, this machine's
processes, is the default; :class:`lfdassist.study.RayExecutor` runs them as Ray tasks.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import TYPE_CHECKING, Protocol

from threadpoolctl import threadpool_limits

from lfdassist.errors import InvalidInputError, LfdassistError

if TYPE_CHECKING:
    from lfdassist.study._job import TrialJob

__all__ = ["Executor", "LocalExecutor", "TrialFailedError"]


class TrialFailedError(LfdassistError):
    """A trial could not be run or written where it ran (its worker died, say).

    The message names the study folder and the trial; the trials finished before it are
    kept, and ``--resume`` runs the others.
    """


class Executor(Protocol):
    """Runs trial jobs; how and where is the executor's business."""

    def run(self, jobs: Sequence[TrialJob]) -> Iterator[TrialJob]:
        """Run every job of ``jobs`` once and yield each when its trial is written.

        An error of a job ends the iteration with that error; the trials written until
        then stay written (a later ``--resume`` keeps them).
        """
        ...


class LocalExecutor:
    """Run trials on the local machine: in ``workers`` forked processes, or in this one.

    Parameters
    ----------
    workers : int, optional
        Parallel processes; 1 runs the trials in this process, one after the other.
    """

    def __init__(self, workers: int = 1) -> None:
        if workers < 1:
            raise InvalidInputError(f"--workers: expected >= 1, got {workers}")
        self.workers = workers

    def run(self, jobs: Sequence[TrialJob]) -> Iterator[TrialJob]:
        """Run the jobs here or in the pool, yielding each as it finishes."""
        if self.workers <= 1:
            with threadpool_limits(limits=1):  # one core per process, as in the workers
                for job in jobs:
                    job()
                    yield job
            return
        with ProcessPoolExecutor(max_workers=self.workers, initializer=_init_worker) as pool:
            # Each worker writes its own trials: only the keys come back, not the logs (a
            # trial's log is megabytes; this process would write them all).
            futures = {pool.submit(job): job for job in jobs}
            for future in as_completed(futures):
                job = futures[future]
                try:
                    future.result()
                except BrokenProcessPool as exc:
                    raise TrialFailedError(
                        f"{job.folder}: trial {job.spec.key}: a worker process died; the "
                        "finished trials are kept, run again with --resume to continue"
                    ) from exc
                yield job


def _init_worker() -> None:
    """A worker's set-up: die with the study, and hold BLAS to one thread.

    The workers already fill the cores; a BLAS thread per core in each of them
    oversubscribes them and slows the trials down (the results are the same).
    """
    _die_with_parent()
    _BLAS_LIMIT.append(threadpool_limits(limits=1))


_BLAS_LIMIT: list[object] = []
"""The worker's BLAS limit, kept for the worker's life."""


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
