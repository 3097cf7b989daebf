"""The paper's statistics: Friedman test across methods, Conover post-hoc comparisons.

Blocks are users by default, as in the paper (each user's mean over their trials of a method).
With 6 users and 3 methods the smallest p-value a Friedman test can reach is about
0.0025, so the paper's "p < 0.001" must have come from more blocks; ``blocks="trial"``
pairs each user's k-th trial of every method into a block (6 users x 5 trials = 30
blocks), which reaches such values.

Next to the tests: Kendall's W (the Friedman statistic scaled to [0, 1], how far the
blocks agree on the ranking), the matched-pairs rank-biserial correlation of each pair
of methods (an effect size in [-1, 1] that goes with the Wilcoxon signed-rank test), the
mean paired difference with its t-interval, and each method's mean, SD and t-interval
over the blocks (:func:`mean_ci`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pandas as pd
from scipy import stats

from lfdassist.errors import InvalidInputError, LfdassistError

__all__ = [
    "BlockMode",
    "FriedmanResult",
    "block_matrix",
    "friedman_conover",
    "kendall_w",
    "mean_ci",
    "min_friedman_p",
    "rank_biserial",
]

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
    df : int
        Degrees of freedom of the Friedman statistic (methods - 1).
    kendall_w : float
        Kendall's coefficient of concordance, ``statistic / (n_blocks * df)``, in [0, 1].
    min_pvalue : float
        The smallest Friedman p-value these many blocks and methods can give (every block
        ranking the methods alike), by the same chi-square approximation.
    sds : dict of str to float
        SD of the metric per method over the blocks (ddof 1).
    cis : dict of str to (float, float)
        95 % t-interval of the mean per method over the blocks.
    rank_biserial : dict of (str, str) to float
        Matched-pairs rank-biserial correlation of each pair (both orders, ``(a, b)``
        positive when ``a`` tends to be larger), on the block values.
    differences : dict of (str, str) to (float, float, float)
        Mean paired difference ``a - b`` over the blocks and its 95 % t-interval.
    """

    metric: str
    methods: tuple[str, ...]
    statistic: float
    pvalue: float
    n_blocks: int
    posthoc: dict[tuple[str, str], float]
    means: dict[str, float]
    df: int = 0
    kendall_w: float = float("nan")
    min_pvalue: float = float("nan")
    sds: dict[str, float] = field(default_factory=dict)
    cis: dict[str, tuple[float, float]] = field(default_factory=dict)
    rank_biserial: dict[tuple[str, str], float] = field(default_factory=dict)
    differences: dict[tuple[str, str], tuple[float, float, float]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (pairs as ``"a vs b"``)."""
        ordered = [(a, b) for a, b in self.posthoc if self.methods.index(a) < self.methods.index(b)]
        nan = float("nan")
        return {
            "metric": self.metric,
            "methods": list(self.methods),
            "friedman_statistic": self.statistic,
            "friedman_df": self.df,
            "friedman_p": self.pvalue,
            "friedman_min_p": self.min_pvalue,
            "kendall_w": self.kendall_w,
            "n_blocks": self.n_blocks,
            "conover_p": {f"{a} vs {b}": self.posthoc[(a, b)] for a, b in ordered},
            "rank_biserial": {
                f"{a} vs {b}": self.rank_biserial.get((a, b), nan) for a, b in ordered
            },
            "mean_difference": {
                f"{a} vs {b}": list(self.differences.get((a, b), (nan, nan, nan)))
                for a, b in ordered
            },
            "means": self.means,
            "sds": self.sds,
            "ci95": {m: list(v) for m, v in self.cis.items()},
        }


def posthoc_module() -> Any:
    """``scikit_posthocs``, from the ``study`` extra.

    Raises
    ------
    LfdassistError
        If it is not installed: one line naming the extra.
    """
    try:
        import scikit_posthocs
    except ImportError:
        raise LfdassistError(
            "the study's statistics need scikit-posthocs: pip install 'lfdassist[study]'"
        ) from None
    return scikit_posthocs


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
        # Every block tied throughout (e.g. every trial at the time limit): NaN, no warning.
        with np.errstate(divide="ignore", invalid="ignore"):
            statistic, pvalue = stats.friedmanchisquare(*values.T)
    else:
        # With two methods the Friedman test is the sign test; scipy needs three groups.
        statistic, pvalue = _friedman_two(values)
    # Blocks that all rank the methods alike give zero residual variance: p = 0, no NaN.
    with np.errstate(divide="ignore", invalid="ignore"):
        post = posthoc_module().posthoc_conover_friedman(values, p_adjust=p_adjust)
    names = list(methods)
    posthoc = {
        (names[i], names[j]): float(post.iloc[i, j])
        for i in range(len(names))
        for j in range(len(names))
        if i != j
    }
    n, k = values.shape
    described = {m: mean_ci(values[:, i]) for i, m in enumerate(names)}
    effects: dict[tuple[str, str], float] = {}
    differences: dict[tuple[str, str], tuple[float, float, float]] = {}
    for i, a in enumerate(names):
        for j, b in enumerate(names):
            if i != j:
                effects[(a, b)] = rank_biserial(values[:, i], values[:, j])
                mean, _, _, low, high = mean_ci(values[:, i] - values[:, j])
                differences[(a, b)] = (mean, low, high)
    return FriedmanResult(
        metric,
        tuple(names),
        float(statistic),
        float(pvalue),
        n,
        posthoc,
        {m: d[0] for m, d in described.items()},
        df=k - 1,
        kendall_w=kendall_w(float(statistic), n, k),
        min_pvalue=min_friedman_p(n, k),
        sds={m: d[1] for m, d in described.items()},
        cis={m: (d[3], d[4]) for m, d in described.items()},
        rank_biserial=effects,
        differences=differences,
    )


def kendall_w(statistic: float, n: int, k: int) -> float:
    """Kendall's W from a Friedman chi-square: ``statistic / (n (k - 1))``.

    Parameters
    ----------
    statistic : float
        Friedman chi-square (tie-corrected as scipy computes it: W is then the
        tie-corrected coefficient).
    n : int
        Blocks.
    k : int
        Treatments (methods), at least 2.

    Returns
    -------
    float
        In [0, 1]: 0 when the blocks rank the methods at random, 1 when they all rank
        them alike. NaN where the statistic is.
    """
    if n < 1 or k < 2:
        raise InvalidInputError(f"Kendall's W: need n >= 1 and k >= 2, got n={n}, k={k}")
    return float(statistic) / (n * (k - 1))


def min_friedman_p(n: int, k: int) -> float:
    """The smallest Friedman p-value of ``n`` blocks and ``k`` methods (chi-square form).

    Every block ranking the methods alike gives the largest statistic, ``n (k - 1)``.
    With 6 users and 3 methods: ``chi2.sf(12, 2)`` = 0.0025.
    """
    if n < 1 or k < 2:
        raise InvalidInputError(f"Friedman: need n >= 1 and k >= 2, got n={n}, k={k}")
    return float(stats.chi2.sf(n * (k - 1), k - 1))


def mean_ci(
    values: np.ndarray | Sequence[float], confidence: float = 0.95
) -> tuple[float, float, int, float, float]:
    """Mean, SD, n and the t-interval of the mean of ``values`` (NaNs left out).

    Parameters
    ----------
    values : array-like, shape (n,)
        One value per block (e.g. each user's mean).
    confidence : float, optional
        Coverage of the interval.

    Returns
    -------
    (mean, sd, n, low, high) : (float, float, int, float, float)
        SD with ddof 1; ``mean -/+ t_{(1+confidence)/2, n-1} sd / sqrt(n)``. With one
        value the SD and the interval are NaN; with none, the mean too.
    """
    if not 0.0 < confidence < 1.0:
        raise InvalidInputError(f"confidence: expected in (0, 1), got {confidence}")
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    nan = float("nan")
    if n == 0:
        return nan, nan, 0, nan, nan
    mean = float(np.mean(x))
    if n == 1:
        return mean, nan, 1, nan, nan
    sd = float(np.std(x, ddof=1))
    half = float(stats.t.ppf(0.5 + confidence / 2.0, n - 1)) * sd / np.sqrt(n)
    return mean, sd, n, mean - half, mean + half


def rank_biserial(a: np.ndarray | Sequence[float], b: np.ndarray | Sequence[float]) -> float:
    """Matched-pairs rank-biserial correlation of paired samples (Kerby's simple difference).

    The differences ``a - b`` that are zero are left out (as the Wilcoxon test's default
    ``zero_method="wilcox"``); the others are ranked by magnitude, ties averaged, and
    ``r = (R+ - R-) / (R+ + R-)`` with ``R+`` and ``R-`` the rank sums of the positive
    and the negative differences.

    Parameters
    ----------
    a, b : array-like, shape (n,)
        Paired values (one pair per block).

    Returns
    -------
    float
        In [-1, 1]: +1 when ``a`` is larger in every pair, -1 when smaller in every
        pair; NaN when every pair is equal.
    """
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    if d.ndim != 1:
        raise InvalidInputError(f"rank-biserial: expected two 1-D samples, got shape {d.shape}")
    d = d[np.isfinite(d) & (d != 0.0)]
    if d.size == 0:
        return float("nan")
    ranks = stats.rankdata(np.abs(d))
    plus = float(ranks[d > 0].sum())
    minus = float(ranks[d < 0].sum())
    return (plus - minus) / (plus + minus)


def _friedman_two(values: np.ndarray) -> tuple[float, float]:
    """Friedman chi-square for two treatments (ranks within blocks, ties averaged)."""
    ranks = stats.rankdata(values, axis=1)
    n, k = values.shape
    rank_sums = ranks.sum(axis=0)
    chi2 = 12.0 / (n * k * (k + 1)) * float(np.sum(rank_sums**2)) - 3.0 * n * (k + 1)
    return chi2, float(stats.chi2.sf(chi2, k - 1))
