"""The docs are what ``make docs`` writes: every generated part fresh, from the records.

These read only the committed records under ``docs/data`` (no study or benchmark runs),
so they are quick and run in ``make check``.
"""

from __future__ import annotations

import json
import re
import shutil
import sys
from pathlib import Path

import pandas as pd
import pytest

from lfdassist._records import main as records_main
from lfdassist._records import read_record, sizes_record, suite_record, timed, write_record
from lfdassist.errors import InvalidInputError
from lfdassist.study._docs import (
    BEGIN,
    END,
    Sources,
    StudyNumbers,
    main,
    render_docs,
    render_images,
    stale_parts,
)
from lfdassist.study._measures import MEASURES
from lfdassist.study._study_records import calibration_record, studies_record
from lfdassist.study._study_records import main as study_records_main

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data"
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
WHOLLY_GENERATED = ("docs/evaluation.md", "docs/benchmarks.md")
"""Pages whose every table of results is a generated block."""
CHECKED = (
    "README.md",
    *WHOLLY_GENERATED,
    "docs/architecture.md",
    "docs/baselines.md",
    "docs/dmp.md",
    "docs/prediction.md",
    "docs/robot.md",
    "docs/session.md",
    "docs/teleop.md",
)
"""Pages on which no table holds a figure typed by hand (README's are made of inline parts)."""
DESCRIBED = ("docs/study.md", "docs/sweep.md", "docs/users.md", "docs/sim.md")
"""Pages whose every table is generated, made of inline parts or marked descriptive (a
descriptive table may hold figures: options, parameters, published data)."""
DESCRIPTIVE_PAGES = ("docs/tasks.md",)
"""Pages that report no result: every table is marked descriptive (a format, options)."""
DESCRIPTIVE = "<!-- descriptive table -->"


def test_every_page_is_held_to_one_of_the_rules() -> None:
    named = {*CHECKED, *DESCRIBED, *DESCRIPTIVE_PAGES}
    assert sorted(str(p.relative_to(ROOT)) for p in PAGES) == sorted(named)


@pytest.mark.parametrize("page", DESCRIPTIVE_PAGES)
def test_a_page_without_results_has_only_descriptive_tables(page: str) -> None:
    text = (ROOT / page).read_text(encoding="utf-8")
    lines = text.splitlines()
    assert [first + 1 for first, _ in _tables(text) if not _descriptive(lines, first)] == []
    assert not BEGIN.findall(text), page


@pytest.fixture(scope="module")
def sources() -> Sources:
    return Sources(StudyNumbers.read(DATA / "study"), DATA)


def _name(page: Path) -> str:
    return page.relative_to(ROOT).as_posix()


def test_every_generated_part_of_the_docs_is_fresh(sources: Sources) -> None:
    stale = []
    parts = 0
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        parts += len(BEGIN.findall(text))
        stale += stale_parts(text, sources, _name(page))
    assert stale == [], "run `make docs`: " + "; ".join(stale)
    # The pages that must have generated parts have them.
    counts = {
        _name(p): len(BEGIN.findall(p.read_text(encoding="utf-8")))
        for p in PAGES
        if _name(p) in ("README.md", "docs/study.md", *WHOLLY_GENERATED)
    }
    assert all(n > 0 for n in counts.values()), counts
    assert parts >= 60


def _tables(text: str) -> list[tuple[int, int]]:
    """``(first line, last line)`` (0-based) of each markdown table in ``text``."""
    lines = text.splitlines()
    tables, i = [], 0
    while i < len(lines):
        if lines[i].startswith("|"):
            j = i
            while j + 1 < len(lines) and lines[j + 1].startswith("|"):
                j += 1
            tables.append((i, j))
            i = j + 1
        else:
            i += 1
    return tables


INLINE = re.compile(r"<!-- generated: [^>]*-->[^<\n]*<!-- end generated -->")
FIGURE = re.compile(r"(?<![\d.])(\d+\.\d+|\d+ ?%)(?![\d.])")
"""A figure that is measured, not a parameter: a decimal number or a share."""


def _in_blocks(lines: list[str]) -> list[bool]:
    """Whether each line lies in a generated block (its markers included)."""
    inside, open_ = [], False
    for line in lines:
        if BEGIN.fullmatch(line.strip()):
            open_ = True
        inside.append(open_)
        if line.strip() == END:
            open_ = False
    return inside


def _hand_typed_tables(text: str) -> list[int]:
    """The 1-based first lines of the tables outside generated blocks that are neither
    marked descriptive nor made of inline generated parts."""
    lines = text.splitlines()
    inside = _in_blocks(lines)
    found = []
    for first, last in _tables(text):
        if inside[first] or (first > 0 and lines[first - 1].strip() == DESCRIPTIVE):
            continue
        if not any(BEGIN.search(line) for line in lines[first : last + 1]):
            found.append(first + 1)
    return found


def _bare_figures(text: str) -> list[str]:
    """``LINE: FIGURE`` of each figure typed into a table outside the generated blocks
    (outside code and inline parts)."""
    lines = text.splitlines()
    inside = _in_blocks(lines)
    found = []
    for first, last in _tables(text):
        for k in range(first, last + 1):
            if not inside[k]:
                bare = INLINE.sub("", re.sub(r"`[^`]*`", "", lines[k]))
                found += [f"{k + 1}: {m.group(1)}" for m in FIGURE.finditer(bare)]
    return found


@pytest.mark.parametrize("page", CHECKED)
def test_no_table_of_results_is_typed_by_hand(page: str) -> None:
    text = (ROOT / page).read_text(encoding="utf-8")
    assert _hand_typed_tables(text) == []
    # Outside the generated parts, a table holds no measured figure.
    assert _bare_figures(text) == [], page


def test_a_hand_typed_table_is_found() -> None:
    text = "# P\n\n| a | b |\n| --- | --- |\n| x | 1.5 |\n\n" + DESCRIPTIVE + "\n| c |\n| --- |\n"
    assert _hand_typed_tables(text) == [3]
    assert _bare_figures(text) == ["5: 1.5"]
    block = "<!-- generated: table t.json -->\n| a |\n| --- |\n<!-- end generated -->\n"
    assert _hand_typed_tables(block) == []
    assert _bare_figures(block.replace("| a |", "| 1.5 |")) == []
    # A table of inline parts is generated; a figure typed beside them is not.
    part = "<!-- generated: figure t.json k -->2.5 s<!-- end generated -->"
    inline = f"| what | result |\n| --- | --- |\n| x | {part}, `v0.9.1` |\n"
    assert (_hand_typed_tables(inline), _bare_figures(inline)) == ([], [])
    assert _bare_figures(inline.replace("`v0.9.1`", "77 %")) == ["3: 77 %"]


def test_a_changed_number_in_a_generated_part_is_found(sources: Sources) -> None:
    name = "docs/evaluation.md"
    text = (ROOT / name).read_text(encoding="utf-8")
    fresh = render_docs(text, sources, name)
    assert fresh == text
    # One cell of the summary table, one inline figure of the prose.
    table = text.index("<!-- generated: evaluation evaluation/default.json -->")
    row = text.index("| demos-pose | dmp | 18 | ", table)
    cell = text[row:].split("|")[4].strip()
    changed = text[:row] + text[row:].replace(f"| {cell} |", "| 0.999 |", 1)
    line = text.count("\n", 0, table) + 1
    assert stale_parts(changed, sources, name) == [
        f"{name}:{line}: evaluation evaluation/default.json"
    ]
    inline = re.search(r"(<!-- generated: eval-range [^>]* lasa 2 -->)([^<]+)<", text)
    assert inline is not None
    changed = text.replace(inline.group(0), inline.group(1) + "0.01<", 1)
    assert len(stale_parts(changed, sources, name)) == 1


def test_a_changed_record_makes_its_part_stale(tmp_path: Path) -> None:
    data = tmp_path / "data"
    shutil.copytree(DATA, data)
    record = data / "benchmarks" / "lasa_reproduction.json"
    content = json.loads(record.read_text(encoding="utf-8"))
    content["table"]["rows"][0][2] = "9.999"
    record.write_text(json.dumps(content), encoding="utf-8")
    page = tmp_path / "benchmarks.md"
    shutil.copy(ROOT / "docs" / "benchmarks.md", page)
    argv = [str(data / "study"), str(page), "--data", str(data)]
    assert main([*argv, "--check"]) == 1
    assert main(argv) == 0
    assert "| ijspeert | demo v0 | 9.999 |" in page.read_text(encoding="utf-8")
    assert main([*argv, "--check"]) == 0


@pytest.mark.slow
def test_the_time_budget_image_is_drawn_from_the_study_record(tmp_path: Path) -> None:
    images = tmp_path / "images"
    page = tmp_path / "page.md"
    page.write_text("no parts\n", encoding="utf-8")
    argv = [str(DATA / "study"), str(page), "--images", str(images)]
    assert main([*argv, "--check"]) == 1  # not drawn yet
    assert main(argv) == 0
    png = (images / "time_budget.png").read_bytes()
    assert png[:4] == b"\x89PNG"
    assert main([*argv, "--check"]) == 0
    # The repository's image is the one the record draws, byte for byte.
    shipped = ROOT / "docs" / "images" / "time_budget.png"
    drawn = render_images(Sources(StudyNumbers.read(DATA / "study")), shipped.parent)
    assert drawn[str(shipped)] == shipped.read_bytes() == png


def _evaluation(path: Path) -> Path:
    rows = [
        {"set": "sim-a", "predictor": "p", "movements": 3, "top1": 0.5, "ece": None},
        {"set": "sim-a", "predictor": "q", "movements": 3, "top1": 0.25, "ece": 0.1},
        {"set": "sim-b", "predictor": "p", "movements": 4, "top1": 0.125, "ece": 0.2},
        {"set": "sim-b", "predictor": "q", "movements": 4, "top1": 0.75, "ece": 0.3},
        {"set": "lasa", "predictor": "p", "movements": 9, "top1": 0.9, "ece": 0.4},
    ]
    path.write_text(json.dumps({"format": "lfdassist.evaluation", "summary": rows}), "utf-8")
    return path


@pytest.mark.parametrize(
    ("part", "shown"),
    [
        ("eval-range e.json top1 p sim-* 2", "0.12-0.50"),
        ("eval-range e.json top1 p * 1", "0.1-0.9"),
        ("eval-range e.json ece p sim-* 3", "0.200"),  # the missing value is left out
        ("eval-range e.json movements p lasa 0", "9"),
        ("eval-below e.json top1 q p sim-*", "1 of the 2"),
        ("eval-below e.json top1 p q *", "1 of the 2"),  # lasa has no q
        ("eval-sets e.json sim-*", "2"),
    ],
)
def test_evaluation_figures(tmp_path: Path, part: str, shown: str) -> None:
    _evaluation(tmp_path / "e.json")
    text = f"x <!-- generated: {part} -->?<!-- end generated --> y"
    assert render_docs(text, Sources(None, tmp_path), "p.md") == (
        f"x <!-- generated: {part} -->{shown}<!-- end generated --> y"
    )


def test_the_evaluation_table_is_the_reports(tmp_path: Path) -> None:
    _evaluation(tmp_path / "e.json")
    text = "<!-- generated: evaluation e.json -->\n<!-- end generated -->\n"
    lines = render_docs(text, Sources(None, tmp_path)).splitlines()[1:-1]
    assert lines[0] == "| set | predictor | n | top-1 share | ECE |"
    assert lines[1] == "|---|---|---|---|---|"
    assert lines[2] == "| sim-a | p | 3 | 0.500 | nan |"
    assert len(lines) == 7


def test_records_round_trip_and_their_parts(tmp_path: Path) -> None:
    path = tmp_path / "r.json"
    write_record(
        path,
        "a test",
        ("call", "median"),
        [("step", 1.5), ("", "2")],
        figures={"wall": "3.1 s"},
        tables={"more": (("a",), [("x",)])},
        command="cmd",
        measured="now",
    )
    record = read_record(path)
    assert (record.what, record.command, record.measured, record.source) == (
        "a test",
        "cmd",
        "now",
        "run",
    )
    assert record.rows == (("step", "1.5"), ("", "2"))
    text = (
        "<!-- generated: table r.json -->\n<!-- end generated -->\n"
        "<!-- generated: table r.json more -->\n<!-- end generated -->\n"
        "took <!-- generated: figure r.json wall -->?<!-- end generated -->.\n"
    )
    assert render_docs(text, Sources(None, tmp_path)) == (
        "<!-- generated: table r.json -->\n| call | median |\n| --- | --- |\n| step | 1.5 |\n"
        "| | 2 |\n<!-- end generated -->\n"
        "<!-- generated: table r.json more -->\n| a |\n| --- |\n| x |\n<!-- end generated -->\n"
        "took <!-- generated: figure r.json wall -->3.1 s<!-- end generated -->.\n"
    )


@pytest.mark.parametrize(
    ("part", "message"),
    [
        ("table r.json other", "p.md:1: record 'r.json' has no table 'other'"),
        ("figure r.json cpu", "p.md:1: record 'r.json' has no figure 'cpu'; it has wall"),
        ("table ../r.json", "expected a path inside"),
        ("table none.json", "none.json: no such record"),
        ("eval-range r.json top1 p * 2", "expected an evaluation"),
        ("results", "a study's part, but no study was given"),
        ("figure r.json", "expected <!-- generated: figure FILE KEY -->"),
    ],
)
def test_bad_record_parts_are_named(tmp_path: Path, part: str, message: str) -> None:
    write_record(tmp_path / "r.json", "x", ("a",), [("1",)], figures={"wall": "1 s"})
    with pytest.raises(InvalidInputError, match=re.escape(message)):
        render_docs(
            f"<!-- generated: {part} -->x<!-- end generated -->", Sources(None, tmp_path), "p.md"
        )


def test_bad_records_are_refused(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="row 1 has 1 cells; expected 2"):
        write_record(tmp_path / "r.json", "x", ("a", "b"), [("1",)])
    with pytest.raises(InvalidInputError, match="a record needs a table or figures"):
        write_record(tmp_path / "r.json", "x")
    assert not (tmp_path / "r.json").exists()
    (tmp_path / "r.json").write_text('{"format": "other"}', encoding="utf-8")
    with pytest.raises(InvalidInputError, match="expected a record with format"):
        read_record(tmp_path / "r.json")


def test_a_timed_command_is_recorded(tmp_path: Path) -> None:
    path = tmp_path / "t.json"
    assert timed(path, "nothing", [sys.executable, "-c", "pass"]) == 0
    record = read_record(path)
    assert set(record.figures) == {"wall", "cpu"}
    assert all(re.fullmatch(r"\d+\.\d s", v) for v in record.figures.values())
    assert record.command.endswith("-c pass")
    # A failing command records nothing.
    assert timed(tmp_path / "f.json", "fails", [sys.executable, "-c", "raise SystemExit(3)"]) == 3
    assert not (tmp_path / "f.json").exists()


def test_a_cell_of_a_record(tmp_path: Path) -> None:
    write_record(
        tmp_path / "r.json",
        "x",
        ("call", "median", "p99"),
        [("`step`, 3 goals", "24.0", "95"), ("`step`, 100 goals", "178.1", "4285")],
        tables={"more": (("a b", "c"), [("x", "1"), ("x", "2")])},
    )
    sources = Sources(None, tmp_path)
    cases = {
        'cell r.json - "`step`, 100 goals" median': "178.1",
        "cell r.json - #1 #3": "95",
        'cell r.json more #2 "a b"': "x",
        "cell r.json more #2 c": "2",
    }
    for spec, shown in cases.items():
        text = f"<!-- generated: {spec} -->?<!-- end generated -->"
        assert render_docs(text, sources) == text.replace("?", shown), spec
    bad = {
        "cell r.json - nothing median": "no row 'nothing'",
        "cell r.json more x c": "2 (use #N) row 'x'",
        "cell r.json - #3 median": "row #3: the table has 2 rows",
        "cell r.json - #1 p50": "no column 'p50'",
        "cell r.json other #1 #1": "record 'r.json' has no table 'other'",
        "cell r.json - #1": "expected <!-- generated: cell FILE NAME ROW COLUMN -->",
        'cell r.json - "#1 #1': "No closing quotation",
    }
    for spec, message in bad.items():
        with pytest.raises(InvalidInputError, match=r"^p\.md:1: .*" + re.escape(message)):
            render_docs(f"<!-- generated: {spec} -->?<!-- end generated -->", sources, "p.md")


def test_the_ratio_of_two_methods(sources: Sources) -> None:
    numbers = sources.numbers("")
    column = MEASURES["time"].column  # the users' mean time
    row = numbers.summary.set_index("method")[column]
    assert f"{row['direct'] / row['dmp']:.2f}" == "1.12"  # the README's speed-up
    text = "<!-- generated: ratio time direct dmp -->?<!-- end generated -->"
    assert render_docs(text, numbers) == text.replace("?", "1.12")
    # Over two populations, the lowest and the highest.
    other = numbers.summary.copy()
    other["population"] = "other"
    other.loc[other["method"] == "dmp", column] = row["direct"] / 2
    two = StudyNumbers(
        numbers.folder,
        {**numbers.settings, "populations": ["people", "other"]},
        pd.concat([numbers.summary, other], ignore_index=True),
    )
    assert render_docs(text, two) == text.replace("?", "1.12-2.00")
    with pytest.raises(InvalidInputError, match="unknown column 'nothing'"):
        render_docs(text.replace("time", "nothing"), two, "p.md")


def test_a_timing_suite_run_is_recorded(tmp_path: Path) -> None:
    figures = [
        {"name": "study.throughput.kinematic", "unit": "sim s/s", "median": 2069.4,
         "p99": 1785.04, "target": 2000, "rate": True, "samples": 5, "description": "d"},
        {"name": "dmp_controller.step.3_goals", "unit": "us", "median": 15.6789,
         "p99": 47.71, "target": None, "rate": False, "samples": 2000, "description": "d"},
    ]  # fmt: skip
    machine = {"cpu": "cpu", "cores": 2, "platform": "Linux", "versions": {"python": "3.11"}}
    source = tmp_path / "suite.json"
    source.write_text(json.dumps({"machine": machine, "figures": figures}), encoding="utf-8")
    target = tmp_path / "r.json"
    assert records_main(["suite", str(source), str(target), "--only", "study."]) == 0
    record = read_record(target)
    assert record.rows == (("study.throughput.kinematic", "sim s/s", "2069", "1785", "2000"),)
    assert dict(record.figures) == {"study.throughput.kinematic": "2069"}
    assert record.measured == "cpu, 2 cores, Linux, Python 3.11, NumPy ?"
    assert record.command.endswith("suite " + f"{source} {target} --only study.")
    everything = suite_record(source, target)
    assert everything.rows[1] == ("dmp_controller.step.3_goals", "us", "15.68", "47.71", "")
    with pytest.raises(InvalidInputError, match=r"no figure starts with sim\."):
        suite_record(source, target, ["sim."])
    source.write_text('{"figures": [{"name": "x"}]}', encoding="utf-8")
    with pytest.raises(InvalidInputError, match="expected the timing suite's JSON"):
        suite_record(source, target)


def test_where_a_records_figures_come_from(tmp_path: Path) -> None:
    write_record(tmp_path / "r.json", "x", ("a",), [("1",)], command="cmd --x", measured="today")
    write_record(tmp_path / "t.json", "x", ("a",), [("1",)], source="transcribed from a page")
    text = "(<!-- generated: about r.json -->?<!-- end generated -->)"
    assert render_docs(text, Sources(None, tmp_path)) == text.replace("?", "`cmd --x`, today")
    measured = "(<!-- generated: measured r.json -->?<!-- end generated -->)"
    assert render_docs(measured, Sources(None, tmp_path)) == measured.replace("?", "today")
    other = text.replace("r.json", "t.json")
    assert render_docs(other, Sources(None, tmp_path)) == other.replace(
        "?", "transcribed from a page"
    )


def _descriptive(lines: list[str], first: int) -> bool:
    return first > 0 and lines[first - 1].strip() == DESCRIPTIVE


@pytest.mark.parametrize("page", DESCRIBED)
def test_no_table_of_results_is_typed_by_hand_on_the_described_pages(page: str) -> None:
    text = (ROOT / page).read_text(encoding="utf-8")
    assert _hand_typed_tables(text) == [], page
    # A table that is not descriptive holds no figure outside its generated parts.
    lines = text.splitlines()
    kept = [
        line if not any(first <= k <= last and _descriptive(lines, first)
                        for first, last in _tables(text)) else ""
        for k, line in enumerate(lines)
    ]  # fmt: skip
    assert _bare_figures("\n".join(kept)) == [], page
    # The page's results are generated: more parts than tables of results.
    assert len(BEGIN.findall(text)) >= 5, page


def _study(folder: Path, **changes: float) -> Path:
    """A copy of the default study's record, with summary cells changed (``method.column``)."""
    shutil.copytree(DATA / "study", folder)
    summary = pd.read_csv(folder / "summary.csv")
    for key, value in changes.items():
        method, column = key.split(".")
        summary[column] = summary[column].astype(float)
        summary.loc[summary["method"] == method, column] = value
    summary.to_csv(folder / "summary.csv", index=False)
    return folder


def _part(spec: str, sources: Sources) -> str:
    text = f"<!-- generated: {spec} -->?<!-- end generated -->"
    rendered = render_docs(text, sources, "p.md")
    return rendered.removeprefix(text.split("?")[0]).removesuffix("<!-- end generated -->")


@pytest.mark.parametrize(
    ("spec", "shown"),
    [
        ("stat people time p", "0.011"),  # as the report prints it
        ("stat people time w", "0.75"),
        ("stat people time min-p", "0.0025"),
        ("stat people time conover dmp direct", "< 0.001"),
        ("stat people time conover direct hindsight", "1"),  # stored as hindsight vs direct
        ("stat people time diff dmp direct", "-11.6"),
        ("stat people time diff direct dmp", "11.6"),
        ("stat people time diff-ci dmp direct", "[-14.2, -9.0]"),
        ("stat people time diff-ci direct dmp", "[9.0, 14.2]"),
        ("stat people inputs conover dmp direct", "0.0012"),
        ("stat people angle diff dmp hindsight", "-1.33"),  # rad, 2 decimals
        ("stat people order p", "0.85"),
        ("value plan_s+switch_s dmp people", "45.0"),  # 31.640 + 13.365
        ("less inputs_success dmp direct", "9"),  # 1661.7 against 1830.4
        ("failed hindsight people", "4 of 30"),
    ],
)
def test_the_studys_statistics_and_sums(sources: Sources, spec: str, shown: str) -> None:
    assert _part(spec, sources) == shown


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("stat others time p", "stats.json has no population 'others'; it has people"),
        ("stat people speed p", "no test 'speed' for 'people'"),
        ("stat people time conover dmp distance", "no pair dmp vs distance in conover_p"),
        ("stat people time median", "expected <!-- generated: stat POPULATION TEST"),
        ("stat people time diff dmp", "expected <!-- generated: stat POPULATION TEST"),
        ("value time_s+angle_rad dmp people", "a sum of columns with different rounding"),
        ("table@study x.json", "a study's part may name another study"),
        ("value@nowhere time dmp people", "nowhere/study.json: missing"),
    ],
)
def test_bad_study_parts_are_named(sources: Sources, spec: str, message: str) -> None:
    with pytest.raises(InvalidInputError, match=r"^p\.md:1: .*" + re.escape(message)):
        _part(spec, sources)


def test_a_study_part_of_another_study(tmp_path: Path) -> None:
    _study(tmp_path / "other", **{"dmp.time_user_mean": 50.04, "direct.time_user_mean": 100.0})
    sources = Sources(StudyNumbers.read(DATA / "study"), tmp_path)
    assert _part("value time dmp people", sources) == "97.3"  # the default study
    assert _part("value@other time dmp people", sources) == "50.0"
    assert _part("ratio@other time direct dmp", sources) == "2.00"
    # The other study's stats.json is its own: without one, its statistics are refused.
    (tmp_path / "other" / "stats.json").unlink()
    fresh = Sources(StudyNumbers.read(DATA / "study"), tmp_path)
    with pytest.raises(InvalidInputError, match=r"has no stats\.json"):
        _part("stat@other people time p", fresh)
    assert _part("stat people time p", fresh) == "0.011"


def test_a_table_of_studies_is_recorded(tmp_path: Path) -> None:
    _study(tmp_path / "a")
    _study(tmp_path / "b", **{"dmp.time_user_mean": 61.26, "dmp.away_share": 0.0333})
    target = tmp_path / "t.json"
    argv = ["studies", str(target), "two studies", "form"]
    argv += ["--column", "time (s)", "{dmp:time} s, {dmp:success}"]
    argv += ["--column", "away", "{dmp:away_share:1} %, {dmp:away_share} %"]
    argv += ["--column", "who", "{population}: {distance:time}"]  # no distance: empty
    argv += ["--row", "default", str(tmp_path / "a"), "people"]
    argv += ["--row", "other", str(tmp_path / "b"), "people"]
    assert study_records_main(argv) == 0
    record = read_record(target)
    assert record.header == ("form", "time (s)", "away", "who")
    assert record.rows == (
        ("default", "97.3 s, 100 %", "3.3 %, 3 %", ""),
        ("other", "61.3 s, 100 %", "3.3 %, 3 %", ""),
    )
    # A share of liquid lost is shown with the success, as the results table shows it.
    _study(tmp_path / "c", **{"dmp.success_rate": 0.5, "dmp.liquid_lost_rate": 0.25})
    one = studies_record(
        target, "x", "f", [("c", "{dmp:success}")], [("c", tmp_path / "c", "people")]
    )
    assert one.rows == (("c", "50 % (25 % liquid lost)"),)
    for columns, rows, message in [
        ([("c", "{dmp:speed}")], [("c", tmp_path / "c", "people")], "unknown column 'speed'"),
        ([("c", "{dmp:time}")], [("c", tmp_path / "c", "axis")], "has no population 'axis'"),
        ([("c", "{dmp:time}")], [("c", tmp_path / "none", "people")], "missing"),
        ([("c", "{dmp:time}")], [], "expected at least one row"),
    ]:
        with pytest.raises(InvalidInputError, match=re.escape(message)):
            studies_record(tmp_path / "u.json", "x", "f", columns, rows)
    assert not (tmp_path / "u.json").exists()


def test_the_size_of_folders_is_recorded(tmp_path: Path) -> None:
    (tmp_path / "s" / "logs").mkdir(parents=True)
    (tmp_path / "s" / "logs" / "a.parquet").write_bytes(b"x" * 1_500_000)
    (tmp_path / "s" / "summary.csv").write_bytes(b"x" * 500_000)
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "big").write_bytes(b"x" * 12_400_000)
    rows = [("small", tmp_path / "s"), ("big", tmp_path / "t")]
    record = sizes_record(tmp_path / "r.json", "sizes", rows)
    assert record.rows == (("small", "2.0 MB", "1.5 MB"), ("big", "12 MB", ""))
    assert dict(record.figures) == {
        "small": "2.0 MB", "small.logs": "1.5 MB", "big": "12 MB", "big.logs": "",
    }  # fmt: skip
    with pytest.raises(InvalidInputError, match="no such folder"):
        sizes_record(tmp_path / "r.json", "sizes", [("x", tmp_path / "none")])


def test_the_users_calibration_is_recorded(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import numpy as np

    import lfdassist.study._study_records as study_records
    from lfdassist.study._calibrate import CALIBRATION_TARGETS, CalibrationRow, UserCalibration

    def calibrate(population: str, users: int, trials: int, seed: int) -> UserCalibration:
        means = {"time": 103.84 + seed, "inputs": 1826.2, "switching_share": 0.1724}
        rows = tuple(
            CalibrationRow(t, means[t.measure], 1.0, 0.9 * means[t.measure],
                           1.1 * means[t.measure], True)
            for t in CALIBRATION_TARGETS
        )  # fmt: skip
        return UserCalibration(population, users, trials, rows, 1.0 - seed / 24, {}, {}, {})

    monkeypatch.setattr(study_records, "calibrate_users", calibrate)
    record = calibration_record(tmp_path / "c.json", (0, 1), users=24, command="cmd")
    assert record.header == ("target", "people", "seed 0", "seed 1")
    assert record.rows[0] == ("completion time, s", "103", "103.8 [93.5, 114.2]",
                              "104.8 [94.4, 115.3]")  # fmt: skip
    assert record.rows[1][1:3] == ("2612", "1826 [1644, 2009]")
    assert record.rows[2][1:3] == ("17.4 %", "17.2 % [15.5, 19.0]")
    assert record.rows[3] == ("trials finished", "all", "24 of 24", "23 of 24")
    assert dict(record.figures) == {"inputs_short": "30 %", "inputs_longer": "43 %"}
    assert np.isclose(1826.2 / 2612, 0.70, atol=0.005)  # the 30 % short
