"""Candidate goals in JSON.

The file holds one object::

    {"goals": [{"name": "bottle", "position": [x, y, z], "orientation": [qx, qy, qz, qw]},
               ...]}

Positions are in m, base frame, with 2 or 3 coordinates (the same for every goal).
``orientation`` is optional per goal (a scalar-last quaternion; needs a 3-D position).
Names are non-empty and unique. Errors name the file and the key path, e.g.
``goals.json: key 'goals[1].position': expected a list of 2 or 3 numbers, got "abc"``.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lfdassist._atomic import write_text_atomic
from lfdassist.errors import DataFileError, InvalidInputError, OutputFileError
from lfdassist.goals import Goal
from lfdassist.spatial import Pose

__all__ = ["goals_from_dict", "goals_to_dict", "read_goals", "write_goals"]

_SHAPE = '{"goals": [{"name": ..., "position": [x, y, z], "orientation": [qx, qy, qz, qw]}]}'
_SHOW_CHARS = 60
_ZERO_NORM = 1e-9


def _show(value: object) -> str:
    """Return a short JSON-like representation of ``value`` for messages."""
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= _SHOW_CHARS else text[: _SHOW_CHARS - 3] + "..."


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _numbers(value: object, key: str, sizes: tuple[int, ...], what: str, src: str) -> list[float]:
    """Parse a list of finite numbers of one of ``sizes`` lengths."""
    if (
        not isinstance(value, list)
        or len(value) not in sizes
        or not all(_is_number(item) for item in value)
    ):
        raise DataFileError(f"{src}: key '{key}': expected {what}, got {_show(value)}")
    for j, item in enumerate(value):
        if not math.isfinite(item):
            raise DataFileError(
                f"{src}: key '{key}[{j}]': expected a finite number, got {_show(item)}"
            )
    return [float(item) for item in value]


def goals_from_dict(data: Any, source: str = "<memory>") -> list[Goal]:
    """Build goals from decoded JSON (see the module docstring for the layout).

    Keys other than ``goals``, ``name``, ``position`` and ``orientation`` are ignored;
    ``"orientation": null`` is the same as no orientation.

    Parameters
    ----------
    data : object
        The decoded JSON document.
    source : str, optional
        Name of the file, used in error messages.

    Returns
    -------
    list of Goal
        In file order; positions in m, orientations as unit quaternions ``(qx, qy, qz, qw)``.

    Raises
    ------
    DataFileError
        ``<source>: key '<path>': expected ..., got ...`` for the first bad key.
    """
    if not isinstance(data, dict):
        raise DataFileError(f"{source}: expected a JSON object {_SHAPE}, got {_show(data)}")
    if "goals" not in data:
        raise DataFileError(f"{source}: missing key 'goals'; expected {_SHAPE}")
    entries = data["goals"]
    if not isinstance(entries, list):
        raise DataFileError(
            f"{source}: key 'goals': expected a list of goals, got {_show(entries)}"
        )
    if not entries:
        raise DataFileError(f"{source}: key 'goals': expected at least one goal, got []")
    goals: list[Goal] = []
    first_of: dict[str, int] = {}
    for i, entry in enumerate(entries):
        key = f"goals[{i}]"
        if not isinstance(entry, dict):
            raise DataFileError(
                f"{source}: key '{key}': expected an object with 'name' and 'position', "
                f"got {_show(entry)}"
            )
        for required in ("name", "position"):
            if required not in entry:
                raise DataFileError(
                    f"{source}: missing key '{key}.{required}'; expected an object with "
                    "'name' and 'position'"
                )
        name = entry["name"]
        if not isinstance(name, str) or not name.strip():
            raise DataFileError(
                f"{source}: key '{key}.name': expected a non-empty string, got {_show(name)}"
            )
        if name in first_of:
            raise DataFileError(
                f"{source}: key '{key}.name': duplicate name {_show(name)} (also "
                f"goals[{first_of[name]}]); expected unique names"
            )
        first_of[name] = i
        position = _numbers(
            entry["position"], f"{key}.position", (2, 3), "a list of 2 or 3 numbers", source
        )
        if goals and len(position) != goals[0].pose.dim:
            raise DataFileError(
                f"{source}: key '{key}.position': expected {goals[0].pose.dim} numbers like "
                f"'goals[0].position' (all goals have the same dimension), got {len(position)}"
            )
        orientation = entry.get("orientation")
        quat = None
        if orientation is not None:
            okey = f"{key}.orientation"
            quat = _numbers(orientation, okey, (4,), "a list of 4 numbers [qx, qy, qz, qw]", source)
            if len(position) != 3:
                raise DataFileError(
                    f"{source}: key '{okey}': needs a 3-D position; '{key}.position' has "
                    f"{len(position)} numbers"
                )
            if math.hypot(*quat) < _ZERO_NORM:
                raise DataFileError(
                    f"{source}: key '{okey}': has zero norm; expected a unit quaternion "
                    "[qx, qy, qz, qw]"
                )
        try:
            pose = Pose(np.array(position), None if quat is None else np.array(quat))
            goals.append(Goal(name, pose))
        except InvalidInputError as exc:
            raise DataFileError(f"{source}: key '{key}': {exc}") from exc
    return goals


def goals_to_dict(goals: Sequence[Goal]) -> dict[str, list[dict[str, Any]]]:
    """Lay out goals as the JSON document that :func:`goals_from_dict` reads.

    Parameters
    ----------
    goals : sequence of Goal
        At least one goal; unique non-empty names; positions of one dimension.

    Returns
    -------
    dict
        ``{"goals": [{"name": ..., "position": [...], "orientation": [...]?}, ...]}``.

    Raises
    ------
    InvalidInputError
        If the goals could not be read back (none, a repeated or empty name, mixed
        dimensions, or an item that is not a Goal).
    """
    if not goals:
        raise InvalidInputError("goals: expected at least one goal")
    entries: list[dict[str, Any]] = []
    names: set[str] = set()
    for i, goal in enumerate(goals):
        if not isinstance(goal, Goal):
            raise InvalidInputError(f"goals[{i}]: expected a Goal, got {goal!r}")
        if not isinstance(goal.name, str) or not goal.name.strip() or goal.name in names:
            raise InvalidInputError(
                f"goals[{i}].name: expected a non-empty unique string, got {goal.name!r}"
            )
        names.add(goal.name)
        if goal.pose.dim != goals[0].pose.dim or goal.pose.dim not in (2, 3):
            raise InvalidInputError(
                f"goals[{i}].position: expected {goals[0].pose.dim} coordinates like goals[0] "
                f"(2 or 3), got {goal.pose.dim}"
            )
        entry: dict[str, Any] = {"name": goal.name, "position": goal.pose.position.tolist()}
        if goal.pose.orientation is not None:
            entry["orientation"] = goal.pose.orientation.tolist()
        entries.append(entry)
    return {"goals": entries}


def read_goals(path: str | os.PathLike[str]) -> list[Goal]:
    """Read candidate goals from a JSON file (see the module docstring for the layout).

    Parameters
    ----------
    path : str or os.PathLike
        The JSON file.

    Returns
    -------
    list of Goal
        In file order.

    Raises
    ------
    DataFileError
        One line naming the file and the key (or the line and column of invalid JSON).
    """
    src = str(path)
    file = Path(path)
    if not file.exists():
        raise DataFileError(f"{src}: file not found; expected a goals file {_SHAPE}")
    try:
        text = file.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataFileError(
            f"{src}: cannot read: not UTF-8 text (byte {exc.start}); expected JSON"
        ) from exc
    except OSError as exc:
        raise DataFileError(f"{src}: cannot read ({exc.strerror}); expected JSON") from exc
    if not text.strip():
        raise DataFileError(f"{src}: file is empty; expected {_SHAPE}")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DataFileError(
            f"{src}: invalid JSON at line {exc.lineno}, column {exc.colno} ({exc.msg}); "
            f"expected {_SHAPE}"
        ) from exc
    return goals_from_dict(data, source=src)


def write_goals(goals: Sequence[Goal], path: str | os.PathLike[str]) -> None:
    """Write goals atomically as JSON that :func:`read_goals` reads back.

    Numbers are written with full precision: positions read back exactly, orientations to
    the last bit of re-normalisation.

    Parameters
    ----------
    goals : sequence of Goal
        The goals (see :func:`goals_to_dict`).
    path : str or os.PathLike
        The JSON file; missing directories are created.

    Raises
    ------
    InvalidInputError
        If the goals could not be read back (see :func:`goals_to_dict`).
    DataFileError
        If the file cannot be written.
    """
    text = json.dumps(goals_to_dict(goals), indent=2) + "\n"
    try:
        write_text_atomic(path, text)
    except OutputFileError:
        raise
    except OSError as exc:
        raise DataFileError(f"{path}: cannot write ({exc.strerror or exc})") from exc
