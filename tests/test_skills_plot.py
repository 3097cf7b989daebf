"""``lfdassist skills plot``: the figure is titled by where its skills came from."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from lfdassist.cli import main
from lfdassist.skills import DATA


@pytest.mark.slow
def test_the_plot_names_the_shipped_skills_or_the_users_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    shipped = tmp_path / "shipped.png"
    assert main(["skills", "plot", "--out", str(shipped)]) == 0
    assert capsys.readouterr().out == f"wrote {shipped} (Shipped skills)\n"
    own = tmp_path / "my-skills"
    shutil.copytree(DATA, own)
    mine = tmp_path / "mine.png"
    assert main(["skills", "plot", "--skills", str(own), "--out", str(mine)]) == 0
    assert capsys.readouterr().out == f"wrote {mine} (Skills of {own})\n"
    for png in (shipped, mine):
        assert png.read_bytes()[:4] == b"\x89PNG"
    # The same skills: the two figures differ by their titles alone.
    assert shipped.read_bytes() != mine.read_bytes()
