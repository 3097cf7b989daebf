"""The study's report: Table I, statistics, figures and the hypotheses, per population."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from lfdassist.io import write_table, write_text_atomic
from lfdassist.study._figures import box_plot
from lfdassist.study._stats import FriedmanResult, block_matrix, friedman_conover

__all__ = [
    "PAPER_TABLE_I",
    "hypotheses",
    "markdown_table",
    "study_statistics",
    "summary_table",
    "write_report",
]

PAPER_TABLE_I = {
    "dmp": {"time": 39.0, "inputs": 1101.0, "angle": 1.39},
    "hindsight": {"time": 46.0, "inputs": 1211.0, "angle": 1.82},
    "direct": {"time": 103.0, "inputs": 2612.0, "angle": float("nan")},
}
"""The paper's Table I (average objective measures): s, total joystick inputs, rad."""

METRICS = {
    "time": ("Task completion time", "time (s)"),
    "inputs": ("Total joystick inputs", "total input (deflection x steps)"),
    "angle": ("Angular difference", "angle (rad)"),
}
LABELS = {"dmp": "DMP-based", "hindsight": "POMDP-based", "direct": "Direct control"}
ALPHA = 0.05


def summary_table(trials: pd.DataFrame, methods: Sequence[str]) -> pd.DataFrame:
    """Table I layout per population and method: mean time, inputs, angle, and more."""
    rows = []
    for population, part in trials.groupby("population", sort=True):
        for m in methods:
            d = part[part["method"] == m]
            if d.empty:
                continue
            rows.append(
                {
                    "population": population,
                    "method": m,
                    "time_s": d["time"].mean(),
                    "inputs": d["inputs"].mean(),
                    "input_seconds": d["input_seconds"].mean(),
                    "time_success_s": d.loc[d["success"].astype(bool), "time"].mean(),
                    "angle_rad": d["angle"].mean(),
                    "angle_full_rad": d["angle_full"].mean(),
                    "success_rate": d["success"].mean(),
                    "liquid_lost_rate": (
                        (d["outcome"] == "liquid lost").mean() if "outcome" in d else np.nan
                    ),
                    "mode_switches": d["mode_switches"].mean(),
                    "switching_share": d["switching_share"].mean(),
                    "accuracy": d["accuracy"].mean(),
                    "time_to_stable_s": d["time_to_stable"].mean(),
                    "prediction_switches": (
                        d["prediction_switches"].mean() if "prediction_switches" in d else np.nan
                    ),
                    "mean_alpha": d["mean_alpha"].mean() if "mean_alpha" in d else np.nan,
                    "spill": d["spill"].mean(),
                    "n_trials": len(d),
                }
            )
    return pd.DataFrame(rows)


def study_statistics(
    trials: pd.DataFrame, methods: Sequence[str]
) -> dict[str, dict[str, FriedmanResult]]:
    """Friedman + Conover per population and metric (angle: assisted methods only).

    A metric is left out where fewer than two users have it for every method compared
    (no test is possible with one block).
    """
    out: dict[str, dict[str, FriedmanResult]] = {}
    for population, part in trials.groupby("population", sort=True):
        res: dict[str, FriedmanResult] = {}
        assisted = [m for m in methods if m != "direct"]
        for metric, compared in (("time", methods), ("inputs", methods), ("angle", assisted)):
            if len(compared) >= 2 and len(block_matrix(part, metric, compared)) >= 2:
                res[metric] = friedman_conover(part, metric, compared)
        out[str(population)] = res
    return out


def _p(value: float) -> str:
    return "n/a" if not math.isfinite(value) else (f"{value:.2g}" if value >= 0.001 else "< 0.001")


def hypotheses(stats: dict[str, FriedmanResult]) -> dict[str, tuple[bool | None, str]]:
    """Whether H1 and H2 hold in one population, with the reason in words.

    H1: direct control takes longer and needs more input than each assisted method
    (means; Friedman p < 0.05 for time and for inputs, and Conover p < 0.05 for direct
    vs each). H2: the DMP method's angular difference is lower than hindsight
    optimization's (means; Friedman and Conover p < 0.05). A post-hoc difference after a
    Friedman test that finds none does not count.
    """
    verdict: dict[str, tuple[bool | None, str]] = {}
    time, inputs = stats.get("time"), stats.get("inputs")
    if time is not None and inputs is not None and "direct" in time.methods:
        others = [m for m in time.methods if m != "direct"]
        parts, ok = [], time.pvalue < ALPHA and inputs.pvalue < ALPHA
        for res, name in ((time, "time"), (inputs, "inputs")):
            for m in others:
                longer = res.means["direct"] > res.means[m]
                p = res.posthoc[("direct", m)]
                ok &= longer and p < ALPHA
                parts.append(
                    f"{name}: direct {res.means['direct']:.1f} vs {m} {res.means[m]:.1f} "
                    f"(Conover p {_p(p)})"
                )
        parts.insert(0, f"Friedman p: time {_p(time.pvalue)}, inputs {_p(inputs.pvalue)}")
        slower = [m for m in others if time.means["direct"] > time.means[m]]
        if not slower:
            parts.insert(0, "direct control is faster than every assisted method")
        elif len(slower) < len(others):
            faster = [m for m in others if m not in slower]
            parts.insert(
                0,
                f"direct control is slower than {', '.join(slower)} only, not {', '.join(faster)}",
            )
        verdict["H1"] = (bool(ok), "; ".join(parts))
    else:
        verdict["H1"] = (None, "needs direct control, an assisted method and at least 2 users")
    angle = stats.get("angle")
    if angle is not None and {"dmp", "hindsight"} <= set(angle.methods):
        lower = angle.means["dmp"] < angle.means["hindsight"]
        p = angle.posthoc[("dmp", "hindsight")]
        holds = bool(lower and angle.pvalue < ALPHA and p < ALPHA)
        reason = "" if holds else ("not significantly; " if lower else "it is not lower; ")
        verdict["H2"] = (
            holds,
            f"{reason}angle: dmp {angle.means['dmp']:.2f} rad vs hindsight "
            f"{angle.means['hindsight']:.2f} rad (Friedman p {_p(angle.pvalue)}, "
            f"Conover p {_p(p)})",
        )
    else:
        verdict["H2"] = (None, "needs the dmp and hindsight methods and at least 2 users")
    return verdict


def write_report(
    trials: pd.DataFrame,
    methods: Sequence[str],
    out: str | os.PathLike[str],
    settings: dict[str, object],
    belief_figures: Sequence[tuple[str, str]] = (),
    heading: str = "Simulated pilot study",
) -> dict[str, dict[str, FriedmanResult]]:
    """Write ``summary.csv``, ``stats.json``, the box plots and ``report.md`` to ``out``.

    Parameters
    ----------
    trials : pandas.DataFrame
        The per-trial table, with a ``population`` column.
    methods : sequence of str
    out : path-like
    settings : dict
        How the study was run (shown in the report).
    belief_figures : sequence of (title, relative path)
        Belief-over-time figures already written, to embed.
    heading : str, optional
        The report's title.

    Returns
    -------
    dict
        The statistics per population and metric.
    """
    folder = Path(out)
    summary = summary_table(trials, methods)
    write_table(summary, folder / "summary.csv")
    stats = study_statistics(trials, methods)
    verdicts = {pop: hypotheses(res) for pop, res in stats.items()}
    payload = {
        pop: {
            "statistics": {metric: r.to_dict() for metric, r in res.items()},
            "hypotheses": {h: {"holds": v[0], "evidence": v[1]} for h, v in verdicts[pop].items()},
        }
        for pop, res in stats.items()
    }
    write_text_atomic(folder / "stats.json", json.dumps(payload, indent=1, allow_nan=True) + "\n")
    figures: list[tuple[object, str, str]] = []
    for population, part in trials.groupby("population", sort=True):
        for metric, (title, ylabel) in METRICS.items():
            shown = [m for m in methods if metric != "angle" or m != "direct"]
            if not shown:
                continue
            name = f"figures/{metric}_{population}.png"
            box_plot(part, metric, shown, folder / name, f"{title} ({population})", ylabel)
            figures.append((str(population), metric, name))
    outcomes = _outcomes(trials, methods)
    text = _markdown(
        summary, verdicts, settings, methods, figures, belief_figures, outcomes, heading
    )
    write_text_atomic(folder / "report.md", text)
    return stats


def _markdown(
    summary: pd.DataFrame,
    verdicts: dict[str, dict[str, tuple[bool | None, str]]],
    settings: dict[str, object],
    methods: Sequence[str],
    figures: Sequence[tuple[object, str, str]],
    belief_figures: Sequence[tuple[str, str]],
    outcomes: pd.DataFrame | None = None,
    heading: str = "Simulated pilot study",
) -> str:
    lines = [f"# {heading}", ""]
    lines += ["Settings: " + ", ".join(f"{k} = {v}" for k, v in settings.items()), ""]
    lines += ["## Hypotheses", ""]
    for pop, verdict in verdicts.items():
        for h, (holds, why) in verdict.items():
            word = {True: "holds", False: "does not hold", None: "not tested"}[holds]
            lines.append(f"- **{h}, {pop} users: {word}.** {why}.")
    lines += [
        "",
        "H1: direct control takes much longer with more input than the assisted methods.",
        "H2: the DMP method has a lower angular difference between user input and "
        "assistive motion than hindsight optimization. Significance level 0.05; "
        "Friedman test across methods with users as blocks, Conover post-hoc.",
        "",
    ]
    lines += ["## Table I, side by side with the paper", ""]
    head = ["population", "method", "time (s)", "paper", "inputs", "paper", "angle (rad)"]
    lines.append("| " + " | ".join([*head, "paper", "success"]) + " |")
    lines.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for row in summary.to_dict("records"):
        method = str(row["method"])
        ref = PAPER_TABLE_I.get(method, {})
        cells = [
            str(row["population"]),
            LABELS.get(method, method),
            f"{row['time_s']:.1f}",
            _num(ref.get("time", np.nan), 0),
            f"{row['inputs']:.0f}",
            _num(ref.get("inputs", np.nan), 0),
            _num(row["angle_rad"]),
            _num(ref.get("angle", np.nan)),
            f"{100 * row['success_rate']:.0f}%",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "Inputs: per-step joystick deflection magnitude in [0, 1] summed over 100 Hz "
        "steps (the paper's unit is not stated; its 2612 inputs in 103 s would be a mean "
        "deflection of 0.25 at 100 Hz).",
        "",
    ]
    if outcomes is not None and not outcomes.empty:
        lines += [
            "## How the trials ended",
            "",
            "A failed trial counts with the time limit as its completion time. `liquid lost`:"
            " less than the pour target left for the bowl (poured into the cup or spilled);"
            " the trial ends there.",
            "",
            markdown_table(outcomes),
            "",
        ]
    lines += ["## More measures", "", markdown_table(summary), ""]
    lines += ["## Figures", ""]
    for group, metric, figure in figures:
        lines.append(f"![{metric} {group}]({figure})")
    for title, figure in belief_figures:
        lines += ["", f"![{title}]({figure})"]
    lines.append("")
    return "\n".join(lines)


def _outcomes(trials: pd.DataFrame, methods: Sequence[str]) -> pd.DataFrame | None:
    """Trials per population, method and outcome (success, timeout, liquid lost)."""
    if "outcome" not in trials:
        return None
    table = trials.groupby(["population", "method", "outcome"]).size().unstack(fill_value=0)
    order = {m: i for i, m in enumerate(methods)}
    table = table.reset_index().rename_axis(columns=None)
    return table.sort_values(
        ["population", "method"], key=lambda c: c.map(order) if c.name == "method" else c
    ).reset_index(drop=True)


def _num(value: float, digits: int = 2) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.{digits}f}"


def markdown_table(frame: pd.DataFrame) -> str:
    """A data frame as a Markdown table (numbers to 3 significant digits)."""

    def cell(value: object) -> str:
        if isinstance(value, float):
            return "n/a" if not math.isfinite(value) else f"{value:.3g}"
        return str(value)

    head = "| " + " | ".join(map(str, frame.columns)) + " |"
    rule = "| " + " | ".join("---" for _ in frame.columns) + " |"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([head, rule, *body])
