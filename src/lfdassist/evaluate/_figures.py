"""Figures of an evaluation: metric curves over the fraction observed, reliability."""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from lfdassist.io import atomic_write

__all__ = ["curve_figure", "reliability_figure"]

_COLUMNS = 4


def _grid(sets: list[str]) -> tuple[Figure, list[Any]]:
    cols = min(_COLUMNS, len(sets))
    rows = math.ceil(len(sets) / cols)
    # Figure objects without pyplot: no global backend state.
    fig = Figure(figsize=(3.4 * cols, 2.8 * rows + 0.4), dpi=110)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel().tolist()
    for ax in axes[len(sets) :]:
        ax.set_visible(False)
    return fig, axes


def _save(fig: Figure, path: str | os.PathLike[str]) -> None:
    fig.tight_layout()
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png")


def curve_figure(
    curves: pd.DataFrame, metric: str, ylabel: str, path: str | os.PathLike[str]
) -> None:
    """One panel per set: ``metric`` against the percentage of the movement observed.

    Parameters
    ----------
    curves : pandas.DataFrame
        :attr:`Evaluation.curves <lfdassist.evaluate.Evaluation.curves>`.
    metric : str
        A column of ``curves``.
    ylabel : str
    path : path-like
        PNG to write (atomically).
    """
    sets = list(dict.fromkeys(curves["set"]))
    fig, axes = _grid(sets)
    for ax, name in zip(axes, sets, strict=False):
        part = curves[curves["set"] == name]
        for label, line in part.groupby("predictor", sort=False):
            ax.plot(100.0 * line["observed"], line[metric], label=str(label), linewidth=1.3)
        ax.set_title(name, fontsize=9)
        ax.set_xlim(0, 100)
        if metric in ("top1", "p_true", "stayed"):
            ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("movement observed (%)", fontsize=8)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=7, loc="best")
    _save(fig, path)


def reliability_figure(calibration: pd.DataFrame, path: str | os.PathLike[str]) -> None:
    """One panel per set: accuracy against confidence of the top belief, per predictor.

    Parameters
    ----------
    calibration : pandas.DataFrame
        :attr:`Evaluation.calibration <lfdassist.evaluate.Evaluation.calibration>`.
    path : path-like
        PNG to write (atomically).
    """
    sets = list(dict.fromkeys(calibration["set"]))
    fig, axes = _grid(sets)
    for ax, name in zip(axes, sets, strict=False):
        part = calibration[(calibration["set"] == name) & (calibration["count"] > 0)]
        ax.plot([0, 1], [0, 1], color="grey", linestyle="--", linewidth=0.8)
        for label, rows in part.groupby("predictor", sort=False):
            ax.plot(
                rows["confidence"], rows["accuracy"], marker="o", markersize=3, label=str(label)
            )
        ax.set_title(name, fontsize=9)
        ax.set_xlim(0, 1)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("top belief (confidence)", fontsize=8)
        ax.set_ylabel("accuracy", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=7, loc="best")
    _save(fig, path)
