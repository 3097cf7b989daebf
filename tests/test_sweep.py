"""``lfdassist sweep`` on the local executor: grid files, refused cells, results, resume."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from lfdassist.cli import main
from lfdassist.errors import DataFileError, InvalidInputError
from lfdassist.study import LocalExecutor, StudyConfig, run_study, summary_table
from lfdassist.sweep import grid_from_dict, parameter_plot, read_grid, run_sweep

SHIPPED = Path(__file__).resolve().parents[1] / "src" / "lfdassist" / "skills" / "data"

GRID_YAML = """
study:
  users: 1
  trials: 1
  methods: [dmp, direct]
  population: demo-like
  max_time: 40
grid:
  dmp.p_max: [0.8, 0.95]
  seed: [0, 1]
"""

GRID_TOML = """
[study]
users = 1
trials = 1
methods = ["dmp", "direct"]
population = "demo-like"
max_time = 40

[grid]
dmp.p_max = [0.8, 0.95]
seed = [0, 1]
"""


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def test_yaml_and_toml_give_the_same_cells(tmp_path: Path) -> None:
    yaml_grid = read_grid(_write(tmp_path, "g.yaml", GRID_YAML))
    toml_grid = read_grid(_write(tmp_path, "g.toml", GRID_TOML))
    assert yaml_grid == toml_grid
    assert yaml_grid.parameters == ("dmp.p_max", "seed")
    names = [c.name for c in yaml_grid.cells]
    assert names == [
        "000_dmp.p_max=0.8_seed=0",
        "001_dmp.p_max=0.8_seed=1",
        "002_dmp.p_max=0.95_seed=0",
        "003_dmp.p_max=0.95_seed=1",
    ]
    last = yaml_grid.cells[3].config
    assert last == StudyConfig(
        users=1,
        trials=1,
        methods=("dmp", "direct"),
        populations=("demo-like",),
        max_time=40.0,
        seed=1,
        params={"dmp": {"p_max": 0.95}},
    )


def test_a_list_of_cells_is_combined_with_each_grid_point(tmp_path: Path) -> None:
    shutil.copytree(SHIPPED, tmp_path / "my-skills")
    grid = grid_from_dict(
        {
            "study": {"users": 2, "dmp": {"p_min": 0.1}, "skills": "my-skills"},
            "grid": {"population": ["axis", "direct"]},
            "cells": [{"seed": 3}, {"seed": 4, "methods": "dmp,direct"}],
        },
        base_folder=tmp_path,
    )
    assert grid.parameters == ("population", "seed", "methods")
    assert [(c.config.populations, c.config.seed) for c in grid.cells] == [
        (("axis",), 3),
        (("direct",), 3),
        (("axis",), 4),
        (("direct",), 4),
    ]
    assert grid.cells[3].config.methods == ("dmp", "direct")
    assert grid.cells[0].config.methods == StudyConfig().methods
    assert all(c.config.params == {"dmp": {"p_min": 0.1}} for c in grid.cells)
    assert grid.cells[0].config.skills == str((tmp_path / "my-skills").resolve())


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        ({"grid": {"users": [1, 2.5]}}, r"cell 001_users=2\.5: users: expected an integer"),
        (
            {"grid": {"dmp.p_max": [0.9, 1.5]}},
            r"cell 001_dmp\.p_max=1\.5: dmp\.p_max=1\.5: .*p_max <= 1",
        ),
        (
            {"grid": {"dmp.p_maxx": [0.9]}},
            r"cell 000_dmp\.p_maxx=0\.9: dmp\.p_maxx=0\.9: .*'p_maxx' is unknown",
        ),
        (
            {"grid": {"backend": ["kinematic", "mujocoo"]}},
            r"cell 001_backend=mujocoo: backend=mujocoo: --backend: expected one of",
        ),
        ({"grid": {"colour": ["red"]}}, r"cell 000_colour=red: colour: unknown setting"),
        ({"grid": {"seed": []}}, r"grid: seed: expected a non-empty list"),
        ({"study": {"trials": 0}}, r"study: need >= 1 user and >= 1 trial"),
    ],
)
def test_a_cell_that_does_not_parse_is_refused_naming_the_cell_and_key(
    grid: dict[str, object], message: str
) -> None:
    with pytest.raises(InvalidInputError, match=message):
        grid_from_dict(grid, "g.yaml")


def test_the_cli_refuses_a_bad_cell_before_anything_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = GRID_YAML.replace("[0.8, 0.95]", "[0.8, 2.0]")
    out = tmp_path / "out"
    assert main(["sweep", str(_write(tmp_path, "g.yaml", bad)), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("lfdassist: error: ") and "cell 002_dmp.p_max=2.0_seed=0" in err[0]
    assert "dmp.p_max=2.0" in err[0]
    assert not out.exists()  # nothing ran, nothing was written


def test_a_grid_file_that_is_not_yaml_is_refused(tmp_path: Path) -> None:
    with pytest.raises(DataFileError, match="not a valid YAML file"):
        read_grid(_write(tmp_path, "g.yaml", "study: [unclosed"))
    with pytest.raises(DataFileError, match=r"unknown table 'grids'"):
        read_grid(_write(tmp_path, "h.yaml", "grids: {}"))
    with pytest.raises(DataFileError, match=r"expected a \.yaml, \.yml or \.toml"):
        read_grid(_write(tmp_path, "g.json", "{}"))


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("sweep")
    grid = _write(folder, "grid.yaml", GRID_YAML)
    rc = main(["sweep", str(grid), "--out", str(folder / "out"), "--workers", "2"])
    assert rc == 0
    return folder


@pytest.mark.slow
def test_the_table_holds_each_cells_study_summary_and_settings(local_sweep: Path) -> None:
    out = local_sweep / "out"
    table = pd.read_parquet(out / "sweep.parquet")
    grid = read_grid(local_sweep / "grid.yaml")
    assert len(table) == 4 * 2  # cells x methods (one population)
    assert list(table["cell"].unique()) == [c.name for c in grid.cells]
    for cell in grid.cells:
        rows = table[table["cell"] == cell.name].reset_index(drop=True)
        trials = pd.read_parquet(out / "cells" / cell.name / "trials.parquet")
        expected = summary_table(trials, cell.config.methods)
        pd.testing.assert_frame_equal(rows[list(expected.columns)], expected, check_exact=True)
        assert (rows["seed"] == cell.config.seed).all()
        assert (rows["dmp.p_max"] == cell.config.params["dmp"]["p_max"]).all()
        assert (rows["users"] == 1).all() and (rows["backend"] == "kinematic").all()
    # The seed changes the users' trials; p_max changes only the DMP method's.
    direct = table[table["method"] == "direct"].set_index("cell")["inputs"]
    assert direct.iloc[0] == direct.iloc[2] and direct.iloc[0] != direct.iloc[1]
    text = (out / "sweep.md").read_text()
    for parameter in ("dmp.p_max", "seed"):
        for measure in ("time_s", "inputs", "angle_rad", "success_rate"):
            name = f"figures/{measure}_vs_{parameter}.png"
            assert (out / name).read_bytes()[:4] == b"\x89PNG"
            assert f"({name})" in text
    # The sweep's table (8 rows) and where assistance pays off (a row per cell).
    assert text.count("\n| 00") == 8 + 4
    sensitivity = pd.read_csv(out / "sensitivity.csv")
    assert list(sensitivity["cell"]) == [c.name for c in grid.cells]
    times = table.set_index(["cell", "method"])["time_s"]
    for _, row in sensitivity.iterrows():
        direct, dmp = times[(row["cell"], "direct")], times[(row["cell"], "dmp")]
        assert row["direct_time_s"] == pytest.approx(direct)
        assert row["ratio_dmp"] == pytest.approx(direct / dmp)
        # One user: no Friedman test, so neither hypothesis can be tested.
        assert row["H1"] == "not tested" and row["H2"] == "not tested"
    for parameter in ("dmp.p_max", "seed"):
        name = f"figures/ratio_vs_{parameter}.png"
        assert (out / name).read_bytes()[:4] == b"\x89PNG" and f"({name})" in text
    assert "## Where assistance pays off" in text
    assert "s in all (the sum of the skills' durations)" in text


@pytest.mark.slow
def test_a_cell_is_an_ordinary_study_folder(local_sweep: Path) -> None:
    grid = read_grid(local_sweep / "grid.yaml")
    cell = grid.cells[1]
    folder = local_sweep / "out" / "cells" / cell.name
    before = pd.read_csv(folder / "summary.csv")
    outcome = run_study(cell.config, folder, resume=True, progress=False)
    assert outcome.ran == []
    pd.testing.assert_frame_equal(pd.read_csv(folder / "summary.csv"), before)


@pytest.mark.slow
def test_resume_runs_only_the_missing_trials_and_refuses_another_grid(
    local_sweep: Path, tmp_path: Path
) -> None:
    grid = read_grid(local_sweep / "grid.yaml")
    out = tmp_path / "out"
    run_sweep(grid, out, LocalExecutor(1), progress=False)
    clean = pd.read_parquet(local_sweep / "out" / "sweep.parquet")
    with pytest.raises(InvalidInputError, match="use --resume"):
        run_sweep(grid, out, LocalExecutor(1), progress=False)
    other = grid_from_dict(
        {**_grid_dict(), "grid": {"dmp.p_max": [0.8, 0.9], "seed": [0, 1]}}, "g.yaml"
    )
    with pytest.raises(InvalidInputError, match="another grid"):
        run_sweep(other, out, LocalExecutor(1), resume=True, progress=False)
    lost = next((out / "cells" / grid.cells[2].name / "trials").glob("*.parquet"))
    lost.unlink()
    outcome = run_sweep(grid, out, LocalExecutor(1), resume=True, progress=False)
    assert outcome.ran == 1
    assert outcome.studies[grid.cells[2].name].ran == [lost.stem]
    pd.testing.assert_frame_equal(outcome.table, clean, check_exact=True)
    saved = json.loads((out / "sweep.json").read_text())
    assert [c["name"] for c in saved["cells"]] == [c.name for c in grid.cells]


def _grid_dict() -> dict[str, object]:
    import yaml

    data = yaml.safe_load(GRID_YAML)
    assert isinstance(data, dict)
    return data


def test_figures_take_equal_values_whose_mean_differs_in_the_last_bit(tmp_path: Path) -> None:
    assert sum([0.1, 0.1, 0.1]) / 3 > 0.1  # the mean lies above each value
    table = pd.DataFrame(
        {
            "cell": ["a", "b", "c", "d"],
            "seed": [0, 1, 2, 0],
            "dmp.p_max": [0.9, 0.9, 0.9, 0.8],
            "population": ["axis"] * 4,
            "method": ["dmp"] * 4,
            "time_s": [0.1, 0.1, 0.1, 0.2],
        }
    )
    path = tmp_path / "time.png"
    parameter_plot(table, "dmp.p_max", "time_s", ["dmp", "direct"], path)
    assert path.read_bytes()[:4] == b"\x89PNG"


def test_the_cli_refuses_an_unknown_executor_and_an_address_without_ray(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grid = str(_write(tmp_path, "g.yaml", GRID_YAML))
    out = str(tmp_path / "out")
    assert main(["sweep", grid, "--out", out, "--executor", "dask"]) == 2
    assert "--executor: expected local or ray, got 'dask'" in capsys.readouterr().err
    assert main(["sweep", grid, "--out", out, "--address", "auto"]) == 2
    assert "--address: only with --executor ray" in capsys.readouterr().err
    assert main(["sweep", grid, "--out", out, "--executor", "ray", "--retries", "-1"]) == 2
    assert "--retries: expected >= 0" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_grid_sweeps_tasks_a_file_relative_to_the_grid_file(tmp_path: Path) -> None:
    from test_task_definition import REACH_AND_POUR

    _write(tmp_path, "reach_and_pour.toml", REACH_AND_POUR)
    grid = grid_from_dict(
        {"study": {"methods": ["direct"], "layout": "near", "task": "reach_and_pour.toml"}},
        base_folder=tmp_path,
    )
    assert grid.cells[0].config.task == str((tmp_path / "reach_and_pour.toml").resolve())
    assert (
        grid_from_dict({"study": {"task": "pour"}}, base_folder=tmp_path).cells[0].config.task
        == "pour"
    )  # a shipped task's name stays a name
    with pytest.raises(InvalidInputError, match=r"layout=paper: --layout: expected one of near"):
        grid_from_dict(
            {"study": {"task": "reach_and_pour.toml"}, "grid": {"layout": ["paper"]}},
            base_folder=tmp_path,
        )
