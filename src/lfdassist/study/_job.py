"""One trial as a job: run it and write its row and step log into the study folder.

Below both the runner (``_runner``) and the executors (``_executor``, ``_ray``), which
pass jobs around without knowing how a trial is run or written.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from lfdassist.errors import InvalidInputError
from lfdassist.io import write_table
from lfdassist.study._protocol import TrialSpec

__all__ = ["LOGS", "SPEC_COLUMNS", "TrialJob", "TrialResult", "compact_log", "trial_paths"]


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


def trial_paths(out: Path, spec: TrialSpec) -> tuple[Path, Path]:
    """The trial row's and the step log's files of ``spec`` in study folder ``out``."""
    return out / "trials" / f"{spec.key}.parquet", out / "logs" / f"{spec.key}.parquet"


SPEC_COLUMNS = ("key", "population", "user", "method", "label", "trial", "order", "seed")
"""The columns of a trial row that name the trial (its measures follow)."""


LOGS = ("full", "compact", "none")
"""What a study keeps of each trial's step log (``--logs``): every column as computed
(default); floats stored as float32 (about half the size, 7 significant digits); none (an
empty table with the columns: the belief figures are left out)."""


def compact_log(log: pd.DataFrame, mode: str) -> pd.DataFrame:
    """The step log as ``mode`` (one of :data:`LOGS`) keeps it."""
    if mode == "full":
        return log
    if mode == "none":
        return log.iloc[:0]
    if mode == "compact":
        floats = log.select_dtypes("float64").columns
        return log.astype(dict.fromkeys(floats, "float32"))
    raise InvalidInputError(f"--logs: expected one of {', '.join(LOGS)}, got {mode!r}")


def _save(out: Path, result: TrialResult, logs: str = "full") -> None:
    """Write the log first, then the trial row: a trial row means a finished trial."""
    trial_path, log_path = trial_paths(out, result.spec)
    write_table(compact_log(result.log, logs), log_path, zstd=True)
    spec = result.spec
    row = {name: getattr(spec, name) for name in SPEC_COLUMNS} | result.metrics
    write_table(pd.DataFrame([row]), trial_path)


@dataclass(frozen=True, eq=False)
class TrialJob:
    """One trial to run and write into its study folder; picklable, it travels to workers.

    Attributes
    ----------
    run_one : callable
        ``TrialSpec -> TrialResult`` (a module-level function or a
        :func:`functools.partial` of one).
    folder : pathlib.Path
        The study folder.
    spec : TrialSpec
    logs : str
        What to keep of the step log (:data:`LOGS`).
    """

    run_one: Callable[[TrialSpec], TrialResult]
    folder: Path
    spec: TrialSpec
    logs: str = "full"

    def __call__(self) -> str:
        """Run the trial and write it where the job runs; the trial's key.

        A trial whose row is there already is not run again: a job that runs twice (a
        retry after a worker died between the write and the reply) writes once.
        """
        if not self.finished():
            self.save(self.run())
        return self.spec.key

    def run(self) -> TrialResult:
        """Run the trial without writing it."""
        return self.run_one(self.spec)

    def save(self, result: TrialResult) -> None:
        """Write ``result`` into the study folder (log first, then the row)."""
        _save(self.folder, result, self.logs)

    def finished(self) -> bool:
        """Whether the trial's row is in the study folder."""
        return trial_paths(self.folder, self.spec)[0].is_file()
