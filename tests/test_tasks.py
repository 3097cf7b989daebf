"""The task model: layouts, liquid, conditions, subtasks."""

from __future__ import annotations

import numpy as np
import pytest

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose, quat_exp
from lfdassist.tasks import (
    SUBTASKS,
    Bottle,
    Container,
    PourModel,
    SceneLayout,
    TaskState,
    TaskTolerances,
    bottle_tilt,
    candidate_goals,
    grasp_fits,
    paper_layout,
    random_layout,
)


def _tilted(xyz: list[float], angle: float, axis: int = 0) -> Pose:
    rot = np.zeros(3)
    rot[axis] = angle / 2.0
    return Pose(xyz, quat_exp(rot))


def test_paper_layout_is_reachable_and_has_two_free_spots() -> None:
    layout = paper_layout()
    for xy in (layout.bottle.xy, layout.cup.xy, layout.bowl.xy, *layout.free_spots):
        assert 0.48 <= np.linalg.norm(xy) <= 0.65
    assert len(layout.spot_poses()) == 3


def test_random_layouts_are_valid_seeded_and_varied() -> None:
    a, b = random_layout(3), random_layout(3)
    np.testing.assert_array_equal(a.bottle.xy, b.bottle.xy)
    positions = np.array([random_layout(s).bottle.xy for s in range(20)])
    assert np.ptp(positions, axis=0).min() > 0.05
    for s in range(20):
        layout = random_layout(s)
        # the cup stands between bottle and bowl: it competes with both
        d_cup = np.linalg.norm(layout.cup.xy - layout.bottle.xy)
        assert d_cup < np.linalg.norm(layout.bowl.xy - layout.bottle.xy)


def test_overlapping_layout_and_bad_sizes_are_refused() -> None:
    layout = paper_layout()
    with pytest.raises(InvalidInputError):
        layout.with_bottle_at(layout.cup.xy)
    with pytest.raises(InvalidInputError):
        Bottle(np.array([0.5, 0.0]), radius=-1.0)
    with pytest.raises(InvalidInputError):
        Container(np.array([np.nan, 0.0]), 0.05, 0.05)
    with pytest.raises(InvalidInputError):
        SceneLayout(layout.bottle, layout.cup, layout.bowl, free_spots=(np.zeros(2),))


def test_flow_starts_past_the_threshold_and_grows_with_tilt() -> None:
    model = PourModel()
    assert model.flow(np.deg2rad(35.0), 1.0) == 0.0
    rates = [model.flow(np.deg2rad(a), 1.0) for a in (45, 55, 65, 90)]
    assert np.all(np.diff(rates) >= 0) and rates[0] > 0
    assert rates[-1] == pytest.approx(model.max_flow)
    # an emptier bottle needs more tilt
    assert model.flow(np.deg2rad(60.0), 0.3) < model.flow(np.deg2rad(60.0), 1.0)
    assert model.flow(np.pi, 0.0) == 0.0


def test_stream_lands_in_whatever_is_below_the_mouth() -> None:
    layout = paper_layout()
    model = PourModel()
    containers = {"cup": layout.cup, "bowl": layout.bowl}
    bowl = layout.bowl
    # a bottle lying horizontally, pointing +x, with its mouth just over the bowl centre
    lying = _tilted([bowl.xy[0] - 0.20, bowl.xy[1], 0.18], np.pi / 2, axis=1)
    landing = model.landing(lying, 0.20, containers)
    assert landing.target == "bowl"
    np.testing.assert_allclose(landing.mouth, [bowl.xy[0], bowl.xy[1], 0.18], atol=1e-9)
    # ballistic: the stream carries forward, falls to the rim plane
    t = np.sqrt(2 * (0.18 - bowl.height) / 9.81)
    np.testing.assert_allclose(landing.point, [bowl.xy[0] + 0.3 * t, bowl.xy[1], bowl.height])
    over_cup = _tilted([layout.cup.xy[0] - 0.23, layout.cup.xy[1], 0.2], np.pi / 2, axis=1)
    assert model.landing(over_cup, 0.20, containers).target == "cup"
    elsewhere = _tilted([0.3, 0.3, 0.2], np.pi / 2, axis=1)
    spill = model.landing(elsewhere, 0.20, containers)
    assert spill.target == "table" and spill.point[2] == 0.0


def test_grasp_fits_only_around_the_bottle() -> None:
    layout = paper_layout()
    bottle = layout.bottle
    tol = TaskTolerances()
    side = Pose([*bottle.xy, 0.1], [0.5, 0.5, 0.5, 0.5])  # approach +x, fingers along y
    assert grasp_fits(side, bottle.pose, bottle, tol)
    assert not grasp_fits(
        Pose(side.position + [0.03, 0, 0], side.quaternion), bottle.pose, bottle, tol
    )
    assert not grasp_fits(
        Pose(side.position + [0, 0, 0.12], side.quaternion), bottle.pose, bottle, tol
    )
    # fingers closing along the bottle's axis cannot hold it
    vertical = Pose([*bottle.xy, 0.1], quat_exp([0.0, np.pi / 4, 0.0]))
    assert not grasp_fits(vertical, bottle.pose, bottle, tol)


def test_bottle_tilt_is_the_angle_from_the_vertical() -> None:
    assert bottle_tilt(_tilted([0, 0, 0], 0.3)) == pytest.approx(0.3)
    assert bottle_tilt(_tilted([0, 0, 0], 2.5, axis=1)) == pytest.approx(2.5)


def test_candidates_and_episode_progress() -> None:
    layout = paper_layout()
    objects = {"bottle": layout.bottle.pose, "cup": layout.cup.pose, "bowl": layout.bowl.pose}
    assert [g.name for g in candidate_goals(SUBTASKS[1], objects, layout)] == ["cup", "bowl"]
    episode = TaskState(layout)
    assert episode.subtask.name == "reach"
    side = Pose([*layout.bottle.xy, 0.1], [0.5, 0.5, 0.5, 0.5])
    assert episode.grasp_stop(side, layout.bottle.pose) == pytest.approx(2 * layout.bottle.radius)
    assert (
        episode.grasp_stop(Pose([0.3, 0.0, 0.3], [0.5, 0.5, 0.5, 0.5]), layout.bottle.pose) is None
    )
    assert episode.update_grasp(True, 0.066) == "grasp"
    episode.advance(layout.bottle.pose, 0.01)
    assert episode.subtask.name == "pour" and episode.done == [True, False, False]
    assert episode.update_grasp(False, 0.10) == "release"
