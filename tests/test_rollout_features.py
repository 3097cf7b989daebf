"""A pose DMP keeps its rollouts' features: the rollouts are those computed afresh."""

from __future__ import annotations

import numpy as np
import pytest

from lfdassist.demo import demo_scene, learn_demo_skill
from lfdassist.dmp import Skill, _pose_dmp
from lfdassist.spatial import Pose


@pytest.fixture(scope="module")
def skill() -> Skill:
    return learn_demo_skill()


def _rollouts(skill: Skill, dts: list[float]) -> list[np.ndarray]:
    """Rollouts of ``skill`` to each demo goal from two starts, for each period in ``dts``."""
    start, goals = demo_scene()
    other = Pose(start.position + [0.05, -0.03, 0.02], start.quaternion)
    out = []
    for dt in dts:
        for s in (start, other):
            for goal in goals:
                roll = skill.dmp.rollout(s, skill.goal_for(goal.pose), dt=dt)
                assert roll.orientation is not None
                out.append(np.concatenate([roll.position, roll.orientation, roll.velocity], 1))
    return out


def test_kept_features_give_the_rollouts_computed_afresh(skill: Skill) -> None:
    dts = [0.02, 0.01, 0.02, 0.05, 0.03, 0.04, 0.02]  # more periods than are kept
    kept = _rollouts(skill, dts)
    fresh = []
    for dt in dts:
        _pose_dmp._FEATURES.clear()
        fresh.extend(_rollouts(skill, [dt]))
    assert len(kept) == len(fresh) == 6 * len(dts)
    for a, b in zip(kept, fresh, strict=True):
        np.testing.assert_array_equal(a, b)


def test_kept_features_are_read_only_and_bounded(skill: Skill) -> None:
    _pose_dmp._FEATURES.clear()
    _rollouts(skill, [0.02, 0.01, 0.05, 0.03, 0.04, 0.025])
    kept = _pose_dmp._FEATURES[skill.dmp.position.basis]
    assert len(kept) == _pose_dmp._FEATURES_KEPT
    for features in kept.values():
        with pytest.raises(ValueError, match="read-only"):
            features[0, 0] = 1.0
