"""Docs that stay true: the generated parts of markdown files, from a small study run here."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.errors import InvalidInputError
from lfdassist.study import StudyConfig, run_study
from lfdassist.study._docs import MISSING, Sources, StudyNumbers, main, render_docs, stale_parts

ROOT = Path(__file__).resolve().parents[1]
CONFIG = StudyConfig(users=2, trials=1, populations=("direct", "axis"))

DOC = """# A page

Over <!-- generated: settings -->old<!-- end generated -->: direct control took
<!-- generated: range time direct -->1-2<!-- end generated --> s, the axis users
<!-- generated: value time direct axis -->9<!-- end generated --> s.

<!-- generated: results -->
| stale |
<!-- end generated -->

<!-- generated: brief -->
<!-- end generated -->
Text after.
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("docs-study") / "study"
    run_study(CONFIG, out, progress=False)
    return out


def _or_missing(value: float, decimals: int) -> str:
    return f"{value:.{decimals}f}" if np.isfinite(value) else MISSING


def _cells(text: str) -> list[list[str]]:
    """The body rows of the first markdown table in ``text``."""
    rows = [line for line in text.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in r.strip("|").split("|")] for r in rows[2:]]


@pytest.mark.slow
def test_the_parts_are_the_study_numbers(study: Path) -> None:
    numbers = StudyNumbers.read(study)
    summary = pd.read_csv(study / "summary.csv")
    text = render_docs(DOC, numbers, "page.md")
    assert text.startswith("# A page\n") and text.endswith("Text after.\n")
    assert "3 methods = 12 trials" in text and "kinematic backend, seed 0" in text
    direct = summary[summary["method"] == "direct"].set_index("population")
    # The users' means of Table I, 1 decimal inline as in the tables.
    low, high = direct["time_user_mean"].min(), direct["time_user_mean"].max()
    expected = f"{low:.1f}" if f"{low:.1f}" == f"{high:.1f}" else f"{low:.1f}-{high:.1f}"
    assert f"direct control took\n<!-- generated: range time direct -->{expected}<" in text
    assert f"-->{direct.loc['axis', 'time_user_mean']:.1f}<!-- end generated --> s." in text
    results = text.split("<!-- generated: results -->")[1].split("<!-- end generated -->")[0]
    rows = _cells(results)
    # The study's population and method order, every cell from summary.csv.
    assert [(r[0], r[1]) for r in rows] == [
        (p, label) for p in ("direct", "axis") for label in ("DMP-based", "hindsight", "direct")
    ]
    for row in rows:
        method = {"DMP-based": "dmp"}.get(row[1], row[1])
        s = summary[(summary["population"] == row[0]) & (summary["method"] == method)].iloc[0]
        assert row[2] == f"{s['time_user_mean']:.1f}"
        assert row[3] == _or_missing(s["time_success_user_mean"], 1)
        assert row[4].startswith(f"{100 * s['success_rate']:.0f} %")
        assert ("liquid lost" in row[4]) == (s["liquid_lost_rate"] > 0)
        assert row[5] == _or_missing(s["inputs_success_user_mean"], 1)
        assert row[6] == _or_missing(s["angle_user_mean"], 2)
        assert row[7] == _or_missing(s["mode_switches_success_user_mean"], 1)
    brief = _cells(text.split("<!-- generated: brief -->")[1])
    assert [r[0] for r in brief] == ["DMP-based", "hindsight", "direct"]
    assert brief[2][2] == f"{direct.loc['axis', 'time_user_mean']:.1f} s, " + rows[-1][4]
    # Rendering is idempotent: the rendered page is not stale.
    assert render_docs(text, numbers) == text
    assert stale_parts(text, numbers, "page.md") == []
    assert stale_parts(DOC, numbers, "page.md") == [
        "page.md:3: settings",
        "page.md:4: range time direct",
        "page.md:5: value time direct axis",
        "page.md:7: results",
        "page.md:11: brief",
    ]


@pytest.mark.slow
def test_check_finds_a_stale_doc_and_make_docs_rewrites_it(
    study: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    page = tmp_path / "page.md"
    page.write_text(DOC, encoding="utf-8")
    assert main([str(study), str(page), "--check"]) == 1
    err = capsys.readouterr().err
    assert f"{page}:7: results: stale; run `make docs`" in err
    assert page.read_text(encoding="utf-8") == DOC  # --check writes nothing
    assert main([str(study), str(page)]) == 0
    fresh = page.read_text(encoding="utf-8")
    assert fresh == render_docs(DOC, StudyNumbers.read(study))
    assert main([str(study), str(page), "--check"]) == 0
    # A number changed by hand in the generated table is found again.
    one = _cells(fresh.split("<!-- generated: results -->")[1])[0][2]
    page.write_text(fresh.replace(f"| {one} |", "| 1.0 |", 1), encoding="utf-8")
    assert main([str(study), str(page), "--check"]) == 1
    assert f"{page}:7: results: stale" in capsys.readouterr().err
    # Nothing to change: the file is not written again.
    page.write_text(fresh, encoding="utf-8")
    os.utime(page, ns=(1, 1))
    assert main([str(study), str(page)]) == 0
    assert page.stat().st_mtime_ns == 1


@pytest.mark.slow
def test_the_repository_docs_have_parts_this_study_fills(study: Path) -> None:
    data = ROOT / "docs" / "data"  # and the records
    for name, part, numbers in (
        ("README.md", "brief", Sources(StudyNumbers.read(study), data)),
        # docs/study.md's figures name the default study's population (`value time dmp
        # people`): the default study's record fills them.
        ("docs/study.md", "results", Sources(StudyNumbers.read(data / "study"), data)),
    ):
        text = (ROOT / name).read_text(encoding="utf-8")
        assert f"<!-- generated: {part} -->\n" in text
        rendered = render_docs(text, numbers, name)  # every part's name and arguments valid
        assert stale_parts(rendered, numbers, name) == []


@pytest.mark.slow
@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ("a\n<!-- generated: results -->\n| x |\n", "page.md:2: <!-- generated: ... --> without"),
        ("a <!-- end generated -->\n", "page.md:1: <!-- end generated --> without"),
        ("<!-- generated: nothing -->x<!-- end generated -->", "unknown generated part 'nothing'"),
        ("<!-- generated: range time -->x<!-- end generated -->", "range COLUMN METHOD"),
        ("<!-- generated: range nope dmp -->x<!-- end generated -->", "unknown column 'nope'"),
        (
            "<!-- generated: value time_s dmp expert -->x<!-- end generated -->",
            "no 'dmp' row for population 'expert'",
        ),
    ],
)
def test_bad_parts_are_named(study: Path, doc: str, message: str) -> None:
    with pytest.raises(InvalidInputError, match=message.replace("(", r"\(").replace(".", r"\.")):
        render_docs(doc, StudyNumbers.read(study), "page.md")


def test_not_a_study_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    page = tmp_path / "page.md"
    page.write_text(DOC, encoding="utf-8")
    assert main([str(tmp_path), str(page)]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"lfdassist: error: {tmp_path / 'study.json'}: missing; expected a finished study "
        "folder (run `make study`)\n"
    )
    assert page.read_text(encoding="utf-8") == DOC
