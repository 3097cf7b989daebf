"""``lfdassist study`` end to end on a small study with the kinematic backend."""

from __future__ import annotations

import json
import re
import shutil
import time
from pathlib import Path

import pandas as pd
import pytest

from lfdassist import cli
from lfdassist.cli import main
from lfdassist.episode import LOG_COLUMNS
from lfdassist.study import BUDGET, StudyConfig, run_study

SMALL = ["--users", "2", "--trials", "1", "--max-time", "12", "--workers", "1", "--no-progress"]


@pytest.fixture(scope="module")
def small_study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("study")
    rc = main(["study", *SMALL, "--population", "direct", "--out", str(out)])
    assert rc == 0
    return out


@pytest.mark.slow
def test_every_output_exists_with_its_columns(small_study: Path) -> None:
    out = small_study
    trials = pd.read_parquet(out / "trials.parquet")
    assert len(trials) == 2 * 3
    measures = {"time", "inputs", "input_seconds", "angle", "success", "mode_switches", "spill"}
    assert measures | {"accuracy", "time_to_stable", "population", "method", "user"} <= set(
        trials.columns
    )
    assert (trials["time"] > 0).all() and (trials["time"] <= 12.0 + 1e-9).all()
    assert trials.loc[trials["method"] == "direct", "angle"].isna().all()
    assisted = trials[trials["method"] != "direct"]
    assert ((assisted["angle"] >= 0) & (assisted["angle"] <= 3.1416)).all()
    logs = sorted((out / "logs").glob("*.parquet"))
    assert len(logs) == 6
    log = pd.read_parquet(logs[0])
    assert list(log.columns) == list(LOG_COLUMNS)
    assert log["t"].iloc[-1] == pytest.approx(trials["time"].max(), abs=12.0)
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["method"]) == ["dmp", "hindsight", "direct"]
    assert {"time_s", "inputs", "angle_rad", "success_rate"} <= set(summary.columns)
    stats = json.loads((out / "stats.json").read_text())
    assert set(stats["direct"]["hypotheses"]) == {"H1", "H2"}
    assert stats["direct"]["statistics"]["time"]["n_blocks"] == 2
    report = (out / "report.md").read_text()
    assert "H1 in the population `direct`" in report and "H2 in the population `direct`" in report
    for figure in ("time_direct", "inputs_direct", "angle_direct", "belief_direct_dmp"):
        assert f"figures/{figure}.png" in report
        assert (out / "figures" / f"{figure}.png").read_bytes()[:4] == b"\x89PNG"
    settings = json.loads((out / "study.json").read_text())
    assert settings["users"] == 2 and settings["backend"] == "kinematic"
    assert settings["code"]["lfdassist"] and "code_earlier" not in settings
    assert "Code: lfdassist " in report and "## Caveats" in report
    users = pd.read_csv(out / "users.csv")
    assert len(users) == 2 * 3 and set(users["position"]) == {1, 2, 3}
    assert {"time_ci_low", "time_ci_high", "inputs_success", "n_success"} <= set(summary.columns)
    ok = trials[trials["success"]].groupby("method")["inputs"].mean()
    by_method = summary.set_index("method")
    for method, value in ok.items():
        assert by_method.loc[method, "inputs_success"] == pytest.approx(value)
    # The time budget covers every step once: its categories sum to each trial's duration.
    budget = trials[list(BUDGET)].sum(axis=1, min_count=1)
    assert budget.to_numpy() == pytest.approx(trials["duration"].to_numpy())
    assert (trials["path_length"] > 0).all()
    assert (
        trials.loc[trials["method"] == "direct", ["against_s", "away_share"]]
        .isna()
        .to_numpy()
        .all()
    )
    assert by_method.loc["dmp", "move_translation_s"] == pytest.approx(
        trials.loc[trials["method"] == "dmp", "move_translation_s"].mean()
    )
    assert "## Where the time goes" in report and "figures/time_budget.png" in report
    assert (out / "figures" / "time_budget.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_a_study_resumed_by_other_code_says_so(small_study: Path, tmp_path: Path) -> None:
    out = tmp_path / "copy"
    shutil.copytree(small_study, out)
    saved = json.loads((out / "study.json").read_text())
    older = {"lfdassist": "0.0.1", "commit": "feedfacecafe0000", "dirty": False}
    saved["code"] = older
    (out / "study.json").write_text(json.dumps(saved))
    args = ["study", *SMALL, "--population", "direct", "--out", str(out), "--resume"]
    assert main(args) == 0  # the code version is not a setting: the study resumes
    again = json.loads((out / "study.json").read_text())
    assert again["code_earlier"] == [older] and again["code"] != older
    report = (out / "report.md").read_text()
    assert "run by other code: lfdassist 0.0.1, commit feedfacecafe" in report
    assert main(args) == 0  # once more by the same code: the earlier one is kept once
    assert json.loads((out / "study.json").read_text())["code_earlier"] == [older]


@pytest.mark.slow
def test_resume_runs_nothing_twice_and_refuses_other_settings(
    small_study: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = pd.read_parquet(small_study / "trials.parquet")
    args = ["study", *SMALL, "--population", "direct", "--out", str(small_study)]
    assert main(args) == 2  # finished trials there, and neither --resume nor --overwrite
    assert "--resume" in capsys.readouterr().err
    assert main([*args, "--resume"]) == 0
    assert "ran 0 of 6 trials" in capsys.readouterr().out
    pd.testing.assert_frame_equal(pd.read_parquet(small_study / "trials.parquet"), before)
    assert main([*args, "--resume", "--seed", "3"]) == 2
    assert "seed" in capsys.readouterr().err
    # A refused run without --resume leaves the saved settings alone.
    assert main([*args, "--seed", "3"]) == 2
    assert main([*args, "--resume", "--seed", "3"]) == 2
    assert json.loads((small_study / "study.json").read_text())["seed"] == 0


@pytest.mark.slow
def test_a_stopped_study_resumes_to_the_same_numbers(small_study: Path, tmp_path: Path) -> None:
    """Delete two finished trials (as if killed before them): resuming reruns only those."""
    reference = pd.read_parquet(small_study / "trials.parquet")
    config = StudyConfig(users=2, trials=1, populations=("direct",), max_time=12.0)
    out = tmp_path / "again"
    first = run_study(config, out, progress=False)
    assert len(first.ran) == 6
    pd.testing.assert_frame_equal(first.trials, reference)  # same seed, same numbers
    removed = sorted((out / "trials").glob("*.parquet"))[:2]
    for path in removed:
        path.unlink()
    second = run_study(config, out, resume=True, progress=False)
    assert sorted(second.ran) == sorted(p.stem for p in removed)
    pd.testing.assert_frame_equal(second.trials, reference)


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--methods", "dmp,teleport", "unknown method 'teleport'"),
        ("--population", "robots", "unknown population 'robots'"),
        ("--backend", "gazebo", "--backend"),
        ("--users", "0", "need >= 1 user"),
        ("--param", "p_max=0.9", "METHOD.NAME=VALUE"),
        ("--param", "direct.p_max=0.9", "takes no parameters"),
        ("--engine", "fast", "--engine: expected one of auto, python"),
        ("--layout", "empty", "--layout: expected one of paper, clear"),
    ],
)
def test_bad_settings_are_refused_with_a_clear_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], option: str, value: str, message: str
) -> None:
    out = tmp_path / "bad"
    assert main(["study", *SMALL, option, value, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not (out / "trials").exists() or not any((out / "trials").iterdir())


def test_a_study_of_direct_control_alone_reports_without_angle(tmp_path: Path) -> None:
    config = StudyConfig(
        users=2, trials=1, methods=("direct",), populations=("direct",), max_time=12.0
    )
    result = run_study(config, tmp_path, progress=False)
    assert list(result.summary["method"]) == ["direct"]
    assert (tmp_path / "figures" / "time_direct.png").exists()
    assert not (tmp_path / "figures" / "angle_direct.png").exists()
    assert "H1 in the population `direct`: not tested" in (tmp_path / "report.md").read_text()


def test_one_user_gives_tables_but_no_test(tmp_path: Path) -> None:
    config = StudyConfig(
        users=1, trials=1, methods=("dmp", "direct"), populations=("direct",), max_time=12.0
    )
    result = run_study(config, tmp_path, progress=False)
    assert len(result.trials) == 2 and result.stats == {"direct": {}}
    report = (tmp_path / "report.md").read_text()
    assert "H1 in the population `direct`: not tested.** needs direct control" in report


@pytest.mark.slow
def test_parallel_workers_give_the_same_numbers(small_study: Path, tmp_path: Path) -> None:
    reference = pd.read_parquet(small_study / "trials.parquet")
    config = StudyConfig(users=2, trials=1, populations=("direct",), max_time=12.0)
    result = run_study(config, tmp_path, workers=2, progress=False)
    pd.testing.assert_frame_equal(result.trials, reference)


@pytest.mark.slow
def test_the_python_loop_gives_the_same_study(small_study: Path, tmp_path: Path) -> None:
    """``--engine python`` runs every trial in run_episode: the same trials and report."""
    out = tmp_path / "python"
    rc = main(["study", *SMALL, "--population", "direct", "--engine", "python", "--out", str(out)])
    assert rc == 0
    reference = pd.read_parquet(small_study / "trials.parquet")
    pd.testing.assert_frame_equal(pd.read_parquet(out / "trials.parquet"), reference)
    for name in sorted((small_study / "logs").iterdir()):
        pd.testing.assert_frame_equal(
            pd.read_parquet(out / "logs" / name.name), pd.read_parquet(name), check_exact=True
        )
    assert (out / "summary.csv").read_text() == (small_study / "summary.csv").read_text()


def test_the_study_api_is_served_from_the_package_root() -> None:
    import lfdassist

    assert lfdassist.StudyConfig is StudyConfig and lfdassist.run_study is run_study
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        lfdassist.nothing  # noqa: B018


def test_overwrite_deletes_nothing_outside_a_study_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mine = tmp_path / "figures" / "holiday.png"
    mine.parent.mkdir()
    mine.write_bytes(b"not a study figure")
    assert main(["study", *SMALL, "--overwrite", "--out", str(tmp_path)]) == 2
    assert "not a study folder" in capsys.readouterr().err
    assert mine.read_bytes() == b"not a study figure"


def test_a_slow_loading_of_the_study_is_announced_and_timed(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Importing the study's modules took 3.7-5.5 s in a fresh process on the loaded
    # 2-core machine, and `lfdassist study` said nothing until its first stage.
    said: list[str] = []
    monkeypatch.setattr(cli, "_say", said.append)
    monkeypatch.setattr(cli, "LOADING_NOTICE", 0.01)
    with cli._loading_study(True):  # a slow import: it waits for the announcement
        for _ in range(6000):
            if said:
                break
            time.sleep(0.01)
    assert said[0] == "loading the study's modules (NumPy, SciPy, pandas, Matplotlib, numba)"
    assert re.fullmatch(r"  the study's modules are loaded \(\d+\.\d s\)", said[1])
    assert len(said) == 2


def test_a_quick_loading_or_no_progress_says_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    said: list[str] = []
    monkeypatch.setattr(cli, "_say", said.append)
    with cli._loading_study(True):  # loaded already: well under the notice's 1 s
        pass
    monkeypatch.setattr(cli, "LOADING_NOTICE", 0.0)
    with cli._loading_study(False):
        time.sleep(0.05)
    assert said == []
