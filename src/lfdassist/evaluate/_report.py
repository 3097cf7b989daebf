"""An evaluation as a markdown report, a JSON file, a per-movement table and figures."""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from lfdassist.evaluate._data import EvalSet
from lfdassist.evaluate._figures import curve_figure, reliability_figure
from lfdassist.evaluate._run import Evaluation
from lfdassist.evaluate._spec import PredictorSpec
from lfdassist.io import write_table, write_text_atomic

__all__ = [
    "REPORT_FILES",
    "summary_markdown",
    "summary_rich",
    "summary_table",
    "write_evaluation",
]

REPORT_FILES = (
    "evaluation.md",
    "evaluation.json",
    "movements.csv",
    "top1_vs_observed.png",
    "p_true_vs_observed.png",
    "reliability.png",
)
"""What :func:`write_evaluation` writes into its folder."""

_HEADERS = {
    "set": "set",
    "predictor": "predictor",
    "movements": "n",
    "top1": "top-1 share",
    "t_stay_s": "t stay (s)",
    "stay_fraction": "t stay / D",
    "ends_wrong": "ends wrong",
    "changes": "changes",
    "nll": "NLL",
    "brier": "Brier",
    "ece": "ECE",
    "final_top1": "top-1 at end",
}


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.3f}"
    return str(value)


def _markdown_table(frame: pd.DataFrame, headers: Sequence[str]) -> list[str]:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for row in frame.itertuples(index=False):
        lines.append("| " + " | ".join(_cell(v) for v in row) + " |")
    return lines


def summary_table(summary: pd.DataFrame) -> str:
    """The summary table in markdown, as ``evaluation.md`` and docs/evaluation.md show it.

    Parameters
    ----------
    summary : pandas.DataFrame
        :attr:`Evaluation.summary` (or the ``summary`` rows of ``evaluation.json``):
        columns among ``set``, ``predictor``, ``movements``, ``top1``, ...

    Returns
    -------
    str
        One line per row, no trailing newline; floats with 3 decimals.
    """
    return "\n".join(_markdown_table(summary, [_HEADERS[c] for c in summary.columns]))


def summary_markdown(
    evaluation: Evaluation,
    predictors: Sequence[PredictorSpec] = (),
    sets: Sequence[EvalSet] = (),
    command: str | None = None,
) -> str:
    """The evaluation as markdown: the summary table, then each set's calibration table.

    Parameters
    ----------
    evaluation : Evaluation
    predictors : sequence of PredictorSpec, optional
        Listed with their specs.
    sets : sequence of EvalSet, optional
        Listed with their descriptions.
    command : str, optional
        The command that made it, shown at the top.

    Returns
    -------
    str
    """
    lines = ["# Goal-prediction evaluation", ""]
    if command:
        lines += ["```sh", command, "```", ""]
    if predictors:
        lines += ["Predictors: " + ", ".join(f"`{p.text}`" for p in predictors) + ".", ""]
    for s in sets:
        lines += [f"- **{s.name}** ({len(s.movements)} movements): {s.description}"]
    if sets:
        lines.append("")
    lines += [
        "Means over movements (each weighs the same). top-1 share: share of time with the "
        "true goal on top; t stay: time until the prediction stays on the true goal (the "
        "movement's duration D when it ends on a wrong goal; those are counted in *ends "
        f"wrong*); changes: top-goal changes per movement; NLL: -ln p(true goal), p floored at "
        f"{evaluation.floor:g}; Brier: multi-class Brier score; ECE: expected calibration "
        f"error of the top belief over {evaluation.bins} bins; top-1 at end: at 100 % observed.",
        "",
    ]
    lines += summary_table(evaluation.summary).splitlines()
    lines.append("")
    lines += [
        "## Calibration",
        "",
        "Per bin of the top belief: mean confidence / accuracy (rows).",
        "",
    ]
    cal = evaluation.calibration
    for name in dict.fromkeys(cal["set"]):
        part = cal[cal["set"] == name]
        labels = list(dict.fromkeys(part["predictor"]))
        first = part[part["predictor"] == labels[0]]
        rows = []
        for b in range(len(first)):
            cells = [f"{first['lo'].iloc[b]:.1f}-{first['hi'].iloc[b]:.1f}"]
            for label in labels:
                r = part[part["predictor"] == label].iloc[b]
                cells.append(
                    "-"
                    if r["count"] == 0
                    else f"{r['confidence']:.2f} / {r['accuracy']:.2f} ({r['count']})"
                )
            rows.append(cells)
        lines += [f"### {name}", ""]
        lines += _markdown_table(pd.DataFrame(rows), ["top belief", *labels])
        lines.append("")
    return "\n".join(lines)


def summary_rich(evaluation: Evaluation) -> Any:
    """The summary as a :class:`rich.table.Table`, for printing to a terminal."""
    from rich.table import Table

    table = Table(title="goal prediction", show_lines=False)
    for column in evaluation.summary.columns:
        table.add_column(
            _HEADERS[column], justify="left" if column in ("set", "predictor") else "right"
        )
    for row in evaluation.summary.itertuples(index=False):
        table.add_row(*(_cell(v) for v in row))
    return table


def _plain(value: Any) -> Any:
    """JSON-ready: NaN and infinities as null, numpy scalars as Python numbers."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, str):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_evaluation(
    evaluation: Evaluation,
    folder: str | os.PathLike[str],
    predictors: Sequence[PredictorSpec] = (),
    sets: Sequence[EvalSet] = (),
    command: str | None = None,
    say: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write :data:`REPORT_FILES` into ``folder``, each atomically.

    Parameters
    ----------
    evaluation : Evaluation
    folder : path-like
    predictors, sets, command : optional
        As :func:`summary_markdown`; also recorded in the JSON.
    say : callable, optional
        Called with a line as each file is written, with the seconds since the start (the
        report of 9 predictors on 16 sets took 15 s: the command's progress).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    base = Path(folder)
    paths = [base / name for name in REPORT_FILES]
    started = time.perf_counter()

    def wrote(k: int) -> None:
        if say is not None:
            elapsed = time.perf_counter() - started
            say(f"  {paths[k].name} ({k + 1} of {len(paths)}, {elapsed:.1f} s)")

    write_text_atomic(paths[0], summary_markdown(evaluation, predictors, sets, command) + "\n")
    wrote(0)
    curves: dict[str, dict[str, dict[str, list[float]]]] = {}
    for (set_name, label), part in evaluation.curves.groupby(["set", "predictor"], sort=False):
        metrics = {c: part[c].tolist() for c in part.columns if c not in ("set", "predictor")}
        curves.setdefault(str(set_name), {})[str(label)] = metrics
    document = {
        "format": "lfdassist.evaluation",
        "version": 1,
        "command": command,
        "floor": evaluation.floor,
        "bins": evaluation.bins,
        "predictors": [
            {"label": p.label, "method": p.method, "params": dict(p.params)} for p in predictors
        ],
        "sets": [
            {"name": s.name, "description": s.description, "movements": len(s.movements)}
            for s in sets
        ],
        "summary": evaluation.summary.to_dict(orient="records"),
        "calibration": evaluation.calibration.to_dict(orient="records"),
        "curves": curves,
        "movements": evaluation.movements.to_dict(orient="records"),
    }
    write_text_atomic(paths[1], json.dumps(_plain(document), indent=1) + "\n")
    wrote(1)
    write_table(evaluation.movements, paths[2])
    wrote(2)
    curve_figure(evaluation.curves, "top1", "true goal on top", paths[3])
    wrote(3)
    curve_figure(evaluation.curves, "p_true", "p(true goal)", paths[4])
    wrote(4)
    reliability_figure(evaluation.calibration, paths[5])
    wrote(5)
    return paths
