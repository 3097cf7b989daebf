"""Where assistance pays off: the paper's hypotheses over a sweep's grid.

A study gives one verdict on H1 and H2 for one set of users and settings; a sweep over
the users' parameters and the methods' forms shows where, if anywhere, those verdicts
change. For each cell and population this module puts side by side direct control's
time, each assisted method's time and success, the time ratio direct / assisted (the
paper's Table I: 103 / 39 = 2.64 for the DMP method, 103 / 46 = 2.24 for hindsight
optimization) and the study's own H1 and H2 verdicts
(:func:`lfdassist.study.hypotheses`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from lfdassist.io import atomic_write
from lfdassist.study import PAPER_TABLE_I, FriedmanResult, hypotheses
from lfdassist.sweep._table import parameter_column

__all__ = ["PAPER_RATIOS", "sensitivity_plot", "sensitivity_table"]

PAPER_RATIOS = {
    m: PAPER_TABLE_I["direct"]["time"] / PAPER_TABLE_I[m]["time"] for m in ("dmp", "hindsight")
}
"""Direct control's mean time over each assisted method's in the paper's Table I."""


def _verdict(value: tuple[bool | None, str] | None) -> str:
    if value is None or value[0] is None:
        return "not tested"
    return "holds" if value[0] else "does not hold"


def sensitivity_table(
    table: pd.DataFrame,
    stats: Mapping[str, Mapping[str, Mapping[str, FriedmanResult]]],
    parameters: Sequence[str],
) -> pd.DataFrame:
    """One row per cell and population: times, ratios to direct control, H1 and H2.

    Parameters
    ----------
    table : pandas.DataFrame
        The sweep table (:func:`lfdassist.sweep.sweep_table`): per cell, population and
        method, ``time_s`` (failed trials at the time limit), ``time_success`` and
        ``success_rate``.
    stats : mapping
        Per cell name, the study's statistics per population and metric
        (:attr:`lfdassist.study.StudyOutcome.stats`).
    parameters : sequence of str
        The swept parameters (grid keys), kept as columns.

    Returns
    -------
    pandas.DataFrame
        ``cell``, the swept parameters, ``population``, ``direct_time_s``; per assisted
        method ``M``: ``M_time_s``, ``M_success``, ``ratio_M`` (direct time over ``M``'s,
        NaN without direct control); ``H1`` and ``H2`` (``holds``, ``does not hold`` or
        ``not tested``). Empty when no cell runs direct control beside another method.
    """
    columns = list(dict.fromkeys(parameter_column(p) for p in parameters))
    rows = []
    for (cell, population), part in table.groupby(["cell", "population"], sort=False):
        by_method = part.set_index("method")
        if "direct" not in by_method.index or len(by_method.index) < 2:
            continue
        times = by_method["time_s"].astype(float)
        success = by_method["success_rate"].astype(float)
        first = part.iloc[0]
        row: dict[str, object] = {"cell": cell}
        row |= {c: first[c] for c in columns if c != "population"}
        row["population"] = population
        direct = float(times["direct"])
        row["direct_time_s"] = direct
        row["direct_success"] = float(success["direct"])
        for method in by_method.index:
            if method == "direct":
                continue
            time = float(times[method])
            row[f"{method}_time_s"] = time
            row[f"{method}_success"] = float(success[method])
            row[f"ratio_{method}"] = direct / time if time > 0 else np.nan
        verdicts = hypotheses(dict(stats.get(str(cell), {}).get(str(population), {})))
        row["H1"] = _verdict(verdicts.get("H1"))
        row["H2"] = _verdict(verdicts.get("H2"))
        rows.append(row)
    return pd.DataFrame(rows)


def sensitivity_plot(
    sensitivity: pd.DataFrame,
    parameter: str,
    path: str | os.PathLike[str],
    by: str | None = None,
) -> None:
    """The time ratio direct / assisted against one swept parameter.

    A panel per population, a line per assisted method (and, where ``by`` is a parameter
    of that method such as ``dmp.preset``, per value of ``by``); a point is the mean over
    the cells with that value of ``parameter`` (and of ``by``) and its bar spans their
    least and greatest value. Above 1 the assisted method is faster than direct control;
    the dotted lines are the paper's ratios (:data:`PAPER_RATIOS`).

    Parameters
    ----------
    sensitivity : pandas.DataFrame
        :func:`sensitivity_table`'s rows.
    parameter : str
        A swept parameter (grid key).
    path : path-like
        PNG to write (atomically).
    by : str, optional
        Another swept parameter, of one method (``METHOD.NAME``), that splits that
        method's line.
    """
    column = parameter_column(parameter)
    split = None if by is None else parameter_column(by)
    populations = list(dict.fromkeys(sensitivity["population"]))
    methods = [c[len("ratio_") :] for c in sensitivity.columns if c.startswith("ratio_")]
    fig = Figure(figsize=(0.8 + 3.8 * len(populations), 3.4), dpi=120)
    axes = fig.subplots(1, len(populations), squeeze=False)[0]
    for ax, population in zip(axes, populations, strict=True):
        part = sensitivity[sensitivity["population"] == population]
        values = list(dict.fromkeys(part[column]))
        numeric = all(isinstance(v, int | float | np.number) for v in values)
        order = sorted(values) if numeric else values
        x = np.array(order, dtype=float) if numeric else np.arange(len(order), dtype=float)
        for method in methods:
            # A method's own parameter (``dmp.preset``) splits that method's line only.
            own = split is not None and by is not None and by.startswith(f"{method}.")
            groups = list(dict.fromkeys(part[split])) if own else [None]
            for group in groups:
                sub = part if group is None else part[part[split] == group]
                ratios = [sub.loc[sub[column] == v, f"ratio_{method}"].dropna() for v in order]
                mean = np.array([r.mean() if len(r) else np.nan for r in ratios])
                if not np.isfinite(mean).any():
                    continue
                # Clipped: the mean of equal values may differ from them in the last bit.
                low = np.maximum(mean - [r.min() if len(r) else np.nan for r in ratios], 0.0)
                high = np.maximum([r.max() if len(r) else np.nan for r in ratios] - mean, 0.0)
                label = method if group is None else f"{method}, {by} = {group}"
                ax.errorbar(x, mean, yerr=[low, high], marker="o", capsize=3, label=label)
            if method in PAPER_RATIOS:
                ax.axhline(PAPER_RATIOS[method], ls=":", lw=1, color="0.4")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xticks(x, [str(v) for v in order])
        ax.set_xlabel(parameter)
        ax.set_title(str(population))
        ax.set_ylabel("time ratio direct / assisted")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png")
