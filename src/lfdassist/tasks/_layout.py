"""The table scene: where the bottle, the cup, the bowl and the free spots stand.

Every object frame has its origin at the centre of the object's base on the table top and
its z axis up; the table top is the plane ``z = 0`` of the robot's base frame (the arm
stands on the table). Positions on the table are ``(x, y)`` in m, base frame; x points
from the robot towards the objects.

The scenes of a task are data (its definition's ``[layouts]`` and ``[random_layout]``,
:mod:`lfdassist.tasks._definition`); this module holds their model
(:class:`SceneLayout`, its :class:`Bottle` and :class:`Container`) and the drawing of a
random scene from the definition's ranges (:func:`draw_layout`). The pouring task's
scenes, :func:`~lfdassist.tasks.paper_layout`, :func:`~lfdassist.tasks.clear_layout`
and :func:`~lfdassist.tasks.random_layout`, are built from ``tasks/data/pour.toml``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import numpy.typing as npt

from lfdassist._validation import finite_array
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.spatial import Pose

__all__ = ["Bottle", "Container", "RandomLayoutRanges", "SceneLayout", "draw_layout"]


def _xy(value: npt.ArrayLike, name: str) -> np.ndarray:
    arr = finite_array(value, name, (2,))
    arr.flags.writeable = False
    return arr


def _yaw_pose(xy: np.ndarray, yaw: float) -> Pose:
    return Pose([xy[0], xy[1], 0.0], [0.0, 0.0, np.sin(yaw / 2.0), np.cos(yaw / 2.0)])


@dataclass(frozen=True, eq=False)
class Bottle:
    """The bottle: a cylinder with the liquid, its mouth at the top centre.

    Parameters
    ----------
    xy : array-like, shape (2,)
        Position of its base centre on the table, m.
    radius : float
        m (default 0.033, a 0.5 l water bottle).
    height : float
        Height of the mouth above the base, m (default 0.20).
    liquid : float
        Initial volume of liquid, ml (default 250).
    yaw : float
        Rotation about the vertical, rad.
    """

    xy: np.ndarray
    radius: float = 0.033
    height: float = 0.20
    liquid: float = 250.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "xy", _xy(self.xy, "bottle position"))
        for name in ("radius", "height", "liquid"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidInputError(f"bottle {name}: expected a number > 0, got {value}")

    @cached_property
    def pose(self) -> Pose:
        """Pose of the bottle's frame as it stands on the table."""
        return _yaw_pose(self.xy, self.yaw)


@dataclass(frozen=True, eq=False)
class Container:
    """An open cylindrical container (the cup or the bowl).

    Parameters
    ----------
    xy : array-like, shape (2,)
        Position of its base centre on the table, m.
    radius : float
        Inner radius at the rim, m.
    height : float
        Height of the rim, m.
    """

    xy: np.ndarray
    radius: float
    height: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "xy", _xy(self.xy, "container position"))
        for name in ("radius", "height"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InvalidInputError(f"container {name}: expected a number > 0, got {value}")

    @cached_property
    def pose(self) -> Pose:
        """Pose of the container's frame (base centre, z up)."""
        return _yaw_pose(self.xy, 0.0)


@dataclass(frozen=True, eq=False)
class SceneLayout:
    """Everything that varies between scenes.

    Parameters
    ----------
    bottle : Bottle
    cup : Container
        The distractor.
    bowl : Container
        Where the liquid is to go.
    free_spots : tuple of numpy.ndarray, shape (2,) each
        At least two free places on the table (m) that compete with the bottle's original
        spot as goals of the return subtask.
    """

    bottle: Bottle
    cup: Container
    bowl: Container
    free_spots: tuple[np.ndarray, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        spots = tuple(_xy(s, "free spot") for s in self.free_spots)
        if len(spots) < 2:
            raise InvalidInputError(
                f"scene layout: expected at least two free spots, got {len(spots)}"
            )
        object.__setattr__(self, "free_spots", spots)
        footprints = [
            ("bottle", self.bottle.xy, self.bottle.radius),
            ("cup", self.cup.xy, self.cup.radius),
            ("bowl", self.bowl.xy, self.bowl.radius),
        ]
        for i, (name_a, xy_a, r_a) in enumerate(footprints):
            for name_b, xy_b, r_b in footprints[i + 1 :]:
                if np.linalg.norm(xy_a - xy_b) < r_a + r_b + 0.01:
                    raise InvalidInputError(f"scene layout: the {name_a} and {name_b} overlap")
        for k, spot in enumerate(spots):
            for name, xy, r in footprints[1:]:
                if np.linalg.norm(spot - xy) < r + self.bottle.radius + 0.01:
                    raise InvalidInputError(f"scene layout: free spot {k + 1} overlaps the {name}")

    def spot_poses(self) -> dict[str, Pose]:
        """Return-subtask places by name: ``bottle_spot`` and ``free_spot_1``, ...

        Each pose is the bottle's frame standing there (upright, the bottle's yaw).
        """
        return dict(self._spots)

    @cached_property
    def spot_goals(self) -> tuple[Goal, ...]:
        """The return subtask's candidate goals (``bottle_spot`` first)."""
        return tuple(Goal(n, p) for n, p in self._spots.items())

    @cached_property
    def _spots(self) -> dict[str, Pose]:
        poses = {"bottle_spot": self.bottle.pose}
        for k, spot in enumerate(self.free_spots):
            poses[f"free_spot_{k + 1}"] = _yaw_pose(spot, self.bottle.yaw)
        return poses

    def with_bottle_at(self, xy: npt.ArrayLike) -> SceneLayout:
        """The same layout with the bottle moved to ``xy``."""
        return replace(self, bottle=replace(self.bottle, xy=np.asarray(xy, dtype=float)))


@dataclass(frozen=True)
class RandomLayoutRanges:
    """The ranges :func:`draw_layout` draws a scene from (a task's ``[random_layout]``).

    Parameters
    ----------
    radius : tuple of 2 float
        Distance from the base axis of the bottle, the bowl, the cup and the free spots,
        m (low, high); the cup is pulled into it after its sideways offset.
    angle : tuple of 2 float
        Azimuth of the bottle and the bowl, rad (low, high).
    separation : float
        Least distance between the bottle and the bowl, m.
    between_offset : float
        Largest sideways offset of the cup from the middle of the way between the bottle
        and the bowl, m.
    spot_angle : tuple of 2 float
        Azimuth of the free spots, rad (low, high).
    spot_draws : int
        Candidate spots drawn per attempt; the first two clear of everything are kept.
    spot_clearance : float
        Least gap, m, between a free spot's bottle footprint and any other footprint.
    yaw : tuple of 2 float
        The bottle's rotation about the vertical, rad (low, high).
    attempts : int
        Arrangements tried before giving up.
    """

    radius: tuple[float, float]
    angle: tuple[float, float]
    separation: float
    between_offset: float
    spot_angle: tuple[float, float]
    spot_draws: int
    spot_clearance: float
    yaw: tuple[float, float]
    attempts: int


def draw_layout(
    ranges: RandomLayoutRanges, sizes: SceneLayout, seed: int | np.random.Generator | None = None
) -> SceneLayout:
    """A random scene with the structure of a task's fixed layouts.

    The bottle and the bowl are drawn on an arc (``ranges.radius``, ``ranges.angle``) in
    front of the robot, at least ``ranges.separation`` apart; the cup stands near the
    middle of the way between them (offset sideways by up to ``ranges.between_offset``),
    so that it competes with the bottle when reaching and with the bowl when pouring; two
    free spots are drawn on the arc (``ranges.spot_angle``) away from everything.

    Parameters
    ----------
    ranges : RandomLayoutRanges
    sizes : SceneLayout
        A layout whose objects' sizes (radius, height, liquid) the drawn one keeps.
    seed : int or numpy.random.Generator, optional

    Returns
    -------
    SceneLayout

    Raises
    ------
    InvalidInputError
        If no valid arrangement is found in ``ranges.attempts`` tries.
    """
    rng = np.random.default_rng(seed)
    r_lo, r_hi = ranges.radius
    r_bottle, r_cup, r_bowl = sizes.bottle.radius, sizes.cup.radius, sizes.bowl.radius

    def on_arc(lo: float, hi: float) -> np.ndarray:
        r = rng.uniform(r_lo, r_hi)
        a = rng.uniform(lo, hi)
        return np.array([r * np.cos(a), r * np.sin(a)])

    for _ in range(ranges.attempts):
        bottle = on_arc(*ranges.angle)
        bowl = on_arc(*ranges.angle)
        if np.linalg.norm(bottle - bowl) < ranges.separation:
            continue
        mid = 0.5 * (bottle + bowl)
        side = np.array([-(bowl - bottle)[1], (bowl - bottle)[0]])
        offset = ranges.between_offset
        cup = mid + rng.uniform(-offset, offset) * side / np.linalg.norm(side)
        cup *= np.clip(np.linalg.norm(cup), r_lo, r_hi) / np.linalg.norm(cup)
        spots = [on_arc(*ranges.spot_angle) for _ in range(ranges.spot_draws)]
        taken = [(bottle, r_bottle), (bowl, r_bowl), (cup, r_cup)]
        free: list[np.ndarray] = []
        for s in spots:
            if all(
                np.linalg.norm(s - xy) > r + r_bottle + ranges.spot_clearance for xy, r in taken
            ):
                free.append(s)
                taken.append((s, r_bottle))
            if len(free) == 2:
                break
        if len(free) < 2:
            continue
        try:
            return SceneLayout(
                bottle=replace(sizes.bottle, xy=bottle, yaw=float(rng.uniform(*ranges.yaw))),
                cup=replace(sizes.cup, xy=cup),
                bowl=replace(sizes.bowl, xy=bowl),
                free_spots=tuple(free),
            )
        except InvalidInputError:
            continue
    raise InvalidInputError("random layout: no valid arrangement found")  # pragma: no cover
