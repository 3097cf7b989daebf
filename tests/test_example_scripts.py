"""The example scripts (one per README section) run where ``lfdassist examples copy`` puts them.

Each runs in a fresh interpreter, in a folder holding only what ``lfdassist examples
copy`` wrote, as a user would run it (``python learn.py``); the test reads the numbers it
prints and the files it writes.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.dmp import Skill
from lfdassist.examples import SCRIPTS, copy_examples
from lfdassist.io import read_goals, read_trajectory

SRC = Path(__file__).resolve().parents[1] / "src"


def _run(folder: Path, script: str) -> str:
    """Run ``script`` in ``folder``; its stdout (a failure shows its stderr)."""
    return _run_both(folder, script)[0]


def _run_both(folder: Path, script: str) -> tuple[str, str]:
    """Run ``script`` in ``folder``; its stdout and stderr (a failure shows its stderr)."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")])
    done = subprocess.run(
        [sys.executable, script], cwd=folder, env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    return done.stdout, done.stderr


def _numbers(pattern: str, text: str) -> tuple[float, ...]:
    match = re.search(pattern, text)
    assert match is not None, (pattern, text)
    return tuple(float(g) for g in match.groups())


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    copy_examples(tmp_path)
    return tmp_path


def test_every_script_is_copied_and_tested(folder: Path) -> None:
    names = sorted(p.name for p in SCRIPTS.glob("*.py"))
    assert names == sorted(n for n in os.listdir(folder) if n.endswith(".py"))
    tested = {n.removeprefix("test_") + ".py" for n in globals() if n.startswith("test_")}
    assert set(names) <= tested


@pytest.mark.slow
def test_learn(folder: Path) -> None:
    out = _run(folder, "learn.py")
    duration, first, second = _numbers(
        r"duration ([\d.]+) s \(demonstrations ([\d.]+), ([\d.]+) s\)", out
    )
    assert duration == pytest.approx((first + second) / 2, abs=0.011)
    (error_mm,) = _numbers(r"max ([\d.]+) mm", out)
    assert error_mm < 5.0  # the two demonstrations' goals agree in their targets' frames
    assert (folder / "reach.json").is_file()


@pytest.mark.slow
def test_rollout(folder: Path) -> None:
    out = _run(folder, "rollout.py")
    samples, seconds = _numbers(r"(\d+) samples over ([\d.]+) s", out)
    error_mm, away_mm = _numbers(r"ends ([\d.]+) mm from .*, (\d+) mm away", out)
    path = read_trajectory(folder / "path.csv")
    assert path.t.size == samples and path.t[-1] == pytest.approx(seconds, abs=0.005)
    skill = Skill.load(folder / "skill.json")
    bottle = read_goals(folder / "goals.json")[0]
    goal = skill.goal_for(bottle.pose).position
    start = read_trajectory(folder / "log.csv").pose(0).position
    assert away_mm == pytest.approx(1e3 * np.linalg.norm(goal - start), abs=0.5)
    assert seconds == pytest.approx(skill.duration, abs=0.01)
    np.testing.assert_allclose(path.position[0], start, atol=1e-9)
    assert error_mm < 10.0
    assert np.linalg.norm(path.position[-1] - goal) == pytest.approx(error_mm / 1e3, abs=1e-5)


@pytest.mark.slow
def test_predict(folder: Path) -> None:
    out = _run(folder, "predict.py")
    names = [g.name for g in read_goals(folder / "goals.json")]
    for method in ("dmp", "hindsight", "distance"):
        line = next(x for x in out.splitlines() if x.startswith(f"{method}:"))
        (share,) = _numbers(r"bottle on top (\d+) %", line)
        beliefs = _numbers(r"final belief " + ", ".join(rf"{n} ([\d.]+)" for n in names), line)
        assert sum(beliefs) == pytest.approx(1.0, abs=0.02)
        # The user reached for the bottle: at the end every method believes it most.
        assert beliefs[0] == max(beliefs), line
        assert 0 < share <= 100


@pytest.mark.slow
def test_controller_loop(folder: Path) -> None:
    out = _run(folder, "controller_loop.py")
    steps, seconds, distance_mm = _numbers(r"after (\d+) steps \(([\d.]+) s\): ([\d.]+) mm", out)
    assert steps == pytest.approx(100 * seconds, abs=1)
    assert distance_mm < 10.0 and seconds < 10.0  # it got there within the 10 s
    assert "predicted bottle" in out
    (alpha,) = _numbers(r"mean alpha ([\d.]+)", out)
    assert 0.0 < alpha <= 1.0  # the assistance took part


@pytest.mark.slow
def test_small_study(folder: Path) -> None:
    out, err = _run_both(folder, "small_study.py")
    # The study's stages come on stderr, so that its seconds (the first time: the compiled
    # loop's minute of compiling) are not silent; stdout holds only the summary.
    stages = [line for line in err.splitlines() if line and not line.startswith("\r")]
    loading = next(k for k, x in enumerate(stages) if x.startswith("loading the simulation's"))
    running = next(k for k, x in enumerate(stages) if x == "running 3 of 3 trials on 1 process(es)")
    assert loading < running, stages
    assert any(x.startswith("  report written (") for x in stages[running:]), stages
    assert "loading" not in out
    summary = pd.read_csv(folder / "small-study" / "summary.csv")
    assert list(summary["method"]) == ["dmp", "hindsight", "direct"]
    assert list(summary["n_trials"]) == [1, 1, 1]
    for row in summary.itertuples():
        time_s, success = _numbers(rf"{row.method}: ([\d.]+) s, success (\d+) %", out)
        assert time_s == pytest.approx(row.time_s, abs=0.05)
        assert success == pytest.approx(100 * row.success_rate)
        assert 0 < row.time_s <= 180.0
    assert "wrote 3 trials" in out
    assert (folder / "small-study" / "report.md").is_file()
