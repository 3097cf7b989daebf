"""The malformed-input corpus of the newer surfaces: sweep grids, the session database,
ProMP parts of skills, robot goals and connection options.

As in ``tests/test_cli_corpus.py``: every case runs in-process through
:func:`lfdassist.cli.main` in one folder of inputs, and the test asserts exactly one line
on stderr, starting ``lfdassist: error:``, exit code 2, no warning, the fragment the line
must contain (the file, key, row or option), no file added to or removed from the folder
and every input unchanged (its size, modification time and mode before and after). The
hand-written cases run with every test run; the generated families (each malformed value
of each setting, answer, row and ProMP part) with the slow ones.
"""

from __future__ import annotations

import copy
import json
import os
import shlex
import shutil
import socket
import sqlite3
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from lfdassist.cli import main
from lfdassist.session import SessionStore, Step, StudySettings, default_items

PREDICT = "predict --method dmp --param predictor=promp --goals goals.json --log log.csv"
ANALYSE = "session analyse"
SIM = "session simulate new.sqlite --participants 1 --trials 1"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


SERVE = f"session serve --db s.sqlite --port {_free_port()}"
ROBOT = "teleop --robot ros1:m1n6s200 --input joy --dry-run --duration 1"
HINT = "ROS /joy (sensor_msgs/Joy): --joy-axes"

# (case id, command line, fragment the error line must contain)
CASES: list[tuple[str, str, str]] = [
    # -- sweep: the grid file ---------------------------------------------------------------
    ("sweep-binary", "sweep bin.yaml --out o", "bin.yaml: not a text grid file"),
    ("sweep-binary-toml", "sweep bin.toml --out o", "bin.toml: not a text grid file"),
    ("sweep-missing", "sweep missing.yaml --out o", "missing.yaml: cannot read"),
    ("sweep-folder", "sweep folder.yaml --out o", "folder.yaml"),
    ("sweep-suffix", "sweep grid.txt --out o", "grid.txt: expected a .yaml"),
    ("sweep-not-yaml", "sweep bad.yaml --out o", "bad.yaml: not a valid YAML"),
    ("sweep-not-toml", "sweep bad.toml --out o", "bad.toml: not a valid TOML"),
    ("sweep-empty", "sweep empty.yaml --out o", "empty.yaml: the grid sets nothing"),
    ("sweep-bare-study", "sweep bare.yaml --out o", "bare.yaml: the grid sets nothing"),
    ("sweep-empty-tables", "sweep emptymaps.yaml --out o", "the grid sets nothing"),
    ("sweep-empty-toml", "sweep empty.toml --out o", "empty.toml: the grid sets nothing"),
    ("sweep-list", "sweep list.yaml --out o", "list.yaml: expected a mapping"),
    ("sweep-duplicate-key", "sweep dup.yaml --out o", "line 3: the key 'users' is given twice"),
    ("sweep-duplicate-grid-key", "sweep dupgrid.yaml --out o", "the key 'dmp.p_max' is given"),
    ("sweep-duplicate-toml", "sweep dup.toml --out o", "dup.toml: not a valid TOML"),
    ("sweep-unknown-table", "sweep table.yaml --out o", "unknown table 'studies'"),
    ("sweep-unknown-setting", "sweep setting.yaml --out o", "study: userz: unknown setting"),
    ("sweep-seed-negative", "sweep seedneg.yaml --out o", "--seed: expected 0 to 4294967295"),
    ("sweep-seed-huge", "sweep seedhuge.yaml --out o", "--seed: expected 0 to 4294967295"),
    ("sweep-seed-inf", "sweep seedinf.yaml --out o", "seed: expected an integer, got inf"),
    ("sweep-seed-nan", "sweep seednan.yaml --out o", "seed: expected an integer, got nan"),
    ("sweep-seed-fraction", "sweep seedfrac.yaml --out o", "seed: expected an integer"),
    ("sweep-seed-text", "sweep seedtext.yaml --out o", "seed: expected an integer"),
    ("sweep-users-1e9", "sweep users1e9.yaml --out o", "--users: expected at most 10000"),
    ("sweep-users-0", "sweep users0.yaml --out o", "need >= 1 user"),
    ("sweep-trials-1e6", "sweep trials1e6.yaml --out o", "--trials: expected at most 1000"),
    ("sweep-study-trials", "sweep studytrials.yaml --out o", "expected at most 1000000"),
    ("sweep-million-cells", "sweep million.yaml --out o", "1000000 cells"),
    ("sweep-many-listed-cells", "sweep cells.yaml --out o", "1001 cells"),
    ("sweep-trials-in-all", "sweep total.yaml --out o", "1500000 trials in all 1000 cells"),
    ("sweep-grid-scalar", "sweep gridscalar.yaml --out o", "grid: users: expected a non-empty"),
    ("sweep-grid-empty-list", "sweep gridempty.yaml --out o", "grid: users: expected a non"),
    ("sweep-cells-not-list", "sweep cellsmap.yaml --out o", "cells: expected a non-empty list"),
    ("sweep-method-unknown", "sweep methodnope.yaml --out o", "unknown method 'nope'"),
    ("sweep-methods-unknown", "sweep methodsnope.yaml --out o", "unknown method 'nope'"),
    ("sweep-population-unknown", "sweep popnope.yaml --out o", "unknown population 'nope'"),
    ("sweep-backend-unknown", "sweep backendnope.yaml --out o", "--backend: expected one of"),
    ("sweep-layout-unknown", "sweep layoutnope.yaml --out o", "--layout: expected one of"),
    ("sweep-max-time-negative", "sweep maxtime.yaml --out o", "--max-time: expected > 0"),
    ("sweep-user-param-unknown", "sweep usernope.yaml --out o", "--user: "),
    ("sweep-param-word", "sweep paramword.yaml --out o", "dmp.p_max=abc"),
    ("sweep-skills-missing", "sweep skills.yaml --out o", "nowhere"),
    # -- sweep: the folder and the executor ------------------------------------------------
    ("sweep-resume-corrupt", "sweep ok.yaml --out damaged --resume", "sweep.json: --resume"),
    ("sweep-resume-not-record", "sweep ok.yaml --out notrecord --resume", "not a sweep's rec"),
    ("sweep-resume-other-grid", "sweep ok2.yaml --out done --resume", "another grid"),
    ("sweep-out-file", "sweep ok.yaml --out afile", "--out is a file"),
    ("sweep-executor-unknown", "sweep ok.yaml --out o --executor nope", "--executor"),
    ("sweep-address-local", "sweep ok.yaml --out o --address 1.2.3.4:6379", "--address: only"),
    ("sweep-store-local", "sweep ok.yaml --out o --store head", "--store: only with"),
    ("sweep-retries-local", "sweep ok.yaml --out o --retries 5", "--retries: only with"),
    (
        "sweep-ray-refused",
        "sweep ok.yaml --out o --executor ray --address 127.0.0.1:1",
        "--address: no Ray cluster answers at 127.0.0.1:1",
    ),
    (
        "sweep-ray-bad-host",
        "sweep ok.yaml --out o --executor ray --address nohost.invalid:6379",
        "--address: unknown host 'nohost.invalid'",
    ),
    ("sweep-ray-junk", "sweep ok.yaml --out o --executor ray --address junk", "HOST:PORT"),
    ("sweep-ray-store", "sweep ok.yaml --out o --executor ray --store nope", "--store"),
    ("sweep-ray-retries", "sweep ok.yaml --out o --executor ray --retries -1", "--retries"),
    # -- study: sizes and seeds ------------------------------------------------------------
    ("study-seed-negative", "study --out st --seed -1", "--seed: expected 0 to"),
    ("study-seed-2-32", "study --out st --seed 4294967296", "--seed: expected 0 to"),
    ("study-users-1e9", "study --out st --users 1000000000", "--users: expected at most"),
    ("study-trials-1e5", "study --out st --trials 100000", "--trials: expected at most"),
    # -- session analyse: the database ----------------------------------------------------
    (
        "analyse-schema-text",
        f"{ANALYSE} schema_abc.sqlite --out a",
        "schema_abc.sqlite: meta: schema_version 'abc' is not a whole number",
    ),
    ("analyse-schema-newer", f"{ANALYSE} schema_7.sqlite --out a", "schema version 7, newer"),
    ("analyse-schema-missing", f"{ANALYSE} schema_none.sqlite --out a", "no schema_version"),
    ("analyse-metrics-not-json", f"{ANALYSE} metrics_junk.sqlite --out a", "trial 2: metrics"),
    ("analyse-metrics-list", f"{ANALYSE} metrics_list.sqlite --out a", "not a JSON object"),
    (
        "analyse-answer-text",
        f"{ANALYSE} answer_text.sqlite --out a",
        "answer of 'P01' to 'control' about method 1: 'great' is not a whole number",
    ),
    ("analyse-answer-99", f"{ANALYSE} answer_99.sqlite --out a", "99 is outside the likert7"),
    ("analyse-answer-0", f"{ANALYSE} answer_0.sqlite --out a", "0 is outside the likert7"),
    ("analyse-answer-fraction", f"{ANALYSE} answer_half.sqlite --out a", "'4.5' is not a whole"),
    ("analyse-answer-nan", f"{ANALYSE} answer_nan.sqlite --out a", "'nan' is not a whole"),
    ("analyse-log-absolute", f"{ANALYSE} log_abs.sqlite --out a", "'/etc/passwd' is outside"),
    ("analyse-log-parent", f"{ANALYSE} log_up.sqlite --out a", "is outside the session's"),
    ("analyse-log-folder", f"{ANALYSE} log_dir.sqlite --out a", "'.' is outside the session's"),
    ("analyse-key-method", f"{ANALYSE} key_nope.sqlite --out a", "method 1 is 'nope'"),
    ("analyse-key-missing", f"{ANALYSE} key_gone.sqlite --out a", "has no method 1"),
    ("analyse-settings-junk", f"{ANALYSE} settings_junk.sqlite --out a", "study: the stored"),
    ("analyse-settings-key", f"{ANALYSE} settings_key.sqlite --out a", "are no 'trials'"),
    ("analyse-not-database", f"{ANALYSE} junk.sqlite --out a", "not a session database"),
    ("analyse-empty-file", f"{ANALYSE} empty.sqlite --out a", "an empty database"),
    ("analyse-foreign-db", f"{ANALYSE} foreign.sqlite --out a", "no 'meta' table"),
    ("analyse-missing-db", f"{ANALYSE} missing.sqlite --out a", "no such session database"),
    ("analyse-db-folder", f"{ANALYSE} folder.yaml --out a", "is a folder"),
    ("analyse-no-study", f"{ANALYSE} nostudy.sqlite --out a", "no study in the database"),
    ("analyse-no-trial", f"{ANALYSE} notrial.sqlite --out a", "no valid trial"),
    ("analyse-out-file", f"{ANALYSE} good.sqlite --out afile", "afile: --out is a file"),
    ("analyse-out-db", f"{ANALYSE} good.sqlite --out good.sqlite", "the database itself"),
    ("analyse-out-under-file", f"{ANALYSE} good.sqlite --out afile/x", "afile is a file"),
    ("analyse-out-unwritable", f"{ANALYSE} good.sqlite --out /proc/lfdassist-no/a", "/proc/"),
    ("export-metrics-not-json", "session export metrics_junk.sqlite --out e", "trial 2"),
    ("export-not-database", "session export junk.sqlite --out e", "not a session database"),
    ("export-out-db", "session export good.sqlite --out good.sqlite", "good.sqlite is a file"),
    ("export-out-unwritable", "session export good.sqlite --out /proc/lfdassist-no", "/proc/"),
    # -- session simulate and serve ----------------------------------------------------------
    ("simulate-participants-0", "session simulate n.sqlite --participants 0", "--participants"),
    ("simulate-trials-0", f"{SIM.replace('--trials 1', '--trials 0')}", "trials"),
    ("simulate-methods-unknown", f"{SIM} --methods dmp,nope", "unknown method 'nope'"),
    ("simulate-methods-one", f"{SIM} --methods dmp", "two or more"),
    ("simulate-backend-unknown", f"{SIM} --backend nope", "backend"),
    ("simulate-practice-negative", f"{SIM} --practice-time -1", "practice_time"),
    ("simulate-max-time-nan", f"{SIM} --max-time nan", "max_time"),
    ("simulate-db-folder", "session simulate folder.yaml --participants 1", "is a folder"),
    ("simulate-db-junk", "session simulate junk.sqlite --participants 1", "not a session"),
    ("simulate-db-foreign", "session simulate foreign.sqlite --participants 1", "no 'meta'"),
    ("serve-population-unknown", f"{SERVE} --simulated nope", "--simulated: unknown population"),
    ("serve-input-unknown", f"{SERVE} --input nope", "--input: expected gamepad or keyboard"),
    ("simulate-population-unknown", f"{SIM} --simulated nope", "--simulated: unknown popul"),
    ("serve-port-0", "session serve --db s.sqlite --port 0", "--port"),
    ("serve-port-huge", "session serve --db s.sqlite --port 70000", "--port"),
    ("serve-host-unknown", "session serve --db s.sqlite --host nohost.invalid", "--host"),
    ("serve-host-foreign", "session serve --db s.sqlite --host 192.0.2.1", "--host: cannot"),
    # -- predict: ProMP parts of the skill ---------------------------------------------------
    (
        "promp-asymmetric",
        f"{PREDICT} --skill promp_asym.json --out p.csv",
        "promp_asym.json: key 'promp': promp cov: expected a symmetric matrix",
    ),
    ("promp-negative-definite", f"{PREDICT} --skill promp_neg.json --out p.csv", "positive def"),
    ("promp-singular", f"{PREDICT} --skill promp_zero.json --out p.csv", "positive definite"),
    ("promp-ill-conditioned", f"{PREDICT} --skill promp_ill.json --out p.csv", "condition num"),
    ("promp-cov-1e300", f"{PREDICT} --skill promp_cov300.json --out p.csv", "promp cov: an"),
    ("promp-mean-1e300", f"{PREDICT} --skill promp_mean300.json --out p.csv", "promp mean: a"),
    ("promp-mean-nan", f"{PREDICT} --skill promp_meannan.json --out p.csv", "promp mean"),
    ("promp-ref-far", f"{PREDICT} --skill promp_ref.json --out p.csv", "promp ref_goal"),
    ("promp-noise-huge", f"{PREDICT} --skill promp_noise.json --out p.csv", "promp noise"),
    ("promp-centers", f"{PREDICT} --skill promp_centers.json --out p.csv", "promp centers"),
    ("promp-cov-shape", f"{PREDICT} --skill promp_shape.json --out p.csv", "covariance of shape"),
    # -- teleop on a robot: goals and options ----------------------------------------------
    ("robot-goal-far", f"{ROBOT} --goals far.json", "far.json: goals: goal 'cup' at (5, 0, 0)"),
    ("robot-goal-1e300", f"{ROBOT} --goals huge.json", "outside the workspace box"),
    ("robot-goal-below", f"{ROBOT} --goals below.json", "goal 'bowl' at (0.44, -0.28, -0.5)"),
    ("robot-free-spot-far", f"{ROBOT} --goals spot.json", "goal 'free_spot_2'"),
    ("robot-home-ros2", "teleop --robot ros2:kortex --input joy --home", "--home: only for ros1"),
    ("robot-name", "teleop --robot ros3:x --input joy", "--robot"),
]


# -- families: each malformed value of each part, generated -------------------------------
# (file name, file text) of the grids, (name, SQL) of the database variants, (name,
# edit) of the ProMP parts; each gives a case of CASES.
GRIDS: dict[str, str] = {}
VARIANTS: dict[str, tuple[str, ...]] = {}
PROMPS: dict[str, tuple[str, object]] = {}

_BAD_SETTINGS = {
    "seed": (
        "-1",
        "-2147483648",
        "4294967296",
        "1.0e+30",
        ".inf",
        "-.inf",
        ".nan",
        "1.5",
        "one",
        "true",
        "[1]",
        "{a: 1}",
    ),
    "users": ("0", "-1", "10001", "1000000000", "1.5", "many", "true", ".inf", "[2]"),
    "trials": ("0", "-1", "1001", "1000000", "2.5", "x", ".nan"),
    "max_time": ("-1", "0", ".inf", ".nan", "long", "true", "[1]"),
    "methods": ("[]", "[nope]", "''", "[dmp, dmp]", "5", "[1, 2]"),
    "population": ("nope", "[]", "[axis, axis]", "3"),
    "backend": ("nope", "3", "[kinematic]"),
    "layout": ("nope", "3"),
    "skills": ("nowhere", "3"),
    "dmp.p_max": ("2.0", "-1", "abc", "[0.5]"),
    "hindsight.preset": ("nope",),
    "user.speed": ("1.0e+9", "-1", "x1e9", "[1]", "true"),
}
for _key, _values in _BAD_SETTINGS.items():
    for _k, _value in enumerate(_values):
        _name = f"family_{_key.replace('.', '_')}_{_k}.yaml"
        GRIDS[_name] = f"study:\n  users: 1\n  {_key}: {_value}\n"

_ANSWER = (
    "UPDATE answer SET value = '{value}' WHERE participant_id = {p} AND label = {label} "
    "AND item = '{item}'"
)
for _item in ("control", "did_what_wanted", "quick", "prefer"):
    for _k, _value in enumerate(("great", "99", "0", "8", "-1", "4.5", "nan", "inf", "1e9", "")):
        VARIANTS[f"fam_answer_{_item}_{_k}"] = (
            _ANSWER.format(value=_value, p=1 + _k % 2, label=1 + _k % 3, item=_item),
        )
for _id in range(1, 13):
    for _k, _value in enumerate(("{not json", "[1, 2]", "null", "3", '"text"', "")):
        VARIANTS[f"fam_metrics_{_id}_{_k}"] = (
            f"UPDATE trial SET metrics = '{_value}' WHERE id = {_id}",
        )
for _id in (2, 4, 6, 8, 10, 12):
    for _k, _value in enumerate(("/etc/passwd", "../x.parquet", "..", ".", "/", "/tmp/x")):
        VARIANTS[f"fam_log_{_id}_{_k}"] = (
            f"UPDATE trial SET log_path = '{_value}' WHERE id = {_id}",
        )
for _k, _value in enumerate(("abc", "1.5", "", "0", "-1", "7", "99", "1e3")):
    VARIANTS[f"fam_schema_{_k}"] = (
        f"UPDATE meta SET value = '{_value}' WHERE key = 'schema_version'",
    )
for _key in (
    "name",
    "methods",
    "trials",
    "practice_time",
    "max_time",
    "participants",
    "backend",
    "items",
):
    VARIANTS[f"fam_settings_no_{_key}"] = (
        f"UPDATE study SET settings = json_remove(settings, '$.{_key}')",
    )
for _key, _value in (
    ("trials", '"abc"'),
    ("items", "5"),
    ("methods", "3"),
    ("items", '[{"nope": 1}]'),
    ("max_time", '"long"'),
):
    VARIANTS[f"fam_settings_bad_{_key}_{len(VARIANTS)}"] = (
        f"UPDATE study SET settings = json_set(settings, '$.{_key}', json('{_value}'))",
    )
for _p in (1, 2):
    for _label in (1, 2, 3):
        VARIANTS[f"fam_key_nope_{_p}_{_label}"] = (
            f"UPDATE blinding_key SET method = 'nope' WHERE participant_id = {_p} "
            f"AND label = {_label}",
        )
        VARIANTS[f"fam_key_gone_{_p}_{_label}"] = (
            f"DELETE FROM blinding_key WHERE participant_id = {_p} AND label = {_label}",
        )

for _part in ("centers", "mean", "cov", "ref_start", "ref_goal"):
    for _k, _value in enumerate(("nan", "inf", "1e300", "text", "missing")):
        PROMPS[f"{_part}_{_k}"] = (_part, _value)
for _part in ("width", "noise"):
    for _k, _value in enumerate(("0", "-1", "1e300", "nan", "text", "missing")):
        PROMPS[f"{_part}_{_k}"] = (_part, _value)
PROMPS["mode_0"] = ("mode", "nope")


def _family_cases() -> list[tuple[str, str, str]]:
    cases = []
    for name in GRIDS:
        key = name.removeprefix("family_").rsplit("_", 1)[0]
        cases.append((f"sweep-{name[:-5]}", f"sweep {name} --out o", f"{name}: "))
        del key
    for name in VARIANTS:
        cases.append((f"analyse-{name}", f"{ANALYSE} {name}.sqlite --out a", f"{name}.sqlite: "))
    for name in PROMPS:
        cases.append(
            (f"promp-{name}", f"{PREDICT} --skill fp_{name}.json --out p.csv", f"fp_{name}.json")
        )
    return cases


FAMILY = _family_cases()
"""The generated cases: run with the slow tests (a minute and a half in all)."""
CASES += FAMILY


def _write_sweep_inputs(base: Path) -> None:
    text = {
        "ok.yaml": "study:\n  users: 1\n  trials: 1\n",
        "ok2.yaml": "study:\n  users: 1\n  trials: 1\n  seed: 5\n",
        "bad.yaml": "study: [unclosed\n",
        "bad.toml": "[study\nusers = 1\n",
        "empty.yaml": "",
        "bare.yaml": "study:\n",
        "emptymaps.yaml": "study: {}\ngrid: {}\n",
        "empty.toml": "",
        "list.yaml": "- users: 1\n",
        "dup.yaml": "study:\n  users: 2\n  users: 3\n",
        "dupgrid.yaml": "grid:\n  dmp.p_max: [0.5]\n  dmp.p_max: [0.6]\n",
        "dup.toml": "[study]\nusers = 1\nusers = 2\n",
        "table.yaml": "studies:\n  users: 1\n",
        "setting.yaml": "study:\n  userz: 1\n",
        "seedneg.yaml": "study:\n  seed: -1\n",
        "seedhuge.yaml": "study:\n  seed: 1.0e+30\n",
        "seedinf.yaml": "study:\n  seed: .inf\n",
        "seednan.yaml": "study:\n  seed: .nan\n",
        "seedfrac.yaml": "study:\n  seed: 1.5\n",
        "seedtext.yaml": "study:\n  seed: one\n",
        "users1e9.yaml": "study:\n  users: 1000000000\n",
        "users0.yaml": "study:\n  users: 0\n",
        "trials1e6.yaml": "study:\n  trials: 1000000\n",
        "studytrials.yaml": "study:\n  users: 10000\n  trials: 1000\n",
        "million.yaml": "grid:\n  seed: [{0}]\n  dmp.p_max: [{0}]\n".format(
            ", ".join(str(k) for k in range(1000))
        ),
        "cells.yaml": "cells:\n" + "".join(f"  - {{seed: {k}}}\n" for k in range(1001)),
        "total.yaml": "study:\n  users: 100\n  trials: 5\ngrid:\n  seed: [{}]\n".format(
            ", ".join(str(k) for k in range(1000))
        ),
        "gridscalar.yaml": "grid:\n  users: 3\n",
        "gridempty.yaml": "grid:\n  users: []\n",
        "cellsmap.yaml": "cells:\n  users: 3\n",
        "methodnope.yaml": "study:\n  nope.x: 1\n",
        "methodsnope.yaml": "study:\n  methods: [dmp, nope]\n",
        "popnope.yaml": "study:\n  population: nope\n",
        "backendnope.yaml": "study:\n  backend: nope\n",
        "layoutnope.yaml": "study:\n  layout: nope\n",
        "maxtime.yaml": "study:\n  max_time: -1\n",
        "usernope.yaml": "study:\n  user.nope: 1\n",
        "paramword.yaml": "study:\n  users: 1\ngrid:\n  dmp.p_max: [0.9, abc]\n",
        "skills.yaml": "study:\n  skills: nowhere\n  dmp.p_max: 0.9\n",
        "grid.txt": "study:\n  users: 1\n",
    }
    for name, content in {**text, **GRIDS}.items():
        (base / name).write_text(content)
    (base / "bin.yaml").write_bytes(b"\xff\xfe\x00binary" * 8)
    (base / "bin.toml").write_bytes(b"\xff\xfe\x00binary" * 8)
    (base / "folder.yaml").mkdir()
    (base / "afile").write_text("a file, not a folder\n")
    for name, record in (("damaged", "{not json"), ("notrecord", "[1, 2]")):
        (base / name).mkdir()
        (base / name / "sweep.json").write_text(record)
    cells = [{"name": "000", "overrides": {}, "settings": {"users": 1}}]
    (base / "done").mkdir()
    (base / "done" / "sweep.json").write_text(json.dumps({"parameters": [], "cells": cells}))


def _settings() -> StudySettings:
    return StudySettings(
        "corpus", ("dmp", "hindsight", "direct"), 1, 0.2, 0.5, 2, "kinematic", default_items()
    )


def _write_session_inputs(base: Path) -> None:
    good = base / "good.sqlite"
    store = SessionStore(good)
    store.create_study(_settings())
    for code in ("P01", "P02"):
        store.enrol(code)
        store.consent(code)
        for label in (1, 2, 3):
            for kind in ("practice", "trial"):
                log = f"good.sqlite.logs/{code}/m{label}_{kind}00_a0.parquet"
                store.add_trial(code, Step(kind, label), log, {"time": 1.0, "success": True})
            answers = {"control": "5", "did_what_wanted": "4", "quick": "6", "prefer": "5"}
            store.submit(code, label, store.new_token(), answers)
    store.close()
    nostudy = SessionStore(base / "nostudy.sqlite")
    nostudy.close()
    notrial = SessionStore(base / "notrial.sqlite")
    notrial.create_study(_settings())
    notrial.close()

    def variant(name: str, *sql: str) -> None:
        path = base / f"{name}.sqlite"
        shutil.copyfile(good, path)
        with sqlite3.connect(path) as db:
            for statement in sql:
                db.execute(statement)
        db.close()

    meta = "UPDATE meta SET value = '{}' WHERE key = 'schema_version'"
    variant("schema_abc", meta.format("abc"))
    variant("schema_7", meta.format("7"))
    variant("schema_none", "DELETE FROM meta")
    variant("metrics_junk", "UPDATE trial SET metrics = '{not json' WHERE id = 2")
    variant("metrics_list", "UPDATE trial SET metrics = '[1, 2]' WHERE id = 2")
    answer = "UPDATE answer SET value = '{}' WHERE participant_id = 1 AND label = 1 AND item = "
    answer += "'control'"
    variant("answer_text", answer.format("great"))
    variant("answer_99", answer.format("99"))
    variant("answer_0", answer.format("0"))
    variant("answer_half", answer.format("4.5"))
    variant("answer_nan", answer.format("nan"))
    log = "UPDATE trial SET log_path = '{}' WHERE id = 2"
    variant("log_abs", log.format("/etc/passwd"))
    variant("log_up", log.format("good.sqlite.logs/../../outside.parquet"))
    variant("log_dir", log.format("."))
    variant(
        "key_nope", "UPDATE blinding_key SET method = 'nope' WHERE participant_id = 1 AND label = 1"
    )
    variant("key_gone", "DELETE FROM blinding_key WHERE participant_id = 1 AND label = 1")
    variant("settings_junk", "UPDATE study SET settings = 'not json'")
    variant("settings_key", "UPDATE study SET settings = json_remove(settings, '$.trials')")
    for name, sql in VARIANTS.items():
        variant(name, *sql)
    (base / "junk.sqlite").write_bytes(bytes(range(256)) * 8)
    (base / "empty.sqlite").write_bytes(b"")
    with sqlite3.connect(base / "foreign.sqlite") as db:
        db.execute("CREATE TABLE other (x INTEGER)")
    db.close()


def _write_skill_inputs(base: Path) -> None:
    assert main(["examples", "copy", str(base / "ex")]) == 0
    for name in ("goals.json", "log.csv", "skill.json"):
        shutil.copyfile(base / "ex" / name, base / name)
    shutil.rmtree(base / "ex")
    skill = json.loads((base / "skill.json").read_text())
    n = len(skill["promp"]["cov"])

    def put(name: str, edit: object) -> None:
        data = copy.deepcopy(skill)
        edit(data["promp"])  # type: ignore[operator]
        (base / f"promp_{name}.json").write_text(json.dumps(data))

    def asymmetric(p: dict) -> None:  # type: ignore[type-arg]
        p["cov"][0][1] += 1e-3

    put("asym", asymmetric)
    put("neg", lambda p: p.update(cov=(-np.array(p["cov"])).tolist()))
    put("zero", lambda p: p.update(cov=np.zeros((n, n)).tolist()))
    put("ill", lambda p: p.update(cov=np.diag(np.r_[1e-16, np.ones(n - 1)]).tolist()))
    put("cov300", lambda p: p.update(cov=(np.array(p["cov"]) * 1e300).tolist()))
    put("mean300", lambda p: p["mean"].__setitem__(0, 1e300))
    put("meannan", lambda p: p["mean"].__setitem__(0, None))
    put("ref", lambda p: p.update(ref_goal=[1e6, 0.0, 0.0]))
    put("noise", lambda p: p.update(noise=1e300))
    put("centers", lambda p: p["centers"].__setitem__(0, -3.0))
    put("shape", lambda p: p.update(cov=np.eye(n - 1).tolist()))
    values = {"nan": float("nan"), "inf": float("inf"), "1e300": 1e300, "text": "text"}
    for name, (part, value) in PROMPS.items():
        data = copy.deepcopy(skill)
        if value == "missing":
            del data["promp"][part]
        elif part in ("width", "noise", "mode"):
            data["promp"][part] = value if part == "mode" else values.get(value, value)
            if part != "mode" and value not in values:
                data["promp"][part] = float(value)
        elif part == "cov":
            data["promp"]["cov"][1][1] = values[value]
        else:
            data["promp"][part][0] = values[value]
        (base / f"fp_{name}.json").write_text(json.dumps(data))


def _write_robot_inputs(base: Path) -> None:
    goals = json.loads((base / "goals.json").read_text())

    def put(name: str, goal: str, position: list[float]) -> None:
        data = copy.deepcopy(goals)
        for g in data["goals"]:
            if g["name"] == goal:
                g["position"] = position
        else:
            if goal not in [g["name"] for g in data["goals"]]:
                data["goals"].append({"name": goal, "position": position})
        (base / f"{name}.json").write_text(json.dumps(data))

    put("far", "cup", [5.0, 0.0, 0.0])
    put("huge", "bottle", [1e300, 0.0, 0.0])
    put("below", "bowl", [0.44, -0.28, -0.5])
    data = copy.deepcopy(goals)
    data["goals"] += [
        {"name": "free_spot_1", "position": [0.5, 0.0, 0.0]},
        {"name": "free_spot_2", "position": [0.5, 3.0, 0.0]},
    ]
    (base / "spot.json").write_text(json.dumps(data))


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    base = tmp_path_factory.mktemp("corpus-surfaces")
    here = Path.cwd()
    os.chdir(base)
    try:
        _write_sweep_inputs(base)
        _write_session_inputs(base)
        _write_skill_inputs(base)
        _write_robot_inputs(base)
    finally:
        os.chdir(here)
    yield base


def _snapshot(base: Path) -> dict[str, object]:
    """Every path under ``base`` with its size, modification time (ns) and mode.

    A write changes the modification time (the folder's too, for a file added or
    removed); hashing the hundreds of databases twice per case would take minutes.
    """
    out: dict[str, object] = {}
    for path in sorted(base.rglob("*")):
        st = path.lstat()
        out[str(path.relative_to(base))] = (st.st_size, st.st_mtime_ns, st.st_mode)
    st = base.stat()
    out["."] = (st.st_mtime_ns, st.st_mode)
    return out


def test_the_corpus_is_large_and_distinct() -> None:
    assert len(CASES) >= 317
    assert len({c[0] for c in CASES}) == len(CASES)
    assert len({c[1] for c in CASES}) == len(CASES)


def _one_error_line(
    base: Path, command: str, capsys: pytest.CaptureFixture[str]
) -> tuple[int, list[str], str]:
    before = _snapshot(base)
    capsys.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main(shlex.split(command))
    captured = capsys.readouterr()
    assert [str(w.message) for w in caught] == []
    assert "Traceback" not in captured.out + captured.err
    assert _snapshot(base) == before
    lines = captured.err.splitlines()
    if command.startswith("teleop") and lines and lines[0].startswith(HINT):
        lines = lines[1:]  # the input's controls, printed as teleop starts
    return code, lines, captured.err


_SLOW = {c[0] for c in FAMILY}


@pytest.mark.parametrize(
    ("command", "fragment"),
    [
        pytest.param(*c[1:], id=c[0], marks=[pytest.mark.slow] if c[0] in _SLOW else [])
        for c in CASES
    ],
)
def test_malformed_input_gives_one_error_line(
    inputs: Path,
    command: str,
    fragment: str,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(inputs)
    code, lines, err = _one_error_line(inputs, command, capsys)
    assert code == 2, err
    assert len(lines) == 1, err
    assert lines[0].startswith("lfdassist: error: ")
    assert fragment in lines[0]


def test_a_port_in_use_is_named(
    inputs: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(inputs)
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        command = f"session serve --db s.sqlite --port {port}"
        code, lines, err = _one_error_line(inputs, command, capsys)
    assert code == 2 and len(lines) == 1, err
    assert lines[0] == (
        f"lfdassist: error: --port: {port} is in use on 127.0.0.1 (another server?); "
        "choose another --port"
    )


def test_no_ros_master_is_one_line_naming_the_variable(
    inputs: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from lfdassist.robot import RosUnavailableError
    from lfdassist.robot._ros1env import ros1

    try:
        ros1()
    except RosUnavailableError as exc:
        pytest.skip(str(exc))
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.chdir(inputs)
    monkeypatch.setenv("ROS_MASTER_URI", f"http://127.0.0.1:{port}")
    code, lines, err = _one_error_line(inputs, f"{ROBOT} --goals goals.json", capsys)
    assert code == 2 and len(lines) == 1, err
    assert lines[0] == (
        f"lfdassist: error: no ROS master at http://127.0.0.1:{port} (Connection refused); "
        "start roscore there, or set ROS_MASTER_URI to the robot's master"
    )
