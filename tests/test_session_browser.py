"""The session app in a real browser: Chromium driven by Playwright, a real server.

A whole study of two participants (consent, three methods, practice, trials run by a
simulated participant, every questionnaire), bad input refused on the page, a
questionnaire submitted from two tabs, a trial marked invalid and repeated, the server
killed in the middle and restarted, and the analysis of the stored sessions. A server
whose gamepad cannot be opened says so on the experimenter's page and in its log, tells
the participant only that the run could not finish, and stores nothing.
"""

from __future__ import annotations

import hashlib
import os
import re
import signal
import socket
import sqlite3
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    *("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"),
    *("--disable-component-update", "--disable-sync", "--no-first-run"),
]
LIKERT = ("control", "did_what_wanted", "quick", "prefer")
METHODS = ("dmp", "hindsight", "direct")

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not CHROMIUM.exists(), reason="needs Debian's chromium (apt-get install chromium)"
    ),
]


def rating(participant: int, label: int, item: int) -> int:
    """The scripted answer of participant ``participant`` to ``item`` about method ``label``."""
    return 1 + (3 * participant + 2 * label + item) % 7


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Server:
    """``lfdassist session serve`` in its own process."""

    def __init__(
        self,
        db: Path,
        port: int,
        args: tuple[str, ...] = ("--simulated", "demo-like"),
        env: dict[str, str] | None = None,
    ) -> None:
        self.db, self.port = db, port
        self.args = args
        self.env = env or os.environ.copy()
        self.url = f"http://127.0.0.1:{port}"
        self.proc: subprocess.Popen[bytes] | None = None
        self.starts = 0

    def start(self) -> None:
        command = [sys.executable, "-m", "lfdassist.cli", "session", "serve", "--db", str(self.db)]
        command += ["--port", str(self.port), *self.args]
        self.log = self.db.with_suffix(f".server{self.starts}.log")
        self.starts += 1
        with self.log.open("wb") as err:
            self.proc = subprocess.Popen(command, env=self.env, stderr=err)
        while True:  # until it answers (or dies)
            assert self.proc.poll() is None, f"the server exited: {self.log.read_text()}"
            try:
                with urllib.request.urlopen(self.url + "/") as r:
                    if r.status == 200:
                        return
            except (urllib.error.URLError, ConnectionError):
                time.sleep(0.2)

    def kill(self) -> None:
        assert self.proc is not None
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait()


@pytest.fixture
def browser() -> Iterator[object]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


def counts(db: Path) -> tuple[int, int, int]:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
        trials = c.execute("SELECT COUNT(*) FROM trial").fetchone()[0]
        answers = c.execute("SELECT COUNT(*) FROM answer").fetchone()[0]
        submitted = c.execute("SELECT COUNT(*) FROM submission").fetchone()[0]
    return int(trials), int(answers), int(submitted)


def fill(page: object, participant: int, label: int, skip: str = "") -> None:
    for k, item in enumerate(LIKERT):
        if item != skip:
            page.check(f"#{item}-{rating(participant, label, k)}")  # type: ignore[attr-defined]
    page.fill("#comments", f"participant {participant} on method {label}")  # type: ignore[attr-defined]


def next_thing(page: object) -> str:
    """Wait for the next actionable page: start, questionnaire or done."""
    loc = page.locator("#start, #submit, #done").first  # type: ignore[attr-defined]
    loc.wait_for()
    return str(loc.get_attribute("id"))


def label_of(page: object) -> int:
    match = re.match(r"Method (\d+)", page.title())  # type: ignore[attr-defined]
    assert match, page.title()  # type: ignore[attr-defined]
    return int(match.group(1))


def drive(page: object, participant: int, until: str | None = None) -> str:
    """Run the participant's session until ``until`` (a title prefix) or done."""
    while True:
        what = next_thing(page)
        if until and page.title().startswith(until):  # type: ignore[attr-defined]
            return what
        if what == "done":
            return what
        if what != "start":
            fill(page, participant, label_of(page))
        # Wait for the page the click leads to, so the next look is not at this one.
        with page.expect_navigation():  # type: ignore[attr-defined]
            page.click(f"#{what}")  # type: ignore[attr-defined]


def test_a_whole_study_in_chromium(browser: object, tmp_path: Path) -> None:
    db = tmp_path / "study.sqlite"
    server = Server(db, free_port())
    server.start()
    try:
        page = browser.new_page()  # type: ignore[attr-defined]
        page.set_default_timeout(300_000)
        base = server.url
        # Create the study; a bad method is refused on the page first.
        page.goto(base + "/")
        values = {"#methods": "dmp,teleport,direct", "#trials": "1", "#practice_time": "0.3"}
        values |= {"#max_time": "1.0", "#participants": "2", "#backend": "kinematic"}
        for sel, v in values.items():
            page.fill(sel, v)
        page.click("#create")
        assert "unknown method 'teleport'" in page.inner_text("#errors")
        page.fill("#methods", "dmp,hindsight,direct")
        page.click("#create")
        assert "2 planned participants (williams counterbalancing)" in page.content()
        for code in ("P01", "P02"):
            page.fill("#code", code)
            page.click("#enrol")
        page.fill("#code", "P01")
        page.click("#enrol")
        assert "already enrolled" in page.inner_text("#errors")

        # P01: consent is needed.
        page.goto(base + "/p/P01")
        page.click("#consent")
        assert "tick the consent box" in page.inner_text("#errors")
        page.check("#agree")
        page.click("#consent")
        # The participant never sees a method's name.
        assert drive(page, 0, until="Method 1: questionnaire") == "submit"
        for name in METHODS:
            assert name not in page.content().lower()
        before = counts(db)
        # An unanswered item: refused with a message, nothing stored.
        fill(page, 0, 1, skip="control")
        page.click("#submit")
        assert '"I felt in control." is not answered' in page.inner_text("#errors")
        assert counts(db) == before
        # An out-of-range rating (a tampered form): refused, nothing stored.
        fill(page, 0, 1)
        page.evaluate("document.querySelector('#quick-7').value = '9'")
        page.check("#quick-7")
        page.click("#submit")
        assert "9 is out of range (expected 1 to 7)" in page.inner_text("#errors")
        assert counts(db) == before
        # Two tabs with the same questionnaire: only the first submission counts.
        other = browser.new_page()  # type: ignore[attr-defined]
        other.goto(base + "/p/P01")
        fill(other, 0, 1)
        fill(page, 0, 1)
        page.click("#submit")
        other.click("#submit")
        assert "already submitted" in other.inner_text("#already")
        assert counts(db) == (before[0], before[1] + 5, before[2] + 1)
        other.close()

        # Kill the server while method 2's first trial may be running; restart it.
        drive(page, 0, until="Method 2: trial 1")
        page.click("#start")
        server.kill()
        stored = counts(db)
        server.start()
        page.goto(base + "/p/P01")
        what = next_thing(page)
        trials_now = counts(db)
        assert trials_now == stored  # nothing lost, nothing added by the restart
        assert stored[0] in (3, 4)
        print(f"killed with {stored[0]} trial rows stored")
        if stored[0] == 3:  # practice 1, trial 1, practice 2 stored: the trial was lost
            assert page.title() == "Method 2: trial 1 of 1" and what == "start"
        else:  # it ended before the kill
            assert page.title() == "Method 2: questionnaire" and what == "submit"
        assert drive(page, 0) == "done"
        assert counts(db) == (6, 15, 3)

        # P02: a trial marked invalid by the experimenter is run again.
        page.goto(base + "/p/P02")
        page.check("#agree")
        page.click("#consent")
        drive(page, 1, until="Method 1: questionnaire")
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
            (trial_id,) = c.execute(
                "SELECT t.id FROM trial t JOIN participant p ON p.id = t.participant_id "
                "WHERE p.code = 'P02' AND t.kind = 'trial'"
            ).fetchone()
        page.goto(base + "/")
        page.click(f"#invalid-{trial_id}")
        assert "needs a reason" in page.inner_text("#errors")
        page.fill(f"#reason-{trial_id}", "participant sneezed")
        page.click(f"#invalid-{trial_id}")
        assert "no: participant sneezed" in page.content()
        page.goto(base + "/p/P02")
        next_thing(page)
        assert page.title() == "Method 1: trial 1 of 1"
        assert drive(page, 1) == "done"
        assert counts(db) == (13, 30, 6)
    finally:
        server.stop()

    # The analysis of the stored sessions, through the study's report.
    digest = hashlib.sha256(db.read_bytes()).hexdigest()
    out = tmp_path / "out"
    subprocess.run(
        [sys.executable, "-m", "lfdassist.cli", "session", "analyse", str(db), "--out", str(out)],
        check=True,
        env=os.environ.copy(),
    )
    assert hashlib.sha256(db.read_bytes()).hexdigest() == digest
    trials = pd.read_parquet(out / "trials.parquet")
    assert len(trials) == 6 and sorted(trials["participant"]) == ["P01"] * 3 + ["P02"] * 3
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
        key = c.execute(
            "SELECT p.position, k.label, k.method FROM blinding_key k "
            "JOIN participant p ON p.id = k.participant_id"
        ).fetchall()
    table = pd.read_csv(out / "table_ii.csv")
    for k, item in enumerate(LIKERT):
        for method in METHODS:
            expected = np.mean([rating(p, label, k) for p, label, m in key if m == method])
            got = table[(table["item"] == item) & (table["method"] == method)]["mean"]
            assert float(got.iloc[0]) == pytest.approx(expected)
    report = (out / "report.md").read_text()
    assert report.startswith("# Study with people: ") and "### Table II" in report
    assert "**H3: " in report


def test_a_session_with_the_virtual_gamepad_in_chromium(browser: object, tmp_path: Path) -> None:
    """The trials run through the live teleop loop, driven by an SDL virtual joystick."""
    import threading

    import uvicorn

    from lfdassist.session import DeviceRunner, SessionStore, StudySettings, default_items, make_app
    from lfdassist.teleop import GamepadInput, InputDeviceError, VirtualJoystick

    try:
        stick = VirtualJoystick()
    except InputDeviceError as exc:  # pragma: no cover - an SDL without the virtual API
        pytest.skip(str(exc))
    db = tmp_path / "pad.sqlite"
    store = SessionStore(db)
    store.create_study(
        StudySettings("pad", METHODS, 1, 0.3, 0.6, 6, "kinematic", tuple(default_items()))
    )
    store.enrol("G01")
    runner = DeviceRunner(device_factory=lambda: GamepadInput(index=stick.index))
    port = free_port()
    server = uvicorn.Server(
        uvicorn.Config(make_app(store, runner), host="127.0.0.1", port=port, log_level="warning")
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        while not server.started:
            time.sleep(0.05)
        stick.set_axis(0, 0.8)  # the participant holds the stick to the right
        page = browser.new_page()  # type: ignore[attr-defined]
        page.set_default_timeout(300_000)
        page.goto(f"http://127.0.0.1:{port}/p/G01")
        page.check("#agree")
        page.click("#consent")
        assert drive(page, 0) == "done"
    finally:
        server.should_exit = True
        thread.join()
        stick.detach()
    trials = store.trials("G01")
    assert [(t["kind"], t["label"]) for t in trials] == [
        (kind, label) for label in (1, 2, 3) for kind in ("practice", "trial")
    ]
    for t in trials:
        log = pd.read_parquet(tmp_path / t["log_path"])
        moving = log["cmd_vx"].to_numpy() > 0.7
        assert moving.mean() > 0.8  # the stick's deflection reached the loop
        assert t["metrics"]["inputs"] == pytest.approx(log["deflection"].sum())
    assert len(store.answers()) == 15
    store.close()


def test_a_gamepad_that_cannot_be_opened_is_named_to_the_experimenter_only(
    browser: object, tmp_path: Path
) -> None:
    """``serve --input gamepad`` where SDL has no joystick (its dummy video driver)."""
    db = tmp_path / "pad.sqlite"
    env = os.environ.copy() | {"SDL_VIDEODRIVER": "dummy"}
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    server = Server(db, free_port(), ("--input", "gamepad"), env)
    server.start()
    try:
        experimenter = browser.new_page()  # type: ignore[attr-defined]
        experimenter.set_default_timeout(120_000)
        experimenter.goto(server.url + "/")
        values = {"#methods": "dmp,direct", "#trials": "1", "#practice_time": "5"}
        values |= {"#max_time": "5", "#participants": "2", "#backend": "kinematic"}
        for sel, v in values.items():
            experimenter.fill(sel, v)
        experimenter.click("#create")
        assert "Trials run on the simulated arm (backend kinematic), input gamepad." in (
            experimenter.inner_text("#runs-on")
        )
        experimenter.fill("#code", "P01")
        experimenter.click("#enrol")

        participant = browser.new_page()  # type: ignore[attr-defined]
        participant.set_default_timeout(120_000)
        participant.goto(server.url + "/p/P01")
        participant.check("#agree")
        participant.click("#consent")
        line = (
            "trial P01/m1_practice00_a0 (method 1: practice): opening the input device "
            "failed: gamepad: no joystick at index 0 (0 found); plug one in or use --input "
            "keyboard"
        )
        for attempt in range(2):  # a second Start fails the same way, nothing stored
            assert participant.title() == "Method 1: practice"
            participant.click("#start")
            participant.locator("#failed").wait_for()
            said = participant.inner_text("#failed")
            assert said == (
                "The last run could not finish; the experimenter has been told. Press Start "
                "when they say so."
            )
            for internal in ("gamepad", "joystick", "input device", "Error", str(tmp_path)):
                assert internal not in participant.content(), internal
            experimenter.goto(server.url + "/")
            assert experimenter.locator("#failures li").all_inner_texts() == [line]
            assert experimenter.inner_text("#next-P01") == "method 1: practice"
            logged = [ln for ln in server.log.read_text().splitlines() if "ERROR" in ln]
            assert len(logged) == attempt + 1
            assert logged[-1].endswith(f" ERROR lfdassist.session: {line}"), logged
            assert counts(db) == (0, 0, 0)
            assert not list((tmp_path / "pad.sqlite.logs").rglob("*.parquet"))
            participant.goto(server.url + "/p/P01")
    finally:
        server.stop()
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
        assert c.execute("SELECT COUNT(*) FROM participant").fetchone()[0] == 1
