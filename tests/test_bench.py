"""The benchmark suite runs and reports its figures (no timing is asserted)."""

from __future__ import annotations

import builtins
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lfdassist.cli import _bench_suite, main

# The suite lives in benchmarks/, outside the package; the CLI finds it in the checkout.
bench = _bench_suite()
BENCHMARKS, Benchmark, Settings, run = bench.BENCHMARKS, bench.Benchmark, bench.Settings, bench.run

QUICK = Settings.quick()
KEYS = {"name", "unit", "median", "p99", "samples", "target", "rate", "description"}


def _check_entries(entries: list[dict[str, Any]]) -> None:
    for e in entries:
        assert set(e) == KEYS
        assert e["unit"] in ("s", "ms", "us", "x")
        assert e["rate"] == (e["unit"] == "x")
        assert np.isfinite(e["median"]) and np.isfinite(e["p99"])
        assert e["median"] > 0.0 and e["p99"] > 0.0
        if e["unit"] != "x":  # a ratio of p99s need not exceed the ratio of medians
            assert e["median"] <= e["p99"]
        assert e["samples"] >= 1


def test_the_suite_is_well_formed() -> None:
    names = [b.name for b in BENCHMARKS]
    assert len(names) == len(set(names))
    for i, b in enumerate(BENCHMARKS):
        assert b.unit in (("sim s/s",) if b.rate else ("s", "ms", "us"))
        if b.compare_to is not None:
            assert b.compare_to in names[:i], "a reference figure comes after its own"
    required = {
        "dmp_controller.step.3_goals",
        "dmp_controller.step.10_goals",
        "dmp_controller.step.100_goals",
        "hindsight.step.3x1",
        "hindsight.step.3x30",
        "dmp.fit.plain_6d",
        "dmp.fit.pose",
        "dmp.rollout.pose",
        "sim.step.kinematic",
        "sim.step.mujoco",
        "study.throughput.kinematic",
        "study.throughput.mujoco",
        "startup.cli.help",
        "startup.cli.version",
    }
    assert required <= set(names)
    assert {b.name: b.target for b in BENCHMARKS if b.name.startswith("startup.cli")} == {
        "startup.cli.help": 500.0,
        "startup.cli.version": 500.0,
    }


@pytest.mark.slow
def test_run_returns_and_writes_one_entry_per_figure(tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    only = ["dmp_controller.step.3", "hindsight", "dmp.fit", "dmp.rollout", "dmp.step"]
    entries = run(out, only=only, settings=QUICK, show=False)
    _check_entries(entries)
    expected = [b.name for b in BENCHMARKS if any(b.name.startswith(p) for p in only)]
    assert [e["name"] for e in entries] == expected
    data = json.loads(out.read_text())
    assert data["figures"] == entries
    assert {"cpu", "cores", "platform", "versions"} <= set(data["machine"])


def test_printing_shows_every_figure(capsys: pytest.CaptureFixture[str]) -> None:
    entries = run(only=["dmp.fit.plain"], settings=QUICK, show=True)
    printed = capsys.readouterr().out
    assert entries[0]["name"] in printed and "median" in printed


def test_reference_figures_are_skipped_cleanly_without_the_extra(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    real_import = builtins.__import__

    def no_movement_primitives(name: str, *args: Any, **kwargs: Any) -> Any:
        if name.split(".")[0] == "movement_primitives":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_movement_primitives)
    entries = run(only=["dmp.fit", "movement_primitives"], settings=QUICK, show=True)
    assert [e["name"] for e in entries] == ["dmp.fit.plain_6d", "dmp.fit.pose"]
    printed = " ".join(capsys.readouterr().out.split())
    assert "movement_primitives is not installed (pip install 'lfdassist[bench]')" in printed


def test_reference_figures_come_with_ratios() -> None:
    pytest.importorskip("movement_primitives")
    only = ["dmp.fit", "dmp.step", "movement_primitives"]
    entries = {e["name"]: e for e in run(only=only, settings=QUICK, show=False)}
    _check_entries(list(entries.values()))
    for b in BENCHMARKS:
        if b.compare_to is not None:
            ratio = entries[f"{b.name}.ratio"]
            assert ratio["unit"] == "x"
            ours, theirs = entries[b.compare_to], entries[b.name]
            scale = bench._UNIT_SCALE[ours["unit"]] / bench._UNIT_SCALE[theirs["unit"]]
            assert ratio["median"] == pytest.approx(theirs["median"] / (ours["median"] * scale))


@pytest.mark.slow
def test_startup_figures_run_in_fresh_interpreters() -> None:
    entries = run(only=["startup.import", "startup.first_calls.cached"], settings=QUICK, show=False)
    _check_entries(entries)
    assert [e["samples"] for e in entries] == [1, 1]


def test_further_benchmarks_are_entries_of_the_suite(monkeypatch: pytest.MonkeyPatch) -> None:
    """A later figure (a simulated step, the study's throughput) is one more Benchmark."""
    step = Benchmark("sim.step.test", "us", "a stand-in", lambda s: np.full(s.steps, 2e-6))
    rates = np.linspace(1000.0, 3000.0, 101)
    study = Benchmark(
        "study.throughput.test", "sim s/s", "a stand-in", lambda s: rates, 2000.0, rate=True
    )
    monkeypatch.setattr(bench, "BENCHMARKS", [*BENCHMARKS, step, study])
    entries = run(only=["sim.step.test", "study.throughput.test"], settings=QUICK, show=False)
    assert entries[0]["median"] == pytest.approx(2.0) and entries[0]["samples"] == QUICK.steps
    assert entries[1]["unit"] == "sim s/s" and entries[1]["rate"]
    assert entries[1]["median"] == pytest.approx(2000.0)
    assert entries[1]["p99"] == pytest.approx(1020.0)  # the slow side of a rate


def test_script_and_command_entry_points(tmp_path: Path) -> None:
    out = tmp_path / "b.json"
    bench.main(["--quick", "--only", "dmp.rollout.plain", "--json", str(out)])
    assert json.loads(out.read_text())["figures"][0]["name"] == "dmp.rollout.plain_6d"
    out.unlink()
    assert main(["bench", "--quick", "--only", "dmp.fit.plain", "--json", str(out)]) == 0
    assert [f["name"] for f in json.loads(out.read_text())["figures"]] == ["dmp.fit.plain_6d"]
