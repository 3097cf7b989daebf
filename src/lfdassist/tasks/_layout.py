"""The table scene: where the bottle, the cup, the bowl and the free spots stand.

Every object frame has its origin at the centre of the object's base on the table top and
its z axis up; the table top is the plane ``z = 0`` of the robot's base frame (the arm
stands on the table). Positions on the table are ``(x, y)`` in m, base frame; x points
from the robot towards the objects.

The default, :func:`paper_layout`, reproduces the arrangement of the paper's Fig. 3 as
far as a description allows: the orange bottle in front of the robot, the blue cup beside
it on the way to the white bowl (so that it competes as a goal both when reaching for the
bottle and when carrying it to the bowl), and the bowl on the other side. The paper gives
no measurements; the distances were chosen so that every object can be grasped or poured
into with the hand horizontal (radial distance 0.48-0.62 m from the base axis, the
comfortable part of the Mico's workspace). :func:`random_layout` draws arrangements with
the same structure for sweeps.

:func:`clear_layout` is the paper layout with the distractor moved off every path: the cup
stands beyond the bowl, on the side away from the bottle, so that no movement of the task
(home to the bottle, the bottle to the bowl, the bowl back to the bottle's spot) passes
it; it is still a candidate goal. :data:`LAYOUTS` names both (``paper``, the distractor on
the carry path, and ``clear``), and the study's ``layout`` setting picks one.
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

__all__ = [
    "LAYOUTS",
    "Bottle",
    "Container",
    "SceneLayout",
    "clear_layout",
    "layout_named",
    "paper_layout",
    "random_layout",
]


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


def paper_layout() -> SceneLayout:
    """The default scene (see the module docstring)."""
    return SceneLayout(
        bottle=Bottle(np.array([0.52, 0.12])),
        cup=Container(np.array([0.56, -0.08]), radius=0.04, height=0.10),
        bowl=Container(np.array([0.44, -0.28]), radius=0.085, height=0.065),
        free_spots=(np.array([0.40, 0.32]), np.array([0.61, 0.02])),
    )


CLEAR_CUP_XY = (0.275, -0.476)
"""Where :func:`clear_layout` puts the cup, m: 0.55 m from the base axis at -60 deg, 0.26 m
beyond the bowl's centre and 0.64 m from the bottle, away from every path of the task."""


def clear_layout() -> SceneLayout:
    """The paper layout with the distractor (the cup) off every path (module docstring)."""
    paper = paper_layout()
    return replace(paper, cup=replace(paper.cup, xy=np.array(CLEAR_CUP_XY)))


LAYOUTS = {"paper": paper_layout, "clear": clear_layout}
"""The study's scenes by name: ``paper`` (the distractor on the carry path) and ``clear``
(the distractor off every path)."""


def layout_named(name: str) -> SceneLayout:
    """The scene of :data:`LAYOUTS` called ``name``.

    Raises
    ------
    InvalidInputError
        If there is no scene of that name (the message lists them).
    """
    if name not in LAYOUTS:
        raise InvalidInputError(f"layout: expected one of {', '.join(LAYOUTS)}, got {name!r}")
    return LAYOUTS[name]()


def random_layout(seed: int | np.random.Generator | None = None) -> SceneLayout:
    """A random scene with the structure of :func:`paper_layout`.

    The bottle and the bowl are drawn on an arc of radius 0.50-0.60 m in front of the
    robot, at least 0.30 m apart; the cup stands near the middle of the way between them
    (offset sideways by up to 4 cm), so that it competes with the bottle when reaching and
    with the bowl when pouring; two free spots are drawn on the arc away from everything.

    Parameters
    ----------
    seed : int or numpy.random.Generator, optional

    Returns
    -------
    SceneLayout
    """
    rng = np.random.default_rng(seed)

    def on_arc(lo: float, hi: float) -> np.ndarray:
        r = rng.uniform(0.50, 0.60)
        a = rng.uniform(lo, hi)
        return np.array([r * np.cos(a), r * np.sin(a)])

    for _ in range(1000):
        bottle = on_arc(-0.7, 0.7)
        bowl = on_arc(-0.7, 0.7)
        if np.linalg.norm(bottle - bowl) < 0.30:
            continue
        mid = 0.5 * (bottle + bowl)
        side = np.array([-(bowl - bottle)[1], (bowl - bottle)[0]])
        cup = mid + rng.uniform(-0.04, 0.04) * side / np.linalg.norm(side)
        cup *= np.clip(np.linalg.norm(cup), 0.50, 0.60) / np.linalg.norm(cup)
        spots = [on_arc(-0.8, 0.8) for _ in range(20)]
        taken = [(bottle, 0.033), (bowl, 0.085), (cup, 0.04)]
        free: list[np.ndarray] = []
        for s in spots:
            if all(np.linalg.norm(s - xy) > r + 0.033 + 0.05 for xy, r in taken):
                free.append(s)
                taken.append((s, 0.033))
            if len(free) == 2:
                break
        if len(free) < 2:
            continue
        try:
            return SceneLayout(
                bottle=Bottle(bottle, yaw=float(rng.uniform(-np.pi, np.pi))),
                cup=Container(cup, radius=0.04, height=0.10),
                bowl=Container(bowl, radius=0.085, height=0.065),
                free_spots=tuple(free),
            )
        except InvalidInputError:
            continue
    raise InvalidInputError("random layout: no valid arrangement found")  # pragma: no cover
