"""Copying the shipped example data set into a user's folder."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from lfdassist.errors import OutputFileError
from lfdassist.skills import DATA

__all__ = ["EXAMPLES", "SCRIPTS", "copy_examples"]

EXAMPLES = Path(__file__).parent / "data"
"""Folder of the shipped example files."""

SCRIPTS = Path(__file__).parent / "scripts"
"""Folder of the example scripts, one per README section (they run on the example files)."""


def copy_examples(folder: str | os.PathLike[str], overwrite: bool = False) -> list[Path]:
    """Copy the example files, scripts and the shipped reach skill into ``folder``.

    The files of ``data/``, the scripts of ``scripts/`` (``learn.py``, ``rollout.py``,
    ``predict.py``, ``controller_loop.py``, ``small_study.py``) and the shipped reach
    skill as ``skill.json``, all in ``folder`` itself.

    Parameters
    ----------
    folder : path-like
        Created if missing.
    overwrite : bool, optional
        Replace files of the same names; otherwise such a file is an error.

    Returns
    -------
    list of pathlib.Path
        The files written, sorted.

    Raises
    ------
    OutputFileError
        If ``folder`` is a file, cannot be created, or already holds one of the files
        (without ``overwrite``).
    """
    base = Path(folder)
    sources = {p.name: p for p in sorted(EXAMPLES.iterdir()) if p.is_file()}
    sources["skill.json"] = DATA / "reach.json"
    sources |= {p.name: p for p in sorted(SCRIPTS.glob("*.py"))}
    if base.exists() and not base.is_dir():
        raise OutputFileError(f"{base}: is a file; expected a folder for the examples")
    clash = [name for name in sources if (base / name).exists()]
    if clash and not overwrite:
        raise OutputFileError(
            f"{base / clash[0]}: exists; pass --overwrite to replace the example files"
        )
    try:
        base.mkdir(parents=True, exist_ok=True)
        written = []
        for name, source in sources.items():
            shutil.copyfile(source, base / name)
            written.append(base / name)
    except OSError as exc:
        raise OutputFileError(f"{base}: cannot write the examples: {exc.strerror}") from exc
    return sorted(written)
