"""The command's start-up and conventions: light imports, one placeholder style, old names.

``lfdassist --help``, ``--version`` and every command's ``--help`` run in a fresh
interpreter under ``python -X importtime``; none may import a heavy module (their import
is what made every call cost seconds). The time itself is ``lfdassist bench``'s figure
``startup.cli.help`` (target 0.5 s), not a bound here.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from lfdassist import cli
from lfdassist.cli import main

SRC = Path(__file__).resolve().parents[1] / "src"

HEAVY = ("numpy", "pandas", "scipy", "numba", "mujoco", "matplotlib", "pyarrow", "PIL", "pydantic")
"""Modules the start-up must not import (pydantic: typer's option checks, which help skips)."""


def _imported(*args: str) -> tuple[set[str], str]:
    """The top-level modules ``python -X importtime -m lfdassist ARGS`` imported, and stdout."""
    env = dict(os.environ, PYTHONPATH=str(SRC), COLUMNS="100")
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "lfdassist", *args],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    names = {
        line.rsplit("|", 1)[1].strip().split(".")[0]
        for line in done.stderr.splitlines()
        if line.startswith("import time:") and "|" in line
    }
    return names, done.stdout


def _commands() -> list[list[str]]:
    """Every command and group of the tool, as argument lists."""
    import typer.main

    found: list[list[str]] = []

    def walk(command: object, path: list[str]) -> None:
        found.append(path)
        for name, sub in getattr(command, "commands", {}).items():
            if not getattr(sub, "hidden", False):
                walk(sub, [*path, name])

    walk(typer.main.get_command(cli.app), [])
    return found


def test_help_and_version_import_no_heavy_module() -> None:
    for args in (["--help"], ["--version"]):
        names, out = _imported(*args)
        assert names.isdisjoint(HEAVY), (args, sorted(names & set(HEAVY)))
    assert out.strip() == "lfdassist 0.1.0"


@pytest.mark.parametrize("path", _commands()[1:], ids=lambda p: " ".join(p))
def test_every_commands_help_imports_no_heavy_module(path: list[str]) -> None:
    names, out = _imported(*path, "--help")
    assert names.isdisjoint(HEAVY), sorted(names & set(HEAVY))
    assert f"Usage: lfdassist {' '.join(path)}" in out


@pytest.mark.slow
def test_import_lfdassist_is_light_and_serves_its_names() -> None:
    code = (
        "import sys, lfdassist; print(sorted(m for m in sys.modules if m.split('.')[0] in "
        f"{HEAVY!r})); print(lfdassist.Pose.__name__, lfdassist.run_study.__name__)"
    )
    env = dict(os.environ, PYTHONPATH=str(SRC))
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    light, served = done.stdout.splitlines()
    assert light == "[]"
    assert served == "Pose run_study"


def test_the_helps_lists_are_the_librarys() -> None:
    from lfdassist.assist import CONTROLLERS
    from lfdassist.dmp import MAX_BASIS, MODES
    from lfdassist.sim import BACKENDS

    assert tuple(sorted(CONTROLLERS)) == cli.METHODS
    assert cli.MODES == MODES
    assert cli.MAX_BASIS == MAX_BASIS
    assert cli.BACKENDS == BACKENDS


@pytest.mark.parametrize("path", _commands(), ids=lambda p: " ".join(p) or "lfdassist")
def test_one_placeholder_style_and_no_bool_metavar(
    path: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*path, "--help"]) == 0
    text = capsys.readouterr().out
    assert "<" not in text, text  # no <bool>, <int>, <path>; no <name> in the help either
    for line in text.splitlines():
        words = line.split()
        flags = [i for i, w in enumerate(words) if w.startswith("--no-")]
        if flags and flags[0] + 1 < len(words):  # a flag: no placeholder after its names
            assert words[flags[0] + 1] not in ("BOOL", "BOOLEAN", "TEXT", "INT"), line


def test_duration_says_which_clock(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["teleop", "--help"]) == 0
    assert "wall-clock" in " ".join(capsys.readouterr().out.split())


def test_session_simulate_takes_population_and_the_old_simulated(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("starlette", reason="the session extra is not installed")
    for option in ("--population", "--simulated"):
        args = ["session", "simulate", str(tmp_path / f"{option}.sqlite"), option, "nobody"]
        assert main([*args, "--participants", "1", "--trials", "1"]) == 2
        assert "nobody" in capsys.readouterr().err
    assert main(["session", "simulate", "--help"]) == 0
    shown = capsys.readouterr().out
    assert "--population" in shown and "--simulated" not in shown
