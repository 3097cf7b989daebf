"""The session tool: design, database, questionnaire, runners, analysis (no browser)."""

from __future__ import annotations

import hashlib
import itertools
import json
import re
import sqlite3
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.errors import InvalidInputError
from lfdassist.session import (
    PAPER_ITEMS,
    SCHEMA_VERSION,
    SessionStore,
    Step,
    StudySettings,
    analyse_sessions,
    check_answers,
    default_items,
    load_items,
    order_design,
    scripted_answers,
    simulate_session,
    williams_design,
)

METHODS = ("dmp", "hindsight", "direct")


def settings(participants: int = 6, trials: int = 1) -> StudySettings:
    return StudySettings(
        "test", METHODS, trials, 0.3, 1.0, participants, "kinematic", tuple(default_items())
    )


@pytest.mark.parametrize("k", [2, 3, 4, 5])
def test_williams_design_balances_positions_and_carry_over(k: int) -> None:
    rows = williams_design(k)
    assert len(rows) == (k if k % 2 == 0 else 2 * k)
    for row in rows:
        assert sorted(row) == list(range(k))
    for position in range(k):
        counts = Counter(row[position] for row in rows)
        assert set(counts.values()) == {len(rows) // k}
    follows = Counter((a, b) for row in rows for a, b in itertools.pairwise(row))
    assert len(follows) == k * (k - 1)
    assert set(follows.values()) == {len(rows) // k}


def test_order_design_complete_when_the_count_fits() -> None:
    kind, orders = order_design(METHODS, 12)
    assert kind == "complete" and len(orders) == 6 and len(set(orders)) == 6
    kind, orders = order_design(METHODS, 4)
    assert kind == "williams" and len(orders) == 6
    kind, orders = order_design(("a", "b", "c", "d"), 8)
    assert kind == "williams" and len(orders) == 4


def test_enrolment_saves_each_order_and_keeps_the_key_apart(tmp_path: Path) -> None:
    store = SessionStore(tmp_path / "s.sqlite")
    store.create_study(settings(participants=6))
    for k in range(6):
        assert store.enrol(f"P{k}") == k
    orders = [tuple(store.method_of(f"P{k}", label) for label in (1, 2, 3)) for k in range(6)]
    assert sorted(orders) == sorted(itertools.permutations(METHODS))
    with pytest.raises(InvalidInputError, match="already enrolled"):
        store.enrol("P0")
    with pytest.raises(InvalidInputError, match="pseudonym"):
        store.enrol("Jane Doe <x>")
    columns = {r[1] for r in store._db.execute("PRAGMA table_info(participant)")}
    assert not any("method" in c for c in columns)
    assert store.next_step("P0") == Step("consent")
    store.consent("P0")
    assert store.next_step("P0") == Step("practice", 1)


def test_a_newer_database_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "s.sqlite"
    SessionStore(path).close()
    with sqlite3.connect(path) as db:
        db.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (SCHEMA_VERSION + 1,))
    with pytest.raises(InvalidInputError, match=r"schema version 2, newer than this lfdassist's 1"):
        SessionStore(path)
    other = tmp_path / "other.sqlite"
    with sqlite3.connect(other) as db:
        db.execute("CREATE TABLE x (a)")
    with pytest.raises(InvalidInputError, match="not a session database"):
        SessionStore(other)


def test_check_answers_refuses_unanswered_and_out_of_range_items() -> None:
    items = default_items(nasa_tlx=True)
    good = {i.id: "4" for i in items if i.scale == "likert7"}
    good.update({i.id: "55" for i in items if i.scale == "tlx"})
    answers, problems = check_answers(items, good)
    assert problems == [] and answers["control"] == "4" and "comments" not in answers
    answers, problems = check_answers(items, {**good, "control": ""})
    assert problems == ['"I felt in control." is not answered']
    _, problems = check_answers(items, {**good, "quick": "8", "tlx_effort": "52"})
    assert len(problems) == 2 and "8 is out of range (expected 1 to 7)" in problems[0]
    assert "in steps of 5" in problems[1]


def test_questionnaire_file(tmp_path: Path) -> None:
    path = tmp_path / "q.json"
    path.write_text(
        '{"items": [{"id": "calm", "text": "I was calm."}], "sus": true, "comments": true}'
    )
    items = load_items(path)
    assert [i.id for i in items][:2] == ["calm", "sus_1"] and items[-1].id == "comments"
    assert len(items) == 12
    path.write_text('{"items": [{"id": "calm", "text": "x", "scale": "likert9"}]}')
    with pytest.raises(InvalidInputError, match="scale 'likert9' is not one of"):
        load_items(path)
    assert PAPER_ITEMS[0].text == "I felt in control."


def test_a_questionnaire_is_stored_once(tmp_path: Path) -> None:
    store = SessionStore(tmp_path / "s.sqlite")
    store.create_study(settings())
    store.enrol("P0")
    assert store.submit("P0", 1, "t1", {"control": "5"})
    assert not store.submit("P0", 1, "t2", {"control": "7"})
    assert store.answers() == [("P0", 1, "control", "5")]


def test_device_runner_runs_the_teleop_loop_with_the_virtual_gamepad() -> None:
    from lfdassist.session import DeviceRunner
    from lfdassist.teleop import GamepadInput, InputDeviceError, VirtualJoystick

    try:
        stick = VirtualJoystick()
    except InputDeviceError as exc:  # pragma: no cover - an SDL without the virtual API
        pytest.skip(str(exc))
    try:
        stick.set_axis(0, 0.8)  # right, translation mode
        runner = DeviceRunner(
            device_factory=lambda: GamepadInput(index=stick.index), realtime=False
        )
        outcome = runner.run("dmp", 0, 0, 0.5, "kinematic", practice=False)
    finally:
        stick.detach()
    log = outcome.log
    assert len(log) == 50
    assert np.all(log["deflection"].to_numpy()[5:] > 0.7)
    assert np.all(log["cmd_vx"].to_numpy()[5:] > 0.7)
    assert outcome.metrics["time"] == pytest.approx(0.5)
    assert outcome.metrics["inputs"] == pytest.approx(log["deflection"].sum())
    assert np.isfinite(outcome.metrics["angle"])


@pytest.mark.slow
def test_simulated_sessions_analysed_by_the_study_report(tmp_path: Path) -> None:
    db = tmp_path / "s.sqlite"
    codes = simulate_session(db, "demo-like", 3, settings(participants=3))
    assert codes == ["S001", "S002", "S003"]
    digest = hashlib.sha256(db.read_bytes()).hexdigest()
    result = analyse_sessions(db, tmp_path / "out")
    assert hashlib.sha256(db.read_bytes()).hexdigest() == digest
    out = tmp_path / "out"
    for name in ("trials.parquet", "summary.csv", "stats.json", "report.md", "table_ii.csv"):
        assert (out / name).is_file()
    assert len(result.trials) == 9 and set(result.trials["method"]) == set(METHODS)
    # Table II: the mean of the scripted answers, method by method.
    items = list(settings().items)
    for method in METHODS:
        for item in PAPER_ITEMS:
            expected = np.mean([int(scripted_answers(items, method, p)[item.id]) for p in range(3)])
            row = result.table_ii[
                (result.table_ii["method"] == method) & (result.table_ii["item"] == item.id)
            ]
            assert float(row["mean"].iloc[0]) == pytest.approx(expected)
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["n_trials"]) == [3, 3, 3]
    report = (out / "report.md").read_text()
    assert "## Table I, side by side with the paper" in report and "### Table II" in report
    assert (out / "figures" / "rating_control.png").stat().st_size > 1000
    # Export: every table as CSV, the database untouched.
    from lfdassist.session import export_tables

    export_tables(db, tmp_path / "export")
    assert hashlib.sha256(db.read_bytes()).hexdigest() == digest
    exported = pd.read_csv(tmp_path / "export" / "trials.csv")
    assert list(exported["kind"]).count("practice") == 9 and len(exported) == 18
    assert len(pd.read_csv(tmp_path / "export" / "answers.csv")) == 9 * 5
    assert len(pd.read_csv(tmp_path / "export" / "blinding_key.csv")) == 9


def test_simulated_sessions_say_each_method_and_trial_number(tmp_path: Path) -> None:
    # The line said "trial 1 done" for each of method 1's trials: the method's number, read
    # as the trial's.
    said: list[str] = []
    simulate_session(tmp_path / "s.sqlite", "demo-like", 1, settings(1, trials=2), say=said.append)
    steps = [re.sub(r" done \(\d+\.\d s\)$", "", line) for line in said[1:]]
    expected = []
    for label in (1, 2, 3):
        expected += [f"  S001: method {label}: practice"]
        expected += [f"  S001: method {label}: trial {k} of 2" for k in (1, 2)]
    assert said[0] == "S001 (1 of 1)"
    assert steps == expected, said
    # The analysis says its stages too (the report of 90 trials took 7 s with nothing said).
    said.clear()
    analyse_sessions(tmp_path / "s.sqlite", tmp_path / "out", say=said.append)
    assert len(said) == 2, said
    assert re.fullmatch(
        r"6 trials of 1 participant\(s\) read \(\d+\.\d s\); writing the report", said[0]
    )
    assert re.fullmatch(r"  report written \(\d+\.\d s\)", said[1])


def test_the_cli_refuses_a_newer_database_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from lfdassist.cli import main

    path = tmp_path / "s.sqlite"
    SessionStore(path).close()
    with sqlite3.connect(path) as db:
        db.execute("UPDATE meta SET value = '7' WHERE key = 'schema_version'")
    assert main(["session", "analyse", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lfdassist: error: ") and "schema version 7, newer" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_the_simulate_analyse_and_export_commands(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from lfdassist.cli import main

    db = tmp_path / "demo.sqlite"
    args = ["session", "simulate", str(db), "--simulated", "axis", "--participants", "2"]
    args += ["--trials", "1", "--practice-time", "0.2", "--max-time", "0.5"]
    assert main(args) == 0
    assert "ran 2 simulated sessions (S001, S002)" in capsys.readouterr().out
    assert main(["session", "analyse", str(db), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "6 trials, 6 questionnaires" in out and "H3 " in out
    assert main(["session", "export", str(db), "--out", str(tmp_path / "csv")]) == 0
    assert len(pd.read_csv(tmp_path / "csv" / "participants.csv")) == 2
    assert main(["session", "analyse", str(tmp_path / "missing.sqlite"), "--out", "x"]) == 2
    assert "no such session database" in capsys.readouterr().err


@pytest.mark.slow
def test_analyse_takes_the_time_budget_from_the_logs_of_older_trials(tmp_path: Path) -> None:
    """Trials stored without the budget (an earlier lfdassist) get it from their step logs:
    a study log, a log as the device runner records it (moving, switching, idle; the
    modes by name; no positions), and NaN where the log is gone."""
    from lfdassist.io import read_table, write_table
    from lfdassist.sim import DT
    from lfdassist.study import BUDGET, time_budget

    db = tmp_path / "s.sqlite"
    simulate_session(db, "axis", 2, settings(participants=2))
    store = SessionStore(db, readonly=True)
    rows = [t for t in store.trials() if t["kind"] == "trial"]
    store.close()
    budget = set(BUDGET) | {"against_s", "restarts", "away_share", "path_length"}
    with sqlite3.connect(db) as con:
        for t in rows:
            old = {k: v for k, v in t["metrics"].items() if k not in budget}
            con.execute("UPDATE trial SET metrics = ? WHERE id = ?", (json.dumps(old), t["id"]))
    con.close()
    device, gone, study = rows[0], rows[1], rows[2:]
    states = ["moving"] * 100 + ["switching"] * 30 + ["moving"] * 60 + ["idle"] * 20
    modes = ["translation"] * 130 + ["rotation"] * 50 + ["gripper"] * 10 + ["rotation"] * 20
    log = pd.DataFrame({"t": np.arange(210) * DT, "state": states, "mode": modes})
    for a in ("vx", "vy", "vz", "wx", "wy", "wz"):
        log[f"cmd_{a}"] = log[f"assist_{a}"] = 0.0
    log["alpha"] = 0.0
    write_table(log, db.parent / device["log_path"])
    (db.parent / gone["log_path"]).unlink()
    result = analyse_sessions(db, tmp_path / "out")
    trials = result.trials.set_index("log")
    got = trials.loc[device["log_path"]]
    assert (got["move_translation_s"], got["switch_s"]) == (pytest.approx(1.0), pytest.approx(0.3))
    assert (got["move_rotation_s"], got["gripper_s"]) == (pytest.approx(0.5), pytest.approx(0.1))
    assert got["pause_s"] == pytest.approx(0.2) and got["done_s"] == 0.0
    assert np.isnan(got[["plan_s", "restarts", "away_share", "path_length"]].astype(float)).all()
    assert np.isnan(trials.loc[gone["log_path"], list(budget)].astype(float)).all()
    for t in study:
        row = trials.loc[t["log_path"]]
        method = row["method"]
        expected = time_budget(read_table(db.parent / t["log_path"]), DT, method != "direct")
        assert row["move_translation_s"] == pytest.approx(expected.move_translation_s)
        assert np.nansum(row[list(BUDGET)].astype(float)) == pytest.approx(row["duration"])
    report = (tmp_path / "out" / "report.md").read_text()
    assert "## Where the time goes" in report and "figures/time_budget.png" in report


@pytest.mark.slow
def test_analyse_warns_of_a_method_it_does_not_know_and_refuses_a_rating_off_the_scale(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A study stored with a method this lfdassist lacks is analysed under its name, with a
    warning; a stored rating of 99 on the 1-7 scale is refused, naming the row, and nothing
    is written."""
    from lfdassist.cli import main

    db = tmp_path / "s.sqlite"
    simulate_session(db, "axis", 2, settings(participants=2))
    with sqlite3.connect(db) as con:
        con.execute("UPDATE study SET settings = replace(settings, '\"direct\"', '\"mystery\"')")
        con.execute("UPDATE blinding_key SET method = 'mystery' WHERE method = 'direct'")
    con.close()
    assert main(["session", "analyse", str(db), "--out", str(tmp_path / "out")]) == 0
    stages = capsys.readouterr().err.splitlines()
    err = [line for line in stages if not re.search(r"read \(|report written \(", line)]
    assert len(stages) == len(err) + 2
    assert err == [
        f"lfdassist: warning: {db}: method 'mystery' is not one this lfdassist knows "
        "(direct, distance, dmp, hindsight); analysed under its stored name"
    ]
    table = pd.read_csv(tmp_path / "out" / "table_ii.csv")
    assert set(table["method"]) == {"dmp", "hindsight", "mystery"}
    with sqlite3.connect(db) as con:
        con.execute("UPDATE answer SET value = '99' WHERE item = 'quick' AND label = 2")
    con.close()
    assert main(["session", "analyse", str(db), "--out", str(tmp_path / "again")]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert "answer of 'S001' to 'quick' about method 2: 99 is outside the likert7 scale" in line
    assert not (tmp_path / "again").exists()
