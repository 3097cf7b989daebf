"""``lfdassist render trial`` shows the scripted run's progress, not 10 s of silence.

The run itself (about 10 s of MuJoCo on the loaded 2-core machine) reports the simulated
time after each step (``run_scripted_trial``'s ``progress``); the command prints it every
4 s, as it prints the frames it draws.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import lfdassist.render
import lfdassist.sim
from lfdassist.cli import main
from lfdassist.sim import Observation, run_scripted_trial


def test_the_scripted_run_reports_the_simulated_time_after_each_step() -> None:
    calls: list[float] = []
    trace = run_scripted_trial("kinematic", max_time=0.5, progress=calls.append)
    assert len(calls) == len(trace) - 1 == 50
    assert calls == [o.t for o in trace[1:]]
    assert np.allclose(np.diff([0.0, *calls]), 0.01)


def test_render_trial_prints_the_runs_progress_every_4_s(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    clock = iter(np.arange(0.0, 1000.0, 1.5))  # 1.5 s between any two readings
    monkeypatch.setattr(
        "lfdassist.cli.time", types.SimpleNamespace(perf_counter=lambda: float(next(clock)))
    )

    def scripted(
        backend: str, progress: Callable[[float], None] | None = None
    ) -> list[Observation]:
        return run_scripted_trial(backend, max_time=0.06, progress=progress)

    def render(out: Path, trace: list[Observation], progress: object = None) -> Path:
        Path(out).write_bytes(b"GIF89a")
        return Path(out)

    monkeypatch.setattr(lfdassist.sim, "run_scripted_trial", scripted)
    monkeypatch.setattr(lfdassist.render, "render_trial", render)
    out = tmp_path / "trial.gif"
    assert main(["render", "trial", "--out", str(out), "--backend", "kinematic"]) == 0
    err = capsys.readouterr().err.splitlines()
    # Readings at 0 (start), then one per step at 1.5, 3.0, 4.5, ...: a line at 4.5 s and
    # at 9.0 s of wall time, i.e. after the third and the sixth step.
    assert err[:3] == [
        "a scripted run of the whole task (kinematic; the first time on a machine: compiling "
        "the world's kernels first, about 15 s)",
        "  0.0 s of the task simulated (4.5 s)",
        "  0.1 s of the task simulated (9.0 s)",
    ]
    assert err[3].startswith("  done (")
