"""Offline prediction (lfdassist.replay): a controller stepped over a recorded log."""

from __future__ import annotations

import numpy as np
import pytest

from lfdassist import replay
from lfdassist.assist import make_controller
from lfdassist.command import CommandScale
from lfdassist.dmp import Skill
from lfdassist.errors import InvalidInputError
from lfdassist.io import Trajectory

DT = 0.01


def _straight_log(start, target, steps: int = 200) -> Trajectory:  # type: ignore[no-untyped-def]
    """A user pushing at 60 % deflection straight at ``target``; the pose follows the twist."""
    scale = CommandScale()
    p = start.position.copy()
    pos, twist = [], []
    for _ in range(steps):
        d = target.position - p
        v = np.zeros(6)
        v[:3] = scale.linear * 0.6 * d / max(np.linalg.norm(d), 1e-9)
        pos.append(p.copy())
        twist.append(v)
        p = p + DT * v[:3]
    quat = np.tile(start.quaternion, (steps, 1))
    return Trajectory(np.arange(steps) * DT, np.array(pos), quat, twist=np.array(twist))


@pytest.mark.parametrize("method", ["dmp", "distance", "direct"])
def test_replay_is_the_controller_stepped_row_by_row(
    reach_skill: Skill,
    scene,  # type: ignore[no-untyped-def]
    method: str,
) -> None:
    start, goals = scene
    scale = CommandScale()
    log = _straight_log(start, reach_skill.goal_for(goals[2].pose), steps=300)
    table = replay(log, goals, make_controller(method, reach_skill, scale=scale), scale)
    assert list(table.columns) == ["t", "p_bottle", "p_cup", "p_bowl", "alpha", "goal"]
    assert np.array_equal(table["t"].to_numpy(), log.t)
    # The same controller stepped by hand, with the log's poses and periods.
    by_hand = make_controller(method, reach_skill, scale=scale)
    by_hand.reset(goals, log.pose(0))
    commands = log.twist / scale.vector(6)  # type: ignore[operator]
    outputs = [by_hand.step(log.pose(i), commands[i], DT) for i in range(len(log))]
    beliefs = table[["p_bottle", "p_cup", "p_bowl"]].to_numpy()
    np.testing.assert_allclose(beliefs, [o.belief for o in outputs], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(table["alpha"], [o.alpha for o in outputs], rtol=0.0, atol=1e-12)
    assert list(table["goal"]) == [o.goal_name for o in outputs]
    np.testing.assert_allclose(beliefs.sum(axis=1), 1.0, atol=1e-9)
    if method == "direct":
        assert np.all(table["alpha"] == 0.0)
    else:
        # Three seconds straight at the bowl: both predict it (measured: dmp 1 - 4e-9,
        # distance 0.62).
        assert table["goal"].iloc[-1] == "bowl"
        assert beliefs[-1, 2] > (0.99 if method == "dmp" else 0.6)


def test_replay_names_the_row_that_it_refuses(reach_skill: Skill, scene) -> None:  # type: ignore[no-untyped-def]
    start, goals = scene
    scale = CommandScale()
    log = _straight_log(start, reach_skill.goal_for(goals[0].pose), steps=20)
    twist = log.twist.copy()  # type: ignore[union-attr]
    twist[7, 0] = 2.0 * scale.linear  # twice full deflection
    fast = Trajectory(log.t, log.position, log.orientation, twist=twist)
    with pytest.raises(InvalidInputError, match=r"row 8: .*\[-1, 1\]"):
        replay(fast, goals, make_controller("distance", reach_skill), scale)
    bare = Trajectory(log.t, log.position, log.orientation)
    with pytest.raises(InvalidInputError, match="missing user twist"):
        replay(bare, goals, make_controller("direct"), scale)
