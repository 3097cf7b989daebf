"""Tests of lfdassist.io: trajectory tables, goal files and atomic writes."""

from __future__ import annotations

import json
import os
import stat
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from lfdassist.assist import Goal
from lfdassist.errors import DataFileError, InvalidInputError
from lfdassist.io import (
    Trajectory,
    atomic_write,
    goals_from_dict,
    goals_to_dict,
    read_goals,
    read_table,
    read_trajectory,
    trajectory_from_frame,
    trajectory_to_frame,
    write_goals,
    write_table,
    write_text_atomic,
    write_trajectory,
)
from lfdassist.spatial import Pose

EXTENSIONS = [".csv", ".parquet", ".pq"]


def _unit_rows(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _traj_2d(rng: np.random.Generator, n: int = 7) -> Trajectory:
    return Trajectory(
        t=np.cumsum(rng.uniform(0.01, 0.1, n)),
        position=rng.normal(size=(n, 2)),
        twist=rng.normal(size=(n, 2)),
        gripper=rng.uniform(0, 1, n),
        target=Pose(np.array([0.3, -0.2])),
    )


def _traj_3d(rng: np.random.Generator, n: int = 6) -> Trajectory:
    return Trajectory(
        t=np.linspace(0.0, 1.0, n),
        position=rng.normal(size=(n, 3)),
        twist=rng.normal(size=(n, 3)),
    )


def _traj_6dof(rng: np.random.Generator, n: int = 9) -> Trajectory:
    return Trajectory(
        t=np.cumsum(rng.uniform(0.001, 0.02, n)) + 12.5,
        position=rng.normal(size=(n, 3)),
        orientation=_unit_rows(rng, n),
        twist=rng.normal(size=(n, 6)),
        gripper=(rng.uniform(size=n) > 0.5).astype(float),
        target=Pose(np.array([0.5, 0.1, 0.7]), np.array([0.1, 0.2, 0.3, 0.9])),
    )


def _assert_same(a: Trajectory, b: Trajectory) -> None:
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.position, b.position)
    for name in ("orientation", "twist", "gripper"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            np.testing.assert_array_equal(x, y, err_msg=name)
    assert (a.target is None) == (b.target is None)
    if a.target is not None and b.target is not None:
        np.testing.assert_array_equal(a.target.position, b.target.position)
        assert (a.target.orientation is None) == (b.target.orientation is None)
        if a.target.orientation is not None:
            # Pose re-normalises on construction: equal to the last bit of rounding.
            np.testing.assert_allclose(a.target.orientation, b.target.orientation, 0, 1e-15)


def _error(path: Path, reader=read_trajectory) -> str:
    with pytest.raises(DataFileError) as info:
        reader(path)
    message = str(info.value)
    assert message.startswith(str(path)), message
    assert "\n" not in message, message
    return message


def _csv(tmp_path: Path, text: str, name: str = "demo.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# --- Trajectory -------------------------------------------------------------------------


def test_trajectory_properties() -> None:
    rng = np.random.default_rng(0)
    traj = _traj_6dof(rng)
    assert len(traj) == 9
    assert traj.dim == 3
    assert traj.has_orientation
    assert traj.duration == pytest.approx(traj.t[-1] - traj.t[0])
    pose = traj.pose(-1)
    np.testing.assert_array_equal(pose.position, traj.position[-1])
    assert pose.orientation is not None and traj.orientation is not None
    np.testing.assert_allclose(pose.orientation, traj.orientation[-1], 0, 1e-15)
    np.testing.assert_allclose(np.linalg.norm(traj.orientation, axis=1), 1.0, atol=1e-15)
    with pytest.raises(ValueError, match="read-only"):
        traj.position[0, 0] = 1.0
    flat = _traj_2d(rng)
    assert flat.dim == 2 and not flat.has_orientation
    assert flat.pose(0).orientation is None


def test_trajectory_normalises_and_smooths_quaternions() -> None:
    q = np.array([[0, 0, 0, 2.0], [0, 0, 0, -1.0], [0, 0, 0.1, -1.0]])
    traj = Trajectory(np.arange(3.0), np.zeros((3, 3)), orientation=q)
    assert traj.orientation is not None
    np.testing.assert_allclose(traj.orientation[:2], [[0, 0, 0, 1], [0, 0, 0, 1]])
    np.testing.assert_allclose(traj.orientation[2], np.array([0, 0, -0.1, 1]) / np.hypot(0.1, 1))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"t": [0.0], "position": [[0, 0]]}, "at least 2 samples, got 1"),
        ({"t": [0.0, 1.0, 1.0], "position": np.zeros((3, 2))}, r"t\[2\] = 1.0 is not greater"),
        ({"t": [0.0, 1.0], "position": np.zeros((2, 4))}, r"\(N, 2\) or \(N, 3\)"),
        ({"t": [0.0, 1.0], "position": np.zeros((3, 2))}, "position: expected shape"),
        ({"t": [0.0, np.nan], "position": np.zeros((2, 2))}, "NaN or Inf"),
        (
            {"t": [0.0, 1.0], "position": np.zeros((2, 2)), "orientation": np.eye(4)[:2]},
            "needs a 3-D position",
        ),
        (
            {"t": [0.0, 1.0], "position": np.zeros((2, 3)), "orientation": np.zeros((2, 4))},
            r"orientation\[0\]: quaternion has zero norm",
        ),
        (
            {
                "t": [0.0, 1.0],
                "position": np.zeros((2, 3)),
                "orientation": np.eye(4)[:2],
                "twist": np.zeros((2, 3)),
            },
            r"twist: expected shape \(2, 6\)",
        ),
        ({"t": [0.0, 1.0], "position": np.zeros((2, 3)), "gripper": [1.0]}, "gripper"),
        (
            {"t": [0.0, 1.0], "position": np.zeros((2, 3)), "target": Pose(np.zeros(2))},
            "target: expected a 3-D position",
        ),
    ],
)
def test_trajectory_rejects_bad_arrays(kwargs: dict, match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        Trajectory(**kwargs, source="here.csv")


# --- round trips ------------------------------------------------------------------------


@pytest.mark.parametrize("ext", EXTENSIONS)
@pytest.mark.parametrize("make", [_traj_2d, _traj_3d, _traj_6dof])
def test_round_trip(tmp_path: Path, ext: str, make) -> None:
    traj = make(np.random.default_rng(3))
    path = tmp_path / "sub" / f"demo{ext}"
    write_trajectory(traj, path)
    back = read_trajectory(path)
    assert back.source == str(path)
    _assert_same(traj, back)
    assert sorted(os.listdir(path.parent)) == [path.name]  # no temp files left


def test_written_columns(tmp_path: Path) -> None:
    rng = np.random.default_rng(4)
    path = tmp_path / "d.csv"
    write_trajectory(_traj_6dof(rng), path)
    header = path.read_text().splitlines()[0].split(",")
    assert header == [
        "t", "x", "y", "z", "qx", "qy", "qz", "qw", "vx", "vy", "vz", "wx", "wy", "wz",
        "gripper", "target_x", "target_y", "target_z",
        "target_qx", "target_qy", "target_qz", "target_qw",
    ]  # fmt: skip
    write_trajectory(_traj_2d(rng), path)
    header = path.read_text().splitlines()[0].split(",")
    assert header == ["t", "x", "y", "vx", "vy", "gripper", "target_x", "target_y"]
    assert list(trajectory_to_frame(_traj_3d(rng)).columns) == [
        "t", "x", "y", "z", "vx", "vy", "vz",
    ]  # fmt: skip


def test_read_csv_by_hand_ignores_extra_columns(tmp_path: Path) -> None:
    path = _csv(
        tmp_path,
        "t, x, y, note, gripper\n0, 1.5, -2, a, 0\n\n0.25, 1e-3, 3, b, 1\n",
    )
    traj = read_trajectory(path)
    np.testing.assert_array_equal(traj.t, [0.0, 0.25])
    np.testing.assert_array_equal(traj.position, [[1.5, -2.0], [1e-3, 3.0]])
    np.testing.assert_array_equal(traj.gripper, [0.0, 1.0])
    assert traj.orientation is None and traj.twist is None and traj.target is None


def test_read_smooths_sign_flips_and_normalises(tmp_path: Path) -> None:
    rows = [
        (0.0, 0, 0, 0, 0, 0, 0, 2.0),
        (0.1, 0, 0, 0, 0, 0, 0, -1.0),
        (0.2, 0, 0, 0, 0, 0, 0.6, -0.8),
        (0.3, 0, 0, 0, 0, 0, -0.6, 0.8),
    ]
    text = "t,x,y,z,qx,qy,qz,qw\n" + "\n".join(",".join(map(str, r)) for r in rows)
    traj = read_trajectory(_csv(tmp_path, text))
    assert traj.orientation is not None
    np.testing.assert_allclose(
        traj.orientation,
        [[0, 0, 0, 1], [0, 0, 0, 1], [0, 0, -0.6, 0.8], [0, 0, -0.6, 0.8]],
        atol=1e-15,
    )
    assert np.all(np.einsum("ij,ij->i", traj.orientation[1:], traj.orientation[:-1]) > 0)


def test_frame_round_trip() -> None:
    traj = _traj_6dof(np.random.default_rng(5))
    back = trajectory_from_frame(trajectory_to_frame(traj), source="frame")
    _assert_same(traj, back)
    assert back.source == "frame"


def _finite(**kwargs) -> st.SearchStrategy[float]:
    return st.floats(allow_nan=False, allow_infinity=False, **kwargs)


@st.composite
def trajectories(draw: st.DrawFn) -> Trajectory:
    n = draw(st.integers(2, 12))
    dim = draw(st.sampled_from([2, 3]))
    times = draw(
        st.lists(_finite(min_value=-1e9, max_value=1e9), min_size=n, max_size=n, unique=True)
    )
    has_quat = dim == 3 and draw(st.booleans())
    orientation = None
    if has_quat:
        q = draw(hnp.arrays(np.float64, (n, 4), elements=_finite(min_value=-1, max_value=1)))
        q[np.linalg.norm(q, axis=1) < 1e-3] = [0.0, 0.0, 0.0, 1.0]
        orientation = q
    width = 6 if has_quat else dim
    twist = draw(st.none() | hnp.arrays(np.float64, (n, width), elements=_finite()))
    gripper = draw(st.none() | hnp.arrays(np.float64, (n,), elements=_finite()))
    target = None
    if draw(st.booleans()):
        pos = draw(hnp.arrays(np.float64, (dim,), elements=_finite()))
        quat = None
        if dim == 3 and draw(st.booleans()):
            quat = draw(hnp.arrays(np.float64, (4,), elements=_finite(min_value=0.1, max_value=1)))
        target = Pose(pos, quat)
    return Trajectory(
        t=np.sort(times),
        position=draw(hnp.arrays(np.float64, (n, dim), elements=_finite())),
        orientation=orientation,
        twist=twist,
        gripper=gripper,
        target=target,
    )


@settings(max_examples=60, deadline=None)
@given(traj=trajectories(), ext=st.sampled_from([".parquet", ".csv"]))
def test_property_any_finite_trajectory_round_trips_exactly(traj: Trajectory, ext: str) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"traj{ext}"
        write_trajectory(traj, path)
        _assert_same(traj, read_trajectory(path))


# --- errors in trajectory files ---------------------------------------------------------


def test_error_missing_file(tmp_path: Path) -> None:
    message = _error(tmp_path / "nope.csv")
    assert "file not found" in message


def test_error_extension(tmp_path: Path) -> None:
    message = _error(_csv(tmp_path, "t,x,y\n0,0,0\n1,1,1\n", "demo.txt"))
    assert "unsupported file extension ('.txt')" in message
    assert ".csv, .parquet or .pq" in message


def test_error_directory(tmp_path: Path) -> None:
    folder = tmp_path / "dir.csv"
    folder.mkdir()
    assert "is a directory" in _error(folder)


@pytest.mark.parametrize("text", ["", "\n\n  \n"])
def test_error_empty_file(tmp_path: Path, text: str) -> None:
    message = _error(_csv(tmp_path, text))
    assert "file is empty; expected" in message and "columns t, x, y" in message


def test_error_empty_parquet(tmp_path: Path) -> None:
    path = tmp_path / "demo.parquet"
    path.write_bytes(b"")
    assert "file is empty" in _error(path)


def test_error_header_only(tmp_path: Path) -> None:
    message = _error(_csv(tmp_path, "t,x,y\n"))
    assert "expected at least 2 data rows, got 0" in message


def test_error_one_row(tmp_path: Path) -> None:
    assert "at least 2 data rows, got 1" in _error(_csv(tmp_path, "t,x,y\n0,0,0\n"))


@pytest.mark.parametrize(
    ("cell", "what"),
    [
        ("abc", "is 'abc'; expected a number"),
        ("", "is empty; expected a number"),
        ("  ", "is empty; expected a number"),
        ("nan", "is 'nan'; expected a finite number"),
        ("-inf", "is '-inf'; expected a finite number"),
    ],
)
def test_error_bad_cell(tmp_path: Path, cell: str, what: str) -> None:
    path = _csv(tmp_path, f"t,x,y\n0,0,0\n1,{cell},1\n2,2,2\n")
    message = _error(path)
    assert message == f"{path}: row 2: column 'x' {what}"


def test_error_t_not_increasing(tmp_path: Path) -> None:
    path = _csv(tmp_path, "t,x,y\n0,0,0\n0.5,0,0\n0.5,0,0\n")
    message = _error(path)
    assert message == (
        f"{path}: row 3: column 't' is 0.5, not greater than 0.5 in row 2; "
        "expected strictly increasing times, s"
    )


def test_error_zero_norm_quaternion(tmp_path: Path) -> None:
    path = _csv(tmp_path, "t,x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,0,1\n1,0,0,0,0,0,0,0\n")
    message = _error(path)
    assert message.startswith(f"{path}: row 2: columns 'qx', 'qy', 'qz', 'qw' have zero norm")
    assert "expected a unit quaternion" in message


@pytest.mark.parametrize(
    ("header", "expected"),
    [
        ("t,x", "missing column 'y'; expected columns t, x, y"),
        ("x,y,z", "missing column 't'"),
        ("t,x,y,z,qx,qy,qz", "missing column 'qw'; expected quaternion columns qx, qy, qz, qw"),
        ("t,x,y,qx,qy,qz,qw", "missing column 'z'; quaternion columns"),
        ("t,x,y,z,qx,qy,qz,qw,vx,vy,vz", "missing columns 'wx', 'wy', 'wz'; expected twist"),
        ("t,x,y,z,vx,vy", "missing column 'vz'; expected twist columns vx, vy, vz"),
        ("t,x,y,vx,vy,vz", "unexpected column 'vz' in this table; expected twist columns vx, vy"),
        ("t,x,y,z,vx,vy,vz,wx,wy,wz", "unexpected columns 'wx', 'wy', 'wz'"),
        ("t,x,y,z,target_x,target_y", "missing column 'target_z'; expected target position"),
        ("t,x,y,target_x,target_y,target_z", "unexpected column 'target_z'"),
        ("t,x,y,z,target_qx,target_qy,target_qz,target_qw", "missing columns 'target_x'"),
        ("t,x,y,z,target_x,target_y,target_z,target_qw", "missing columns 'target_qx'"),
    ],
)
def test_error_columns(tmp_path: Path, header: str, expected: str) -> None:
    n = len(header.split(","))
    row = ",".join(["1"] * n)
    path = _csv(tmp_path, f"{header}\n{row}\n{row}\n")
    assert _error(path).startswith(f"{path}: {expected}")


def test_error_target_not_constant(tmp_path: Path) -> None:
    path = _csv(
        tmp_path,
        "t,x,y,target_x,target_y\n0,0,0,1,2\n1,0,0,1,2\n2,0,0,1,2.5\n3,0,0,1.5,2\n",
    )
    message = _error(path)
    assert message == (
        f"{path}: row 3: column 'target_y' is 2.5, differs from 2.0 in row 1; "
        "expected the same target pose in every row"
    )


def test_error_target_zero_quaternion(tmp_path: Path) -> None:
    header = "t,x,y,z,target_x,target_y,target_z,target_qx,target_qy,target_qz,target_qw"
    path = _csv(tmp_path, f"{header}\n0,0,0,0,1,1,1,0,0,0,0\n1,0,0,0,1,1,1,0,0,0,0\n")
    assert _error(path).startswith(f"{path}: row 1: columns 'target_qx'")


def test_error_field_count(tmp_path: Path) -> None:
    path = _csv(tmp_path, "t,x,y\n0,0,0\n1,1\n")
    assert _error(path) == f"{path}: row 2: expected 3 fields like the header, got 2"


def test_error_duplicate_column(tmp_path: Path) -> None:
    path = _csv(tmp_path, "t,x,y,x\n0,0,0,0\n1,1,1,1\n")
    assert "duplicate column 'x'" in _error(path)


def test_error_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "demo.csv"
    path.write_bytes(b"t,x,y\n0,0,\xff\xfe\n")
    assert "not UTF-8 text" in _error(path)


def test_error_not_parquet(tmp_path: Path) -> None:
    path = _csv(tmp_path, "t,x,y\n0,0,0\n1,1,1\n", "demo.parquet")
    message = _error(path)
    assert "cannot read Parquet file" in message and "expected a Parquet table" in message


def test_error_parquet_cells(tmp_path: Path) -> None:
    path = tmp_path / "demo.parquet"
    pd.DataFrame({"t": [0.0, 1.0, 2.0], "x": [0.0, np.nan, 1.0], "y": [0.0, 0.0, 0.0]}).to_parquet(
        path
    )
    assert _error(path).startswith(f"{path}: row 2: column 'x' is nan")
    pd.DataFrame({"t": [0.0, 1.0], "x": [0.0, 1.0], "y": ["1.5", "abc"]}).to_parquet(path)
    assert _error(path) == f"{path}: row 2: column 'y' is 'abc'; expected a number"
    pd.DataFrame({"t": [0, 1], "x": [0, 1], "y": [2, 3]}).to_parquet(path)  # integers are fine
    np.testing.assert_array_equal(read_trajectory(path).position, [[0.0, 2.0], [1.0, 3.0]])


# --- generic tables ---------------------------------------------------------------------


@pytest.mark.parametrize("ext", EXTENSIONS)
def test_write_table_round_trip(tmp_path: Path, ext: str) -> None:
    frame = pd.DataFrame(
        {"t": [0.0, 0.1, 1 / 3], "goal": ["cup", "cup", "bottle"], "p": [0.25, 0.5, 2 / 3]}
    )
    path = tmp_path / f"pred{ext}"
    write_table(frame, path)
    back = read_table(path)
    assert list(back.columns) == ["t", "goal", "p"]
    np.testing.assert_array_equal(back["t"].to_numpy(float), frame["t"].to_numpy())
    np.testing.assert_array_equal(back["p"].to_numpy(float), frame["p"].to_numpy())
    assert list(back["goal"]) == ["cup", "cup", "bottle"]


def test_write_table_bad_extension_leaves_file(tmp_path: Path) -> None:
    path = tmp_path / "out.json"
    path.write_text("old")
    with pytest.raises(DataFileError, match=r"out\.json: unsupported file extension"):
        write_table(pd.DataFrame({"a": [1.0]}), path)
    assert path.read_text() == "old"


# --- atomic writes ----------------------------------------------------------------------


def test_atomic_write_keeps_old_content_on_error(tmp_path: Path) -> None:
    path = tmp_path / "data.csv"
    path.write_text("old content")
    with pytest.raises(RuntimeError, match="boom"), atomic_write(path) as tmp:
        assert tmp.parent == path.parent and tmp.suffix == ".csv" and tmp != path
        tmp.write_text("half written")
        raise RuntimeError("boom")
    assert path.read_text() == "old content"
    assert os.listdir(tmp_path) == ["data.csv"]


def test_atomic_write_trajectory_writer_fails(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "demo.parquet"
    traj = _traj_3d(np.random.default_rng(1))
    write_trajectory(traj, path)
    before = path.read_bytes()

    plain = Path.write_bytes

    def broken(self: Path, data: bytes) -> int:  # the disk fills in the middle of the file
        plain(self, b"PAR1 partial")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_bytes", broken)
    with pytest.raises(DataFileError, match=r"demo\.parquet: cannot write: No space left"):
        write_trajectory(_traj_6dof(np.random.default_rng(2)), path)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["demo.parquet"]


def test_atomic_write_creates_parent_and_keeps_mode(tmp_path: Path) -> None:
    path = tmp_path / "a" / "b" / "notes.txt"
    write_text_atomic(path, "one\n")
    assert path.read_text() == "one\n"
    path.chmod(0o640)
    write_text_atomic(path, "two\n")
    assert path.read_text() == "two\n"
    assert stat.S_IMODE(path.stat().st_mode) == 0o640


# --- goals ------------------------------------------------------------------------------


def _goals_3d() -> list[Goal]:
    return [
        Goal("bottle", Pose(np.array([0.4, -0.1, 0.2]), np.array([0, 0, 0.3826834, 0.9238795]))),
        Goal("cup", Pose(np.array([0.1, 1 / 3, 0.05]))),
    ]


def test_goals_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "cfg" / "goals.json"
    goals = _goals_3d()
    write_goals(goals, path)
    back = read_goals(path)
    assert [g.name for g in back] == ["bottle", "cup"]
    np.testing.assert_array_equal(back[0].pose.position, [0.4, -0.1, 0.2])
    np.testing.assert_array_equal(back[1].pose.position, [0.1, 1 / 3, 0.05])
    assert back[0].pose.orientation is not None and goals[0].pose.orientation is not None
    np.testing.assert_allclose(back[0].pose.orientation, goals[0].pose.orientation, 0, 1e-15)
    assert back[1].pose.orientation is None
    assert "orientation" not in json.loads(path.read_text())["goals"][1]


def test_goals_2d_and_normalised() -> None:
    data = {"goals": [{"name": "a", "position": [1, 2]}, {"name": "b", "position": [3.5, -4]}]}
    goals = goals_from_dict(data)
    assert [g.pose.dim for g in goals] == [2, 2]
    np.testing.assert_array_equal(goals[1].pose.position, [3.5, -4.0])
    data = {"goals": [{"name": "a", "position": [0, 0, 0], "orientation": [0, 0, 0, 2]}]}
    (goal,) = goals_from_dict(data)
    np.testing.assert_array_equal(goal.pose.orientation, [0, 0, 0, 1])
    assert goals_to_dict([goal]) == {
        "goals": [{"name": "a", "position": [0.0, 0.0, 0.0], "orientation": [0, 0, 0, 1.0]}]
    }


def _goal_error(tmp_path: Path, text: str) -> tuple[Path, str]:
    path = tmp_path / "goals.json"
    path.write_text(text)
    return path, _error(path, read_goals)


def test_goals_error_example_message(tmp_path: Path) -> None:
    text = '{"goals": [{"name": "a", "position": [1, 2, 3]}, {"name": "b", "position": "abc"}]}'
    path, message = _goal_error(tmp_path, text)
    assert message == (
        f"{path}: key 'goals[1].position': expected a list of 2 or 3 numbers, got \"abc\""
    )


def test_goals_error_invalid_json(tmp_path: Path) -> None:
    path, message = _goal_error(tmp_path, '{"goals": [\n  {"name": "a",, }\n]}')
    assert message.startswith(f"{path}: invalid JSON at line 2, column 16")


@pytest.mark.parametrize(
    ("doc", "expected"),
    [
        ("[]", "expected a JSON object"),
        ('{"goal": []}', "missing key 'goals'"),
        ('{"goals": {}}', "key 'goals': expected a list of goals, got {}"),
        ('{"goals": []}', "key 'goals': expected at least one goal, got []"),
        ('{"goals": [3]}', "key 'goals[0]': expected an object with 'name' and 'position'"),
        ('{"goals": [{"position": [1, 2]}]}', "missing key 'goals[0].name'"),
        ('{"goals": [{"name": "a"}]}', "missing key 'goals[0].position'"),
        ('{"goals": [{"name": "", "position": [1, 2]}]}', "key 'goals[0].name': expected a non"),
        (
            '{"goals": [{"name": 7, "position": [1, 2]}]}',
            "key 'goals[0].name': expected a non-empty string, got 7",
        ),
        (
            '{"goals": [{"name": "a", "position": [1, 2]}, {"name": "a", "position": [1, 2]}]}',
            "key 'goals[1].name': duplicate name \"a\" (also goals[0]); expected unique names",
        ),
        (
            '{"goals": [{"name": "a", "position": [1]}]}',
            "key 'goals[0].position': expected a list of 2 or 3 numbers, got [1]",
        ),
        (
            '{"goals": [{"name": "a", "position": [1, true]}]}',
            "key 'goals[0].position': expected a list of 2 or 3 numbers, got [1, true]",
        ),
        (
            '{"goals": [{"name": "a", "position": [1, NaN]}]}',
            "key 'goals[0].position[1]': expected a finite number, got NaN",
        ),
        (
            '{"goals": [{"name": "a", "position": [1, 2]}, {"name": "b", "position": [1, 2, 3]}]}',
            "key 'goals[1].position': expected 2 numbers like 'goals[0].position'",
        ),
        (
            '{"goals": [{"name": "a", "position": [1, 2], "orientation": [0, 0, 0, 1]}]}',
            "key 'goals[0].orientation': needs a 3-D position",
        ),
        (
            '{"goals": [{"name": "a", "position": [1, 2, 3], "orientation": [0, 1]}]}',
            "key 'goals[0].orientation': expected a list of 4 numbers [qx, qy, qz, qw], got [0, 1]",
        ),
        (
            '{"goals": [{"name": "a", "position": [1, 2, 3], "orientation": [0, 0, 0, 0]}]}',
            "key 'goals[0].orientation': has zero norm",
        ),
    ],
)
def test_goals_errors(tmp_path: Path, doc: str, expected: str) -> None:
    path, message = _goal_error(tmp_path, doc)
    assert message.startswith(f"{path}: {expected}"), message


def test_goals_error_file(tmp_path: Path) -> None:
    assert "file not found" in _error(tmp_path / "none.json", read_goals)
    _, message = _goal_error(tmp_path, "  \n")
    assert "file is empty" in message


def test_goals_to_dict_refuses_unreadable_goals(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="at least one goal"):
        write_goals([], tmp_path / "g.json")
    cup = Goal("cup", Pose(np.zeros(3)))
    with pytest.raises(InvalidInputError, match=r"goals\[1\]\.name"):
        goals_to_dict([cup, cup])
    with pytest.raises(InvalidInputError, match=r"goals\[1\]\.position: expected 3"):
        goals_to_dict([cup, Goal("pen", Pose(np.zeros(2)))])
    assert not (tmp_path / "g.json").exists()
