"""The Makefile's installs show pip's progress: none runs pip with ``--quiet``.

``make study``'s install of the ``study`` extra ran ``pip install --quiet``: 53 s of
silence on a fresh clone (pip 25+ draws a bar over the packages it installs, at its
normal verbosity only). ``make test``'s install of ``dev`` already showed it.
"""

from __future__ import annotations

import re
from pathlib import Path

MAKEFILE = Path(__file__).resolve().parents[1] / "Makefile"


def _pip_installs() -> list[str]:
    """Each Makefile line that runs ``pip install``."""
    text = MAKEFILE.read_text(encoding="utf-8").replace("\\\n", " ")
    return [line for line in text.splitlines() if re.search(r"pip install\b", line)]


def test_every_install_shows_its_progress() -> None:
    installs = _pip_installs()
    assert any("'.[study]'" in line for line in installs)
    assert any("'.[dev]'" in line for line in installs)
    for line in installs:
        words = line.split()
        assert "--quiet" not in words and "-q" not in words, line
        if "-e" in words:
            assert "--progress-bar on" in line, line
