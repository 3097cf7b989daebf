"""The README's and the docs' code blocks run as written (so that they cannot rot).

Every ``sh``/``bash``/``python`` block in README.md and docs/*.md is preceded by a marker
line: ``<!-- doctest: run -->`` (run here, in order, in a fresh folder holding the example
data set of ``lfdassist examples copy``) or ``<!-- doctest: skip: REASON -->`` (a command
that takes minutes, needs a device, a cluster or a display, or writes a maintainer's
files; the reason is stated). A block without a marker fails the first test, so nothing
is skipped silently.
"""

from __future__ import annotations

import contextlib
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from doc_interpreter import call, stop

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
INTERPRETER = Path(__file__).resolve().parent / "doc_interpreter.py"


@contextlib.contextmanager
def _interpreter(cwd: Path, env: dict[str, str]) -> Iterator[tuple[str, Path]]:
    """One interpreter for a doc file's blocks (tests/doc_interpreter.py): its socket, log."""
    folder = Path(tempfile.mkdtemp(prefix="doc-"))  # short: a socket's path has 107 bytes
    sock, log = str(folder / "s"), folder / "server.log"
    with log.open("wb") as err:
        server = subprocess.Popen(
            [sys.executable, str(INTERPRETER), "serve", sock],
            cwd=cwd,
            env=env,
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
        )
    try:
        assert server.stdout is not None
        assert server.stdout.readline() == "ready\n", log.read_text()
        yield sock, log
    finally:
        if server.poll() is None:
            server.terminate()
        server.wait()
        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.slow
@pytest.mark.parametrize("path", RUNNABLE, ids=[p.name for p in RUNNABLE])
def test_runnable_blocks_run(path: Path, tmp_path: Path) -> None:
    """Each doc file's blocks, in order, in one interpreter that imported lfdassist once.

    A shell block runs in bash as written, its ``lfdassist`` a shell function that has the
    interpreter run the command line in a child forked from it (the block's working folder,
    environment and standard streams); a Python block runs the same way.
    """
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    blocks = _blocks(path)
    with _interpreter(tmp_path, env) as (sock, log):
        client = f"{shlex.quote(sys.executable)} -S {shlex.quote(str(INTERPRETER))} call"
        function = f'lfdassist() {{ {client} {shlex.quote(sock)} lfdassist "$@"; }}'
        prelude = f"set -euo pipefail\n{function}\n"
        if not any(m == "run" and "lfdassist examples copy" in c for _, _, m, c in blocks):
            copy = subprocess.run(
                ["bash", "-c", prelude + "lfdassist examples copy ."],
                cwd=tmp_path,
                env=env,
                capture_output=True,
                text=True,
            )
            assert copy.returncode == 0, copy.stderr
        ran = 0
        for line, language, marker, code in blocks:
            if marker != "run":
                continue
            where = f"{path.relative_to(ROOT)}:{line}"
            if language == "python":
                with (
                    open(os.devnull, "rb") as null,
                    tempfile.TemporaryFile() as out,
                    tempfile.TemporaryFile() as err,
                ):
                    streams = (null.fileno(), out.fileno(), err.fileno())
                    status = call(sock, ["python", code], streams, str(tmp_path), env)
                    out.seek(0)
                    err.seek(0)
                    said = f"{out.read().decode()}\n{err.read().decode()}"
                assert status == 0, f"{where} failed:\n{said}\n{log.read_text()}"
            else:
                done = subprocess.run(
                    ["bash", "-c", prelude + code],
                    cwd=tmp_path,
                    env=env,
                    capture_output=True,
                    text=True,
                )
                said = f"{done.stdout}\n{done.stderr}\n{log.read_text()}"
                assert done.returncode == 0, f"{where} failed:\n{said}"
            ran += 1
        assert ran >= 1
        stop(sock)


def test_docs_stand_alone() -> None:
    """The docs state their decisions themselves: no file outside the repository is cited."""
    citing = [p.name for p in DOCS if "DESIGN.md" in p.read_text(encoding="utf-8")]
    assert citing == []
