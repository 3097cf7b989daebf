"""The example data set, its copy command, and commands that leave src/ and docs/ alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lfdassist.cli import main
from lfdassist.examples import EXAMPLES, copy_examples
from lfdassist.io import read_goals, read_trajectory
from lfdassist.skills import DATA

NAMES = ["goals.json", "log.csv", "reach1.csv", "reach2.csv", "skill.json"]
SCRIPTS = ["controller_loop.py", "learn.py", "predict.py", "rollout.py", "small_study.py"]


def test_copy_writes_the_data_set(tmp_path: Path) -> None:
    written = copy_examples(tmp_path / "ex")
    assert [p.name for p in written] == sorted(NAMES + SCRIPTS)
    assert (tmp_path / "ex" / "skill.json").read_bytes() == (DATA / "reach.json").read_bytes()
    goals = read_goals(tmp_path / "ex" / "goals.json")
    assert [g.name for g in goals] == ["bottle", "cup", "bowl"]
    log = read_trajectory(tmp_path / "ex" / "log.csv")
    assert log.twist is not None and log.twist.shape == (log.t.size, 6)
    np.testing.assert_allclose(np.diff(log.t), 0.01, atol=1e-9)
    # The log is a reach for the bottle: it ends within 5 cm of the bottle's goal frame.
    bottle = goals[0].pose.position
    assert np.linalg.norm(log.position[-1, :2] - bottle[:2]) < 0.05
    for name in ("reach1.csv", "reach2.csv"):
        demo = read_trajectory(tmp_path / "ex" / name)
        assert demo.target is not None


def test_copy_refuses_to_overwrite(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["examples", "copy", str(tmp_path)]) == 0
    (tmp_path / "log.csv").write_text("mine\n")
    assert main(["examples", "copy", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "goals.json: exists; pass --overwrite" in err
    assert (tmp_path / "log.csv").read_text() == "mine\n"
    assert main(["examples", "copy", str(tmp_path), "--overwrite"]) == 0
    assert (tmp_path / "log.csv").read_bytes() == (EXAMPLES / "log.csv").read_bytes()


def test_copy_into_a_file_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "f").write_text("")
    assert main(["examples", "copy", str(tmp_path / "f")]) == 2
    assert "expected a folder" in capsys.readouterr().err


def test_skills_build_needs_out_or_shipped(capsys: pytest.CaptureFixture[str]) -> None:
    before = {p: p.stat().st_mtime_ns for p in DATA.rglob("*") if p.is_file()}
    assert main(["skills", "build"]) == 2
    assert "give --out FOLDER (or --shipped" in capsys.readouterr().err
    assert main(["skills", "build", "--out", "x", "--shipped"]) == 2
    assert "--out and --shipped are exclusive" in capsys.readouterr().err
    assert {p: p.stat().st_mtime_ns for p in DATA.rglob("*") if p.is_file()} == before


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    from lfdassist import __version__

    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"lfdassist {__version__}\n"
