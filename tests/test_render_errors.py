"""Offscreen rendering where its library is missing: one line with the apt hint."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

# Runs the CLI in a fresh interpreter where loading libOSMesa fails as it does on a
# machine without the package (ctypes cannot open the shared object).
HIDE_OSMESA = """
import ctypes, sys
_init = ctypes.CDLL.__init__
def _missing(self, name, *args, **kwargs):
    if name and "OSMesa" in str(name):
        raise OSError(f"{name}: cannot open shared object file: No such file or directory")
    _init(self, name, *args, **kwargs)
ctypes.CDLL.__init__ = _missing
from lfdassist.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow
def test_forced_osmesa_without_the_library(tmp_path: Path) -> None:
    env = {**os.environ, "MUJOCO_GL": "osmesa"}
    env.pop("PYOPENGL_PLATFORM", None)
    out = tmp_path / "scene.png"
    done = subprocess.run(
        [sys.executable, "-c", HIDE_OSMESA, "render", "scene", "--out", str(out)],
        env=env, capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("lfdassist: error: MUJOCO_GL=osmesa: no offscreen OpenGL")
    assert "apt-get install libosmesa6" in lines[0]
    assert "unset MUJOCO_GL" in lines[0]
    assert not out.exists()
