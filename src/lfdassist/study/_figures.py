"""Figures of the study: box plots like the paper's Figs. 4-6, belief over time."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from lfdassist.io import atomic_write

__all__ = ["belief_plot", "box_plot"]


def box_plot(
    trials: pd.DataFrame,
    metric: str,
    methods: Sequence[str],
    path: str | os.PathLike[str],
    title: str,
    ylabel: str,
) -> None:
    """Box plot of a metric per method, means marked as triangles (as the paper's figures).

    Parameters
    ----------
    trials : pandas.DataFrame
        One row per trial with columns ``method`` and ``metric``.
    metric : str
    methods : sequence of str
        Methods in plotting order (those without data are left out).
    path : path-like
        PNG to write (atomically).
    title, ylabel : str
    """
    present = [m for m in methods if trials.loc[trials["method"] == m, metric].notna().any()]
    data = [trials.loc[trials["method"] == m, metric].dropna().to_numpy() for m in present]
    # Figure objects without pyplot: no global backend state, safe in worker processes.
    fig = Figure(figsize=(4.2, 3.4), dpi=120)
    ax = fig.subplots()
    ax.boxplot(
        data,
        tick_labels=present,
        showmeans=True,
        meanprops={"marker": "^", "markerfacecolor": "#7fd17f", "markeredgecolor": "#3a8f3a"},
        medianprops={"color": "#3a8f3a"},
        flierprops={"marker": "o", "markerfacecolor": "black", "markersize": 3},
    )
    ax.set_title(title)
    ax.set_ylabel(ylabel)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png")


def belief_plot(
    t: np.ndarray,
    beliefs: np.ndarray,
    names: Sequence[str],
    path: str | os.PathLike[str],
    title: str,
    boundaries: Sequence[float] = (),
) -> None:
    """Goal belief over time, one line per candidate, subtask boundaries dashed.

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
        Times of subtask changes, s.
    """
    fig = Figure(figsize=(6.0, 2.8), dpi=120)
    ax = fig.subplots()
    for j, name in enumerate(names):
        ax.plot(t, beliefs[:, j], label=name, linewidth=1.2)
    for b in boundaries:
        ax.axvline(b, color="grey", linestyle="--", linewidth=0.8)
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("belief")
    ax.set_title(title)
    ax.legend(loc="center right", fontsize=7)
    fig.tight_layout()
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png")
