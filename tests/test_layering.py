"""The package graph: imports go down the layering, never in a cycle, never into privates.

Every module's imports (those inside functions and under ``TYPE_CHECKING`` too) are read
with ``ast``. A module's layer is the first name after ``lfdassist``
(``lfdassist.sim._base`` is in ``sim``; a top-level module such as ``lfdassist.errors`` is
its own layer). Each import must be one that :data:`ALLOWED` permits, the permitted graph
must have no cycle, no module may import a private module (a name with a leading
underscore) of a package it is not in, and inside each package the modules import each
other without a cycle either.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "lfdassist"

ALLOWED: dict[str, set[str]] = {
    # Bottom: errors, the shared checks, the compile decorators, atomic writes.
    "errors": set(),
    "_compile": set(),
    "_atomic": {"errors"},
    "_validation": {"errors"},
    "command": {"errors"},
    "spatial": {"errors", "_validation", "_compile"},
    # Value types shared by predictors, controllers, the task and the files.
    "goals": {"errors", "_validation", "spatial"},
    "io": {"errors", "_validation", "_atomic", "spatial", "goals"},
    "dmp": {"errors", "_validation", "_compile", "_atomic", "spatial"},
    "joystick": {"errors", "_validation", "_compile"},
    "predict": {"errors", "_validation", "_compile", "command", "spatial", "goals"},
    "assist": {
        *("errors", "_validation", "_compile", "command", "spatial", "goals", "io"),
        *("dmp", "predict"),
    },
    "tasks": {"errors", "_validation", "_compile", "spatial", "goals"},
    "sim": {"errors", "_validation", "_compile", "command", "spatial", "goals", "tasks"},
    # Images of the worlds (with a belief from a predictor), and the gymnasium environment
    # whose frames they are: above the world, which does not know how it is drawn.
    "render": {
        *("errors", "_atomic", "spatial", "goals", "predict", "tasks", "sim"),
    },
    "gym": {"command", "tasks", "sim", "render"},
    "users": {"errors", "_validation", "_compile", "command", "spatial", "joystick", "tasks"},
    # The closed loop (its step body, its log, its drivers) and what runs it.
    "loop": {
        *("errors", "_validation", "_compile", "command", "spatial", "goals", "joystick"),
        *("predict", "assist", "tasks", "sim", "users"),
    },
    "episode": {"loop"},
    "skills": {
        *("errors", "spatial", "io", "dmp", "assist", "tasks", "sim", "users"),
        "episode",
    },
    "engine": {"loop"},
    "examples": {
        *("errors", "_atomic", "command", "assist", "tasks", "sim", "users", "episode"),
        "skills",
    },
    # The study's docs generator (study._docs) writes the evaluation's tables too.
    "study": {
        *("errors", "_compile", "command", "io", "dmp", "assist", "tasks", "sim", "users"),
        *("_atomic", "episode", "skills", "engine", "_records", "evaluate"),
    },
    "teleop": {
        *("errors", "command", "spatial", "io", "joystick", "assist", "sim", "render", "loop"),
        "skills",
        "robot",
    },
    # Real arms over ROS: below teleop (which runs its loop on them), above sim and tasks.
    "robot": {
        *("errors", "_validation", "_atomic", "command", "spatial", "goals", "io"),
        *("tasks", "sim"),
    },
    "demo": {"command", "spatial", "goals", "dmp", "assist"},
    "sweep": {"errors", "io", "assist", "tasks", "study"},
    # Running the study with people: the web app, its database and its analysis.
    "session": {
        *("errors", "command", "io", "assist", "sim", "skills", "users"),
        *("study", "teleop"),
    },
    # The docs' records (docs/data): a table and figures per JSON file; a set's sizes.
    "_records": {"errors", "io", "evaluate"},
    # Offline evaluation of predictors and the labelled sets; the CLI and the docs
    # generator import it.
    "evaluate": {
        *("errors", "_validation", "_atomic", "command", "spatial", "goals", "io", "dmp"),
        *("assist", "tasks", "sim", "users", "episode", "skills", "engine"),
    },
    "cli": {
        *("errors", "command", "spatial", "io", "dmp", "assist", "sim", "render", "skills"),
        *("study", "teleop", "demo", "evaluate"),
        "sweep",
        "robot",
        "examples",
        "session",
    },
    "__main__": {"cli"},
}
"""The packages (and top-level modules) each layer may import."""

LAZY_ROOT = {"study", "engine"}
"""Served by ``lfdassist/__init__.py`` on first use; everything else it may import."""

PRIVATE_ALLOWED: dict[tuple[str, str], str] = {}
"""Imports of another package's private module that stay for now, each with its reason."""


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_module(name: str) -> bool:
    path = SRC.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def _imports(path: Path) -> Iterator[tuple[str, int]]:
    """``(imported module, line)`` of every import of ``lfdassist`` in the file."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            # ``from lfdassist.x import _y`` imports the module lfdassist.x._y where it is one.
            submodules = [f"{target}.{a.name}" for a in node.names]
            found = [m for m in submodules if _is_module(m)]
            yield from ((m, node.lineno) for m in found)
            if len(found) < len(submodules):
                yield target, node.lineno


def _modules() -> list[Path]:
    """The package's modules: its ``.py`` files in folders that are packages.

    Files in a folder without ``__init__.py`` are data (the example scripts of
    ``examples/scripts``, which import the public API as users do), not modules.
    """
    return [
        p
        for p in sorted(PACKAGE.rglob("*.py"))
        if all((d / "__init__.py").is_file() for d in p.parents if d.is_relative_to(PACKAGE))
    ]


def _edges() -> list[tuple[str, str, int]]:
    """``(importer, imported, line)`` over the package, internal imports only."""
    edges = []
    for path in _modules():
        importer = _module_name(path)
        for target, line in _imports(path):
            if target == "lfdassist" or target.startswith("lfdassist."):
                edges.append((importer, target, line))
    return edges


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "lfdassist"


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a path that starts and ends at the same node, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state and (found := visit(nxt)) is not None:
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)) is not None:
            return found
    return None


def _layers_on_disk() -> set[str]:
    return {_layer(_module_name(p)) for p in _modules()} - {"lfdassist"}


def test_every_layer_is_in_the_map_and_the_map_has_no_cycle() -> None:
    assert _layers_on_disk() == set(ALLOWED)
    assert _cycle(ALLOWED) is None
    for layer, allowed in ALLOWED.items():
        assert allowed <= set(ALLOWED), layer


def test_every_import_is_allowed_by_the_map() -> None:
    wrong = []
    for importer, target, line in _edges():
        source, dest = _layer(importer), _layer(target)
        if source == dest:
            continue
        if source == "lfdassist":
            ok = dest in LAZY_ROOT or dest in ALLOWED
        else:
            ok = dest in ALLOWED[source]
        if not ok:
            wrong.append(f"{importer}:{line} imports {target} ({source} -> {dest})")
    assert wrong == []


def test_the_packages_import_each_other_without_a_cycle() -> None:
    graph: dict[str, set[str]] = {}
    for importer, target, _ in _edges():
        source, dest = _layer(importer), _layer(target)
        if source != dest and source != "lfdassist":
            graph.setdefault(source, set()).add(dest)
    assert _cycle(graph) is None


def _package_graph() -> dict[str, dict[str, set[str]]]:
    """Per package, its modules' imports of modules of the same package (itself excluded).

    The package's ``__init__`` is a node too: a module that imports a name from its own
    package imports the ``__init__``, which imports the modules.
    """
    graphs: dict[str, dict[str, set[str]]] = {}
    for importer, target, _ in _edges():
        layer = _layer(importer)
        if layer == "lfdassist" or _layer(target) != layer or importer == target:
            continue
        graphs.setdefault(layer, {}).setdefault(importer, set()).add(target)
    return graphs


def test_the_modules_of_a_package_import_each_other_without_a_cycle() -> None:
    cycles = {}
    for layer, graph in sorted(_package_graph().items()):
        found = _cycle(graph)
        if found is not None:
            cycles[layer] = " -> ".join(found)
    assert cycles == {}


def test_no_module_imports_a_private_module_of_another_package() -> None:
    wrong, used = [], set()
    for importer, target, line in _edges():
        parts = target.split(".")
        for i in range(1, len(parts)):
            if not parts[i].startswith("_"):
                continue
            owner = ".".join(parts[:i])
            if importer != owner and not importer.startswith(owner + "."):
                key = (importer, ".".join(parts[: i + 1]))
                if key in PRIVATE_ALLOWED:
                    used.add(key)
                else:
                    wrong.append(f"{importer}:{line} imports {target}")
            break
    assert wrong == []
    assert used == set(PRIVATE_ALLOWED), "an allow-list entry is no longer needed"


@pytest.mark.slow
def test_the_checks_see_what_they_should() -> None:
    """The scanner on the imports it must catch: in functions, relative, of a submodule."""
    edges = {(a, b) for a, b, _ in _edges()}
    assert ("lfdassist.cli", "lfdassist.study") in edges  # inside a function
    assert ("lfdassist.loop._compiled", "lfdassist.loop._trial") in edges  # from x import _y
    assert ("lfdassist.assist", "lfdassist.assist._dmp") in edges
    # Under TYPE_CHECKING (a type-only import still ties the modules together).
    assert ("lfdassist.study._executor", "lfdassist.study._job") in edges
    # A package's modules are nodes of its own graph, the __init__ among them.
    tasks = _package_graph()["tasks"]
    assert "lfdassist.tasks._kernels" in tasks["lfdassist.tasks._state"]
    assert "lfdassist.tasks._state" in tasks["lfdassist.tasks.kernels"]
    assert "lfdassist.tasks._state" in tasks["lfdassist.tasks"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


_ALONE = """
import importlib, sys, types
root = types.ModuleType("lfdassist")
root.__path__ = [sys.argv[1]]
sys.modules["lfdassist"] = root
module = importlib.import_module(sys.argv[2])
for name in getattr(module, "__all__", ()):
    getattr(module, name)
"""
"""Import one subpackage with ``lfdassist/__init__.py`` bypassed, then each of its names."""


@pytest.mark.slow
@pytest.mark.parametrize("layer", sorted(set(ALLOWED) - {"__main__"}))
def test_each_layer_imports_alone_in_a_fresh_interpreter(layer: str) -> None:
    done = subprocess.run(
        [sys.executable, "-c", _ALONE, str(PACKAGE), f"lfdassist.{layer}"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr.strip().splitlines()[-1:]
