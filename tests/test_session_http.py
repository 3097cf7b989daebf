"""The session app's refusals over HTTP, against the real server in its own process.

A local attacker's requests (no form token, a token for someone else, a token the server
never issued, a foreign ``Origin``, ``Referer`` or ``Host``) are refused with 403 and
store nothing; unknown participants, methods and trial ids are 404, never 500; a trial
that fails shows its error (with the server's paths) to the experimenter only; the
temporary file of a log write that a killed server left is removed at start.
"""

from __future__ import annotations

import os
import re
import socket
import sqlite3
import subprocess
import sys
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class _NoRedirect(urllib.request.HTTPRedirectHandler):
    def redirect_request(self, *args: object, **kwargs: object) -> None:
        return None


_OPENER = urllib.request.build_opener(_NoRedirect)


class Client:
    """Plain HTTP requests to the server: status and body, no redirects followed."""

    def __init__(self, url: str) -> None:
        self.url = url

    def request(
        self, path: str, form: dict[str, str] | None = None, headers: dict[str, str] | None = None
    ) -> tuple[int, str]:
        data = None if form is None else urllib.parse.urlencode(form).encode()
        req = urllib.request.Request(self.url + path, data=data, headers=headers or {})
        try:
            with _OPENER.open(req, timeout=30) as r:
                return r.status, r.read().decode()
        except urllib.error.HTTPError as exc:
            return exc.code, exc.read().decode()

    def wait_until_up(self, server: subprocess.Popen[bytes], log: Path) -> None:
        """Until the server answers ``/`` with 200; fails with its log if it exits first."""
        while True:
            assert server.poll() is None, log.read_text()
            try:
                if self.request("/")[0] == 200:
                    return
            except (urllib.error.URLError, ConnectionError):
                time.sleep(0.2)

    def own(self, path: str, form: dict[str, str]) -> tuple[int, str]:
        """A post as the app's own page sends it (same Origin)."""
        return self.request(path, form, {"Origin": self.url})


def _token(page: str, name: str = "csrf") -> str:
    match = re.search(rf'name="{name}" value="([^"]+)"', page)
    assert match is not None, page
    return match.group(1)


@pytest.fixture()
def server(tmp_path: Path) -> Iterator[tuple[Client, Path]]:
    db = tmp_path / "s.sqlite"
    stale = tmp_path / "s.sqlite.logs" / "P01" / ".m1_trial00_a0.parquet.0123abcd.tmp.parquet"
    stale.parent.mkdir(parents=True)
    stale.write_bytes(b"half a parquet file")
    port = _free_port()
    command = [sys.executable, "-m", "lfdassist.cli", "session", "serve", "--db", str(db)]
    command += ["--port", str(port), "--simulated", "demo-like"]
    log = tmp_path / "server.log"
    with log.open("wb") as err:
        proc = subprocess.Popen(command, env=os.environ.copy(), stderr=err)
    client = Client(f"http://127.0.0.1:{port}")
    try:
        client.wait_until_up(proc, log)
        assert not stale.exists()  # cleaned at start
        assert stale.parent.is_dir()
        yield client, db
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def _rows(db: Path, table: str) -> int:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
        (n,) = c.execute(f"SELECT COUNT(*) FROM {table}").fetchone()
    return int(n)


def _until(client: Client, path: str, title: str) -> str:
    """Follow a participant's page until its title is ``title`` (trials run in between)."""
    for _ in range(600):
        status, page = client.request(path)
        assert status == 200, page
        if f"<title>{title}</title>" in page:
            return page
        if 'id="start"' in page:
            form = {k: v for k, v in re.findall(r'name="(\w+)" value="([^"]*)"', page)}
            assert client.own(path + "/run", form)[0] == 303
        time.sleep(0.2)
    raise AssertionError(f"{path} never showed {title!r}")


def test_the_server_refuses_forged_and_foreign_forms_and_unknown_ids(
    server: tuple[Client, Path], tmp_path: Path
) -> None:
    client, db = server
    study = {
        "name": "http",
        "methods": "dmp,direct",
        "trials": "1",
        "practice_time": "0.2",
        "max_time": "0.4",
        "participants": "2",
        "backend": "kinematic",
    }
    status, home = client.request("/")
    experimenter = _token(home)
    # Creating the study: no token, a made-up token, a foreign origin or host: refused.
    assert client.own("/study", study)[0] == 403
    assert client.own("/study", study | {"csrf": "0" * 32})[0] == 403
    foreign = {"Origin": "http://evil.example"}
    assert client.request("/study", study | {"csrf": experimenter}, foreign)[0] == 403
    referer = {"Referer": "http://evil.example/page"}
    assert client.request("/study", study | {"csrf": experimenter}, referer)[0] == 403
    host = {"Host": f"evil.example:{client.url.rsplit(':', 1)[1]}"}
    assert client.request("/study", study | {"csrf": experimenter}, host)[0] == 403
    assert _rows(db, "study") == 0
    assert client.own("/study", study | {"csrf": experimenter})[0] == 303
    assert _rows(db, "study") == 1

    # Enrolment from a foreign origin: refused; from the page: stored.
    enrol = {"code": "P01", "csrf": experimenter}
    assert client.request("/enrol", enrol, foreign)[0] == 403
    assert _rows(db, "participant") == 0
    assert client.own("/enrol", enrol)[0] == 303
    assert client.own("/enrol", {"code": "P02", "csrf": experimenter})[0] == 303
    assert _rows(db, "participant") == 2

    # Unknown participants, methods and ids: 404, never 500.
    for path in ("/p/NOPE/consent", "/p/NOPE/run", "/p/NOPE/questionnaire/1"):
        assert client.own(path, {"csrf": experimenter})[0] == 404, path
    assert client.request("/p/NOPE")[0] == 404
    huge = "9" * 30
    assert client.own(f"/trial/{huge}/invalid", {"csrf": experimenter, "reason": "x"})[0] == 404
    assert client.own("/trial/12345/invalid", {"csrf": experimenter, "reason": "x"})[0] == 404

    # The participant's own token only: the experimenter's (or another's) is refused.
    page = client.request("/p/P01")[1]
    mine = _token(page)
    assert mine != experimenter
    assert client.own("/p/P01/consent", {"agree": "yes", "csrf": experimenter})[0] == 403
    assert client.own("/p/P02/consent", {"agree": "yes", "csrf": mine})[0] == 403
    assert client.own("/p/P01/consent", {"agree": "yes", "csrf": mine})[0] == 303
    assert client.own(f"/p/P01/questionnaire/{huge}", {"csrf": mine})[0] == 404
    assert client.own("/p/P01/questionnaire/7", {"csrf": mine})[0] == 404

    # The questionnaire: a token the server never issued, or a foreign origin: not stored.
    page = _until(client, "/p/P01", "Method 1: questionnaire")
    answers = {"control": "5", "did_what_wanted": "4", "quick": "6", "prefer": "5"}
    issued = {"csrf": _token(page), "token": _token(page, "token")}
    forged = answers | issued | {"token": "never-issued"}
    status, body = client.own("/p/P01/questionnaire/1", forged)
    assert status == 400 and "token" in body
    assert client.request("/p/P01/questionnaire/1", answers | issued, foreign)[0] == 403
    assert _rows(db, "answer") == 0 and _rows(db, "submission") == 0
    assert client.own("/p/P01/questionnaire/1", answers | issued)[0] == 303
    assert _rows(db, "answer") == 4 and _rows(db, "submission") == 1
    status, body = client.own("/p/P01/questionnaire/1", answers | issued)
    assert status == 409 and _rows(db, "answer") == 4

    # A trial that fails: the experimenter sees why (the path), the participant does not.
    (tmp_path / "s.sqlite.logs" / "P02").write_text("a file where the folder goes")
    page = client.request("/p/P02")[1]
    assert client.own("/p/P02/consent", {"agree": "yes", "csrf": _token(page)})[0] == 303
    page = client.request("/p/P02")[1]
    form = {k: v for k, v in re.findall(r'name="(\w+)" value="([^"]*)"', page)}
    assert client.own("/p/P02/run", form)[0] == 303
    for _ in range(300):
        page = client.request("/p/P02")[1]
        if "could not finish" in page:
            break
        time.sleep(0.2)
    assert "could not finish" in page and str(tmp_path) not in page
    assert "Error" not in page and "OutputFileError" not in page
    home = client.request("/")[1]
    assert 'id="failures"' in home and str(tmp_path / "s.sqlite.logs" / "P02") in home
    assert _rows(db, "trial") == 2  # P01's practice and trial; P02's failed one not stored
