"""Which code ran a study: the lfdassist version and, in a git checkout, the commit."""

from __future__ import annotations

import importlib.metadata
import subprocess
from collections.abc import Mapping
from pathlib import Path

__all__ = ["code_version", "describe_code"]

_PACKAGE = Path(__file__).resolve().parent.parent


def _git(*args: str) -> str | None:
    """Output of a git command in the package's folder, or None where git cannot tell."""
    try:
        done = subprocess.run(
            ["git", *args],
            cwd=_PACKAGE,
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None  # no git on the machine, or it hung
    return done.stdout.strip() if done.returncode == 0 else None


def code_version() -> dict[str, object]:
    """The version of the running lfdassist and, where it runs from a git checkout, its commit.

    The commit is that of the checkout the package's own files are tracked in (a package
    installed into some other repository's folder, or from a wheel, has none).

    Returns
    -------
    dict
        ``lfdassist``: the installed distribution's version (``unknown`` when it is not
        installed); ``commit``: the full hash, or None; ``dirty``: whether the package's
        files differ from that commit (None without a commit).
    """
    try:
        version = importlib.metadata.version("lfdassist")
    except importlib.metadata.PackageNotFoundError:
        version = "unknown"
    commit: str | None = None
    dirty: bool | None = None
    # Only where this very file is tracked: not the commit of an unrelated repository
    # that happens to hold the installed package.
    if _git("ls-files", "--error-unmatch", "__init__.py") is not None:
        commit = _git("rev-parse", "HEAD")
        if commit is not None:
            status = _git("status", "--porcelain", "--untracked-files=no", "--", ".")
            dirty = None if status is None else bool(status)
    return {"lfdassist": version, "commit": commit, "dirty": dirty}


def describe_code(code: Mapping[str, object]) -> str:
    """One line for a report: ``lfdassist 0.1.0, commit 65ab193cdae3 (with local changes)``."""
    text = f"lfdassist {code.get('lfdassist', 'unknown')}"
    commit = code.get("commit")
    if not commit:
        return text + ", not run from a git checkout (no commit known)"
    text += f", commit {str(commit)[:12]}"
    if code.get("dirty"):
        text += " with uncommitted changes to the package"
    return text
