"""Where compiled kernels are cached: a change to any kernel module starts a fresh cache."""

from __future__ import annotations

from pathlib import Path

from lfdassist._compile import cache_directory, source_digest


def _tree(root: Path) -> None:
    (root / "sub").mkdir(parents=True)
    (root / "a.py").write_text("@kernel\ndef f(x):\n    return g(x)\n")
    (root / "sub" / "_b.py").write_text("@kernel\ndef g(x):\n    return x + 1\n")
    (root / "plain.py").write_text("def h():\n    return 1\n")


def test_a_kernel_compiled_by_a_call_counts_too(tmp_path: Path) -> None:
    _tree(tmp_path)
    before = source_digest(tmp_path)
    (tmp_path / "lazy.py").write_text("def f():\n    return kernel(g)\n")
    assert source_digest(tmp_path) != before


def test_a_change_to_a_called_kernel_changes_the_cache_key(tmp_path: Path) -> None:
    _tree(tmp_path)
    before = source_digest(tmp_path)
    assert len(before) == 16
    (tmp_path / "sub" / "_b.py").write_text("@kernel\ndef g(x):\n    return x + 2\n")
    assert source_digest(tmp_path) != before


def test_modules_without_kernels_do_not_change_the_cache_key(tmp_path: Path) -> None:
    _tree(tmp_path)
    before = source_digest(tmp_path)
    # Names that merely contain the words (a caller of the compiled loop) are not kernels.
    (tmp_path / "plain.py").write_text("def h():\n    return run_compiled_episode(_kernel())\n")
    (tmp_path / "notes.txt").write_text("anything")
    assert source_digest(tmp_path) == before


def test_the_cache_lives_under_numba_cache_dir(monkeypatch, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    cache_directory.cache_clear()
    try:
        where = cache_directory()
    finally:
        cache_directory.cache_clear()
    assert where.parent == tmp_path
    assert where.name.startswith("numba-")
