"""Study protocol, resumable runner and report, with stand-in trials."""

from __future__ import annotations

import functools
import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pandas as pd
import pytest

from fake_trials import fake_trial
from lfdassist.errors import InvalidInputError
from lfdassist.study._protocol import method_orders, trial_plan
from lfdassist.study._report import write_report
from lfdassist.study._runner import completed_keys, run_trials

METHODS = ["dmp", "hindsight", "direct"]


def test_counterbalanced_plan() -> None:
    plan = trial_plan(6, 5, METHODS, seed=1)
    assert len(plan) == 90
    assert len({s.key for s in plan}) == 90
    firsts = Counter(next(s.method for s in plan if s.user == u) for u in range(6))
    assert firsts == Counter({m: 2 for m in METHODS})  # each method first for 2 users
    for u in range(6):
        mine = [s for s in plan if s.user == u]
        assert [s.order for s in mine] == list(range(15))
        labels = {s.method: s.label for s in mine}
        assert sorted(labels.values()) == [1, 2, 3]
    assert len(method_orders(METHODS)) == 6
    assert trial_plan(6, 5, METHODS, seed=1) == plan
    assert [s.seed for s in trial_plan(6, 5, METHODS, seed=2)] != [s.seed for s in plan]
    with pytest.raises(InvalidInputError):
        trial_plan(0, 5, METHODS)


@pytest.mark.parametrize("workers", [1, 2])
def test_runner_writes_every_trial(tmp_path: Path, workers: int) -> None:
    plan = trial_plan(2, 2, METHODS)
    ran = run_trials(plan, fake_trial, tmp_path, workers=workers, progress=False)
    assert sorted(ran) == sorted(s.key for s in plan)
    assert completed_keys(tmp_path) == {s.key for s in plan}
    row = pd.read_parquet(tmp_path / "trials" / f"{plan[0].key}.parquet")
    assert row.loc[0, "method"] == plan[0].method and row.loc[0, "time"] > 0
    assert (tmp_path / "logs" / f"{plan[0].key}.parquet").exists()
    with pytest.raises(InvalidInputError, match="--resume"):
        run_trials(plan, fake_trial, tmp_path, progress=False)


@pytest.mark.slow
def test_resume_after_a_kill_loses_and_repeats_nothing(tmp_path: Path) -> None:
    calls = tmp_path / "calls.txt"
    out = tmp_path / "study"
    script = (
        "import functools, sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from fake_trials import fake_trial\n"
        "from lfdassist.study._protocol import trial_plan\n"
        "from lfdassist.study._runner import run_trials\n"
        f"plan = trial_plan(2, 2, {METHODS!r})\n"
        f"run_trials(plan, functools.partial(fake_trial, calls={str(calls)!r}, kill_at=5), "
        f"{str(out)!r}, progress=False)\n"
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, timeout=300)
    assert proc.returncode == -9  # SIGKILL during the fifth trial
    finished = completed_keys(out)
    started = calls.read_text().split()
    assert len(started) == 5 and finished == set(started[:4])
    plan = trial_plan(2, 2, METHODS)
    ran = run_trials(
        plan, functools.partial(fake_trial, calls=str(calls)), out, resume=True, progress=False
    )
    assert set(ran) == {s.key for s in plan} - finished  # nothing finished is repeated
    assert completed_keys(out) == {s.key for s in plan}  # nothing is lost
    assert started[4] in ran  # the killed trial ran again, once
    assert Counter(calls.read_text().split())[started[0]] == 1


@pytest.mark.slow
def test_report_has_every_output(tmp_path: Path) -> None:
    plan = trial_plan(3, 3, METHODS, population="demo-like")
    plan += trial_plan(3, 3, METHODS, seed=1, population="direct")
    run_trials(plan, fake_trial, tmp_path, progress=False)
    trials = pd.concat(pd.read_parquet(p) for p in sorted((tmp_path / "trials").glob("*.parquet")))
    write_report(trials, METHODS, tmp_path, {"users": 6, "trials": 3})
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert {"population", "method", "time_s", "inputs", "angle_rad"} <= set(summary.columns)
    assert len(summary) == 6  # 2 populations x 3 methods
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert set(stats) == {"demo-like", "direct"}
    demo = stats["demo-like"]
    assert demo["statistics"]["time"]["n_blocks"] == 3
    assert set(demo["statistics"]["angle"]["methods"]) == {"dmp", "hindsight"}
    assert demo["hypotheses"]["H2"]["holds"] in (True, False)
    report = (tmp_path / "report.md").read_text()
    assert "H1 in the population `demo-like`" in report and "Table I" in report
    assert "| hindsight |" in report and "POMDP" not in report.replace('"POMDP-based"', "")
    for name in ("time", "inputs", "angle"):
        figure = tmp_path / "figures" / f"{name}_direct.png"
        assert figure.read_bytes()[:4] == b"\x89PNG"
        assert f"figures/{name}_direct.png" in report


def test_a_pool_worker_that_dies_stops_the_run_naming_the_trial(tmp_path: Path) -> None:
    from lfdassist.study import LocalExecutor, TrialFailedError

    calls = tmp_path / "calls.txt"
    plan = trial_plan(2, 2, METHODS)
    dying = functools.partial(fake_trial, calls=str(calls), kill_at=3)
    with pytest.raises(TrialFailedError, match=r"trial .*: a worker process died.*--resume"):
        run_trials(plan, dying, tmp_path / "s", executor=LocalExecutor(2), progress=False)
    finished = completed_keys(tmp_path / "s")
    assert len(finished) < len(plan)
    ran = run_trials(plan, fake_trial, tmp_path / "s", resume=True, progress=False)
    assert set(ran) == {s.key for s in plan} - finished
    assert completed_keys(tmp_path / "s") == {s.key for s in plan}


def test_a_job_that_runs_twice_writes_its_trial_once(tmp_path: Path) -> None:
    from lfdassist.study import TrialJob

    calls = tmp_path / "calls.txt"
    spec = trial_plan(1, 1, METHODS)[0]
    job = TrialJob(functools.partial(fake_trial, calls=str(calls)), tmp_path / "s", spec)
    assert not job.finished()
    assert job() == job() == spec.key  # as a retried task after its write would
    assert calls.read_text().split() == [spec.key]
    assert job.finished() and completed_keys(tmp_path / "s") == {spec.key}
