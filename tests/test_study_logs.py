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


@pytest.mark.slow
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


@pytest.mark.slow
def test_logs_are_zstd_with_split_floats_and_lossless(tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    from lfdassist.io import write_table
    from lfdassist.study import run_study_trial, study_plan

    outcome = run_study(CONFIG, tmp_path / "s", workers=1, progress=False)
    spec = study_plan(CONFIG)[0]
    path = outcome.out / "logs" / f"{spec.key}.parquet"
    # Lossless: the log read back is the trial's log, bit for bit.
    pd.testing.assert_frame_equal(pd.read_parquet(path), run_study_trial(spec, CONFIG).log)
    meta = pq.ParquetFile(path).metadata.row_group(0)
    columns = [meta.column(i) for i in range(meta.num_columns)]
    assert {c.compression for c in columns} == {"ZSTD"}
    log = pd.read_parquet(path)
    floats = {str(c) for c in log.columns if log[c].dtype == np.float64}
    assert len(floats) > 30
    split = {c.path_in_schema for c in columns if "BYTE_STREAM_SPLIT" in c.encodings}
    assert split == floats
    # Smaller than the same table in pandas' default codec (snappy).
    write_table(log, tmp_path / "snappy.parquet")
    assert path.stat().st_size < 0.85 * (tmp_path / "snappy.parquet").stat().st_size
