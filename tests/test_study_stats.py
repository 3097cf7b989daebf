"""Study statistics and figures against scipy / scikit-posthocs on the same numbers."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pandas as pd
import pytest
import scikit_posthocs as sp
from scipy import stats

from lfdassist.errors import InvalidInputError
from lfdassist.study import (
    block_matrix,
    box_plot,
    friedman_conover,
    kendall_w,
    mean_ci,
    min_friedman_p,
    rank_biserial,
)

METHODS = ["dmp", "hindsight", "direct"]


def _trials(seed: int = 0, users: int = 6, trials: int = 5) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for u in range(users):
        skill = rng.normal(0, 5)
        for m, base in zip(METHODS, (39.0, 46.0, 103.0), strict=True):
            for k in range(trials):
                rows.append(
                    {
                        "user": f"u{u}",
                        "method": m,
                        "trial": k,
                        "time": base + skill + rng.normal(0, 8),
                    }
                )
    return pd.DataFrame(rows)


@pytest.mark.parametrize("blocks", ["user", "trial"])
def test_friedman_and_conover_match_the_libraries(blocks: str) -> None:
    trials = _trials()
    result = friedman_conover(trials, "time", METHODS, blocks=blocks)  # type: ignore[arg-type]
    keys = ["user"] if blocks == "user" else ["user", "trial"]
    matrix = trials.groupby([*keys, "method"])["time"].mean().unstack()[METHODS].to_numpy()
    expected = stats.friedmanchisquare(*matrix.T)
    assert result.statistic == pytest.approx(expected.statistic, rel=1e-12)
    assert result.pvalue == pytest.approx(expected.pvalue, rel=1e-12)
    assert result.n_blocks == (6 if blocks == "user" else 30)
    post = sp.posthoc_conover_friedman(matrix)
    for i, a in enumerate(METHODS):
        for j, b in enumerate(METHODS):
            if i != j:
                assert result.posthoc[(a, b)] == pytest.approx(post.iloc[i, j], rel=1e-12)
    assert result.means["direct"] > result.means["dmp"]


def test_consistent_ranking_gives_the_textbook_statistic() -> None:
    """n blocks that all rank the methods the same way: chi2 = 2n for k = 3."""
    rows = [
        {"user": u, "method": m, "trial": 0, "x": v + u}
        for u in range(6)
        for m, v in zip(METHODS, (1.0, 2.0, 3.0), strict=True)
    ]
    result = friedman_conover(pd.DataFrame(rows), "x", METHODS)
    assert result.statistic == pytest.approx(12.0)
    # With six users as blocks no p-value below ~0.0025 is possible (see module doc).
    assert result.pvalue == pytest.approx(stats.chi2.sf(12.0, 2))
    assert result.pvalue > 0.002


def test_two_methods_and_bad_tables() -> None:
    trials = _trials()
    two = friedman_conover(trials, "time", ["dmp", "hindsight"])
    assert 0.0 <= two.pvalue <= 1.0
    assert set(two.to_dict()["conover_p"]) == {"dmp vs hindsight"}  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="lacks columns"):
        friedman_conover(trials.drop(columns=["trial"]), "time", METHODS)
    with pytest.raises(InvalidInputError, match="two methods"):
        friedman_conover(trials, "time", ["dmp"])
    assert len(block_matrix(trials[trials.user != "u0"], "time", METHODS)) == 5


def test_box_plot_writes_a_png(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "fig" / "time.png"
    box_plot(_trials(), "time", METHODS, path, "Task completion time", "time (s)")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_kendall_w_on_a_hand_computed_example() -> None:
    """4 users rank 3 methods: rank sums 5, 8, 11, S = 18, W = 12 S / (m^2 (n^3 - n)) = 0.5625."""
    ranks = [(1, 2, 3), (1, 3, 2), (2, 1, 3), (1, 2, 3)]
    rows = [
        {"user": u, "method": m, "trial": 0, "x": float(r)}
        for u, order in enumerate(ranks)
        for m, r in zip(METHODS, order, strict=True)
    ]
    result = friedman_conover(pd.DataFrame(rows), "x", METHODS)
    assert result.statistic == pytest.approx(4.5)  # m (n - 1) W, no ties
    assert result.df == 2
    assert result.kendall_w == pytest.approx(0.5625)
    assert kendall_w(4.5, 4, 3) == pytest.approx(0.5625)
    assert result.min_pvalue == pytest.approx(stats.chi2.sf(8.0, 2))  # 4 blocks x (k - 1)


def test_kendall_w_and_the_smallest_p_match_scipy() -> None:
    trials = _trials(seed=3)
    result = friedman_conover(trials, "time", METHODS)
    matrix = trials.groupby(["user", "method"])["time"].mean().unstack()[METHODS].to_numpy()
    chi2 = stats.friedmanchisquare(*matrix.T).statistic
    assert result.kendall_w == pytest.approx(chi2 / (6 * 2), rel=1e-12)
    assert 0.0 <= result.kendall_w <= 1.0
    # Six users all ranking alike give the largest statistic, 12: p 0.0025 (module doc).
    assert min_friedman_p(6, 3) == pytest.approx(0.00248, abs=1e-5)
    same = np.tile([1.0, 2.0, 3.0], (6, 1))
    assert min_friedman_p(6, 3) == pytest.approx(stats.friedmanchisquare(*same.T).pvalue)
    with pytest.raises(InvalidInputError, match="k >= 2"):
        kendall_w(1.0, 4, 1)


def test_the_interval_matches_scipy_and_a_hand_computed_one() -> None:
    # 1..5: mean 3, SD sqrt(2.5), t(0.975, 4) = 2.776 (table): 3 -/+ 1.963.
    mean, sd, n, low, high = mean_ci([1.0, 2.0, 3.0, 4.0, 5.0])
    assert (mean, n) == (3.0, 5) and sd == pytest.approx(np.sqrt(2.5))
    assert low == pytest.approx(3 - 1.963, abs=1e-3) and high == pytest.approx(3 + 1.963, abs=1e-3)
    values = np.random.default_rng(5).normal(40.0, 9.0, 6)
    expected = stats.t.interval(0.95, 5, loc=values.mean(), scale=stats.sem(values))
    assert mean_ci(values)[3:] == pytest.approx(expected, rel=1e-12)
    assert mean_ci(values, confidence=0.9)[3:] == pytest.approx(
        stats.t.interval(0.9, 5, loc=values.mean(), scale=stats.sem(values)), rel=1e-12
    )
    assert mean_ci([])[2] == 0 and np.isnan(mean_ci([2.0])[1])
    assert np.isnan(mean_ci([2.0, np.nan])[3]) and mean_ci([2.0, np.nan])[2] == 1


def test_rank_biserial_matches_scipys_wilcoxon_and_a_hand_computed_one() -> None:
    # d = 1, -2, 3, 4 (and a 0, left out): ranks 1..4, R+ = 8, R- = 2: r = 0.6.
    assert rank_biserial([1.0, 0.0, 3.0, 4.0, 5.0], [0.0, 2.0, 0.0, 0.0, 5.0]) == pytest.approx(0.6)
    assert rank_biserial([1.0, 1.0, 0.0], [0.0, 0.0, 1.0]) == pytest.approx(1 / 3)  # tied ranks
    assert rank_biserial([3.0, 4.0], [1.0, 2.0]) == 1.0
    assert np.isnan(rank_biserial([1.0, 2.0], [1.0, 2.0]))
    rng = np.random.default_rng(7)
    for _ in range(5):
        a, b = rng.normal(0, 1, 9), rng.normal(0.3, 1, 9)
        plus = stats.wilcoxon(a, b, alternative="greater").statistic
        assert rank_biserial(a, b) == pytest.approx(4 * plus / (9 * 10) - 1, rel=1e-12)
        assert rank_biserial(b, a) == pytest.approx(-rank_biserial(a, b))


def test_the_result_carries_sds_intervals_and_pairwise_effects() -> None:
    trials = _trials(seed=1)
    result = friedman_conover(trials, "time", METHODS)
    matrix = trials.groupby(["user", "method"])["time"].mean().unstack()[METHODS]
    for m in METHODS:
        assert result.sds[m] == pytest.approx(matrix[m].std(ddof=1), rel=1e-12)
        assert result.cis[m] == pytest.approx(mean_ci(matrix[m].to_numpy())[3:], rel=1e-12)
    diff = (matrix["direct"] - matrix["dmp"]).to_numpy()
    mean, _, _, low, high = mean_ci(diff)
    assert result.differences[("direct", "dmp")] == pytest.approx((mean, low, high), rel=1e-12)
    assert result.rank_biserial[("direct", "dmp")] == pytest.approx(rank_biserial(diff, 0 * diff))
    assert result.rank_biserial[("direct", "dmp")] == 1.0  # direct is 60 s slower for everyone
    payload = json.loads(json.dumps(result.to_dict()))
    assert payload["kendall_w"] == pytest.approx(result.kendall_w)
    assert payload["friedman_df"] == 2
    assert set(payload["rank_biserial"]) == {
        "dmp vs hindsight",
        "dmp vs direct",
        "hindsight vs direct",
    }
    assert payload["mean_difference"]["dmp vs direct"][0] == pytest.approx(-mean)


def test_blocks_tied_throughout_give_nan_statistics_without_warnings() -> None:
    """Every trial at the time limit: no ranking, the statistic and W are NaN, no warning."""
    rows = [{"user": u, "method": m, "trial": 0, "time": 180.0} for u in range(4) for m in METHODS]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = friedman_conover(pd.DataFrame(rows), "time", METHODS)
    assert np.isnan(result.statistic) and np.isnan(result.kendall_w)
    assert np.isnan(result.rank_biserial[("dmp", "direct")])
    assert result.differences[("dmp", "direct")] == (0.0, 0.0, 0.0)
