"""Figures of the study: box plots like the paper's Figs. 4-6, belief over time."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from lfdassist.io import atomic_write

__all__ = ["belief_panels", "belief_plot", "box_data", "box_plot"]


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
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=7)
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
