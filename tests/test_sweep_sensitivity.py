"""Where assistance pays off: the sweep's ratios to direct control and H1/H2 per cell."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.study import StudyConfig, study_statistics, summary_table
from lfdassist.sweep import PAPER_RATIOS, sensitivity_plot, sensitivity_table, sweep_table
from test_study_report import METHODS, _trials


def _cell(name: str, base: dict[str, float], fail: bool) -> tuple[str, StudyConfig, pd.DataFrame]:
    trials = _trials(base=base, fail=fail)
    config = StudyConfig(users=6, trials=2, methods=tuple(METHODS), populations=("people",))
    return name, config, trials


def test_the_ratios_and_the_verdicts_follow_each_cells_study() -> None:
    cells = [
        # assistance faster than direct control in every trial: H1 holds
        _cell("fast", {"dmp": 40.0, "hindsight": 46.0, "direct": 103.0}, fail=False),
        # assistance slower than direct control: H1 does not hold
        _cell("slow", {"dmp": 130.0, "hindsight": 120.0, "direct": 60.0}, fail=False),
        # hindsight fails in 9 of 12 trials, each counted at the 180 s limit
        _cell("failing", {"dmp": 40.0, "hindsight": 46.0, "direct": 103.0}, fail=True),
    ]
    table = sweep_table([(n, c, summary_table(t, c.methods)) for n, c, t in cells])
    stats = {n: study_statistics(t, list(c.methods)) for n, c, t in cells}
    sens = sensitivity_table(table, stats, ["population"]).set_index("cell")
    for name, _, trials in cells:
        mean = trials.groupby("method")["time"].mean()
        assert sens.loc[name, "direct_time_s"] == pytest.approx(mean["direct"])
        for method in ("dmp", "hindsight"):
            assert sens.loc[name, f"{method}_time_s"] == pytest.approx(mean[method])
            assert sens.loc[name, f"ratio_{method}"] == pytest.approx(mean["direct"] / mean[method])
    assert sens.loc["fast", "ratio_dmp"] > 1.0 > sens.loc["slow", "ratio_dmp"]
    assert list(sens["H1"]) == ["holds", "does not hold", "does not hold"]
    assert sens.loc["failing", "ratio_hindsight"] < 1.0 < sens.loc["failing", "ratio_dmp"]
    assert sens.loc["fast", "H2"] == "holds"  # dmp's angle 1.0 + 0.1 user < hindsight's
    assert sens.loc["failing", "hindsight_success"] == pytest.approx(3 / 12)
    assert PAPER_RATIOS["dmp"] == pytest.approx(103 / 39)


def test_without_direct_control_there_is_nothing_to_compare() -> None:
    name, config, trials = _cell("x", {"dmp": 40.0, "hindsight": 46.0, "direct": 1.0}, False)
    assisted = trials[trials["method"] != "direct"]
    table = sweep_table([(name, config, summary_table(assisted, ["dmp", "hindsight"]))])
    assert sensitivity_table(table, {}, []).empty


def test_the_figure_draws_each_method_against_the_parameter(tmp_path: Path) -> None:
    rows = [
        {"cell": f"c{k}", "user.speed": s, "population": "people", "direct_time_s": 100.0,
         "ratio_dmp": r, "ratio_hindsight": r / 2, "H1": "holds", "H2": "holds"}
        for k, (s, r) in enumerate([(0.4, 0.5), (0.4, 0.7), (0.8, 1.5)])
    ]  # fmt: skip
    path = tmp_path / "ratio.png"
    sensitivity_plot(pd.DataFrame(rows), "user.speed", path)
    assert path.read_bytes()[:4] == b"\x89PNG"
    assert np.isfinite([r["ratio_dmp"] for r in rows]).all()
