"""What a study keeps of its step logs (``--logs full|compact|none``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.errors import InvalidInputError
from lfdassist.study import StudyConfig, run_study

CONFIG = StudyConfig(users=1, trials=1, methods=("dmp", "direct"), populations=("direct",))


def _size(folder: Path) -> int:
    return sum(p.stat().st_size for p in (folder / "logs").glob("*.parquet"))


def test_logs_modes_keep_the_same_trials(tmp_path: Path) -> None:
    outcomes = {
        mode: run_study(CONFIG, tmp_path / mode, workers=1, progress=False, logs=mode)
        for mode in ("full", "compact", "none")
    }
    full = outcomes["full"]
    for mode in ("compact", "none"):
        pd.testing.assert_frame_equal(outcomes[mode].trials, full.trials)
        pd.testing.assert_frame_equal(outcomes[mode].summary, full.summary)
    key = full.trials["key"].iloc[0]
    log_full = pd.read_parquet(tmp_path / "full" / "logs" / f"{key}.parquet")
    log_compact = pd.read_parquet(tmp_path / "compact" / "logs" / f"{key}.parquet")
    log_none = pd.read_parquet(tmp_path / "none" / "logs" / f"{key}.parquet")
    assert len(log_full) > 1000 and list(log_compact.columns) == list(log_full.columns)
    assert len(log_none) == 0 and list(log_none.columns) == list(log_full.columns)
    assert (log_compact.dtypes == np.float32).sum() == (log_full.dtypes == np.float64).sum()
    np.testing.assert_allclose(log_compact["x"], log_full["x"], rtol=1e-6)
    assert _size(tmp_path / "compact") < 0.75 * _size(tmp_path / "full")
    assert list((tmp_path / "full" / "figures").glob("belief_*.png"))
    assert not list((tmp_path / "none" / "figures").glob("belief_*.png"))


def test_unknown_logs_mode(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="--logs: expected one of full, compact, none"):
        run_study(CONFIG, tmp_path / "x", progress=False, logs="some")
