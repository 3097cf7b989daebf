"""``lfdassist study --task``: a study on a task read from its definition file."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from lfdassist.cli import main
from lfdassist.errors import InvalidInputError
from lfdassist.study import StudyConfig, check_config
from test_task_definition import REACH_AND_POUR


def _task_file(folder: Path, text: str = REACH_AND_POUR) -> Path:
    path = folder / "reach_and_pour.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.slow
def test_a_study_runs_on_a_task_from_its_file_alone(tmp_path: Path) -> None:
    # Two subtasks (reach and grasp, pour into the bowl), their own layout "near" and the
    # shipped skills of those names: the study's three methods run the file's task.
    task = _task_file(tmp_path)
    out = tmp_path / "study"
    rc = main(
        [
            *("study", "--task", str(task), "--layout", "near", "--users", "1"),
            *("--trials", "1", "--workers", "1", "--max-time", "150", "--no-progress"),
            *("--out", str(out)),
        ]
    )
    assert rc == 0
    trials = pd.read_parquet(out / "trials.parquet")
    assert sorted(trials["method"]) == ["direct", "dmp", "hindsight"]
    assert trials["success"].all(), trials[["method", "time"]]
    assert (trials["poured"] >= 0.8 * 200.0 - 1e-9).all()  # the file's bottle holds 200 ml
    for log in (out / "logs").glob("*.parquet"):
        assert sorted(set(pd.read_parquet(log, columns=["subtask"])["subtask"])) == [0, 1]
    settings = json.loads((out / "study.json").read_text())
    assert settings["task"] == str(task) and settings["layout"] == "near"


def test_the_pour_task_is_the_default_and_leaves_study_json_as_before(tmp_path: Path) -> None:
    # Folders written before the option resume: the default task is not written down.
    from lfdassist.study._study import _settings

    assert StudyConfig().task == "pour"
    assert "task" not in _settings(StudyConfig())
    assert _settings(StudyConfig(task="x.toml"))["task"] == "x.toml"


def test_a_task_the_study_cannot_run_is_refused_before_any_trial(tmp_path: Path) -> None:
    task = _task_file(tmp_path)
    with pytest.raises(InvalidInputError, match=r"^--layout: expected one of near \(the layouts"):
        check_config(StudyConfig(task=str(task)))  # its layouts are not the pour's
    renamed = _task_file(tmp_path, REACH_AND_POUR.replace('name = "pour"', 'name = "tip"'))
    with pytest.raises(InvalidInputError, match=r"there is none for 'tip' \(the skills: reach"):
        check_config(StudyConfig(task=str(renamed), layout="near"))
    check_config(StudyConfig(task=str(renamed), layout="near", methods=("direct",)))
    broken = _task_file(tmp_path, REACH_AND_POUR.replace('goal = "bowl"', 'goal = "plate"'))
    with pytest.raises(InvalidInputError, match=rf"^{broken}: subtasks\[1\]\.goal: "):
        check_config(StudyConfig(task=str(broken), layout="near"))
