"""One figure per measure: the console, report.md's Table I and the generated docs agree.

Each output is written as the study writes it and read back as text; the figures are
compared as the strings a reader sees.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.cli import main
from lfdassist.study import MEASURES, console_table, trial_plan, write_report
from lfdassist.study._docs import StudyNumbers, render_docs

METHODS = ["dmp", "hindsight", "direct"]
SHOWN = ("time", "success_rate", "time_success", "inputs_success", "angle")
"""The measures that the console, Table I and the docs' results table all show."""

DOC = "<!-- generated: results -->\n<!-- end generated -->\n"
SMALL = ["--users", "2", "--trials", "1", "--max-time", "12", "--workers", "1", "--no-progress"]


def _first(cell: str) -> str:
    """The figure of a cell: ``97.3`` of ``97.3 ± 10.7 [...]``, ``87`` of ``87 % (...)``."""
    return cell.split()[0] if cell.strip() else cell


def _markdown_rows(text: str) -> list[dict[str, str]]:
    """The first Markdown table of ``text`` as rows of header -> cell."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| "))
    table = []
    for line in lines[start:]:
        if not line.startswith("| "):
            break
        table.append([c.strip() for c in line.strip().strip("|").split("|")])
    return [dict(zip(table[0], row, strict=True)) for row in table[2:]]


def _table_i(report: str) -> dict[tuple[str, str], dict[str, str]]:
    section = report.split("## Table I, side by side with the paper")[1].split("\n## ")[0]
    rows = _markdown_rows(section)
    return {
        (r["population"], r["method"]): {n: _first(r[MEASURES[n].label]) for n in SHOWN}
        for r in rows
    }


def _console(text: str) -> dict[tuple[str, str], dict[str, str]]:
    lines = [line for line in text.splitlines() if line.strip()]
    start = next(i for i, line in enumerate(lines) if line.startswith("population"))
    head = re.split(r"\s{2,}", lines[start].strip())
    out = {}
    for line in lines[start + 1 :]:
        cells = re.split(r"\s{2,}", line.strip())
        if len(cells) != len(head):
            break
        row = dict(zip(head, cells, strict=True))
        out[(row["population"], row["method"])] = {n: _first(row[MEASURES[n].label]) for n in SHOWN}
    return out


def _docs(folder: Path) -> dict[tuple[str, str], dict[str, str]]:
    text = render_docs(DOC, StudyNumbers.read(folder), "page.md")
    return {
        (r["population"], r["method"]): {
            n: _first(r[MEASURES[n].label]).replace("\u2013", "n/a") for n in SHOWN
        }
        for r in _markdown_rows(text)
    }


def _trials() -> pd.DataFrame:
    """Three users x 3 trials per method; hindsight fails trial 0 of every user and trial 2
    of user 1, so its users succeed 2, 1 and 2 times: the trial mean of the time of its
    successful trials (74.4 s) differs from the users' mean (74.3 s)."""
    rows = []
    base = {"dmp": 60.0, "hindsight": 70.0, "direct": 100.0}
    for spec in trial_plan(3, 3, METHODS, population="people"):
        failed = spec.method == "hindsight" and (
            spec.trial == 0 or (spec.user, spec.trial) == (1, 2)
        )
        time = base[spec.method] + 3.0 * spec.user + spec.trial
        rows.append(
            {
                "key": spec.key,
                "population": spec.population,
                "user": spec.user,
                "method": spec.method,
                "label": spec.label,
                "trial": spec.trial,
                "order": spec.order,
                "seed": spec.seed,
                "time": 180.0 if failed else time,
                "duration": 20.0 if failed else time,
                "outcome": "liquid lost" if failed else "success",
                "success": not failed,
                "inputs": 100.0 if failed else 25.0 * time + 0.37 * spec.user,
                "input_seconds": 1.0 if failed else 0.25 * time,
                "angle": {"dmp": 1.0, "hindsight": 1.3}.get(spec.method, np.nan)
                + 0.013 * spec.user,
                "angle_full": np.nan,
                "mode_switches": 2 if failed else 20,
                "switching_share": 0.17,
                "spill": 0.0,
                "poured": 0.0,
                "accuracy": 0.8,
                "time_to_stable": 1.0,
            }
        )
    return pd.DataFrame(rows)


def test_the_report_the_console_and_the_docs_show_one_figure_per_measure(
    tmp_path: Path,
) -> None:
    trials = _trials()
    write_report(trials, METHODS, tmp_path, {"users": 3}, code={"lfdassist": "0"})
    settings = {"methods": METHODS, "populations": ["people"], "users": 3, "trials": 3}
    (tmp_path / "study.json").write_text(json.dumps(settings), encoding="utf-8")
    summary = pd.read_csv(tmp_path / "summary.csv")
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    table, console, docs = _table_i(report), _console(console_table(summary)), _docs(tmp_path)
    labels = {("people", m) for m in ("DMP-based", "hindsight", "direct")}
    assert set(table) == set(console) == set(docs) == labels
    for key in labels:
        assert table[key] == console[key] == docs[key], key
    hindsight = table[("people", "hindsight")]
    # The users' mean, not the trial mean of the same trials (74.4 s).
    assert hindsight["time_success"] == "74.3" and hindsight["success_rate"] == "56"
    trial_mean = summary.set_index("method").loc["hindsight", "time_success_s"]
    assert f"{trial_mean:.1f}" == "74.4"
    assert table[("people", "DMP-based")]["angle"] == "1.01"
    assert table[("people", "direct")]["angle"] == "n/a"
    # The verdicts quote the same figures, the hypotheses stated before them.
    assert report.index("- **H1**: direct control") < report.index("### Verdicts")
    dmp, direct = table[("people", "DMP-based")], table[("people", "direct")]
    assert f"time: direct {direct['time']} vs dmp {dmp['time']}" in report
    assert f"inputs: direct {direct['inputs_success']} vs dmp {dmp['inputs_success']}" in report
    # One name for the method, the paper's as a note only.
    assert report.count("POMDP") == 1 and '"POMDP-based"' in report


@pytest.mark.slow
def test_a_study_run_from_the_command_line_shows_the_same_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "study"
    assert main(["study", *SMALL, "--population", "direct,axis", "--out", str(out)]) == 0
    console = _console(capsys.readouterr().out)
    report = (out / "report.md").read_text(encoding="utf-8")
    table, docs = _table_i(report), _docs(out)
    assert len(table) == 6 and set(table) == set(console) == set(docs)
    for key in table:
        assert table[key] == console[key] == docs[key], key
    # Titles that match the files: the first trial's log is ``..._t00``.
    assert "trial 0 (direct_u000_dmp_t00)" in report
    assert (out / "logs" / "direct_u000_dmp_t00.parquet").is_file()
