"""A stand-in trial for testing the study runner without a world (not a test module)."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import numpy as np
import pandas as pd

from lfdassist.study._protocol import TrialSpec
from lfdassist.study._runner import TrialResult

BASE = {"dmp": 40.0, "hindsight": 47.0, "direct": 100.0}


def fake_trial(
    spec: TrialSpec, calls: str | None = None, kill_at: int | None = None
) -> TrialResult:
    """Deterministic measures from the spec; optionally log the call and SIGKILL itself."""
    if calls is not None:
        path = Path(calls)
        with path.open("a") as f:
            f.write(spec.key + "\n")
        if kill_at is not None and len(path.read_text().split()) >= kill_at:
            os.kill(os.getpid(), signal.SIGKILL)
    rng = np.random.default_rng(spec.seed)
    time = BASE[spec.method] + rng.normal(0, 4) + spec.user
    metrics = {
        "time": time,
        "success": True,
        "inputs": 25 * time,
        "input_seconds": 0.25 * time,
        "angle": {"dmp": 1.2, "hindsight": 1.7}.get(spec.method, np.nan) + rng.normal(0, 0.05),
        "angle_full": np.nan,
        "mode_switches": 10,
        "switching_share": 0.17,
        "spill": 0.0,
        "poured": 1.0,
        "accuracy": 0.8,
        "time_to_stable": 2.0,
    }
    log = pd.DataFrame({"t": np.arange(5) * 0.01, "x": np.zeros(5)})
    return TrialResult(spec, metrics, log)
