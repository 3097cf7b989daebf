"""A sweep: every cell of a grid as a study, all their trials on one executor.

:func:`run_sweep` is what ``lfdassist sweep`` runs. The sweep folder holds

- ``sweep.json``: the cells and their settings (a resumed sweep must have the same ones),
- ``cells/<name>/``: one ordinary study folder per cell (:func:`lfdassist.study.run_study`'s
  outputs, resumable the same way),
- ``sweep.parquet``: one row per cell, population and method (:func:`sweep_table`),
- ``figures/<measure>_vs_<parameter>.png`` and ``sweep.md``.

Every cell is checked before anything runs; then every cell's folder is held and checked
(:func:`lfdassist.study.open_study`), and the unfinished trials of all cells go to the
executor together, so the cores stay busy across the cells, under one progress bar.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import ExitStack, contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

import pandas as pd

from lfdassist.errors import InvalidInputError
from lfdassist.io import write_table, write_text_atomic
from lfdassist.study import (
    Executor,
    LocalExecutor,
    OpenStudy,
    StudyOutcome,
    TrialJob,
    default_workers,
    load_skills,
    markdown_table,
    open_study,
    run_jobs,
)
from lfdassist.sweep._figures import MEASURES, parameter_plot
from lfdassist.sweep._grid import SweepCell, SweepGrid
from lfdassist.sweep._sensitivity import PAPER_RATIOS, sensitivity_plot, sensitivity_table
from lfdassist.sweep._table import parameter_column, sweep_table

__all__ = ["SweepOutcome", "check_ray_address", "run_sweep"]

CONNECT_TIMEOUT = 3.0
"""How long a cluster's address may take to accept a connection, s."""


def check_ray_address(address: str | None, timeout: float = CONNECT_TIMEOUT) -> None:
    """Refuse, within ``timeout``, a Ray address that nothing listens on.

    Parameters
    ----------
    address : str or None
        ``HOST:PORT`` or ``ray://HOST:PORT``; None, ``auto`` and ``local`` are left to
        Ray (a new local cluster, or the one started on this machine).
    timeout : float, optional
        s.

    Raises
    ------
    InvalidInputError
        Naming ``--address``, the address and why (an unknown host, refused, timed out).
    """
    if address is None or address in ("auto", "local"):
        return
    text = address.split("://", 1)[1] if "://" in address else address
    host, colon, port_text = text.rstrip("/").rpartition(":")
    if not colon or not host or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise InvalidInputError(
            f"--address: expected HOST:PORT (ray start --head prints it), got {address!r}"
        )
    host = host.strip("[]")
    try:
        with socket.create_connection((host, int(port_text)), timeout=timeout):
            pass
    except socket.gaierror:
        raise InvalidInputError(f"--address: unknown host {host!r} in {address!r}") from None
    except OSError as exc:
        why = f"timed out after {timeout:g} s" if isinstance(exc, TimeoutError) else exc.strerror
        raise InvalidInputError(
            f"--address: no Ray cluster answers at {address} ({why}); start one with "
            "ray start --head, or give its address"
        ) from None


@dataclass(frozen=True, eq=False)
class SweepOutcome:
    """What a finished sweep produced.

    Attributes
    ----------
    out : pathlib.Path
        The sweep folder.
    table : pandas.DataFrame
        The ``sweep.parquet`` table.
    studies : dict of str to StudyOutcome
        Each cell's study, by cell name.
    ran : int
        Trials run by this call (the others were finished before).
    """

    out: Path
    table: pd.DataFrame
    studies: dict[str, StudyOutcome]
    ran: int


def _cells_json(grid: SweepGrid) -> dict[str, object]:
    cells = []
    for cell in grid.cells:
        settings = asdict(cell.config)
        settings["params"] = {m: dict(v) for m, v in cell.config.params.items()}
        cells.append({"name": cell.name, "overrides": dict(cell.overrides), "settings": settings})
    return json.loads(json.dumps({"parameters": list(grid.parameters), "cells": cells}))


def _check_folder(out: Path, grid: SweepGrid, resume: bool) -> None:
    """Refuse a folder that holds another sweep, or a resume of a changed grid."""
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"{out}: --out is a file; expected a sweep folder")
    saved_path = out / "sweep.json"
    if not saved_path.exists():
        if resume and (out / "cells").is_dir() and any((out / "cells").iterdir()):
            raise InvalidInputError(
                f"{out}: --resume refused, the folder holds cells but no sweep.json; "
                "choose another --out"
            )
        return
    if not resume:
        raise InvalidInputError(
            f"{out}: holds a sweep (sweep.json); use --resume to continue it or another --out"
        )
    try:
        saved = json.loads(saved_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) else "not JSON"
        raise InvalidInputError(
            f"{saved_path}: --resume refused, the sweep's record is damaged ({why}); "
            "choose another --out"
        ) from None
    if not isinstance(saved, dict) or not isinstance(saved.get("cells"), list):
        raise InvalidInputError(
            f"{saved_path}: --resume refused, not a sweep's record (no list of cells); "
            "choose another --out"
        )
    if saved != _cells_json(grid):
        before = {str(c.get("name")): c for c in saved["cells"] if isinstance(c, dict)}
        now = {c["name"]: c for c in _cells_json(grid)["cells"]}  # type: ignore[attr-defined]
        changed = sorted(set(before) ^ set(now)) or sorted(
            n for n in now if before.get(n) != now[n]
        )
        raise InvalidInputError(
            f"{out}: --resume with another grid than the sweep there (cells "
            f"{', '.join(changed[:3]) or 'parameters'} differ); use the same grid or another --out"
        )


def run_sweep(
    grid: SweepGrid,
    out: str | os.PathLike[str],
    executor: Executor | None = None,
    resume: bool = False,
    progress: bool = True,
) -> SweepOutcome:
    """Run every cell of ``grid`` into ``out`` and write the sweep's table and figures.

    Parameters
    ----------
    grid : SweepGrid
        The cells (:func:`lfdassist.sweep.read_grid`), each already checked.
    out : path-like
        Sweep folder.
    executor : Executor, optional
        Where the trials run (default: :class:`lfdassist.study.LocalExecutor` with
        every core). The same grid gives the same numbers on any executor.
    resume : bool, optional
        Continue a sweep in ``out`` that was stopped: every finished trial is kept and
        only the others run (the grid must be the same).
    progress : bool, optional
        Show one progress bar over the trials of every cell, and each stage (loading the
        compiled code, the trials, the reports) with its duration on stderr.

    Returns
    -------
    SweepOutcome
    """
    folder = Path(out).absolute()
    _check_folder(folder, grid, resume)
    executor = executor or LocalExecutor(default_workers())
    with ExitStack() as stack:
        # The first cell announces the loading (the first time: the compiling) of the
        # compiled loop and the controllers' kernels; the other cells find them loaded.
        started = time.perf_counter()
        studies = [
            stack.enter_context(
                open_study(
                    c.config, folder / "cells" / c.name, resume=resume, verbose=progress and k == 0
                )
            )
            for k, c in enumerate(grid.cells)
        ]
        _say(progress, f"  {len(studies)} cells ready ({time.perf_counter() - started:.1f} s)")
        write_text_atomic(folder / "sweep.json", json.dumps(_cells_json(grid), indent=1) + "\n")
        jobs: list[TrialJob] = [job for study in studies for job in study.jobs()]
        total = sum(len(study.plan) for study in studies)
        _say(progress, f"running {len(jobs)} of {total} trials of {len(studies)} cells")
        started = time.perf_counter()
        ended = run_jobs(jobs, executor, progress, total)
        _say(
            progress,
            f"  trials done ({time.perf_counter() - started:.1f} s); writing the cells' "
            "reports and the sweep's table and figures",
        )
        started = time.perf_counter()
        ran: dict[Path, list[str]] = {}
        for job in ended:
            ran.setdefault(job.folder, []).append(job.spec.key)
        finished = _finish(studies, ran, progress)
        outcomes = {cell.name: o for cell, o in zip(grid.cells, finished, strict=True)}
        _say(
            progress,
            f"  {len(studies)} cells' reports written ({time.perf_counter() - started:.1f} s); "
            "drawing the sweep's table and figures",
        )
    drawing = time.perf_counter()
    # The sweep's own figures (two per measure and parameter) took 8 s of a 20-cell sweep
    # after the last cell's report: the tick says that time too.
    with _ticking(progress, lambda elapsed: f"  the sweep's table and figures ({elapsed:.1f} s)"):
        table = sweep_table([(c.name, c.config, outcomes[c.name].summary) for c in grid.cells])
        write_table(table, folder / "sweep.parquet")
        figures = _figures(table, grid, folder)
        stats = {c.name: outcomes[c.name].stats for c in grid.cells}
        sensitivity = sensitivity_table(table, stats, grid.parameters)
        sensitivity_figures = []
        if len(sensitivity):
            write_table(sensitivity, folder / "sensitivity.csv")
            for parameter in grid.parameters:
                if sensitivity[parameter_column(parameter)].nunique(dropna=False) < 2:
                    continue
                name = f"figures/ratio_vs_{_safe(parameter)}.png"
                by = next((p for p in grid.parameters if p != parameter and _method_param(p)), None)
                sensitivity_plot(sensitivity, parameter, folder / name, by)
                sensitivity_figures.append(name)
    text = _markdown(table, grid, figures)
    if len(sensitivity):
        text += _sensitivity_markdown(sensitivity, grid, sensitivity_figures)
    write_text_atomic(folder / "sweep.md", text)
    _say(progress, f"  the sweep's table and figures drawn ({time.perf_counter() - drawing:.1f} s)")
    return SweepOutcome(folder, table, outcomes, len(ended))


def _say(verbose: bool, text: str) -> None:
    """Print a stage of the sweep on stderr when ``verbose`` (as a study prints its stages)."""
    if verbose:
        print(text, file=sys.stderr, flush=True)


TICK = 4.0
"""Seconds between two lines of the reports' stage, s."""


def _finish(
    studies: list[OpenStudy], ran: dict[Path, list[str]], progress: bool = False
) -> list[StudyOutcome]:
    """Write every cell's tables and report, in parallel on this machine's cores.

    The reports (a dozen figures per cell) take longer than the trials of a small cell;
    they are written here, where the sweep runs, whatever ran the trials. With
    ``progress``, a line every :data:`TICK` s says how many cells' reports are written
    (the 72 of ``make sensitivity`` take over a minute), from a thread, so that it comes
    on time also while no cell ends (one cell's report took 5 s).
    """
    written = [0]

    def line(elapsed: float) -> str:
        return f"  {written[0]} of {len(studies)} cells' reports ({elapsed:.1f} s)"

    processes = min(len(studies), default_workers())
    if processes <= 1:
        outcomes = []
        with _ticking(progress, line):
            for study in studies:
                outcomes.append(study.finish(ran.get(study.folder, [])))
                written[0] = len(outcomes)
        return outcomes
    # Forked: the workers share this process's loaded modules; each writes into one held
    # cell folder that this process keeps locked. The pool forks them all at the first
    # submission, before the tick's thread starts (a fork while it printed could leave a
    # child with a held lock).
    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=processes, mp_context=context) as pool:
        futures = [pool.submit(s.finish, ran.get(s.folder, [])) for s in studies]
        with _ticking(progress, line):
            for done, _ in enumerate(as_completed(futures), start=1):
                written[0] = done
        return [f.result() for f in futures]


@contextmanager
def _ticking(verbose: bool, line: Callable[[float], str]) -> Iterator[None]:
    """While the block runs, print ``line(seconds since it began)`` every :data:`TICK` s."""
    if not verbose:
        yield
        return
    started = time.perf_counter()
    stop = threading.Event()

    def tick() -> None:
        while not stop.wait(TICK):
            _say(True, line(time.perf_counter() - started))

    thread = threading.Thread(target=tick, name="sweep-reports-tick", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


def _figures(table: pd.DataFrame, grid: SweepGrid, folder: Path) -> list[str]:
    """Each measure against each swept parameter that takes more than one value."""
    methods = list(dict.fromkeys(m for c in grid.cells for m in c.config.methods))
    names = []
    for parameter in grid.parameters:
        if table[parameter_column(parameter)].nunique(dropna=False) < 2:
            continue
        for measure in MEASURES:
            name = f"figures/{measure}_vs_{_safe(parameter)}.png"
            parameter_plot(table, parameter, measure, methods, folder / name)
            names.append(name)
    return names


def _method_param(parameter: str) -> bool:
    """Whether a grid key is a method's parameter (``dmp.preset``), not a user's or a setting."""
    method, dot, _ = parameter.partition(".")
    return bool(dot) and method != "user"


def _safe(text: str) -> str:
    return "".join(c if c.isalnum() or c in "._-" else "-" for c in text)


def _markdown(table: pd.DataFrame, grid: SweepGrid, figures: list[str]) -> str:
    swept = [parameter_column(p) for p in grid.parameters]
    shown = list(dict.fromkeys(["cell", *swept, "population", "method", *MEASURES, "n_trials"]))
    lines = ["# Sweep", ""]
    lines += [
        f"{len(grid.cells)} cells, each a study folder under `cells/` with its own "
        "`report.md`; swept: " + (", ".join(f"`{p}`" for p in grid.parameters) or "nothing"),
        "",
        "One row per cell, population and method (all measures: `sweep.parquet`).",
        "",
        markdown_table(table[shown]),
        "",
    ]
    if figures:
        lines += ["## Figures", ""]
        lines += [f"![{Path(f).stem}]({f})" for f in figures]
        lines.append("")
    lines += ["## Cells", ""]
    lines += [f"- [{c.name}](cells/{c.name}/report.md): {_overrides(c)}" for c in grid.cells]
    lines.append("")
    return "\n".join(lines)


def _sensitivity_markdown(sensitivity: pd.DataFrame, grid: SweepGrid, figures: list[str]) -> str:
    """Where assistance pays off: the ratios to direct control and the verdicts per cell."""
    demonstrated = sorted(
        {
            round(sum(s.duration for s in load_skills(c.config.skills).values()), 1)
            for c in grid.cells
        }
    )
    ratios = [c for c in sensitivity.columns if c.startswith("ratio_")]
    paying = {c: int((sensitivity[c] > 1.0).sum()) for c in ratios}
    lines = ["## Where assistance pays off", ""]
    lines += [
        "Per cell and population: direct control's mean time, each assisted method's, the "
        "ratio direct / assisted (above 1: the assisted method is faster; the paper's "
        + ", ".join(f"{m} {r:.2f}" for m, r in PAPER_RATIOS.items())
        + ") and the study's verdicts on H1 and H2 (`sensitivity.csv`).",
        "",
        "The demonstrations of the skills take "
        + " / ".join(f"{d:.1f}" for d in demonstrated)
        + " s in all (the sum of the skills' durations): a user who let the DMP drive at "
        "the demonstrator's pace would need about that long; direct control takes "
        f"{sensitivity['direct_time_s'].min():.1f}-{sensitivity['direct_time_s'].max():.1f} s "
        "in these cells.",
        "",
    ]
    lines += [
        f"- `{c[len('ratio_') :]}` is faster than direct control in {n} of "
        f"{int(sensitivity[c].notna().sum())} rows."
        for c, n in paying.items()
    ]
    lines.append(
        f"- H1 holds in {int((sensitivity['H1'] == 'holds').sum())} of {len(sensitivity)} "
        f"rows, H2 in {int((sensitivity['H2'] == 'holds').sum())}."
    )
    lines += ["", markdown_table(sensitivity), ""]
    lines += [f"![{Path(f).stem}]({f})" for f in figures]
    if figures:
        lines.append("")
    return "\n".join(lines)


def _overrides(cell: SweepCell) -> str:
    return ", ".join(f"{k} = {v}" for k, v in cell.overrides.items()) or "the base settings"
