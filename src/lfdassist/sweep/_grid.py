"""The grid file of a sweep: base study settings and the cells' overrides.

A grid file (YAML or TOML) has up to three tables::

    study:                      # the base settings of every cell
      users: 2
      methods: [dmp, hindsight, direct]
      dmp.p_max: 0.9            # a method's parameter: METHOD.NAME
    grid:                       # every combination of these values is a cell
      dmp.p_max: [0.7, 0.8, 0.9]
      population: [demo-like, axis]
    cells:                      # and/or a list of cells, each a set of overrides
      - {users: 3, seed: 1}

With both ``grid`` and ``cells``, each listed cell is combined with each grid point.
Settings are the options of ``lfdassist study``: ``users``, ``trials``, ``methods``,
``population`` (or ``populations``), ``backend``, ``seed``, ``max_time``, ``skills``
(relative to the grid file), ``layout`` (``paper`` or ``clear``: the distractor on or off
the carry path; ``layout: [paper, clear]`` in ``grid`` runs and reports both), ``task``
(a shipped task's name, or a task definition file relative to the grid file),
``METHOD.NAME`` for a method's parameter (a nested table ``dmp: {p_max: 0.9}`` is the
same as ``dmp.p_max: 0.9``; TOML writes it so) and ``user.NAME`` for a user parameter
applied to every drawn user (a number sets it, a text ``xF`` scales each user's own
value; :func:`lfdassist.users.with_overrides`).

A file that sets nothing (empty, or a bare ``study:``) is refused rather than run as the
default study, and so is a key given twice in one table. A grid has at most
:data:`MAX_CELLS` cells and :data:`MAX_SWEEP_TRIALS` trials in all, counted before any
cell is built.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from lfdassist.assist import CONTROLLERS
from lfdassist.errors import DataFileError, InvalidInputError, LfdassistError
from lfdassist.study import StudyConfig, check_config
from lfdassist.tasks import SHIPPED_TASKS

__all__ = [
    "MAX_CELLS",
    "MAX_SWEEP_TRIALS",
    "SETTINGS",
    "SweepCell",
    "SweepGrid",
    "grid_from_dict",
    "read_grid",
]

MAX_CELLS = 1_000
"""Most cells of one grid (each is a study folder with its own report)."""
MAX_SWEEP_TRIALS = 1_000_000
"""Most trials of one sweep, all cells together."""

SETTINGS = (
    *("users", "trials", "methods", "population", "backend", "seed", "max_time", "skills"),
    *("layout", "task"),
)
"""The study settings a grid may set (besides ``METHOD.NAME`` parameters)."""

_ALIASES = {"populations": "population", "max-time": "max_time"}
_TABLES = ("study", "grid", "cells")


@dataclass(frozen=True)
class SweepCell:
    """One study of a sweep.

    Attributes
    ----------
    name : str
        Its folder name under the sweep's ``cells/`` (index and overrides, e.g.
        ``003_dmp.p_max=0.8_seed=1``).
    overrides : dict
        The settings this cell sets over the base, by grid key.
    config : StudyConfig
        The cell's whole settings.
    """

    name: str
    overrides: Mapping[str, object]
    config: StudyConfig


@dataclass(frozen=True)
class SweepGrid:
    """Every cell of a sweep, each checked.

    Attributes
    ----------
    parameters : tuple of str
        The keys that the cells set, in the file's order (the swept parameters).
    cells : tuple of SweepCell
    """

    parameters: tuple[str, ...]
    cells: tuple[SweepCell, ...]


def read_grid(path: str | os.PathLike[str]) -> SweepGrid:
    """Read and check a grid file (``.yaml``/``.yml`` or ``.toml``).

    Raises
    ------
    DataFileError
        If the file is missing, unreadable, or not a mapping of the three tables.
    InvalidInputError
        If a cell's settings do not parse or cannot run, naming the cell and the key.
    """
    file = Path(path)
    suffix = file.suffix.lower()
    if suffix not in (".yaml", ".yml", ".toml"):
        raise DataFileError(f"{file}: expected a .yaml, .yml or .toml grid file")
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as exc:
        raise DataFileError(f"{file}: cannot read the grid file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise DataFileError(
            f"{file}: not a text grid file (byte {exc.start} is not UTF-8)"
        ) from None
    try:
        if suffix == ".toml":
            data: Any = tomllib.loads(text)
        else:
            data = _load_yaml(text)
    except DataFileError as exc:
        raise DataFileError(f"{file}: {exc}") from None
    except Exception as exc:  # yaml.YAMLError, tomllib.TOMLDecodeError
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DataFileError(f"{file}: not a valid {suffix[1:].upper()} file: {first}") from None
    return grid_from_dict(data, str(file), base_folder=file.parent)


def _load_yaml(text: str) -> Any:
    """The YAML document in ``text``, refusing a key given twice in one mapping.

    Raises
    ------
    DataFileError
        Naming the key and its line, for a duplicate key.
    yaml.YAMLError
        If the text is not YAML.
    """
    import yaml

    class _Loader(yaml.SafeLoader):
        pass

    def mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> Any:
        seen: set[object] = set()
        for key_node, _ in node.value:
            key = loader.construct_object(key_node)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:  # an unhashable key: the mapping constructor says so
                break
            if duplicate:
                line = key_node.start_mark.line + 1
                raise DataFileError(f"line {line}: the key {key!r} is given twice")
        return loader.construct_mapping(node)

    _Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    return yaml.load(text, Loader=_Loader)


def grid_from_dict(
    data: object, source: str = "grid", base_folder: str | os.PathLike[str] | None = None
) -> SweepGrid:
    """The sweep of a parsed grid file (see the module's notes).

    Parameters
    ----------
    data : object
        The parsed file: a mapping with ``study``, ``grid`` and/or ``cells``.
    source : str, optional
        Name of the file, for messages.
    base_folder : path-like, optional
        Folder that a relative ``skills`` path is relative to (default: the current one).

    Returns
    -------
    SweepGrid
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise DataFileError(f"{source}: expected a mapping of {', '.join(_TABLES)}")
    unknown = [str(k) for k in data if k not in _TABLES]
    if unknown:
        raise DataFileError(
            f"{source}: unknown table {unknown[0]!r}; expected some of {', '.join(_TABLES)}"
        )
    if not any(data.get(t) for t in _TABLES):
        raise DataFileError(
            f"{source}: the grid sets nothing; expected settings under study, grid or cells "
            "(an empty study: table would run the default study)"
        )
    base = _flat(data.get("study") or {}, f"{source}: study")
    axes: dict[str, list[object]] = {}
    for key, values in _flat(data.get("grid") or {}, f"{source}: grid").items():
        if not isinstance(values, list) or not values:
            raise InvalidInputError(
                f"{source}: grid: {key}: expected a non-empty list of values, got {values!r}"
            )
        axes[key] = values
    listed = data.get("cells")
    if listed is None:
        listed = [{}]
    if not isinstance(listed, list) or not listed:
        raise InvalidInputError(f"{source}: cells: expected a non-empty list of mappings")
    extra = [_flat(c, f"{source}: cells[{i}]") for i, c in enumerate(listed)]
    count = len(extra) * math.prod(len(v) for v in axes.values())
    if count > MAX_CELLS:
        raise InvalidInputError(
            f"{source}: {count} cells ({' x '.join(str(len(v)) for v in axes.values()) or 1}"
            f" grid points x {len(extra)} listed); expected at most {MAX_CELLS}, split the grid"
        )

    _config({}, base, f"{source}: study", base_folder)
    parameters = list(axes)
    for cell in extra:
        parameters += [k for k in cell if k not in parameters]
    cells: list[SweepCell] = []
    for listed_cell in extra:
        for point in itertools.product(*axes.values()):
            overrides = dict(zip(axes, point, strict=True)) | listed_cell
            name = _name(len(cells), overrides)
            where = f"{source}: cell {name}"
            config = _config(base, overrides, where, base_folder)
            _check(config, base, overrides, where, base_folder)
            cells.append(SweepCell(name, overrides, config))
    trials = sum(
        c.config.users * c.config.trials * len(c.config.methods) * len(c.config.populations)
        for c in cells
    )
    if trials > MAX_SWEEP_TRIALS:
        raise InvalidInputError(
            f"{source}: {trials} trials in all {len(cells)} cells; expected at most "
            f"{MAX_SWEEP_TRIALS}, run fewer cells, users or trials"
        )
    return SweepGrid(tuple(parameters), tuple(cells))


def _flat(table: object, where: str) -> dict[str, object]:
    """A settings table with nested method tables flattened to ``METHOD.NAME`` keys."""
    if not isinstance(table, Mapping):
        raise InvalidInputError(f"{where}: expected a mapping of settings, got {table!r}")
    flat: dict[str, object] = {}
    for key, value in table.items():
        name = _ALIASES.get(str(key), str(key))
        if isinstance(value, Mapping) and name in CONTROLLERS:
            for sub, v in value.items():
                flat[f"{name}.{sub}"] = v
        else:
            flat[name] = value
    return flat


def _config(
    base: Mapping[str, object],
    overrides: Mapping[str, object],
    where: str,
    base_folder: str | os.PathLike[str] | None,
) -> StudyConfig:
    """The study settings of ``base`` with ``overrides``; a key that does not parse raises."""
    changes: dict[str, Any] = {}
    params: dict[str, dict[str, object]] = {}
    user: dict[str, object] = {}
    for key, value in {**base, **overrides}.items():
        what = f"{where}: {key}"
        if key.startswith("user."):
            name = key.partition(".")[2]
            if isinstance(value, Mapping | list | bool) or not name:
                raise InvalidInputError(f"{what}: expected one value, got {value!r}")
            user[name] = value  # checked with the cell (check_config)
        elif "." in key:
            method, _, name = key.partition(".")
            if method not in CONTROLLERS or not name:
                raise InvalidInputError(
                    f"{what}: unknown method {method!r}; expected METHOD.NAME with METHOD one "
                    f"of {', '.join(CONTROLLERS)}"
                )
            if isinstance(value, Mapping | list):
                raise InvalidInputError(f"{what}: expected one value, got {value!r}")
            params.setdefault(method, {})[name] = value
        elif key in ("users", "trials", "seed"):
            changes[key] = _integer(value, what)
        elif key == "max_time":
            changes[key] = _number(value, what)
        elif key in ("methods", "population"):
            changes["methods" if key == "methods" else "populations"] = _names(value, what)
        elif key in ("backend", "layout"):
            if not isinstance(value, str):
                raise InvalidInputError(f"{what}: expected a name, got {value!r}")
            changes[key] = value
        elif key == "task":
            if not isinstance(value, str) or not value:
                raise InvalidInputError(f"{what}: expected a task's name or file, got {value!r}")
            if value not in SHIPPED_TASKS and base_folder is not None:
                value = str((Path(base_folder) / value).resolve())
            changes[key] = value
        elif key == "skills":
            if value is not None and not isinstance(value, str):
                raise InvalidInputError(f"{what}: expected a folder, got {value!r}")
            if value is not None and base_folder is not None:
                value = str((Path(base_folder) / value).resolve())
            changes[key] = value
        else:
            raise InvalidInputError(
                f"{what}: unknown setting; expected one of {', '.join(SETTINGS)}, METHOD.NAME "
                "or user.NAME"
            )
    return replace(StudyConfig(), **changes, params=params, user=user)


def _check(
    config: StudyConfig,
    base: Mapping[str, object],
    overrides: Mapping[str, object],
    where: str,
    base_folder: str | os.PathLike[str] | None,
) -> None:
    """Refuse a cell that cannot run, naming the override that makes it so."""
    try:
        check_config(config)
    except LfdassistError as exc:  # a bad setting, or a skills folder that does not load
        culprit = None
        for key in overrides:  # the one override without which the cell would run
            others = {k: v for k, v in overrides.items() if k != key}
            try:
                check_config(_config(base, others, where, base_folder))
            except LfdassistError:
                continue
            culprit = key
            break
        named = f"{culprit}={_text(overrides[culprit])}: " if culprit is not None else ""
        raise InvalidInputError(f"{where}: {named}{exc}") from None


def _integer(value: object, what: str) -> int:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or value != int(value)
    ):
        raise InvalidInputError(f"{what}: expected an integer, got {value!r}")
    return int(value)


def _number(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InvalidInputError(f"{what}: expected a finite number, got {value!r}")
    return float(value)


def _names(value: object, what: str) -> tuple[str, ...]:
    """A list of names, or one comma-separated string of them."""
    items: Sequence[object]
    items = value.split(",") if isinstance(value, str) else value  # type: ignore[assignment]
    if not isinstance(items, list | tuple) or not all(isinstance(v, str) for v in items):
        raise InvalidInputError(f"{what}: expected a list of names, got {value!r}")
    names = tuple(str(v).strip() for v in items if str(v).strip())
    if not names:
        raise InvalidInputError(f"{what}: expected at least one name, got {value!r}")
    return names


def _text(value: object) -> str:
    """A value as the cell's name and messages show it."""
    if isinstance(value, list | tuple):
        return "+".join(_text(v) for v in value)
    if isinstance(value, str | int | float | bool) or value is None:
        return str(value)
    return json.dumps(value)


def _name(index: int, overrides: Mapping[str, object]) -> str:
    """The cell's folder name: its index (which keeps it unique), then its overrides."""
    parts = [f"{index:03d}", *(f"{k}={_text(v)}" for k, v in overrides.items())]
    return re.sub(r"[^A-Za-z0-9._=+-]", "-", "_".join(parts))[:120]
