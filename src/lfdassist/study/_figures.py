"""Figures of the study: box plots like the paper's Figs. 4-6, belief over time, budget."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from lfdassist.io import atomic_write

__all__ = [
    "belief_panels",
    "belief_plot",
    "box_data",
    "box_plot",
    "budget_data",
    "budget_plot",
]


def box_data(
    trials: pd.DataFrame, metric: str, methods: Sequence[str], success: str | None = None
) -> tuple[list[str], list[np.ndarray], list[np.ndarray]]:
    """What :func:`box_plot` draws: per method, the values in its box and its failed ones.

    Returns
    -------
    methods : list of str
        The methods with any value of ``metric``, in the given order.
    boxes : list of numpy.ndarray
        Per method, the values of the trials in its box (all, or with ``success`` the
        successful ones).
    failed : list of numpy.ndarray
        Per method, the values of its other trials (empty without ``success``).
    """
    present = [m for m in methods if trials.loc[trials["method"] == m, metric].notna().any()]
    ok = (
        trials[success].astype(bool)
        if success is not None
        else pd.Series(True, index=trials.index, dtype=bool)
    )
    boxes, failed = [], []
    for m in present:
        rows = (trials["method"] == m) & trials[metric].notna()
        boxes.append(trials.loc[rows & ok, metric].to_numpy(dtype=float))
        failed.append(trials.loc[rows & ~ok, metric].to_numpy(dtype=float))
    return present, boxes, failed


def box_plot(
    trials: pd.DataFrame,
    metric: str,
    methods: Sequence[str],
    path: str | os.PathLike[str],
    title: str,
    ylabel: str,
    success: str | None = None,
    failed_note: str = "failed trial (not in the box)",
) -> None:
    """Box plot of a metric per method, means marked as triangles (as the paper's figures).

    Each method's tick says on how many trials its box rests; the legend names the mean
    marker, the median line and, with ``success``, the failed trials' marker.

    Parameters
    ----------
    trials : pandas.DataFrame
        One row per trial with columns ``method`` and ``metric`` (and ``success``).
    metric : str
    methods : sequence of str
        Methods in plotting order (those without data are left out).
    path : path-like
        PNG to write (atomically).
    title, ylabel : str
    success : str, optional
        A boolean column: only the rows where it is true make the box and the mean; the
        others are drawn apart, as red crosses at their own value (a failed trial's
        time: the time limit, at the top), and counted under the tick. Default: every
        row in the box.
    failed_note : str, optional
        The legend's text for the failed trials' marker.
    """
    present, data, failed = box_data(trials, metric, methods, success)
    ticks = [
        f"{m}\nn = {d.size}" + (f"\n{f.size} failed" if success is not None else "")
        for m, d, f in zip(present, data, failed, strict=True)
    ]
    # Figure objects without pyplot: no global backend state, safe in worker processes.
    fig = Figure(figsize=(4.6, 4.0), dpi=120, layout="constrained")
    ax = fig.subplots()
    mean_style = {"marker": "^", "markerfacecolor": "#7fd17f", "markeredgecolor": "#3a8f3a"}
    positions = np.arange(1, len(present) + 1)
    ax.boxplot(
        # An empty box (every trial failed) is drawn as nothing, its tick stays.
        [d if d.size else np.array([np.nan]) for d in data],
        positions=positions,
        tick_labels=ticks,
        showmeans=True,
        meanprops=mean_style,
        medianprops={"color": "#3a8f3a"},
        flierprops={"marker": "o", "markerfacecolor": "black", "markersize": 3},
    )
    handles = [
        Line2D([], [], linestyle="none", markersize=7, label="mean", **mean_style),  # type: ignore[arg-type]
        Line2D([], [], color="#3a8f3a", label="median"),
        Line2D([], [], linestyle="none", marker="o", color="black", markersize=3, label="outlier"),
    ]
    if any(f.size for f in failed):
        rng = np.random.default_rng(0)  # a fixed jitter: the same figure every time
        for x, f in zip(positions, failed, strict=True):
            if f.size:
                jitter = rng.uniform(-0.12, 0.12, f.size)
                ax.plot(x + jitter, f, linestyle="none", marker="x", color="#c0392b", ms=5)
        handles.append(
            Line2D([], [], linestyle="none", marker="x", color="#c0392b", label=failed_note)
        )
    ax.set_title(title)
    ax.set_ylabel(ylabel)
    ax.tick_params(axis="x", labelsize=8)
    ax.grid(axis="y", alpha=0.3)
    # Two rows: the failed trials' note is long, one row of four would be clipped.
    fig.legend(handles=handles, loc="outside lower center", ncol=min(3, len(handles)), fontsize=7)
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png")


def belief_panels(
    beliefs: np.ndarray, names: Sequence[str], subtask: np.ndarray | None = None
) -> list[tuple[np.ndarray, list[str]]]:
    """What :func:`belief_plot` draws: per panel, its steps and the goals drawn in it.

    Parameters
    ----------
    beliefs : numpy.ndarray, shape (N, n)
    names : sequence of str, length n
    subtask : numpy.ndarray, shape (N,), optional

    Returns
    -------
    list of (numpy.ndarray, list of str)
        Without ``subtask``, one panel of every step and every goal; with it, one panel per
        run of equal subtask values, with the goals whose belief is finite somewhere in it
        (the subtask's candidates).
    """
    beliefs = np.asarray(beliefs, dtype=float)
    every = np.arange(beliefs.shape[0])
    if subtask is None:
        return [(every, list(names))]
    subtask = np.asarray(subtask)
    cuts = np.flatnonzero(subtask[1:] != subtask[:-1]) + 1
    panels = []
    for rows in np.split(every, cuts):
        if rows.size:
            finite = np.isfinite(beliefs[rows]).any(axis=0)
            panels.append((rows, [n for n, f in zip(names, finite, strict=True) if f]))
    return panels


def belief_plot(
    t: np.ndarray,
    beliefs: np.ndarray,
    names: Sequence[str],
    path: str | os.PathLike[str],
    title: str,
    boundaries: Sequence[float] = (),
    subtask: np.ndarray | None = None,
    intended: np.ndarray | None = None,
) -> None:
    """Goal belief over time, one line per candidate.

    With ``subtask``, one panel per subtask (a run of equal values), side by side on
    one time axis, each drawing only that subtask's candidates (the goals whose belief
    is not NaN in it) and naming the goal the user intends there; a goal has the same
    colour in every panel. Without it, one panel with the ``boundaries`` dashed.

    Parameters
    ----------
    t : numpy.ndarray, shape (N,)
        s.
    beliefs : numpy.ndarray, shape (N, n)
        Belief per candidate (NaN where a candidate is not in the current subtask).
    names : sequence of str, length n
    path : path-like
        PNG to write.
    title : str
    boundaries : sequence of float, optional
        Times of subtask changes, s (without ``subtask``).
    subtask : numpy.ndarray, shape (N,), optional
        The subtask of each step.
    intended : numpy.ndarray, shape (N,), optional
        The goal the user intends at each step (shown in each panel's title).
    """
    t = np.asarray(t, dtype=float)
    beliefs = np.asarray(beliefs, dtype=float)
    panels = belief_panels(beliefs, names, subtask)
    segments = [rows for rows, _ in panels]
    colours = {n: f"C{j % 10}" for j, n in enumerate(names)}
    spans = [max(float(t[s[-1]] - t[s[0]]), 1e-3) for s in segments]
    total = sum(spans)
    # Each panel at least a tenth of the width, so that a short subtask stays readable.
    widths = [max(w / total, 0.1) for w in spans]
    fig = Figure(figsize=(7.0 if subtask is not None else 6.0, 3.0), dpi=120, layout="constrained")
    axes = fig.subplots(1, len(segments), sharey=True, width_ratios=widths, squeeze=False)[0]
    for i, (ax, rows) in enumerate(zip(axes, segments, strict=True)):
        for name in panels[i][1]:
            values = beliefs[rows, list(names).index(name)]
            ax.plot(t[rows], values, label=name, linewidth=1.2, color=colours[name])
        if subtask is None:
            for b in boundaries:
                ax.axvline(b, color="grey", linestyle="--", linewidth=0.8)
        else:
            heading = f"subtask {int(subtask[rows[0]]) + 1}"
            if intended is not None:
                heading += f": {intended[rows[0]]}"
            ax.set_title(heading, fontsize=8)
            if i:
                ax.axvline(t[rows[0]], color="grey", linestyle="--", linewidth=0.8)
            ax.tick_params(axis="x", labelsize=7)
            ax.legend(loc="best", fontsize=6)
        ax.set_ylim(-0.02, 1.02)
    axes[0].set_ylabel("belief")
    fig.supxlabel("time (s)", fontsize=9)
    fig.suptitle(title, fontsize=10)
    if subtask is None:
        axes[0].legend(loc="center right", fontsize=7)
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png")


_BUDGET_COLOURS = {
    "plan_s": "#9ecae1",
    "check_s": "#6baed6",
    "look_s": "#4292c6",
    "pause_s": "#c6dbef",
    "switch_s": "#e6550d",
    "move_translation_s": "#31a354",
    "move_rotation_s": "#a1d99b",
    "gripper_s": "#756bb1",
    "done_s": "#bdbdbd",
}
"""A colour per budget category: pauses blue, switching orange, moving green."""


def budget_data(
    summary: pd.DataFrame, categories: Sequence[str], methods: Sequence[str]
) -> tuple[list[tuple[str, str]], list[str], np.ndarray]:
    """What :func:`budget_plot` draws: the bars, the categories and their seconds.

    Parameters
    ----------
    summary : pandas.DataFrame
        One row per population and method (``population``, ``method`` and the
        categories' mean seconds, as :func:`lfdassist.study.summary_table` gives them).
    categories : sequence of str
        The budget's columns, in stacking order.
    methods : sequence of str
        Methods in plotting order.

    Returns
    -------
    bars : list of (str, str)
        ``(population, method)`` of each bar: per population (sorted), the methods in
        order, those without a row left out.
    shown : list of str
        The categories with a value in some bar (the others are left out).
    seconds : numpy.ndarray, shape (len(bars), len(shown))
        Each bar's mean seconds per category, s (0 where a bar has none).
    """
    present = [c for c in categories if c in summary and summary[c].notna().any()]
    bars: list[tuple[str, str]] = []
    values: list[list[float]] = []
    for population, part in summary.groupby("population", sort=True):
        for m in methods:
            row = part[part["method"] == m]
            if row.empty:
                continue
            bars.append((str(population), m))
            values.append([float(np.nan_to_num(row[c].iloc[0])) for c in present])
    return bars, present, np.asarray(values, dtype=float).reshape(len(bars), len(present))


def budget_plot(
    summary: pd.DataFrame,
    categories: Sequence[str],
    labels: Mapping[str, str],
    methods: Sequence[str],
    path: str | os.PathLike[str],
    title: str = "Where the time goes",
) -> None:
    """Stacked bars of the time budget, a bar per population and method.

    Each segment is a category's mean seconds per trial; the bar's total is written above.

    Parameters
    ----------
    summary : pandas.DataFrame
        See :func:`budget_data`.
    categories : sequence of str
        The budget's columns, bottom to top.
    labels : mapping of str to str
        Each category's name in the legend.
    methods : sequence of str
    path : path-like
        PNG to write (atomically).
    title : str, optional
    """
    bars, shown, seconds = budget_data(summary, categories, methods)
    fig = Figure(figsize=(max(4.6, 1.0 + 0.9 * len(bars)), 4.4), dpi=120, layout="constrained")
    ax = fig.subplots()
    groups = sorted({p for p, _ in bars})
    # A gap of half a bar between populations.
    x = np.arange(len(bars)) + 0.5 * np.array([groups.index(p) for p, _ in bars], dtype=float)
    bottom = np.zeros(len(bars))
    for j, c in enumerate(shown):
        colour = _BUDGET_COLOURS.get(c, f"C{j % 10}")
        ax.bar(x, seconds[:, j], 0.7, bottom=bottom, label=labels.get(c, c), color=colour)
        bottom += seconds[:, j]
    for xi, total in zip(x.tolist(), bottom.tolist(), strict=True):
        ax.text(xi, total, f"{total:.0f} s", ha="center", va="bottom", fontsize=7)
    several = len(groups) > 1
    ax.set_xticks(x, [f"{m}\n{p}" if several else m for p, m in bars])
    ax.tick_params(axis="x", labelsize=8)
    ax.set_ylabel("mean time per trial (s)")
    ax.set_title(title if several or not bars else f"{title} ({bars[0][0]})")
    ax.grid(axis="y", alpha=0.3)
    ax.set_ylim(0, max(1.0, float(bottom.max(initial=0.0))) * 1.08)
    fig.legend(loc="outside right center", fontsize=7, reverse=True)
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png")
