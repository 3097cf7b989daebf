"""Library checks behind the command line's one-line errors (issue: every bad input one line).

Writes that fail name the path; fits and rollouts that overflow are refused; sizes are
bounded before allocating; huge finite quaternions are normalised. The command lines
themselves are in ``tests/test_cli_corpus.py``.
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.demo import demo_scene, synthetic_reach
from lfdassist.dmp import MAX_BASIS, BasisFunctions, PoseDMP, ProMP, check_rollout, fit_skill
from lfdassist.dmp._promp import MAX_CONDITION
from lfdassist.errors import DataFileError, InvalidInputError, OutputFileError
from lfdassist.io import Trajectory, atomic_write, check_writable, write_table
from lfdassist.session import SessionStore, Step, StudySettings, default_items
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


# -- ProMP parts -------------------------------------------------------------------------------


def _promp() -> ProMP:
    start, goals = demo_scene()
    demos = []
    for shift in (0.0, 0.02, -0.02):
        rec = synthetic_reach(start, goals[0].pose)
        demos.append((rec.t, rec.position + shift * np.array([0.0, 1.0, 0.0])))
    return ProMP.fit(demos, start.position, goals[0].pose.position, n_basis=6)


def test_a_fitted_promp_passes_the_checks_and_survives_its_file() -> None:
    promp = _promp()
    again = ProMP.from_dict(json.loads(json.dumps(promp.to_dict())), "p.json")
    np.testing.assert_array_equal(again.cov, promp.cov)
    eigen = np.linalg.eigvalsh(promp.cov)
    assert eigen[0] > 0 and eigen[-1] / eigen[0] < MAX_CONDITION


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d["cov"][0].__setitem__(1, d["cov"][0][1] + 1e-6), "symmetric"),
        (lambda d: d.update(cov=(-np.array(d["cov"])).tolist()), "positive definite"),
        (lambda d: d.update(cov=(np.array(d["cov"]) * 1e300).tolist()), "at most 10000 m"),
        (lambda d: d["mean"].__setitem__(0, 1e300), r"promp mean: a value of 1e\+300 m"),
        (lambda d: d.update(ref_start=[0.0, 0.0, 200.0]), "promp ref_start"),
        (lambda d: d.update(noise=1e3), "promp noise"),
        (lambda d: d.update(width=5.0), "promp width"),
        (lambda d: d["centers"].__setitem__(-1, 1.5), r"promp centers: expected values in \[0"),
    ],
)
def test_promp_parts_are_checked_on_load(edit: object, match: str) -> None:
    data = _promp().to_dict()
    edit(data)  # type: ignore[operator]
    with pytest.raises(InvalidInputError, match=r"p\.json: key 'promp': .*" + match):
        ProMP.from_dict(data, "p.json")


def test_an_ill_conditioned_covariance_is_refused_at_the_bound() -> None:
    data = _promp().to_dict()
    n = len(data["cov"])
    data["cov"] = np.diag(np.r_[1.0, np.full(n - 1, 1.0 / (0.5 * MAX_CONDITION))]).tolist()
    ProMP.from_dict(data, "p.json")  # condition 0.5e12: accepted
    data["cov"] = np.diag(np.r_[1.0, np.full(n - 1, 1.0 / (2.0 * MAX_CONDITION))]).tolist()
    with pytest.raises(InvalidInputError, match=r"condition number 2e\+12"):
        ProMP.from_dict(data, "p.json")


# -- sweep grids ------------------------------------------------------------------------------


def test_a_duplicate_key_is_refused_at_any_depth_and_toml_too(tmp_path: Path) -> None:
    from lfdassist.sweep import read_grid

    nested = tmp_path / "g.yaml"
    nested.write_text("cells:\n  - {seed: 1}\n  - seed: 2\n    users: 1\n    seed: 3\n")
    with pytest.raises(DataFileError, match=r"g\.yaml: line 5: the key 'seed' is given twice"):
        read_grid(nested)
    same_value_twice = tmp_path / "h.yaml"
    same_value_twice.write_text("study:\n  users: 1\n  users: 1\n")
    with pytest.raises(DataFileError, match="given twice"):
        read_grid(same_value_twice)
    ok = tmp_path / "ok.yaml"
    ok.write_text("study:\n  users: 1\ngrid:\n  seed: [1, 2]\ncells:\n  - {trials: 1}\n")
    grid = read_grid(ok)
    assert [c.config.seed for c in grid.cells] == [1, 2]


def test_grid_sizes_are_counted_before_any_cell_is_built(tmp_path: Path) -> None:
    from lfdassist.sweep import MAX_CELLS, grid_from_dict

    axis = list(range(MAX_CELLS))
    with pytest.raises(InvalidInputError, match=f"{MAX_CELLS * 2} cells"):
        grid_from_dict({"grid": {"seed": axis, "users": [1, 2]}})
    grid = grid_from_dict({"grid": {"seed": axis}})
    assert len(grid.cells) == MAX_CELLS


def test_an_unreachable_ray_address_is_refused_within_the_timeout() -> None:
    import socket

    from lfdassist.sweep import check_ray_address

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(InvalidInputError, match=f"no Ray cluster answers at 127.0.0.1:{port}"):
        check_ray_address(f"127.0.0.1:{port}")
    with pytest.raises(InvalidInputError, match="HOST:PORT"):
        check_ray_address("ray://head")
    with socket.socket() as listening:
        listening.bind(("127.0.0.1", 0))
        listening.listen()
        check_ray_address(f"ray://127.0.0.1:{listening.getsockname()[1]}")
    check_ray_address(None)
    check_ray_address("auto")


# -- the session database ---------------------------------------------------------------------


def _session(db: Path) -> SessionStore:
    store = SessionStore(db)
    store.create_study(
        StudySettings("t", ("dmp", "direct"), 1, 0.2, 0.5, 2, "kinematic", default_items())
    )
    store.enrol("P01")
    store.consent("P01")
    return store


def test_a_read_only_opening_creates_nothing_beside_the_database(tmp_path: Path) -> None:
    store = _session(tmp_path / "s.sqlite")
    store.add_trial("P01", Step("practice", 1), "s.sqlite.logs/P01/a.parquet", {"time": 1.0})
    store.close()
    before = sorted(p.name for p in tmp_path.iterdir())
    reader = SessionStore(tmp_path / "s.sqlite", readonly=True)
    assert [t["metrics"] for t in reader.trials()] == [{"time": 1.0}]
    assert sorted(p.name for p in tmp_path.iterdir()) == before == ["s.sqlite"]
    reader.close()


def test_a_reader_sees_the_rows_in_a_live_write_ahead_log(tmp_path: Path) -> None:
    writer = _session(tmp_path / "s.sqlite")
    writer.add_trial("P01", Step("practice", 1), "s.sqlite.logs/P01/a.parquet", {"time": 2.0})
    assert (tmp_path / "s.sqlite-wal").stat().st_size > 0  # the rows are in the log only
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    reader = SessionStore(tmp_path / "s.sqlite", readonly=True)
    assert [t["metrics"] for t in reader.trials()] == [{"time": 2.0}]
    assert reader.participant("P01")["consent_at"] is not None
    reader.close()
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    writer.close()


def test_log_paths_are_confined_to_the_session_folder(tmp_path: Path) -> None:
    store = _session(tmp_path / "s.sqlite")
    inside = store.log_file("s.sqlite.logs/P01/m1.parquet")
    assert inside == (tmp_path / "s.sqlite.logs" / "P01" / "m1.parquet").resolve()
    (tmp_path / "s.sqlite.logs").mkdir()
    (tmp_path / "s.sqlite.logs" / "out").symlink_to("/etc")
    for path in ("/etc/passwd", "../x.parquet", "s.sqlite.logs/out/passwd", "."):
        with pytest.raises(InvalidInputError, match="is outside the session's folder"):
            store.log_file(path, 7)
        with pytest.raises(InvalidInputError, match="outside"):
            store.add_trial("P01", Step("practice", 1), path, {})
    assert store.trials() == []
    store.close()


# -- robot goals ------------------------------------------------------------------------------


def test_goals_outside_the_workspace_box_are_named() -> None:
    from lfdassist.robot import goal_problem

    q = [0.0, 0.0, 0.0, 1.0]
    assert goal_problem("cup", Pose([0.56, -0.08, 0.0], q)) is None
    assert goal_problem("cup", Pose([0.75, -0.75, -0.05], q)) is None  # on the edges
    for position in ([0.76, 0.0, 0.0], [0.5, 0.0, -0.06], [0.5, 0.0, 0.91], [1e300, 0, 0]):
        problem = goal_problem("cup", Pose(position, q))
        assert problem is not None and problem.startswith("goal 'cup' at (")
        assert "outside the workspace box" in problem
