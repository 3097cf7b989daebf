"""Tasks as data: the typed model of a task definition file, its reader and its checks.

A task definition is a TOML file (``docs/tasks.md`` describes every key): the scene's
objects with their sizes and roles, the named layouts and the random layout's ranges,
the ordered subtasks with their candidate goals, goal hand pose, finger action, success
and failure conditions, and the operators' plans (via points, then the goal). The
pouring task ships as ``lfdassist/tasks/data/pour.toml``; :func:`load_task` reads it (or
any file) into a :class:`TaskDefinition`, refusing a bad file with one line naming the
file and the key: ``FILE: KEY: what was expected``.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, cast

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.tasks._layout import (
    Bottle,
    Container,
    RandomLayoutRanges,
    SceneLayout,
    draw_layout,
)
from lfdassist.tasks._subtasks import (
    CONDITIONS,
    CONTAINER_POSES,
    FAILURES,
    GOAL_POSES,
    GRIPS,
    HELD_POSES,
    MAX_SUBTASKS,
    STEP_POSES,
    Grip,
    PlanStep,
    Subtask,
)

__all__ = [
    "FORMAT",
    "OBJECT_KINDS",
    "REACH",
    "SHIPPED_TASKS",
    "SPOTS",
    "LayoutSpec",
    "SceneObject",
    "TaskDefinition",
    "build_layout",
    "load_task",
    "parse_task",
]

FORMAT = 1
"""The version of the file format this reader reads (the file's ``format`` key)."""

OBJECT_KINDS = ("bottle", "container")
"""Kinds of scene objects: the bottle that is grasped and poured from (radius, height,
liquid) and open cylindrical containers (radius, height)."""

WORLD_OBJECTS = {"bottle": "bottle", "cup": "container", "bowl": "container"}
"""The objects the simulation worlds model (their MuJoCo scene, their kernels' records),
by name and kind; a scene declares exactly these for now."""

REACH = 0.70
"""Largest horizontal distance of a goal from the robot's base axis, m (the Mico's reach
is about 0.7 m)."""

SPOTS = "spots"
"""The candidate entry that stands for the layout's spots: the bottle's own
(``bottle_spot``), then the free ones (``free_spot_1``, ...)."""

SHIPPED_TASKS = ("pour",)
"""The task definitions shipped in ``lfdassist/tasks/data``, by name."""

_TOP_KEYS = {"format", "name", "description", "spill_limit", "scene", "layouts"}
_TOP_KEYS |= {"random_layout", "subtasks"}
_RANDOM_KEYS = {
    "radius",
    "angle",
    "separation",
    "between_offset",
    "spot_angle",
    "spot_draws",
    "spot_clearance",
    "yaw",
    "attempts",
}
_STEP_KEYS = {"pose", "grip", "position_tolerance", "angle_tolerance", "upright", "keep"}
_POSE_PARAMS = {"lift": {"height"}, "pregrasp": {"back", "up"}, "place": {"lift"}}
_GOAL_KEYS = {"pose", "grip", "position_tolerance", "angle_tolerance", "height", "back", "up"}
_GOAL_KEYS.add("lift")
"""The keys of a subtask's table that describe its goal step."""
_SUBTASK_KEYS = {"name", "goal", "candidates", "success", "failures", "via", *_GOAL_KEYS}
_SUCCESS_GOAL = {"grasped": "bottle", "poured_into": "bowl", "placed_on": "bottle_spot"}
"""The goal each success condition's kernel checks: the bottle held, the liquid in the
bowl, the bottle back on its own spot."""


@dataclass(frozen=True)
class SceneObject:
    """One object of the scene.

    Parameters
    ----------
    name : str
    kind : str
        One of :data:`OBJECT_KINDS`.
    radius, height : float
        m (for a bottle, the height of its mouth; for a container, of its rim).
    liquid : float or None
        A bottle's initial liquid, ml; None for a container.
    roles : tuple of str
        The roles it plays besides its name (a subtask's candidates name roles).
    """

    name: str
    kind: str
    radius: float
    height: float
    liquid: float | None
    roles: tuple[str, ...]


@dataclass(frozen=True)
class LayoutSpec:
    """A named fixed layout.

    Parameters
    ----------
    name : str
    positions : tuple of (str, (float, float))
        Each object's base centre on the table, m, base frame, in the scene's order.
    free_spots : tuple of (float, float)
        The free spots, m.
    """

    name: str
    positions: tuple[tuple[str, tuple[float, float]], ...]
    free_spots: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class TaskDefinition:
    """A task read from its definition file (:func:`load_task`).

    Parameters
    ----------
    name : str
    description : str
    objects : tuple of SceneObject
        The scene, in the file's order.
    layouts : tuple of LayoutSpec
        The named layouts, the default first.
    random : RandomLayoutRanges
        The random layout's ranges.
    subtasks : tuple of Subtask
        In order.
    spill_limit : float
        Liquid on the table, ml, beyond which a subtask with the ``spill`` failure fails.
    source : str
        The file it was read from (not compared).
    """

    name: str
    description: str
    objects: tuple[SceneObject, ...]
    layouts: tuple[LayoutSpec, ...]
    random: RandomLayoutRanges
    subtasks: tuple[Subtask, ...]
    spill_limit: float
    source: str = field(default="", compare=False)

    @property
    def layout_names(self) -> tuple[str, ...]:
        """The names of the fixed layouts, the default first."""
        return tuple(spec.name for spec in self.layouts)

    def object(self, name: str) -> SceneObject:
        """The scene object called ``name``."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise InvalidInputError(f"task {self.name}: no object {name!r}")

    def subtask(self, name: str) -> Subtask:
        """The subtask called ``name``.

        Raises
        ------
        InvalidInputError
            If there is none (the message lists them).
        """
        for sub in self.subtasks:
            if sub.name == name:
                return sub
        names = ", ".join(s.name for s in self.subtasks)
        raise InvalidInputError(f"task {self.name}: unknown subtask {name!r}; expected {names}")

    def layout(self, name: str | None = None) -> SceneLayout:
        """The fixed layout called ``name`` (default: the first).

        Raises
        ------
        InvalidInputError
            If there is no layout of that name (the message lists them).
        """
        spec = self.layouts[0] if name is None else None
        for candidate in self.layouts:
            if candidate.name == name:
                spec = candidate
        if spec is None:
            raise InvalidInputError(
                f"layout: expected one of {', '.join(self.layout_names)}, got {name!r}"
            )
        return build_layout(spec, self.objects)

    def random_layout(self, seed: int | np.random.Generator | None = None) -> SceneLayout:
        """A random scene drawn from :attr:`random` with the scene's sizes."""
        return draw_layout(self.random, self.layout(), seed)


def build_layout(spec: LayoutSpec, objects: Sequence[SceneObject]) -> SceneLayout:
    """The :class:`SceneLayout` of a fixed layout with the scene's sizes.

    Raises
    ------
    InvalidInputError
        From :class:`SceneLayout`'s checks (overlapping objects or spots).
    """
    size = {o.name: o for o in objects}
    xy = {name: np.array(position) for name, position in spec.positions}
    bottle, cup, bowl = size["bottle"], size["cup"], size["bowl"]
    return SceneLayout(
        bottle=Bottle(
            xy["bottle"],
            radius=bottle.radius,
            height=bottle.height,
            liquid=cast(float, bottle.liquid),
        ),
        cup=Container(xy["cup"], radius=cup.radius, height=cup.height),
        bowl=Container(xy["bowl"], radius=bowl.radius, height=bowl.height),
        free_spots=tuple(np.array(s) for s in spec.free_spots),
    )


# --- reading ----------------------------------------------------------------------------------


def load_task(path_or_name: str | Path) -> TaskDefinition:
    """Read a task definition: a shipped one by name (``"pour"``) or a TOML file.

    Parameters
    ----------
    path_or_name : str or pathlib.Path
        A name of :data:`SHIPPED_TASKS`, or the path of a ``.toml`` file.

    Returns
    -------
    TaskDefinition

    Raises
    ------
    InvalidInputError
        If the file cannot be read or is not a valid definition: ``FILE: KEY: what was
        expected``.
    """
    if isinstance(path_or_name, str) and path_or_name in SHIPPED_TASKS:
        shipped = resources.files("lfdassist.tasks") / "data" / f"{path_or_name}.toml"
        return parse_task(shipped.read_text(encoding="utf-8"), str(shipped))
    path = Path(path_or_name)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        shipped_names = ", ".join(SHIPPED_TASKS)
        raise InvalidInputError(
            f"{path}: cannot read the task definition ({exc.__class__.__name__}: "
            f"{getattr(exc, 'strerror', None) or exc}); shipped tasks: {shipped_names}"
        ) from None
    return parse_task(text, str(path))


def parse_task(text: str, source: str = "<task>") -> TaskDefinition:
    """Read a task definition from TOML text.

    Parameters
    ----------
    text : str
        The file's contents.
    source : str, optional
        The file's name, for the messages.

    Returns
    -------
    TaskDefinition

    Raises
    ------
    InvalidInputError
        ``SOURCE: KEY: what was expected``.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError(f"{source}: not valid TOML: {exc}") from None
    return _Reader(source).task(data)


class _Reader:
    """Typed reads of the TOML tables, each error naming the file and the key."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, expected: str) -> InvalidInputError:
        return InvalidInputError(f"{self.source}: {key}: {expected}")

    def table(self, value: Any, key: str, allowed: set[str] | None = None) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a table, got {_kind(value)}")
        if allowed is not None:
            unknown = sorted(set(value) - allowed)
            if unknown:
                raise self.fail(
                    f"{key}.{unknown[0]}" if key else unknown[0],
                    f"unknown key; expected one of {', '.join(sorted(allowed))}",
                )
        return value

    def required(self, table: Mapping[str, Any], name: str, key: str, what: str) -> Any:
        if name not in table:
            raise self.fail(_join(key, name), f"expected {what}, missing")
        return table[name]

    def string(self, value: Any, key: str, choices: Sequence[str] | None = None) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(key, f"expected a non-empty string, got {_kind(value)}")
        if choices is not None and value not in choices:
            raise self.fail(key, f"expected one of {', '.join(choices)}, got {value!r}")
        return value

    def number(self, value: Any, key: str, low: float = -math.inf, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(key, f"expected a number, got {_kind(value)}")
        x = float(value)
        if not math.isfinite(x):
            raise self.fail(key, f"expected a finite number, got {x}")
        if positive and not x > 0:
            raise self.fail(key, f"expected a number > 0, got {x}")
        if x < low:
            raise self.fail(key, f"expected a number >= {low:g}, got {x}")
        return x

    def integer(self, value: Any, key: str, low: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise self.fail(key, f"expected an integer >= {low}, got {value!r}")
        return value

    def pair(self, value: Any, key: str, ordered: bool = False) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(key, f"expected two numbers [a, b], got {_kind(value)}")
        a, b = (self.number(v, f"{key}[{i}]") for i, v in enumerate(value))
        if ordered and not a < b:
            raise self.fail(key, f"expected [low, high] with low < high, got [{a}, {b}]")
        return a, b

    def strings(self, value: Any, key: str) -> tuple[str, ...]:
        if not isinstance(value, list):
            raise self.fail(key, f"expected a list of strings, got {_kind(value)}")
        return tuple(self.string(v, f"{key}[{i}]") for i, v in enumerate(value))

    # --- the sections -------------------------------------------------------------------------

    def task(self, data: dict[str, Any]) -> TaskDefinition:
        self.table(data, "", _TOP_KEYS)
        version = self.required(data, "format", "", f"the format version ({FORMAT})")
        if version != FORMAT:
            raise self.fail("format", f"expected {FORMAT}, got {version!r}")
        name = self.string(self.required(data, "name", "", "the task's name"), "name")
        description = data.get("description", "")
        if not isinstance(description, str):
            raise self.fail("description", f"expected a string, got {_kind(description)}")
        spill_limit = self.number(data.get("spill_limit", 0.0), "spill_limit", low=0.0)
        objects = self.scene(self.required(data, "scene", "", "the scene's objects"))
        layouts = self.layouts(self.required(data, "layouts", "", "at least one layout"), objects)
        random = self.random(self.required(data, "random_layout", "", "the random layout's ranges"))
        subtasks = self.subtasks(
            self.required(data, "subtasks", "", "the ordered subtasks"), objects, layouts
        )
        return TaskDefinition(
            name, description, objects, layouts, random, subtasks, spill_limit, self.source
        )

    def scene(self, value: Any) -> tuple[SceneObject, ...]:
        scene = self.table(value, "scene")
        objects = []
        for name, entry in scene.items():
            key = f"scene.{name}"
            allowed = {"kind", "radius", "height", "roles"}
            kind = self.string(
                self.required(self.table(entry, key), "kind", key, "the object's kind"),
                f"{key}.kind",
                OBJECT_KINDS,
            )
            if kind == "bottle":
                allowed.add("liquid")
            self.table(entry, key, allowed)
            radius = self.number(
                self.required(entry, "radius", key, "its radius, m"), f"{key}.radius", positive=True
            )
            height = self.number(
                self.required(entry, "height", key, "its height, m"), f"{key}.height", positive=True
            )
            liquid = None
            if kind == "bottle":
                liquid = self.number(
                    self.required(entry, "liquid", key, "its liquid, ml"),
                    f"{key}.liquid",
                    positive=True,
                )
            roles = self.strings(entry.get("roles", []), f"{key}.roles")
            if len(set(roles)) != len(roles):
                raise self.fail(f"{key}.roles", f"expected distinct roles, got {list(roles)}")
            if SPOTS in roles:
                raise self.fail(f"{key}.roles", f"{SPOTS!r} is reserved for the layout's spots")
            objects.append(SceneObject(name, kind, radius, height, liquid, roles))
        names = {o.name: o.kind for o in objects}
        if names != WORLD_OBJECTS:
            want = ", ".join(f"{n} ({k})" for n, k in WORLD_OBJECTS.items())
            got = ", ".join(f"{n} ({k})" for n, k in names.items()) or "none"
            raise self.fail(
                "scene",
                f"expected the objects the simulation worlds model, {want}; got {got}",
            )
        taken = set(names)
        for obj in objects:
            clash = taken.intersection(obj.roles)
            if clash:
                raise self.fail(
                    f"scene.{obj.name}.roles",
                    f"role {sorted(clash)[0]!r} is an object's name; expected a distinct name",
                )
        return tuple(objects)

    def layouts(self, value: Any, objects: tuple[SceneObject, ...]) -> tuple[LayoutSpec, ...]:
        layouts = self.table(value, "layouts")
        if not layouts:
            raise self.fail("layouts", "expected at least one layout")
        names = [o.name for o in objects]
        specs = []
        for lname, entry in layouts.items():
            key = f"layouts.{lname}"
            self.table(entry, key, {*names, "free_spots"})
            positions = []
            for name in names:
                xy = self.pair(
                    self.required(entry, name, key, f"the {name}'s position [x, y], m"),
                    f"{key}.{name}",
                )
                self.within_reach(xy, f"{key}.{name}")
                positions.append((name, xy))
            spots_value = self.required(entry, "free_spots", key, "two or more free spots")
            if not isinstance(spots_value, list) or len(spots_value) < 2:
                raise self.fail(
                    f"{key}.free_spots",
                    f"expected two or more [x, y] spots, got {_kind(spots_value)}",
                )
            spots = []
            for i, s in enumerate(spots_value):
                xy = self.pair(s, f"{key}.free_spots[{i}]")
                self.within_reach(xy, f"{key}.free_spots[{i}]")
                spots.append(xy)
            spec = LayoutSpec(lname, tuple(positions), tuple(spots))
            try:
                build_layout(spec, objects)
            except InvalidInputError as exc:
                raise self.fail(key, str(exc)) from None
            specs.append(spec)
        return tuple(specs)

    def within_reach(self, xy: tuple[float, float], key: str) -> None:
        distance = math.hypot(*xy)
        if distance > REACH:
            raise self.fail(
                key,
                f"expected a place within the arm's reach ({REACH:g} m from the base axis), "
                f"got ({xy[0]:g}, {xy[1]:g}) at {distance:.3g} m",
            )

    def random(self, value: Any) -> RandomLayoutRanges:
        key = "random_layout"
        entry = self.table(value, key, _RANDOM_KEYS)

        def get(name: str, what: str) -> Any:
            return self.required(entry, name, key, what)

        radius = self.pair(get("radius", "[low, high] distance, m"), f"{key}.radius", True)
        if radius[0] <= 0:
            raise self.fail(f"{key}.radius", f"expected distances > 0, got {list(radius)}")
        if radius[1] > REACH:
            raise self.fail(
                f"{key}.radius",
                f"expected distances within the arm's reach ({REACH:g} m), got {radius[1]:g}",
            )
        return RandomLayoutRanges(
            radius=radius,
            angle=self.pair(get("angle", "[low, high] azimuth, rad"), f"{key}.angle", True),
            separation=self.number(
                get("separation", "a distance, m"), f"{key}.separation", low=0.0
            ),
            between_offset=self.number(
                get("between_offset", "a distance, m"), f"{key}.between_offset", low=0.0
            ),
            spot_angle=self.pair(
                get("spot_angle", "[low, high] azimuth, rad"), f"{key}.spot_angle", True
            ),
            spot_draws=self.integer(get("spot_draws", "a count"), f"{key}.spot_draws", 2),
            spot_clearance=self.number(
                get("spot_clearance", "a distance, m"), f"{key}.spot_clearance", low=0.0
            ),
            yaw=self.pair(get("yaw", "[low, high] rotation, rad"), f"{key}.yaw", True),
            attempts=self.integer(get("attempts", "a count"), f"{key}.attempts", 1),
        )

    def subtasks(
        self, value: Any, objects: tuple[SceneObject, ...], layouts: tuple[LayoutSpec, ...]
    ) -> tuple[Subtask, ...]:
        if not isinstance(value, list) or not value:
            raise self.fail("subtasks", "expected one or more [[subtasks]]")
        if len(value) > MAX_SUBTASKS:
            raise self.fail(
                "subtasks",
                f"expected at most {MAX_SUBTASKS} subtasks (the task's compiled state holds "
                f"{MAX_SUBTASKS}), got {len(value)}",
            )
        roles: dict[str, list[str]] = {}
        for obj in objects:
            for role in (obj.name, *obj.roles):
                roles.setdefault(role, []).append(obj.name)
        spot_names = ["bottle_spot"] + [
            f"free_spot_{k + 1}" for k in range(min(len(spec.free_spots) for spec in layouts))
        ]
        subtasks: list[Subtask] = []
        for index, entry in enumerate(value):
            key = f"subtasks[{index}]"
            entry = self.table(entry, key, _SUBTASK_KEYS)
            name = self.string(
                self.required(entry, "name", key, "the subtask's name"), f"{key}.name"
            )
            if any(s.name == name for s in subtasks):
                raise self.fail(f"{key}.name", f"expected a name not used before, got {name!r}")
            entries = self.strings(
                self.required(entry, "candidates", key, "its candidate roles"), f"{key}.candidates"
            )
            if not entries:
                raise self.fail(f"{key}.candidates", "expected at least one role")
            candidates: list[str] = []
            spots = False
            for i, role in enumerate(entries):
                if role == SPOTS:
                    spots = True
                    continue
                if role not in roles:
                    known = ", ".join([*roles, SPOTS])
                    raise self.fail(
                        f"{key}.candidates[{i}]", f"unknown role {role!r}; expected one of {known}"
                    )
                candidates += [n for n in roles[role] if n not in candidates]
            goal = self.string(
                self.required(entry, "goal", key, "the name of the intended goal"), f"{key}.goal"
            )
            allowed = candidates + (spot_names if spots else [])
            if goal not in allowed:
                raise self.fail(
                    f"{key}.goal",
                    f"expected one of its candidates ({', '.join(allowed)}), got {goal!r}",
                )
            success = self.string(
                self.required(entry, "success", key, "its success condition"),
                f"{key}.success",
                CONDITIONS,
            )
            if goal != _SUCCESS_GOAL[success]:
                raise self.fail(
                    f"{key}.goal",
                    f"expected {_SUCCESS_GOAL[success]!r}: the {success!r} condition checks it, "
                    f"got {goal!r}",
                )
            failures = self.strings(entry.get("failures", []), f"{key}.failures")
            for i, failure in enumerate(failures):
                self.string(failure, f"{key}.failures[{i}]", FAILURES)
                if failure == "lost" and success != "poured_into":
                    raise self.fail(
                        f"{key}.failures[{i}]",
                        "expected 'lost' only with the 'poured_into' condition",
                    )
            if len(set(failures)) != len(failures):
                raise self.fail(f"{key}.failures", f"expected distinct names, got {list(failures)}")
            vias = entry.get("via", [])
            if not isinstance(vias, list):
                raise self.fail(f"{key}.via", f"expected [[{key}.via]] tables, got {_kind(vias)}")
            plan = [
                self.step(v, f"{key}.via[{i}]", STEP_POSES, via=True) for i, v in enumerate(vias)
            ]
            goal_entry = {k: v for k, v in entry.items() if k in _GOAL_KEYS}
            plan.append(self.step(goal_entry, key, GOAL_POSES, via=False))
            kinds = {o.name: o.kind for o in objects}
            grasped = any(s.success == "grasped" for s in subtasks)
            for j, step in enumerate(plan):
                where = f"{key}.via[{j}]" if j < len(plan) - 1 else key
                if step.pose in CONTAINER_POSES:
                    other = [n for n in candidates if kinds[n] != "container"]
                    if spots or other:
                        raise self.fail(
                            f"{where}.pose",
                            f"the {step.pose!r} pose needs containers as the candidates, got "
                            f"{(other or ['spots'])[0]!r}",
                        )
                if (step.pose in HELD_POSES or step.upright) and not grasped:
                    raise self.fail(
                        f"{where}.pose",
                        f"the {step.pose!r} step holds the bottle: expected a subtask with the "
                        "'grasped' condition before it",
                    )
            subtasks.append(
                Subtask(index, name, goal, tuple(candidates), spots, success, failures, tuple(plan))
            )
        pours = [s for s in subtasks if s.success == "poured_into"]
        if len(pours) > 1:
            raise self.fail(
                f"subtasks[{pours[1].index}].success",
                "expected one 'poured_into' subtask at most (the bottle holds one pour)",
            )
        return tuple(subtasks)

    def step(self, value: Any, key: str, poses: Sequence[str], via: bool) -> PlanStep:
        allowed = _STEP_KEYS | {"height", "back", "up", "lift"}
        if not via:
            allowed -= {"upright", "keep"}
        entry = self.table(value, key, allowed)
        pose = self.string(
            self.required(entry, "pose", key, "the hand pose" + ("" if via else " at the goal")),
            f"{key}.pose",
            poses,
        )
        params = _POSE_PARAMS.get(pose, set())
        for extra in ("height", "back", "up", "lift"):
            if extra in entry and extra not in params:
                raise self.fail(
                    f"{key}.{extra}",
                    f"the {pose!r} pose takes {', '.join(sorted(params)) or 'no parameters'}",
                )
        if pose == "lift" and "height" not in entry:
            raise self.fail(f"{key}.height", "expected the height of the lift, m, missing")
        grip = entry.get("grip")
        if grip is not None:
            grip = self.string(grip, f"{key}.grip", GRIPS)
        angle = entry.get("angle_tolerance")
        if angle == "any":
            angle = math.pi
        elif angle is not None:
            angle = self.number(angle, f"{key}.angle_tolerance", low=0.0)
        position = entry.get("position_tolerance")
        if position is not None:
            position = self.number(position, f"{key}.position_tolerance", positive=True)
        upright = entry.get("upright", False)
        if not isinstance(upright, bool):
            raise self.fail(f"{key}.upright", f"expected true or false, got {_kind(upright)}")
        keep = entry.get("keep")
        if keep is not None and keep != "position":
            raise self.fail(f"{key}.keep", f"expected 'position', got {keep!r}")

        def param(name: str, low: float = 0.0) -> float | None:
            return None if name not in entry else self.number(entry[name], f"{key}.{name}", low)

        return PlanStep(
            pose,
            cast(Grip | None, grip),
            position,
            angle,
            upright,
            keep == "position",
            param("height"),
            param("back", -math.inf),
            param("up", -math.inf),
            param("lift"),
        )


def _join(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


def _kind(value: Any) -> str:
    """A short description of a TOML value for a message."""
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    return repr(value)
