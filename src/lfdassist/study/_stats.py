"""The paper's statistics: Friedman test across methods, Conover post-hoc comparisons.

Blocks are users by default, as in the paper (each user's mean over their trials of a method).
With 6 users and 3 methods the smallest p-value a Friedman test can reach is about
0.0025, so the paper's "p < 0.001" must have come from more blocks; ``blocks="trial"``
pairs each user's k-th trial of every method into a block (6 users x 5 trials = 30
blocks), which reaches such values.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd
import scikit_posthocs as sp
from scipy import stats

from lfdassist.errors import InvalidInputError

__all__ = ["BlockMode", "FriedmanResult", "block_matrix", "friedman_conover"]

BlockMode = Literal["user", "trial"]


@dataclass(frozen=True)
class FriedmanResult:
    """Friedman test and Conover post-hoc p-values for one metric.

    Attributes
    ----------
    metric : str
    methods : tuple of str
    statistic : float
        Friedman chi-square statistic.
    pvalue : float
    n_blocks : int
    posthoc : dict of (str, str) to float
        Conover p-value of each pair of methods (both orders).
    means : dict of str to float
        Mean of the metric per method over the blocks.
    """

    metric: str
    methods: tuple[str, ...]
    statistic: float
    pvalue: float
    n_blocks: int
    posthoc: dict[tuple[str, str], float]
    means: dict[str, float]

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (pairs as ``"a vs b"``)."""
        pairs = {
            f"{a} vs {b}": p
            for (a, b), p in self.posthoc.items()
            if self.methods.index(a) < self.methods.index(b)
        }
        return {
            "metric": self.metric,
            "methods": list(self.methods),
            "friedman_statistic": self.statistic,
            "friedman_p": self.pvalue,
            "n_blocks": self.n_blocks,
            "conover_p": pairs,
            "means": self.means,
        }


def block_matrix(
    trials: pd.DataFrame, metric: str, methods: Sequence[str], blocks: BlockMode = "user"
) -> pd.DataFrame:
    """Blocks x methods table of a metric.

    Parameters
    ----------
    trials : pandas.DataFrame
        One row per trial with columns ``user``, ``method``, ``trial`` (index of the trial
        within the user's trials of that method) and ``metric``.
    metric : str
        Column to test.
    methods : sequence of str
        Methods to compare (columns, in this order).
    blocks : {"user", "trial"}, optional
        ``user``: each user's mean; ``trial``: each (user, trial index) pair.

    Returns
    -------
    pandas.DataFrame
        Rows: blocks with a value for every method; columns: ``methods``.
    """
    missing = {"user", "method", "trial", metric} - set(trials.columns)
    if missing:
        raise InvalidInputError(f"statistics: trial table lacks columns {sorted(missing)}")
    data = trials[trials["method"].isin(methods)].dropna(subset=[metric])
    keys = ["user"] if blocks == "user" else ["user", "trial"]
    if blocks not in ("user", "trial"):
        raise InvalidInputError(f"blocks: expected 'user' or 'trial', got {blocks!r}")
    table = data.pivot_table(index=keys, columns="method", values=metric, aggfunc="mean")
    return table.reindex(columns=list(methods)).dropna()


def friedman_conover(
    trials: pd.DataFrame,
    metric: str,
    methods: Sequence[str],
    blocks: BlockMode = "user",
    p_adjust: str | None = None,
) -> FriedmanResult:
    """Friedman test across ``methods`` and Conover's post-hoc test (scikit-posthocs).

    Parameters
    ----------
    trials : pandas.DataFrame
        See :func:`block_matrix`.
    metric : str
    methods : sequence of str
        At least two methods.
    blocks : {"user", "trial"}, optional
    p_adjust : str, optional
        Multiple-comparison adjustment of the post-hoc p-values (scikit-posthocs names,
        e.g. ``"holm"``); none by default, as the paper reports none.

    Returns
    -------
    FriedmanResult
    """
    if len(methods) < 2:
        raise InvalidInputError("statistics: need at least two methods to compare")
    matrix = block_matrix(trials, metric, methods, blocks)
    if len(matrix) < 2:
        raise InvalidInputError(
            f"statistics: {metric!r} needs at least 2 complete blocks, got {len(matrix)}"
        )
    values = matrix.to_numpy(dtype=float)
    if len(methods) >= 3:
        statistic, pvalue = stats.friedmanchisquare(*values.T)
    else:
        # With two methods the Friedman test is the sign test; scipy needs three groups.
        statistic, pvalue = _friedman_two(values)
    # Blocks that all rank the methods alike give zero residual variance: p = 0, no NaN.
    with np.errstate(divide="ignore", invalid="ignore"):
        post = sp.posthoc_conover_friedman(values, p_adjust=p_adjust)
    names = list(methods)
    posthoc = {
        (names[i], names[j]): float(post.iloc[i, j])
        for i in range(len(names))
        for j in range(len(names))
        if i != j
    }
    means = {m: float(matrix[m].mean()) for m in names}
    return FriedmanResult(
        metric, tuple(names), float(statistic), float(pvalue), len(matrix), posthoc, means
    )


def _friedman_two(values: np.ndarray) -> tuple[float, float]:
    """Friedman chi-square for two treatments (ranks within blocks, ties averaged)."""
    ranks = stats.rankdata(values, axis=1)
    n, k = values.shape
    rank_sums = ranks.sum(axis=0)
    chi2 = 12.0 / (n * k * (k + 1)) * float(np.sum(rank_sums**2)) - 3.0 * n * (k + 1)
    return chi2, float(stats.chi2.sf(chi2, k - 1))
