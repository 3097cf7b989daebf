"""Trials as Ray tasks: one machine's cores or a whole Ray cluster.

Install with ``pip install 'lfdassist[ray]'``. Each trial is one task that needs one CPU;
at most ``workers`` run at a time. Where the trial is written is ``store``:

- ``shared``: the task writes its trial into the study folder, atomically, as a local
  worker does; every node must see the folder at the same path (a shared file system).
  A trial that the sweep's process then does not find is an error that says so.
- ``head``: the task sends the trial back and the process that runs the study (on the
  head node, or wherever the driver runs) writes it; nodes need no shared file system.

A worker that dies during a trial loses only that trial: its writes are atomic, so what
it left is never a finished trial. Ray runs the task again up to ``max_retries`` times (a
task that finds its trial written does not run it again); after that the study stops
with an error, and ``--resume`` runs the trials that are missing.
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Iterator, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from lfdassist.errors import InvalidInputError
from lfdassist.study._executor import TrialFailedError

if TYPE_CHECKING:
    from lfdassist.study._job import TrialJob, TrialResult

__all__ = ["STORES", "RayExecutor"]

STORES = ("shared", "head")
"""Where Ray trials are written: by the worker into the shared folder, or by the driver."""


def lfdassist_trial(job: TrialJob) -> str:
    """The Ray task of ``store="shared"``: run the trial and write it on the worker."""
    return job()


def lfdassist_trial_result(job: TrialJob) -> TrialResult | None:
    """The Ray task of ``store="head"``: run the trial and send it back (None: written)."""
    return None if job.finished() else job.run()


class RayExecutor:
    """Run trials as Ray tasks on a running cluster, or on one started for the purpose.

    Parameters
    ----------
    address : str, optional
        The cluster's address (``ray start --head`` prints it; ``auto`` finds a cluster
        started on this machine). None: connect to the cluster that this process has
        already joined, or else start a local one with ``workers`` CPUs (it ends with
        the run).
    workers : int, optional
        Tasks in flight at once (default: the cluster's CPUs).
    store : {"shared", "head"}, optional
        Where each trial is written (see the module's notes).
    max_retries : int, optional
        Times Ray runs a trial again whose worker or node died.
    """

    def __init__(
        self,
        address: str | None = None,
        workers: int | None = None,
        store: str = "shared",
        max_retries: int = 3,
    ) -> None:
        if workers is not None and workers < 1:
            raise InvalidInputError(f"--workers: expected >= 1, got {workers}")
        if store not in STORES:
            raise InvalidInputError(f"--store: expected one of {', '.join(STORES)}, got {store!r}")
        if max_retries < 0:
            raise InvalidInputError(f"--retries: expected >= 0, got {max_retries}")
        self.address = address
        self.workers = workers
        self.store = store
        self.max_retries = max_retries

    def run(self, jobs: Sequence[TrialJob]) -> Iterator[TrialJob]:
        """Submit the jobs as tasks (``workers`` at a time); yield each when written."""
        try:
            import ray
        except ImportError:
            raise InvalidInputError(
                "--executor ray: Ray is not installed; pip install 'lfdassist[ray]'"
            ) from None
        started = self._connect(ray)
        pending: dict[Any, TrialJob] = {}
        try:
            function = lfdassist_trial if self.store == "shared" else lfdassist_trial_result
            task = ray.remote(num_cpus=1, max_retries=self.max_retries)(function)
            limit = self.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
            queue = iter(jobs)

            def submit(job: TrialJob) -> None:
                # A worker's working folder is not this process's: it gets absolute paths.
                pending[task.remote(replace(job, folder=job.folder.absolute()))] = job

            for job in itertools.islice(queue, limit):
                submit(job)
            while pending:
                (ref,), _ = ray.wait(list(pending), num_returns=1)
                job = pending.pop(ref)
                self._finish(ray, ref, job)
                yield job
                for nxt in itertools.islice(queue, 1):
                    submit(nxt)
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
            if started:
                ray.shutdown()

    def _connect(self, ray: Any) -> bool:
        """Join the cluster; whether this call started it (and so must end it)."""
        if ray.is_initialized():
            return False
        options: dict[str, Any] = {"logging_level": logging.WARNING, "log_to_driver": False}
        if self.address is None:
            options |= {"num_cpus": self.workers, "include_dashboard": False}
        try:
            ray.init(address=self.address, **options)
        except (ConnectionError, RuntimeError) as exc:  # no cluster, or not Ray's there
            raise InvalidInputError(
                f"--address: cannot join a Ray cluster at {self.address or 'a new local one'} "
                f"({' '.join(str(exc).split())[:160]})"
            ) from None
        return True

    def _finish(self, ray: Any, ref: Any, job: TrialJob) -> None:
        """Write or check the trial of a task that ended; a failed task raises."""
        try:
            value = ray.get(ref)
        except ray.exceptions.RayTaskError as exc:
            raise exc.as_instanceof_cause() from None
        except ray.exceptions.RayError as exc:
            raise TrialFailedError(
                f"{job.folder}: trial {job.spec.key}: its Ray task failed "
                f"({type(exc).__name__}, after {self.max_retries} retries); the finished "
                "trials are kept, run again with --resume to continue"
            ) from exc
        if self.store == "head" and value is not None:
            job.save(value)
        if not job.finished():
            raise TrialFailedError(
                f"{job.folder}: trial {job.spec.key} ran on a Ray worker, but its row is not "
                "in this folder: the nodes do not share the file system; use --store head"
            )
