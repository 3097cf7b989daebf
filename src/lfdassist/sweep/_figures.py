"""Figures of a sweep: each measure against each swept parameter, per method and population."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from lfdassist.io import atomic_write
from lfdassist.sweep._table import parameter_column

__all__ = ["MEASURES", "parameter_plot"]

MEASURES = {
    "time_s": "time (s)",
    "inputs": "total input (deflection x steps)",
    "angle_rad": "angle (rad)",
    "success_rate": "success rate",
}
"""The measures plotted (columns of the sweep table) and their axis labels."""


def parameter_plot(
    table: pd.DataFrame,
    parameter: str,
    measure: str,
    methods: Sequence[str],
    path: str | os.PathLike[str],
) -> None:
    """A measure against a swept parameter: a panel per population, a line per method.

    Where other parameters are swept too, a point is the mean over the cells with that
    value of ``parameter`` and its bar spans their least and greatest value.

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep table (:func:`lfdassist.sweep.sweep_table`).
    parameter : str
        A swept parameter (a grid key).
    measure : str
        A column of ``table``, e.g. one of :data:`MEASURES`.
    methods : sequence of str
        Methods in legend order (those without data are left out).
    path : path-like
        PNG to write (atomically).
    """
    column = parameter_column(parameter)
    panels: list[object] = [None] if column == "population" else _ordered(table["population"])
    fig = Figure(figsize=(0.8 + 3.6 * len(panels), 3.3), dpi=120)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, population in zip(axes, panels, strict=True):
        part = table if population is None else table[table["population"] == population]
        values = _ordered(part[column])
        numeric = all(_is_number(v) for v in values)
        x = np.array(values, dtype=float) if numeric else np.arange(len(values), dtype=float)
        for method in methods:
            grouped = part[part["method"] == method].groupby(column, sort=False)[measure]
            mean = grouped.mean().reindex(values).to_numpy(float)
            if not np.isfinite(mean).any():
                continue
            # Clipped: the mean of equal values may differ from them in the last bit.
            low = np.maximum(mean - grouped.min().reindex(values).to_numpy(float), 0.0)
            high = np.maximum(grouped.max().reindex(values).to_numpy(float) - mean, 0.0)
            ax.errorbar(x, mean, yerr=[low, high], marker="o", capsize=3, label=method)
        if not numeric:
            ax.set_xticks(x, [str(v) for v in values])
        ax.set_xlabel(parameter)
        ax.set_title(str(population) if population is not None else "")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(MEASURES.get(measure, measure))
    axes[-1].legend(fontsize=7)
    fig.tight_layout()
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png")


def _ordered(values: pd.Series) -> list[object]:
    """The distinct values, numbers ascending, other values in order of first appearance."""
    distinct = list(dict.fromkeys(values.tolist()))
    if all(_is_number(v) for v in distinct):
        return sorted(distinct, key=float)
    return distinct


def _is_number(value: object) -> bool:
    return (
        isinstance(value, int | float | np.number)
        and not isinstance(value, bool)
        and np.isfinite(float(value))
    )
