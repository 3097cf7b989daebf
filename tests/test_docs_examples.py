"""The README's and the docs' code blocks run as written (so that they cannot rot).

Every ``sh``/``bash``/``python`` block in README.md and docs/*.md is preceded by a marker
line: ``<!-- doctest: run -->`` (run here, in order, in a fresh folder holding the example
data set of ``lfdassist examples copy``) or ``<!-- doctest: skip: REASON -->`` (a command
that takes minutes, needs a device, a cluster or a display, or writes a maintainer's
files; the reason is stated). A block without a marker fails the first test, so nothing
is skipped silently.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```(\w+)\s*$")
MARKER = re.compile(r"^<!-- doctest: (run|skip: .+\S) -->$")
LANGUAGES = {"sh", "bash", "python"}


def _blocks(path: Path) -> list[tuple[int, str, str | None, str]]:
    """``(line, language, marker, code)`` of each fenced block of ``path``."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks = []
    i = 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if match is None:
            i += 1 if not lines[i].startswith("```") else _skip_fence(lines, i)
            continue
        start = i
        end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
        before = next((lines[j] for j in range(start - 1, -1, -1) if lines[j].strip()), "")
        marker = MARKER.match(before)
        code = "\n".join(lines[start + 1 : end]) + "\n"
        blocks.append((start + 1, match.group(1), marker.group(1) if marker else None, code))
        i = end + 1
    return blocks


def _skip_fence(lines: list[str], i: int) -> int:
    """Lines to skip past an unlabelled fence starting at ``i``."""
    end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
    return end + 1 - i


def test_every_code_block_is_marked() -> None:
    unmarked = [
        f"{path.relative_to(ROOT)}:{line} ({language})"
        for path in DOCS
        for line, language, marker, _ in _blocks(path)
        if language in LANGUAGES and marker is None
    ]
    assert unmarked == [], "code blocks without <!-- doctest: run|skip: REASON -->"


def test_the_readme_has_runnable_blocks() -> None:
    runs = [b for b in _blocks(ROOT / "README.md") if b[2] == "run"]
    assert sum(b[1] == "python" for b in runs) >= 2
    assert sum(b[1] == "sh" for b in runs) >= 2


RUNNABLE = [path for path in DOCS if any(b[2] == "run" for b in _blocks(path))]


@pytest.mark.parametrize("path", RUNNABLE, ids=[p.name for p in RUNNABLE])
def test_runnable_blocks_run(path: Path, tmp_path: Path) -> None:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    python = shlex.quote(sys.executable)
    prelude = f'set -euo pipefail\nlfdassist() {{ {python} -m lfdassist "$@"; }}\n'
    blocks = _blocks(path)
    if not any(m == "run" and "lfdassist examples copy" in c for _, _, m, c in blocks):
        subprocess.run(
            [sys.executable, "-m", "lfdassist", "examples", "copy", "."],
            cwd=tmp_path,
            env=env,
            check=True,
            capture_output=True,
        )
    ran = 0
    for line, language, marker, code in blocks:
        if marker != "run":
            continue
        if language == "python":
            command = [sys.executable, "-c", code]
        else:
            command = ["bash", "-c", prelude + code]
        done = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
        where = f"{path.relative_to(ROOT)}:{line}"
        assert done.returncode == 0, f"{where} failed:\n{done.stdout}\n{done.stderr}"
        ran += 1
    assert ran >= 1


def test_docs_stand_alone() -> None:
    """The docs state their decisions themselves: no file outside the repository is cited."""
    citing = [p.name for p in DOCS if "DESIGN.md" in p.read_text(encoding="utf-8")]
    assert citing == []
