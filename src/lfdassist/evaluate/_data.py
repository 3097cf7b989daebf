"""Labelled movements and evaluation sets, in memory and on disk.

A **movement** is one stretch of a log with one true goal: the recorded poses and the
user's twist (a :class:`~lfdassist.io.Trajectory`), the candidate goals, the name of the
true goal, and, for methods that need one, the skill.

A **log** is a trajectory table (CSV or Parquet, the columns of :mod:`lfdassist.io`) with
the user's twist ``vx, vy[, vz][, wx, wy, wz]``. Its true goal is given per log, or per row
in a column ``intended`` (else ``goal``): then each run of consecutive rows with the same
label is one movement, replayed from its own first row.

An **evaluation set** is a folder with ``set.json``::

    {"format": "lfdassist.evaluation-set", "version": 1,
     "name": "sim-demo-like-pose", "description": "...",
     "scale": {"linear": 0.2, "angular": 0.4},
     "movements": [{"name": "u0-t0-reach", "log": "logs/u0-t0-reach.parquet",
                    "goals": "goals/reach.json", "skill": "skills/reach.json",
                    "intended": "bottle", "tags": {"subtask": "reach"}}, ...]}

with paths relative to the folder; ``skill``, ``intended`` (then the log's column is used),
``tags``, ``description`` and ``scale`` (default 0.2 m/s, 0.4 rad/s) are optional.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfdassist.command import CommandScale
from lfdassist.dmp import Skill
from lfdassist.errors import DataFileError, InvalidInputError, LfdassistError
from lfdassist.goals import Goal
from lfdassist.io import (
    Trajectory,
    goals_to_dict,
    read_goals,
    read_table,
    read_trajectory,
    trajectory_to_frame,
    write_table,
    write_text_atomic,
)

__all__ = [
    "LABEL_COLUMNS",
    "SET_FILE",
    "SET_FORMAT",
    "EvalSet",
    "Movement",
    "Tag",
    "check_movement",
    "movements_from_log",
    "read_set",
    "slice_trajectory",
    "write_set",
]

SET_FILE = "set.json"
"""The manifest of an evaluation set folder."""

SET_FORMAT = "lfdassist.evaluation-set"
"""The ``format`` key of a manifest; its ``version`` is 1."""

LABEL_COLUMNS = ("intended", "goal")
"""Columns that label the true goal per row, in order of preference."""

Tag = str | int | float | bool
"""A movement's tag value."""


@dataclass(frozen=True, eq=False)
class Movement:
    """One labelled movement.

    Parameters
    ----------
    name : str
        Unique within its set.
    log : Trajectory
        Times (s), poses and the user's twist (``log.twist``, required).
    goals : sequence of Goal
        The candidates.
    intended : str
        Name of the true goal, one of ``goals``.
    skill : Skill, optional
        For methods that need one (``dmp``); the other methods aim at its goal at each
        object when it is given.
    tags : mapping, optional
        Labels for grouping (population, subtask, shape, ...).
    source : str, optional
        Where the movement came from, for messages (file and rows).
    """

    name: str
    log: Trajectory
    goals: tuple[Goal, ...]
    intended: str
    skill: Skill | None = None
    tags: Mapping[str, Tag] = field(default_factory=dict)
    source: str = "<memory>"

    def __post_init__(self) -> None:
        object.__setattr__(self, "goals", tuple(self.goals))
        object.__setattr__(self, "tags", dict(self.tags))

    @property
    def true_index(self) -> int:
        """Index of the true goal among ``goals``."""
        return [g.name for g in self.goals].index(self.intended)


@dataclass(frozen=True, eq=False)
class EvalSet:
    """A named collection of labelled movements.

    Parameters
    ----------
    name : str
    movements : sequence of Movement
    scale : CommandScale, optional
        Twist at full deflection: the replay turns the logged twist into commands with it.
    description : str, optional
    """

    name: str
    movements: tuple[Movement, ...]
    scale: CommandScale = field(default_factory=CommandScale)
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "movements", tuple(self.movements))
        if not self.movements:
            raise InvalidInputError(f"evaluation set {self.name!r}: has no movements")
        seen: set[str] = set()
        for m in self.movements:
            if m.name in seen:
                raise InvalidInputError(
                    f"evaluation set {self.name!r}: movement name {m.name!r} appears twice"
                )
            seen.add(m.name)


def check_movement(
    movement: Movement, goals_source: str = "goals", skill_source: str = "skill"
) -> None:
    """Refuse a movement whose log, goals, label and skill do not fit together.

    Parameters
    ----------
    movement : Movement
    goals_source, skill_source : str, optional
        Names of the goals and skill files, for messages.

    Raises
    ------
    DataFileError
        One line naming the file (and row or key) and what was expected.
    """
    log, src = movement.log, movement.source
    if log.twist is None:
        raise DataFileError(
            f"{src}: missing user twist columns; expected vx, vy[, vz] (and wx, wy, wz with "
            "quaternion columns): the evaluation steps each predictor on the user's twist"
        )
    names = [g.name for g in movement.goals]
    if not names:
        raise DataFileError(f"{goals_source}: expected at least one goal")
    for g in movement.goals:
        if g.pose.dim != log.dim:
            raise DataFileError(
                f"{goals_source}: goal {g.name!r} is {g.pose.dim}-D, but {src} is {log.dim}-D; "
                "expected goals of the log's dimension"
            )
        if g.pose.has_orientation and not log.has_orientation:
            raise DataFileError(
                f"{goals_source}: goal {g.name!r} has an orientation, but {src} has no "
                "quaternion columns; expected position-only goals for a position-only log"
            )
    if movement.intended not in names:
        raise DataFileError(
            f"{src}: goal {movement.intended!r} is not among the goals of {goals_source} "
            f"({', '.join(names)})"
        )
    skill = movement.skill
    if skill is not None:
        if skill.dmp.dim != log.dim:
            raise DataFileError(
                f"{skill_source}: the skill is {skill.dmp.dim}-D, but {src} is {log.dim}-D"
            )
        if skill.has_orientation != log.has_orientation:
            have = "has" if skill.has_orientation else "has no"
            log_have = "has" if log.has_orientation else "has no"
            raise DataFileError(
                f"{skill_source}: the skill {have} orientation, but {src} {log_have} "
                "quaternion columns; expected a skill of the log's kind"
            )


def slice_trajectory(log: Trajectory, start: int, stop: int, source: str) -> Trajectory:
    """Rows ``start:stop`` of a trajectory (times kept as recorded).

    Parameters
    ----------
    log : Trajectory
    start, stop : int
        Row range, ``stop - start >= 2``.
    source : str
        The slice's ``source``.

    Returns
    -------
    Trajectory
    """
    cut = slice(start, stop)

    def part(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else a[cut]

    return Trajectory(
        log.t[cut],
        log.position[cut],
        part(log.orientation),
        part(log.twist),
        part(log.gripper),
        log.target,
        source=source,
    )


def _labels(path: Path, n_rows: int) -> np.ndarray | None:
    """The per-row labels of a log (:data:`LABEL_COLUMNS`), or None without such a column."""
    table = read_table(path)
    column = next((c for c in LABEL_COLUMNS if c in table.columns), None)
    if column is None:
        return None
    values = table[column].to_numpy()
    labels = np.empty(n_rows, dtype=object)
    for i, value in enumerate(values):
        text = "" if value is None or (isinstance(value, float) and np.isnan(value)) else value
        if not isinstance(text, str) or not text.strip():
            raise DataFileError(
                f"{path}: row {i + 1}: column '{column}' is {value!r}; expected a goal name"
            )
        labels[i] = text.strip()
    return labels


def movements_from_log(
    path: str | os.PathLike[str],
    goals: str | os.PathLike[str] | Sequence[Goal],
    skill: str | os.PathLike[str] | Skill | None = None,
    intended: str | None = None,
    name: str | None = None,
    tags: Mapping[str, Tag] | None = None,
) -> list[Movement]:
    """Read the labelled movements of one log.

    Parameters
    ----------
    path : path-like
        The log table.
    goals : path-like or sequence of Goal
        The candidates (a goals file or the goals).
    skill : path-like or Skill, optional
    intended : str, optional
        The true goal of the whole log; default: the log's ``intended`` (else ``goal``)
        column, each run of equal labels one movement.
    name : str, optional
        Name of the movement (default the file's stem); several get ``-1``, ``-2``, ...
    tags : mapping, optional

    Returns
    -------
    list of Movement
        Checked with :func:`check_movement`.

    Raises
    ------
    DataFileError
        For a missing twist, an unknown goal label (naming the row), mismatching goals or
        skill files, or a label run of fewer than 2 rows.
    """
    file = Path(path)
    goals_source = "goals" if not isinstance(goals, str | os.PathLike) else str(goals)
    candidates = tuple(read_goals(goals) if isinstance(goals, str | os.PathLike) else goals)
    skill_source = str(skill) if isinstance(skill, str | os.PathLike) else "skill"
    loaded = Skill.load(skill) if isinstance(skill, str | os.PathLike) else skill
    log = read_trajectory(file)
    base = name or file.stem
    spans: list[tuple[int, int, str]]
    if intended is not None:
        spans = [(0, len(log), intended)]
    else:
        labels = _labels(file, len(log))
        if labels is None:
            raise DataFileError(
                f"{file}: no true goal: expected a column {' or '.join(LABEL_COLUMNS)} "
                "with a goal name per row, or the goal given for the whole log"
            )
        known = {g.name for g in candidates}
        for i, label in enumerate(labels):
            if label not in known:
                raise DataFileError(
                    f"{file}: row {i + 1}: goal {label!r} is not among the goals of "
                    f"{goals_source} ({', '.join(g.name for g in candidates)})"
                )
        edges = [0, *(np.flatnonzero(labels[1:] != labels[:-1]) + 1).tolist(), len(log)]
        spans = [(a, b, str(labels[a])) for a, b in itertools.pairwise(edges)]
    movements = []
    for k, (a, b, label) in enumerate(spans, start=1):
        if b - a < 2:
            raise DataFileError(
                f"{file}: rows {a + 1}-{b}: goal {label!r} labels fewer than 2 rows; "
                "expected each movement to have at least 2 rows"
            )
        where = str(file) if len(spans) == 1 else f"{file} rows {a + 1}-{b}"
        try:
            part = log if len(spans) == 1 else slice_trajectory(log, a, b, where)
        except InvalidInputError as exc:
            raise DataFileError(str(exc)) from exc
        movement = Movement(
            base if len(spans) == 1 else f"{base}-{k}",
            part,
            candidates,
            label,
            loaded,
            tags or {},
            where,
        )
        check_movement(movement, goals_source, skill_source)
        movements.append(movement)
    return movements


def _key(data: Mapping[str, Any], key: str, kind: type, src: str, where: str) -> Any:
    if key not in data:
        raise DataFileError(f"{src}: missing key '{where}{key}'")
    value = data[key]
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise DataFileError(f"{src}: key '{where}{key}': expected a {kind.__name__}, got {value!r}")
    return value


def read_set(folder: str | os.PathLike[str]) -> EvalSet:
    """Read an evaluation set folder (its ``set.json``; see the module docstring).

    Parameters
    ----------
    folder : path-like

    Returns
    -------
    EvalSet

    Raises
    ------
    DataFileError
        Naming the manifest and key, or the log, goals or skill file at fault.
    """
    base = Path(folder)
    manifest = base / SET_FILE
    src = str(manifest)
    try:
        data = json.loads(manifest.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise DataFileError(f"{src}: file not found; expected an evaluation set folder") from exc
    except json.JSONDecodeError as exc:
        raise DataFileError(f"{src}: line {exc.lineno}: invalid JSON ({exc.msg})") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{src}: cannot read ({exc})") from exc
    if not isinstance(data, dict):
        raise DataFileError(f"{src}: expected a JSON object")
    if data.get("format") != SET_FORMAT:
        raise DataFileError(
            f"{src}: key 'format': expected {SET_FORMAT!r}, got {data.get('format')!r}"
        )
    if data.get("version") != 1:
        raise DataFileError(
            f"{src}: key 'version': this lfdassist reads 1, got {data.get('version')!r}"
        )
    name = _key(data, "name", str, src, "")
    scale_data = data.get("scale", {})
    try:
        scale = CommandScale(
            float(scale_data.get("linear", 0.2)), float(scale_data.get("angular", 0.4))
        )
    except (AttributeError, TypeError, ValueError, LfdassistError) as exc:
        raise DataFileError(
            f"{src}: key 'scale': expected {{'linear': m/s, 'angular': rad/s}}: {exc}"
        ) from exc
    entries = _key(data, "movements", list, src, "")
    movements: list[Movement] = []
    for i, entry in enumerate(entries):
        where = f"movements[{i}]."
        if not isinstance(entry, dict):
            raise DataFileError(f"{src}: key 'movements[{i}]': expected an object")
        log = base / _key(entry, "log", str, src, where)
        goals = base / _key(entry, "goals", str, src, where)
        skill = None
        if entry.get("skill") is not None:
            skill = base / _key(entry, "skill", str, src, where)
        intended = None
        if entry.get("intended") is not None:
            intended = _key(entry, "intended", str, src, where)
        movement_name = None
        if entry.get("name") is not None:
            movement_name = _key(entry, "name", str, src, where)
        tags = entry.get("tags", {})
        if not isinstance(tags, dict):
            raise DataFileError(f"{src}: key '{where}tags': expected an object")
        movements.extend(movements_from_log(log, goals, skill, intended, movement_name, tags))
    try:
        return EvalSet(name, tuple(movements), scale, str(data.get("description", "")))
    except InvalidInputError as exc:
        raise DataFileError(f"{src}: {exc}") from exc


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:10]


def write_set(evalset: EvalSet, folder: str | os.PathLike[str]) -> Path:
    """Write a set as a folder :func:`read_set` reads back (files written atomically).

    Logs go to ``logs/<movement>.parquet`` (the trajectory columns and ``intended``),
    goals and skills to ``goals/`` and ``skills/``, one file per distinct one.

    Parameters
    ----------
    evalset : EvalSet
    folder : path-like

    Returns
    -------
    pathlib.Path
        The manifest.
    """
    base = Path(folder)
    goal_files: dict[str, str] = {}
    skill_files: dict[int, str] = {}
    entries = []
    for m in evalset.movements:
        frame = trajectory_to_frame(m.log)
        frame["intended"] = m.intended
        log_name = f"logs/{m.name}.parquet"
        write_table(frame, base / log_name)
        text = json.dumps(goals_to_dict(m.goals), indent=1) + "\n"
        digest = _digest(text)
        if digest not in goal_files:
            stem = str(m.tags.get("subtask", "goals"))
            goal_files[digest] = f"goals/{stem}-{digest}.json"
            write_text_atomic(base / goal_files[digest], text)
        entry: dict[str, Any] = {"name": m.name, "log": log_name, "goals": goal_files[digest]}
        if m.skill is not None:
            if id(m.skill) not in skill_files:
                skill_text = json.dumps(m.skill.to_dict(), indent=1) + "\n"
                skill_files[id(m.skill)] = f"skills/{m.skill.name}-{_digest(skill_text)}.json"
                write_text_atomic(base / skill_files[id(m.skill)], skill_text)
            entry["skill"] = skill_files[id(m.skill)]
        entry["intended"] = m.intended
        entry["tags"] = dict(m.tags)
        entries.append(entry)
    manifest = {
        "format": SET_FORMAT,
        "version": 1,
        "name": evalset.name,
        "description": evalset.description,
        "scale": {"linear": evalset.scale.linear, "angular": evalset.scale.angular},
        "movements": entries,
    }
    path = base / SET_FILE
    write_text_atomic(path, json.dumps(manifest, indent=1) + "\n")
    return path
