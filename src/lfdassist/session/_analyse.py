"""Analysis of the sessions: the study's report from real trials, plus the questionnaire.

:func:`analyse_sessions` opens the database read-only, joins the blinding key to the
valid trials and the answers, and writes

- ``trials.parquet``: one row per valid trial in the study's layout (its spec columns,
  population ``participants``, then :class:`lfdassist.study.TrialMetrics`), with the
  participant's pseudonym in ``participant``; a trial stored without the time budget
  (:class:`lfdassist.study.TimeBudget`, recorded by an earlier lfdassist) gets it from
  its step log, NaN where the log is gone or lacks its columns;
- ``summary.csv``, ``stats.json``, ``figures/*.png``, ``report.md``: the study's own
  report (:func:`lfdassist.study.write_report`) of those trials;
- ``ratings.csv``: one row per participant and method with every answer;
- ``table_ii.csv``: the paper's Table II layout, the mean rating per method and
  statement with its standard deviation, median and count;
- ``stats.json`` gains ``subjective``: Friedman and Conover per rated item with
  participants as blocks, and the H3 verdict; ``report.md`` gains their section and
  the box plots ``figures/rating_<item>.png`` (the paper's Figs. 7-10).
"""

from __future__ import annotations

import json
import math
import os
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pandas as pd

from lfdassist.errors import DataFileError, InvalidInputError
from lfdassist.io import check_writable, read_table, write_table, write_text_atomic
from lfdassist.session._questionnaire import SCALES
from lfdassist.session._store import SessionStore
from lfdassist.sim import DT
from lfdassist.study import (
    FriedmanResult,
    TimeBudget,
    block_matrix,
    box_plot,
    friedman_conover,
    markdown_table,
    time_budget,
    write_report,
)

__all__ = [
    "POPULATION",
    "SessionAnalysis",
    "analyse_sessions",
    "export_tables",
    "h3_verdict",
    "table_ii",
]

POPULATION = "participants"
"""The population name of the real participants in the study's tables."""

ALPHA = 0.05
_LABELS = {"dmp": "DMP-based", "hindsight": "hindsight", "direct": "direct"}


@dataclass(frozen=True, eq=False)
class SessionAnalysis:
    """What :func:`analyse_sessions` produced.

    Attributes
    ----------
    trials : pandas.DataFrame
    ratings : pandas.DataFrame
    table_ii : pandas.DataFrame
    subjective : dict of str to FriedmanResult
    h3 : (bool or None, str)
    warnings : tuple of str
        What the analysis found odd but analysed (a method this lfdassist does not
        know, say); the command prints each on stderr.
    """

    trials: pd.DataFrame
    ratings: pd.DataFrame
    table_ii: pd.DataFrame
    subjective: dict[str, FriedmanResult]
    h3: tuple[bool | None, str]
    warnings: tuple[str, ...] = ()


def _method(
    store: SessionStore, key: dict[tuple[str, int], str], code: str, label: int, where: str
) -> str:
    """The method behind ``label`` for ``code`` by the blinding key, one of the study's."""
    settings = store.settings()
    assert settings is not None
    method = key.get((code, label))
    if method is None:
        raise InvalidInputError(
            f"{store.path}: {where}: participant {code!r} has no method {label} in the blinding key"
        )
    if method not in settings.methods:
        raise InvalidInputError(
            f"{store.path}: blinding key: participant {code!r} method {label} is {method!r}, "
            f"not one of the study's methods {list(settings.methods)}"
        )
    return method


def _trials_table(store: SessionStore) -> pd.DataFrame:
    key = {(c, label): m for c, label, m in store.blinding_key()}
    rows = []
    count: dict[tuple[str, str], int] = {}
    order: dict[str, int] = {}
    for t in store.trials():
        if t["kind"] != "trial" or not t["valid"]:
            continue
        method = _method(store, key, t["code"], t["label"], f"trial {t['id']}")
        store.log_file(str(t["log_path"]), t["id"])  # confined to the session's logs
        k = count.get((t["code"], method), 0)
        count[(t["code"], method)] = k + 1
        position = order.get(t["code"], 0)
        order[t["code"]] = position + 1
        spec = {
            "key": f"{t['code']}_{method}_t{k:02d}",
            "population": POPULATION,
            "user": int(t["position"]),
            "method": method,
            "label": int(t["label"]),
            "trial": k,
            "order": position,
            "seed": 0,
        }
        metrics = {**t["metrics"], **_budget(store, t, method)}
        rows.append({**spec, **metrics, "participant": t["code"], "log": t["log_path"]})
    return pd.DataFrame(rows)


_BUDGET_FIELDS = tuple(f.name for f in fields(TimeBudget))


def _budget(store: SessionStore, trial: dict[str, object], method: str) -> dict[str, float]:
    """The time budget of a trial stored without one, from its step log (else nothing).

    A log that is gone or unreadable gives NaN for every part.
    """
    metrics = trial["metrics"]
    assert isinstance(metrics, dict)
    if all(name in metrics for name in _BUDGET_FIELDS):
        return {}
    try:
        log = read_table(store.log_file(str(trial["log_path"]), trial["id"]))
    except DataFileError:
        return dict.fromkeys(_BUDGET_FIELDS, math.nan)
    return time_budget(log, DT, assisted=method != "direct").as_dict()


def _ratings(store: SessionStore) -> pd.DataFrame:
    settings = store.settings()
    assert settings is not None
    key = {(c, label): m for c, label, m in store.blinding_key()}
    positions = {p["code"]: p["position"] for p in store.participants()}
    scales = {i.id: i.scale for i in settings.items}
    rows: dict[tuple[str, int], dict[str, object]] = {}
    for code, label, name, value in store.answers():
        where = f"answer of {code!r} to {name!r} about method {label}"
        row = rows.setdefault(
            (code, label),
            {
                "participant": code,
                "user": positions[code],
                "method": _method(store, key, code, label, where),
                "label": label,
                "trial": 0,
            },
        )
        row[name] = _answer(store, scales.get(name, "text"), value, where)
    frame = pd.DataFrame(list(rows.values()))
    for item in settings.items:
        if item.id not in frame and not frame.empty:
            frame[item.id] = np.nan if item.scale != "text" else ""
    if not frame.empty and all(f"sus_{k}" in frame for k in range(1, 11)):
        odd = sum(frame[f"sus_{k}"] - 1 for k in (1, 3, 5, 7, 9))
        even = sum(5 - frame[f"sus_{k}"] for k in (2, 4, 6, 8, 10))
        frame["sus_score"] = 2.5 * (odd + even)
    tlx = [i.id for i in settings.items if i.scale == "tlx"]
    if tlx and not frame.empty:
        frame["tlx_raw"] = frame[tlx].mean(axis=1)
    return frame


def _answer(store: SessionStore, scale: str, value: str, where: str) -> str | float:
    """A stored answer as analysed: text, or a rating checked against its scale."""
    bounds = SCALES.get(scale)
    if bounds is None:
        return value
    low, high, step = bounds
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not (math.isfinite(number) and number == int(number)):
        raise InvalidInputError(
            f"{store.path}: {where}: {value[:40]!r} is not a whole number on the {scale} scale"
        )
    if not (low <= number <= high) or (int(number) - low) % step:
        raise InvalidInputError(
            f"{store.path}: {where}: {value} is outside the {scale} scale ({low} to {high}"
            + (f" in steps of {step})" if step != 1 else ")")
        )
    return number


def _rated(store: SessionStore, ratings: pd.DataFrame) -> list[tuple[str, str]]:
    """``(column, text)`` of every numeric measure of the questionnaire."""
    settings = store.settings()
    assert settings is not None
    out = [(i.id, i.text) for i in settings.items if i.scale != "text"]
    out += [(c, c) for c in ("sus_score", "tlx_raw") if c in ratings]
    return out


def table_ii(
    ratings: pd.DataFrame, items: list[tuple[str, str]], methods: list[str]
) -> pd.DataFrame:
    """Table II layout: per statement and method, mean rating, SD, median and count."""
    rows = []
    for column, text in items:
        for m in methods:
            values = ratings.loc[ratings["method"] == m, column].dropna().to_numpy(dtype=float)
            rows.append(
                {
                    "item": column,
                    "statement": text,
                    "method": m,
                    "mean": float(values.mean()) if values.size else math.nan,
                    "sd": float(values.std(ddof=1)) if values.size > 1 else math.nan,
                    "median": float(np.median(values)) if values.size else math.nan,
                    "n": int(values.size),
                }
            )
    return pd.DataFrame(rows)


def h3_verdict(results: dict[str, FriedmanResult]) -> tuple[bool | None, str]:
    """H3: the DMP method gives a higher feeling of control than hindsight optimization.

    Holds when the mean rating of "I felt in control." is higher with ``dmp`` than with
    ``hindsight``, the Friedman test across methods has p < 0.05 and Conover's post-hoc
    test of the pair has p < 0.05.
    """
    res = results.get("control")
    if res is None or not {"dmp", "hindsight"} <= set(res.methods):
        return None, "needs the dmp and hindsight methods, the control statement and 2 participants"
    higher = res.means["dmp"] > res.means["hindsight"]
    p = res.posthoc[("dmp", "hindsight")]
    holds = bool(higher and res.pvalue < ALPHA and p < ALPHA)
    reason = "" if holds else ("not significantly; " if higher else "it is not higher; ")
    return holds, (
        f"{reason}'I felt in control.': dmp {res.means['dmp']:.2f} vs hindsight "
        f"{res.means['hindsight']:.2f} (Friedman p {res.pvalue:.3g}, Conover p {p:.3g}, "
        f"{res.n_blocks} participants)"
    )


def analyse_sessions(
    db: str | os.PathLike[str],
    out: str | os.PathLike[str],
    say: Callable[[str], None] | None = None,
) -> SessionAnalysis:
    """Write the study's report of the sessions in ``db`` and the subjective measures.

    The database is opened read-only: nothing is written into it (a database in a
    read-only folder is read from a private copy). Every row is checked, and ``out``
    too, before anything is written: a rating outside its scale, metrics that are not
    JSON, a log path outside the session's logs folder, a method missing from the
    blinding key are each refused in one line naming the row.

    Parameters
    ----------
    db : path-like
        The session database.
    out : path-like
        Output folder (created).
    say : callable, optional
        Called with a line when the checked trials are read and the report's writing
        starts, and one when it is written, each with its duration in seconds.

    Returns
    -------
    SessionAnalysis
    """
    # The stages' lines: the report of 90 trials took 7 s here with nothing said.
    tell = say if say is not None else (lambda text: None)
    started = time.perf_counter()
    store = SessionStore(db, readonly=True)
    try:
        settings = store.settings()
        if settings is None:
            raise InvalidInputError(f"{db}: no study in the database")
        methods = list(settings.methods)
        trials = _trials_table(store)
        if trials.empty:
            raise InvalidInputError(f"{db}: no valid trial to analyse yet")
        ratings = _ratings(store)
        items = _rated(store, ratings) if not ratings.empty else []
    finally:
        store.close()
    from lfdassist.assist import CONTROLLERS

    notes = tuple(
        f"{db}: method {m!r} is not one this lfdassist knows ({', '.join(CONTROLLERS)}); "
        "analysed under its stored name"
        for m in methods
        if m not in CONTROLLERS
    )
    folder = Path(out)
    _check_out(folder, Path(db))
    # Said once every row and ``out`` are checked, so that a refusal stays one line.
    tell(
        f"{len(trials)} trials of {trials['participant'].nunique()} participant(s) read "
        f"({time.perf_counter() - started:.1f} s); writing the report"
    )
    started = time.perf_counter()
    folder.mkdir(parents=True, exist_ok=True)
    write_table(trials, folder / "trials.parquet")
    report_settings: dict[str, object] = {
        "study": settings.name,
        "participants": trials["participant"].nunique(),
        "trials per method": settings.trials,
        "methods": ", ".join(methods),
        "backend": settings.backend,
        "max time (s)": settings.max_time,
        "practice (s)": settings.practice_time,
        "counterbalancing": settings.design,
    }
    write_report(
        trials, methods, folder, report_settings, heading=f"Study with people: {settings.name}"
    )
    table = table_ii(ratings, items, methods) if items else pd.DataFrame()
    results: dict[str, FriedmanResult] = {}
    figures = []
    if items:
        write_table(ratings, folder / "ratings.csv")
        write_table(table, folder / "table_ii.csv")
        for column, text in items:
            if len(block_matrix(ratings, column, methods)) >= 2:
                # Every participant giving every method the same rating: no ranks, p NaN.
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    results[column] = friedman_conover(ratings, column, methods)
            name = f"figures/rating_{column}.png"
            box_plot(ratings, column, methods, folder / name, text[:60], "rating")
            figures.append((column, name))
    h3 = h3_verdict(results)
    stats_path = folder / "stats.json"
    payload = json.loads(stats_path.read_text(encoding="utf-8"))
    payload["subjective"] = {
        "statistics": {k: r.to_dict() for k, r in results.items()},
        "hypotheses": {"H3": {"holds": h3[0], "evidence": h3[1]}},
    }
    write_text_atomic(stats_path, json.dumps(payload, indent=1, allow_nan=True) + "\n")
    report = (folder / "report.md").read_text(encoding="utf-8")
    report += _subjective_markdown(table, results, h3, figures, methods, ratings)
    write_text_atomic(folder / "report.md", report)
    tell(f"  report written ({time.perf_counter() - started:.1f} s)")
    return SessionAnalysis(trials, ratings, table, results, h3, notes)


def _check_out(folder: Path, db: Path) -> None:
    """Refuse an output folder that is a file (the database, say) or cannot be written."""
    if folder.exists() and not folder.is_dir():
        what = "the database itself" if folder.resolve() == db.resolve() else "a file"
        raise InvalidInputError(f"{folder}: --out is {what}; expected an output folder")
    check_writable(folder / "report.md")


def _subjective_markdown(
    table: pd.DataFrame,
    results: dict[str, FriedmanResult],
    h3: tuple[bool | None, str],
    figures: list[tuple[str, str]],
    methods: list[str],
    ratings: pd.DataFrame,
) -> str:
    word = {True: "holds", False: "does not hold", None: "not tested"}[h3[0]]
    lines = ["", "## Subjective measures", "", f"- **H3: {word}.** {h3[1]}.", ""]
    lines += [
        "H3: the DMP method gives a higher feeling of control than hindsight optimization "
        "(Friedman test across methods with participants as blocks, Conover post-hoc, 0.05).",
        "",
        "### Table II: mean rating (SD), 1 = strongly disagree, 7 = strongly agree",
        "",
    ]
    if table.empty:
        return "\n".join([*lines, "No questionnaire answered yet.", ""])
    head = ["statement", *[_LABELS.get(m, m) for m in methods]]
    lines += ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for _, part in table.groupby("item", sort=False):
        cells = [str(part["statement"].iloc[0])]
        for m in methods:
            r = part[part["method"] == m].iloc[0]
            sd = "" if not math.isfinite(r["sd"]) else f" ({r['sd']:.2f})"
            cells.append("n/a" if not math.isfinite(r["mean"]) else f"{r['mean']:.2f}{sd}")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "### Friedman and Conover per item", ""]
    stats_rows = []
    for item, res in results.items():
        row: dict[str, object] = {"item": item, "Friedman p": res.pvalue, "blocks": res.n_blocks}
        for i, a in enumerate(methods):
            for b in methods[i + 1 :]:
                row[f"{a} vs {b}"] = res.posthoc[(a, b)]
        stats_rows.append(row)
    if stats_rows:
        lines += [markdown_table(pd.DataFrame(stats_rows)), ""]
    else:
        lines += ["Needs at least two participants with every method rated.", ""]
    if "comments" in ratings:
        said = ratings[ratings["comments"].astype(str).str.strip() != ""]
        said = said[said["comments"].notna()]
        if not said.empty:
            lines += ["### Comments", ""]
            lines += [f"- {r.participant}, {r.method}: {r.comments}" for r in said.itertuples()]
            lines.append("")
    lines += ["### Figures", ""]
    lines += [f"![{item}]({name})" for item, name in figures]
    lines.append("")
    return "\n".join(lines)


def export_tables(db: str | os.PathLike[str], out: str | os.PathLike[str]) -> list[Path]:
    """Every table of the database as CSV in ``out``, the database opened read-only.

    Writes ``participants.csv``, ``blinding_key.csv`` (keep it apart from the rest while
    the study is blind), ``trials.csv`` (one row per practice block and trial, valid or
    not, with its measures) and ``answers.csv``.

    Returns
    -------
    list of Path
        The files written.
    """
    store = SessionStore(db, readonly=True)
    try:
        participants = pd.DataFrame(store.participants())
        key = pd.DataFrame(store.blinding_key(), columns=["participant", "label", "method"])
        rows = []
        for t in store.trials():
            metrics = t.pop("metrics")
            rows.append({**t, **metrics})
        trials = pd.DataFrame(rows)
        answers = pd.DataFrame(store.answers(), columns=["participant", "label", "item", "value"])
    finally:
        store.close()
    folder = Path(out)
    paths = []
    for name, frame in (
        ("participants", participants),
        ("blinding_key", key),
        ("trials", trials),
        ("answers", answers),
    ):
        path = folder / f"{name}.csv"
        write_table(frame, path)
        paths.append(path)
    return paths
