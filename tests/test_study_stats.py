"""Study statistics and figures against scipy / scikit-posthocs on the same numbers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import scikit_posthocs as sp
from scipy import stats

from lfdassist.errors import InvalidInputError
from lfdassist.study import block_matrix, box_plot, friedman_conover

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
