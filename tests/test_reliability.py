"""Library checks behind the command line's one-line errors (issue: every bad input one line).

Writes that fail name the path; fits and rollouts that overflow are refused; sizes are
bounded before allocating; huge finite quaternions are normalised. The command lines
themselves are in ``tests/test_cli_corpus.py``.
"""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.demo import demo_scene, synthetic_reach
from lfdassist.dmp import MAX_BASIS, BasisFunctions, PoseDMP, check_rollout, fit_skill
from lfdassist.errors import DataFileError, InvalidInputError, OutputFileError
from lfdassist.io import Trajectory, atomic_write, check_writable, write_table
from lfdassist.spatial import Pose, normalize_quaternion


def _reach(scale_t: float = 1.0, scale_p: float = 1.0) -> Trajectory:
    start, goals = demo_scene()
    rec = synthetic_reach(start, goals[0].pose)
    return Trajectory(rec.t * scale_t, rec.position * scale_p, rec.orientation, source="r.csv")


# -- writes -----------------------------------------------------------------------------------


def test_a_failed_write_names_the_path_and_is_an_os_error(tmp_path: Path) -> None:
    frame = pd.DataFrame({"a": [1.0]})
    (tmp_path / "afile").write_text("x")
    (tmp_path / "folder.csv").mkdir()
    with pytest.raises(OutputFileError, match=r"afile/t\.csv: cannot write: .*afile is a file"):
        write_table(frame, tmp_path / "afile" / "t.csv")
    with pytest.raises(OutputFileError, match=r"folder\.csv: cannot write: it is a folder"):
        write_table(frame, tmp_path / "folder.csv")
    with pytest.raises(OSError, match=r"/proc/lfdassist-none/t\.csv: cannot write"):
        write_table(frame, "/proc/lfdassist-none/t.csv")
    err = OutputFileError("x")
    assert isinstance(err, DataFileError) and isinstance(err, OSError)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "folder.csv"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_an_unwritable_folder_is_named(tmp_path: Path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        with pytest.raises(OutputFileError, match=r"ro/t\.csv: cannot write: permission denied"):
            write_table(pd.DataFrame({"a": [1.0]}), folder / "t.csv")
        with pytest.raises(OutputFileError, match="permission denied"):
            check_writable(folder / "b.json")
    finally:
        folder.chmod(0o755)


def test_an_os_error_inside_the_write_is_named_and_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "out.bin"
    with (
        pytest.raises(OutputFileError, match=r"out\.bin: cannot write: No space left"),
        atomic_write(target),
    ):
        raise OSError(28, "No space left on device")
    assert list(tmp_path.iterdir()) == []


def test_check_writable_leaves_no_file(tmp_path: Path) -> None:
    check_writable(tmp_path / "sub" / "b.json")
    assert [p.name for p in tmp_path.rglob("*")] == ["sub"]


def test_bench_json_is_checked_before_any_benchmark_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    try:
        import suite
    finally:
        sys.path.pop(0)
    ran: list[str] = []
    monkeypatch.setattr(suite, "_measure", lambda bench, *a: ran.append(bench.name))
    with pytest.raises(OutputFileError, match=r"/proc/lfdassist-none/b\.json"):
        suite.run("/proc/lfdassist-none/b.json", show=False)
    assert ran == []


# -- fitting and rollouts -----------------------------------------------------------------------


@pytest.mark.parametrize(("scale_t", "scale_p"), [(1e300, 1.0), (1e-300, 1.0), (1.0, 1e300)])
def test_a_fit_that_overflows_or_is_not_finite_is_refused(scale_t: float, scale_p: float) -> None:
    demo = _reach(scale_t, scale_p)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning on the way to the error
        with pytest.raises(InvalidInputError, match=r"r\.csv: the fit"):
            fit_skill([demo])


def test_a_good_fit_is_unchanged_by_the_checks() -> None:
    demo = _reach()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        skill = fit_skill([demo], n_basis=20)
    reference = PoseDMP.fit([(demo.t, demo.position, demo.orientation)], 20)
    np.testing.assert_array_equal(skill.dmp.position.weights, reference.position.weights)


def test_sizes_are_bounded_before_allocating() -> None:
    with pytest.raises(InvalidInputError, match="n_basis: expected 2 to 1000"):
        BasisFunctions.make(MAX_BASIS + 1)
    with pytest.raises(InvalidInputError, match=r"--dt: a rollout of 1e\+09 s"):
        check_rollout(1e9, 4.0, 0.01, names=("--duration", "--dt"))
    with pytest.raises(InvalidInputError, match="dt: expected at most the duration"):
        check_rollout(None, 4.0, 100.0)
    with pytest.raises(InvalidInputError, match="at most 25000 "):
        check_rollout(4.0, 4.0, 1e-4, n_basis=1000)  # the feature matrix bounds it too
    assert check_rollout(None, 4.0, 0.01) == (4.0, 401)


def test_a_rollout_that_overflows_is_refused() -> None:
    skill = fit_skill([_reach()], n_basis=20)
    far = Pose([1e300, 0.0, 0.0], skill.demo_goal.orientation)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InvalidInputError, match="rollout: the trajectory overflows"):
            skill.dmp.rollout(skill.demo_start, far)


# -- poses --------------------------------------------------------------------------------------


@pytest.mark.parametrize("big", [1e155, 1e200, 1e300, 1.7e308])
def test_a_huge_finite_quaternion_is_normalised(big: float) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pose = Pose([0.0, 0.0, 0.0], [big, 0.0, 0.0, big])
    assert pose.orientation is not None
    np.testing.assert_allclose(pose.orientation, [0.5**0.5, 0.0, 0.0, 0.5**0.5], rtol=1e-15)
    q = normalize_quaternion(np.array([[big, big, big, big], [0.0, 0.0, 0.0, 2.0]]))
    np.testing.assert_allclose(q, [[0.5] * 4, [0.0, 0.0, 0.0, 1.0]], rtol=1e-15)


def test_ordinary_quaternions_normalise_bit_for_bit_as_before() -> None:
    rng = np.random.default_rng(3)
    q = rng.normal(size=(50, 4))
    expected = q / np.linalg.norm(q, axis=-1, keepdims=True)
    np.testing.assert_array_equal(normalize_quaternion(q), expected)
