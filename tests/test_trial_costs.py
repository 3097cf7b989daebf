"""The shortcuts that keep a study trial cheap give what the plain forms give.

A kinematic study trial is tens of milliseconds, of which the compiled loop is under half:
the rest is reading the step log into measures, framing the log and setting up. Each
shortcut here (names compared as integer codes, sub-frames read column by column, the
commands read once, the drawn population kept, the log framed from one transposed copy of
its buffers) is held to the plain form it replaces, bit for bit.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.command import AXES
from lfdassist.errors import InvalidInputError
from lfdassist.loop import _log
from lfdassist.study import _budget, _metrics
from lfdassist.study import _trial as trial
from lfdassist.study._budget import Labels, columns_matrix, time_budget
from lfdassist.study._metrics import trial_metrics
from lfdassist.users import UserParams, population

STATES = ["moving", "planning", "switching", "moving", "done", "looking", "pausing", "idle"]


def _log_frame(n: int = 400, seed: int = 0) -> pd.DataFrame:
    """A step log of ``n`` rows with every column the measures read, random but seeded."""
    rng = np.random.default_rng(seed)
    data: dict[str, object] = {
        "t": np.arange(n) * 0.01,
        "x": rng.normal(size=n),
        "y": rng.normal(size=n),
        "z": rng.normal(size=n),
        "deflection": rng.uniform(size=n),
        "switched": rng.uniform(size=n) < 0.05,
        "state": rng.choice(STATES, size=n),
        "mode": rng.integers(0, 3, size=n),
        "subtask": np.repeat([0, 1, 2], [n // 3, n // 3, n - 2 * (n // 3)]),
        "intended": rng.choice(["bottle", "bowl"], size=n),
        "goal": rng.choice(["bottle", "bowl", "cup"], size=n),
        "alpha": rng.uniform(size=n),
        "restart": rng.uniform(size=n) < 0.03,
    }
    for a in AXES:
        # Zeros in both, so that the modes and the "no command" rows are met.
        data[f"cmd_{a}"] = np.where(rng.uniform(size=n) < 0.4, 0.0, rng.normal(size=n))
        data[f"assist_{a}"] = np.where(rng.uniform(size=n) < 0.2, 0.0, rng.normal(size=n))
    return pd.DataFrame(data)


def test_labels_compare_as_the_strings_do() -> None:
    column = pd.Series(["moving", None, "done", "moving", np.nan, "idle"], dtype=object)
    labels = Labels.of(column)
    strings = column.astype(str).to_numpy()
    for names in (("moving",), ("done", "idle"), ("absent",), ("moving", "absent"), ()):
        np.testing.assert_array_equal(labels.rows(*names), np.isin(strings, names))
    # A missing value is no name at all.
    assert labels.codes[1] == -1 and labels.codes[4] == -1


def test_columns_matrix_is_the_sub_frame_in_its_layout(tmp_path: Path) -> None:
    log = _log_frame()
    log.to_parquet(tmp_path / "log.parquet")
    for frame in (log, pd.read_parquet(tmp_path / "log.parquet")):
        names = ["x", "y", "z"]
        expected = frame[names].to_numpy(dtype=float)
        got = columns_matrix(frame, names)
        np.testing.assert_array_equal(got, expected)
        assert got.flags.f_contiguous == expected.flags.f_contiguous


def test_the_measures_equal_the_plain_forms_bit_for_bit() -> None:
    """The budget and the trial's measures, against the string comparisons they replace."""
    log = _log_frame(seed=3)
    budget = time_budget(log, 0.01)
    states = log["state"].astype(str).to_numpy()
    mode = log["mode"].to_numpy()
    moving = states == "moving"
    assert budget.move_rotation_s == float(np.count_nonzero(moving & (mode == 1)) * 0.01)
    assert budget.pause_s == float(np.count_nonzero(np.isin(states, ["pausing", "idle"])) * 0.01)
    rows = np.flatnonzero(log["restart"].to_numpy())
    before = states[rows[rows > 0] - 1]
    assert budget.restarts_plan == float(np.count_nonzero(before == "planning"))
    position = log[["x", "y", "z"]].to_numpy(dtype=float)
    assert budget.path_length == float(np.sum(np.linalg.norm(np.diff(position, axis=0), axis=1)))
    metrics = trial_metrics(log, 0.01, success=True)
    assert metrics.switching_share == float(np.mean(states == "switching"))
    # The shallow as_dict is dataclasses.asdict.
    assert metrics.as_dict() == dataclasses.asdict(metrics)
    assert budget.as_dict() == dataclasses.asdict(budget)


def test_trial_metrics_reads_each_command_matrix_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """The budget takes the commands that ``trial_metrics`` read: two reads, not four."""
    reads: list[str] = []
    plain = _budget.command_matrix

    def counted(log: pd.DataFrame, prefix: str) -> np.ndarray:
        reads.append(prefix)
        return plain(log, prefix)

    monkeypatch.setattr(_budget, "command_matrix", counted)
    monkeypatch.setattr(_metrics, "_commands", counted)
    log = _log_frame()
    measures = trial_metrics(log, 0.01, success=True)
    assert sorted(reads) == ["assist_", "cmd_"]
    assert measures.against_s == time_budget(log, 0.01).against_s


def test_the_drawn_population_is_kept_per_process(monkeypatch: pytest.MonkeyPatch) -> None:
    draws: list[str] = []

    def counted(name: str, n: int, seed: int = 0) -> list[UserParams]:
        draws.append(name)
        return population(name, n, seed=seed)

    monkeypatch.setattr(trial, "population", counted)
    trial._users.cache_clear()
    try:
        first = trial._users("people", 3, 0)
        again = trial._users("people", 3, 0)
        other = trial._users("people", 3, 1)
    finally:
        trial._users.cache_clear()
    assert draws == ["people", "people"]  # once per (population, size, seed)
    assert first is again and first == tuple(population("people", 3, seed=0))
    assert other == tuple(population("people", 3, seed=1))


def test_the_framed_log_holds_none_of_the_buffers() -> None:
    """The frame's columns are copies: the loop reuses its buffers for the next trial."""
    rng = np.random.default_rng(1)
    rows = 50
    LF = rng.normal(size=(rows, _log.N_LOG))
    LI = np.zeros((rows, _log.N_LOG_INT), dtype=np.int64)
    LI[:, _log.LI_SUBTASK] = np.repeat([0, 1], rows // 2)
    LI[:, _log.LI_GOAL] = rng.integers(-1, 2, size=rows)
    LI[:, _log.LI_MODE] = rng.integers(0, 3, size=rows)
    subtasks = {
        0: _log.Subtask("reach", "bottle", ("bottle", "cup")),
        1: _log.Subtask("pour", "bowl", ("bowl", "cup")),
    }
    frame = _log.log_frame(LF, LI, subtasks, "episode", ["a", "b"])
    kept = frame.copy(deep=True)
    for name in frame.columns:
        values = frame[name].to_numpy()
        if values.dtype != object:
            assert values.flags.c_contiguous
            assert not np.shares_memory(values, LF) and not np.shares_memory(values, LI)
    np.testing.assert_array_equal(frame["x"], LF[:, _log.L_POSE])
    np.testing.assert_array_equal(frame["mode"], LI[:, _log.LI_MODE])
    LF[:], LI[:] = np.nan, 7
    pd.testing.assert_frame_equal(frame, kept)


@pytest.mark.parametrize("zstd", [True, False])
def test_write_table_writes_the_bytes_of_to_parquet(tmp_path: Path, zstd: bool) -> None:
    """Parquet is made in memory and written at once: the file ``to_parquet`` writes."""
    from lfdassist.io import write_table
    from lfdassist.io._tables import _zstd_options

    log = _log_frame()
    write_table(log, tmp_path / "ours.parquet", zstd=zstd)
    options = {"compression": "zstd", **_zstd_options(log)} if zstd else {}
    log.to_parquet(tmp_path / "pandas.parquet", index=False, **options)
    assert (tmp_path / "ours.parquet").read_bytes() == (tmp_path / "pandas.parquet").read_bytes()
    # A frame's attrs go into the file as to_parquet puts them there.
    log.attrs["source"] = "test"
    write_table(log, tmp_path / "attrs.parquet", zstd=zstd)
    assert pd.read_parquet(tmp_path / "attrs.parquet").attrs == {"source": "test"}


# --- the measures' kernels against the NumPy forms they replace ------------------------------


def _numpy_angles(u: np.ndarray, a: np.ndarray, active_only: bool) -> np.ndarray:
    """The former ``angle_between``: masks, norms, ``einsum`` and ``arccos`` in NumPy."""
    if active_only:
        halves = np.stack([np.any(u[:, :3] != 0, axis=1), np.any(u[:, 3:] != 0, axis=1)], 1)
        a = np.where(np.repeat(halves, 3, axis=1), a, 0.0)
    nu, na = np.linalg.norm(u, axis=1), np.linalg.norm(a, axis=1)
    ok = (nu > 1e-9) & (na > 1e-9)
    cos = np.einsum("ij,ij->i", u, a) / np.where(ok, nu * na, 1.0)
    return np.where(ok, np.arccos(np.clip(cos, -1.0, 1.0)), np.nan)


def _numpy_apart(u: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The former ``_against``'s rows: both non-zero within the mode, a negative product."""
    halves = np.stack([np.any(u[:, :3] != 0, axis=1), np.any(u[:, 3:] != 0, axis=1)], 1)
    a = np.where(np.repeat(halves, 3, axis=1), a, 0.0)
    both = (np.linalg.norm(u, axis=1) > 1e-9) & (np.linalg.norm(a, axis=1) > 1e-9)
    return both & (np.einsum("ij,ij->i", u, a) < 0.0)


def _numpy_away(u: np.ndarray, a: np.ndarray, subtask: np.ndarray, p: np.ndarray) -> float:
    """The former ``_away_share``, by masks per subtask."""
    end = np.empty_like(p)
    for index in np.unique(subtask):
        rows = subtask == index
        end[rows] = p[np.flatnonzero(rows)[-1]]
    to_end = end - p
    counted = np.any(u[:, :3] != 0.0, axis=1) & (np.linalg.norm(to_end, axis=1) > 0.05)
    if not counted.any():
        return float("nan")
    return float(np.mean((np.einsum("ij,ij->i", a[:, :3], to_end) < 0.0)[counted]))


def _numpy_runs(log: pd.DataFrame) -> tuple[int, list[float]]:
    """The former per-subtask loop of ``trial_metrics``: goal changes, times to stable."""
    correct = (log["goal"] == log["intended"]).to_numpy(dtype=bool)
    subtask, goals, t = log["subtask"].to_numpy(), log["goal"].to_numpy(), log["t"].to_numpy()
    switches, stable = 0, []
    for index in np.unique(subtask):
        rows = subtask == index
        g, ok = goals[rows], correct[rows]
        switches += int(np.count_nonzero(g[1:] != g[:-1]))
        wrong = np.flatnonzero(~ok)
        if wrong.size == 0:
            stable.append(0.0)
        elif wrong[-1] == ok.size - 1:
            stable.append(float("nan"))
        else:
            stable.append(float(t[rows][wrong[-1] + 1] - t[rows][0]))
    return switches, stable


def _bits(x: float) -> bytes:
    return np.float64(x).tobytes()


@pytest.mark.parametrize(("n", "seed"), [(400, 0), (37, 1), (5000, 2), (20000, 3)])
def test_the_measures_kernels_give_the_numpy_forms_bit_for_bit(n: int, seed: int) -> None:
    """The per-row kernels (``study._kernels``) against the NumPy expressions they replace.

    The angles, the rows against the assistance, the away share, the path length and
    the per-subtask goal changes and times to stable, on logs with zero commands, zero
    halves and wrong predictions; the subtasks interleave in the last log.
    """
    log = _log_frame(n, seed)
    if n == 20000:
        log["subtask"] = np.random.default_rng(seed).integers(0, 4, size=n)
    user = columns_matrix(log, [f"cmd_{a}" for a in AXES])
    assist = columns_matrix(log, [f"assist_{a}" for a in AXES])
    terms = _budget.command_terms(user, assist)
    for got, active_only in ((terms.angle, True), (terms.angle_full, False)):
        assert got is not None
        expected = _numpy_angles(user, assist, active_only)
        # The kernel's acos is the C library's; NumPy's arccos is the same one on this
        # machine's x86-64 without AVX-512 (the shipped study: bit for bit), its own SIMD
        # routine where there is AVX-512, within one unit in the last place of it.
        np.testing.assert_array_equal(np.isnan(got), np.isnan(expected))
        finite = ~np.isnan(expected)
        np.testing.assert_array_max_ulp(got[finite], expected[finite], maxulp=1)
    np.testing.assert_array_equal(terms.active, np.any(user != 0.0, axis=1))
    np.testing.assert_array_equal(terms.apart, _numpy_apart(user, assist))
    position = columns_matrix(log, ["x", "y", "z"])
    subtask = log["subtask"].to_numpy()
    away = _budget._away_share(user, assist, subtask, position)
    assert _bits(away) == _bits(_numpy_away(user, assist, subtask, position))
    path = float(np.sum(np.linalg.norm(np.diff(position, axis=0), axis=1)))
    assert _bits(_budget.path_length(position)) == _bits(path)
    switches, stable = _numpy_runs(log)
    metrics = trial_metrics(log, 0.01, success=True)
    assert metrics.prediction_switches == float(switches)
    assert _bits(metrics.time_to_stable) == _bits(float(np.nanmean(stable)))
    angle = _numpy_angles(user, assist, True)
    assert _bits(metrics.angle) == _bits(float(np.nanmean(angle)))


def test_the_string_columns_are_numbered_as_factorize_numbers_them() -> None:
    """pyarrow's dictionary codes of a log's strings are ``pd.factorize``'s, and the goal's
    codes are shared with the intended goal's."""
    log = _log_frame(500, 4)
    assert log["state"].dtype.storage == "pyarrow"  # the step log's strings
    codes, names = pd.factorize(log["state"].astype(str))
    labels = _budget.state_labels(log)
    np.testing.assert_array_equal(labels.codes, codes)
    assert labels.names == tuple(names)
    goal, correct = _metrics._goal_codes(log)
    np.testing.assert_array_equal(correct, (log["goal"] == log["intended"]).to_numpy())
    np.testing.assert_array_equal(goal, pd.factorize(log["goal"])[0])
    # A column with a missing value is numbered by factorize (missing: -1).
    gaps = log["state"].astype(object)
    gaps.iloc[3] = None
    assert Labels.of(pd.Series(gaps, dtype="str")).codes[3] == -1


def test_angle_between_refuses_arrays_of_other_shapes() -> None:
    with pytest.raises(InvalidInputError, match="angle_between"):
        _metrics.angle_between(np.zeros((3, 6)), np.zeros((3, 3)))
