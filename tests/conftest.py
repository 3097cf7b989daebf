"""Shared fixtures: synthetic demonstrations and the demo scene."""

from __future__ import annotations

import numpy as np
import pytest

from lfdassist.demo import demo_scene, learn_demo_skill
from lfdassist.dmp import Skill


@pytest.fixture(scope="session")
def reach_skill() -> Skill:
    """The 6-DoF reach skill of the built-in demo (learned from 4 synthetic demos)."""
    return learn_demo_skill()


@pytest.fixture(scope="session")
def scene():  # type: ignore[no-untyped-def]
    return demo_scene()


def lift_move_lower(
    start: np.ndarray, goal: np.ndarray, lift: float = 0.1, n: int = 301, duration: float = 3.0
) -> tuple[np.ndarray, np.ndarray]:
    """Position-only min-jerk reach with a vertical bump, shape (n,), (n, 3)."""
    t = np.linspace(0.0, duration, n)
    s = t / duration
    s = 10 * s**3 - 15 * s**4 + 6 * s**5
    y = start + s[:, None] * (goal - start)
    y[:, 2] += lift * np.sin(np.pi * s)
    return t, y
