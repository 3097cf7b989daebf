"""The session web app (Starlette, server-rendered pages): experimenter and participant.

- ``/``: the experimenter's page: create the study, enrol participants, see every trial,
  mark a trial invalid with a reason (it is then run again).
- ``/p/<code>``: the participant's page. It shows whatever comes next for that
  participant (consent, "method N" practice, trial, questionnaire, done), derived from the
  database alone, so a refresh or a restarted server resumes where it stood. The methods
  are only ever named "method 1, 2, 3" there.

A trial runs in a background thread (one at a time); its page (and the experimenter's)
reloads every second until the trial's row is committed. The experimenter's page shows
what the running trial is doing (its time, the arm stopped by a dead input or a lost
robot state) and a button that stops it (the arm is then stopped, as teleop's quit does;
the trial is stored invalid, so it is run again).

When a trial cannot run (the input device cannot be opened, the robot does not answer, a
controller fails to build, the log or the database cannot be written), the experimenter's
page and the server's log (ERROR, logger ``lfdassist.session``) get the same line naming
the trial, the stage that failed and the error; the participant reads only that the run
could not finish. Nothing of it is stored: no trial row, and a log written for a row that
could not be committed is removed.

Against a local attacker (another page in the participant's browser, another user of the
machine): every form carries a token that this server issued for that page's owner (the
experimenter, or one participant: an HMAC of a secret drawn when the server starts), and
every form post is refused (403) unless its token is the one issued, its ``Origin`` (or
``Referer``) is this server and its ``Host`` is the address served. Unknown participants,
methods and trial ids are 404; a failed trial shows its error to the experimenter only
(the participant reads that the trial could not run). At start the temporary files of a
log write that a killed server left are removed.
"""

from __future__ import annotations

import contextlib
import hashlib
import hmac
import html
import logging
import math
import os
import secrets
import shutil
import threading
from collections.abc import AsyncIterator, Awaitable, Callable, Collection, Mapping
from pathlib import Path
from typing import Any

import anyio.to_thread
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, RedirectResponse, Response
from starlette.routing import Route

from lfdassist.errors import InvalidInputError, LfdassistError
from lfdassist.io import write_table
from lfdassist.session._questionnaire import SCALES, Item, check_answers, default_items, load_items
from lfdassist.session._store import SessionStore, Step, StudySettings
from lfdassist.session._trials import TrialControl, TrialError, TrialRunner

__all__ = ["LOCAL_HOSTS", "SessionApp", "make_app"]

LOG = logging.getLogger("lfdassist.session")

LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")
"""The host names a request may name in ``Host`` (besides the one served)."""

_MAX_ID = 2**63 - 1
"""Largest trial id or method number a URL may name (SQLite's integers)."""

_Handler = Callable[[Request], Awaitable[Response]]

_STYLE = """
body{font-family:sans-serif;max-width:52em;margin:2em auto;padding:0 1em;line-height:1.4}
.errors{background:#fde;border:1px solid #c66;padding:.5em 1em}
table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:.2em .5em}
fieldset{margin:.6em 0}button{font-size:1.1em;padding:.3em 1em}
"""


def _page(title: str, body: str, refresh: float | None = None, status: int = 200) -> HTMLResponse:
    meta = f'<meta http-equiv="refresh" content="{refresh}">' if refresh else ""
    text = (
        f'<!doctype html><html><head><meta charset="utf-8">{meta}<title>{html.escape(title)}'
        f"</title><style>{_STYLE}</style></head><body><h1>{html.escape(title)}</h1>{body}"
        "</body></html>"
    )
    return HTMLResponse(text, status_code=status)


def _errors(problems: list[str]) -> str:
    if not problems:
        return ""
    items = "".join(f"<li>{html.escape(p)}</li>" for p in problems)
    return f'<div class="errors" id="errors"><p>Not saved:</p><ul>{items}</ul></div>'


class SessionApp:
    """The app's state: the store, the trial runner and the trial running now.

    Parameters
    ----------
    store : SessionStore
    runner : TrialRunner
        Runs every trial (a real input device, or a simulated participant).
    hosts : collection of str, optional
        Host names a request's ``Host`` header may give (default :data:`LOCAL_HOSTS`);
        None in it: any (a server bound to every interface).
    """

    def __init__(
        self, store: SessionStore, runner: TrialRunner, hosts: Collection[str | None] = ()
    ) -> None:
        self.store = store
        self.runner = runner
        self.hosts = {*LOCAL_HOSTS, *hosts}
        self._secret = secrets.token_bytes(32)
        self._lock = threading.Lock()
        self.running: dict[str, Step] = {}
        self.controls: dict[str, TrialControl] = {}
        """The running (or last) trial's control of each participant."""
        self.failures: dict[str, str] = {}
        """The last failure's line of each participant (cleared by their next start)."""
        self.notes: dict[str, str] = {}
        """What the experimenter should know about each participant's last trial."""
        self._threads: list[threading.Thread] = []

    # Forms -----------------------------------------------------------------------------

    def token(self, owner: str) -> str:
        """The form token this server issues to ``owner`` (``"experimenter"`` or ``p:CODE``)."""
        return hmac.new(self._secret, owner.encode(), hashlib.sha256).hexdigest()[:32]

    def form_problem(self, request: Request, form: Mapping[str, object], owner: str) -> str | None:
        """Why a form post is refused (a forged or foreign form), or None when it may go on."""
        host = request.headers.get("host", "")
        name = host.rsplit(":", 1)[0] if not host.startswith("[") else host[1:].split("]")[0]
        if None not in self.hosts and name not in self.hosts:
            return f"Host {host!r} is not this server"
        own = f"{request.url.scheme}://{host}"
        origin = request.headers.get("origin")
        referer = request.headers.get("referer")
        if origin is not None and origin != own:
            return f"Origin {origin!r} is not this server"
        if (
            origin is None
            and referer is not None
            and not (referer == own or referer.startswith(own + "/"))
        ):
            return "Referer is not this server"
        given = str(form.get("csrf", ""))
        if not hmac.compare_digest(given.encode(), self.token(owner).encode()):
            return "the form token is not one this server issued"
        return None

    def _refused(self, why: str) -> Response:
        LOG.warning("session: form refused: %s", why)
        return _page(
            "Not accepted",
            _errors([f"This form was not accepted ({why}). Reload the page and try again."]),
            status=403,
        )

    def _known(self, code: str) -> bool:
        try:
            self.store.participant(code)
        except InvalidInputError:
            return False
        return True

    def _not_found(self, what: str) -> Response:
        return _page("Not found", _errors([what]), status=404)

    # Trials ----------------------------------------------------------------------------

    def start(self, code: str, step: Step) -> bool:
        """Start ``step`` of ``code`` in a thread unless a trial is running already."""
        with self._lock:
            if self.running:
                return False
            self.running[code] = step
            self.controls[code] = TrialControl()
            self.failures.pop(code, None)
            self.notes.pop(code, None)
        thread = threading.Thread(target=self._run, args=(code, step), daemon=True)
        self._threads.append(thread)
        thread.start()
        return True

    def stop(self, by: str = "the experimenter") -> list[str]:
        """Ask every running trial to stop (the arm is stopped); the participants' codes."""
        with self._lock:
            codes = sorted(self.running)
            for code in codes:
                self.controls[code].request_stop(by)
        return codes

    @staticmethod
    def trial_id(code: str, step: Step) -> str:
        """The name of a run: ``<code>/m<label>_<practice|trial><k>_a<attempt>`` (its log's)."""
        return f"{code}/m{step.label}_{step.what}{step.index:02d}_a{step.attempt}"

    def _run(self, code: str, step: Step) -> None:
        control = self.controls[code]
        trial_id = self.trial_id(code, step)
        path = self.store.logs_folder / f"{trial_id}.parquet"
        if self.runner.bags:  # recorded hidden, named as the log's when the row is stored
            control.bag = self.store.new_bag(path)
        written: list[Path] = []  # the log and bag written for a row not committed yet
        try:
            try:
                settings = self.store.settings()
                assert settings is not None
                participant = self.store.participant(code)
                method = self.store.method_of(code, step.label)
            except Exception as exc:
                raise TrialError("reading the study", exc) from exc
            practice = step.what == "practice"
            duration = settings.practice_time if practice else settings.max_time
            outcome = self.runner.run(
                method,
                participant["position"],
                step.index,
                duration,
                settings.backend,
                practice,
                settings.participants,
                control=control,
            )
            try:
                write_table(outcome.log, path)
            except Exception as exc:
                raise TrialError("writing the step log", exc) from exc
            written.append(path)
            if control.bag is not None:
                try:
                    written.append(self._keep_bag(control.bag, path))
                except Exception as exc:
                    raise TrialError("storing the bag", exc) from exc
            relative = str(path.relative_to(self.store.path.parent))
            try:
                self.store.add_trial(code, step, relative, outcome.metrics, outcome.stopped)
            except Exception as exc:
                raise TrialError("storing the trial", exc) from exc
            written.clear()  # stored with its row
            note = "; ".join(t for t in (outcome.stopped or "", outcome.note) if t)
            if outcome.stopped:
                note += " (the arm was stopped; stored invalid, so it is run again)"
            if note:
                self.notes[code] = f"trial {trial_id} ({_step_text(step)}): {note}"
                LOG.warning("session: trial %s: %s", trial_id, note)
        except Exception as exc:  # the line on the experimenter's page and in the log
            failure = exc if isinstance(exc, TrialError) else TrialError(control.stage, exc)
            line = f"trial {trial_id} ({_step_text(step)}): {failure}"[:600]
            self.failures[code] = line
            LOG.error("%s", line)
            if not isinstance(failure.cause, (LfdassistError, AssertionError)):
                LOG.debug("session: trial %s: the traceback", trial_id, exc_info=failure.cause)
            for half in written:  # a log or bag without its row is half a trial
                _remove(half)
            if control.bag is not None:  # a bag of a run that failed
                _remove(control.bag)
        finally:
            with self._lock:
                self.running.pop(code, None)

    def _keep_bag(self, recorded: Path, log: Path) -> Path:
        """Name the bag ``recorded`` as the trial's (:meth:`SessionStore.bag_of`); that name.

        A folder of that name already is a bag of this trial from a server killed before
        the trial's row was stored (the trial is run because it has no row): replaced.
        """
        bag = self.store.bag_of(log)
        if not recorded.is_dir():
            raise InvalidInputError(f"{recorded}: the run recorded no bag")
        if bag.is_dir() and not bag.is_symlink():
            LOG.warning("session: replacing %s, the bag of a trial that was not stored", bag)
            shutil.rmtree(bag)
        os.replace(recorded, bag)
        return bag

    def wait(self, timeout: float | None = None) -> None:
        """Wait for the running trial's thread (tests, shutdown), at most ``timeout`` s each."""
        for thread in list(self._threads):
            thread.join(timeout)

    def shutdown(self) -> None:
        """Stop the running trial (the arm is stopped) and wait for it (the server ends)."""
        if self.stop(by="the server's shutdown"):
            LOG.warning("session: the server is stopping: the running trial is stopped")
        self.wait(timeout=10.0)

    # Pages -----------------------------------------------------------------------------

    async def home(self, request: Request) -> Response:
        settings = self.store.settings()
        if settings is None:
            return _page("New study", _create_form({}, [], self.token("experimenter")))
        refresh = 1.0 if self.running else None
        return _page(f"Study: {settings.name}", self._dashboard(settings), refresh=refresh)

    async def stop_trial(self, request: Request) -> Response:
        form = await request.form()
        if (why := self.form_problem(request, form, "experimenter")) is not None:
            return self._refused(why)
        for code in self.stop():
            LOG.warning("session: %s: the experimenter stopped the trial", code)
        return RedirectResponse("/", status_code=303)

    async def create(self, request: Request) -> Response:
        form = {k: str(v) for k, v in (await request.form()).items()}
        if (why := self.form_problem(request, form, "experimenter")) is not None:
            return self._refused(why)
        if self.store.settings() is not None:
            return RedirectResponse("/", status_code=303)
        try:
            settings = _settings_from_form(form)
            self.store.create_study(settings)
        except InvalidInputError as exc:
            return _page(
                "New study", _create_form(form, [str(exc)], self.token("experimenter")), status=400
            )
        return RedirectResponse("/", status_code=303)

    async def enrol(self, request: Request) -> Response:
        form = await request.form()
        if (why := self.form_problem(request, form, "experimenter")) is not None:
            return self._refused(why)
        settings = self.store.settings()
        if settings is None:
            return self._not_found("no study yet: create it first")
        code = str(form.get("code", ""))
        try:
            self.store.enrol(code)
        except InvalidInputError as exc:
            return _page("Study", _errors([str(exc)]) + self._dashboard(settings), status=400)
        return RedirectResponse("/", status_code=303)

    async def invalid(self, request: Request) -> Response:
        form = await request.form()
        if (why := self.form_problem(request, form, "experimenter")) is not None:
            return self._refused(why)
        settings = self.store.settings()
        trial = int(request.path_params["trial"])
        if settings is None or not 0 < trial <= _MAX_ID:
            return self._not_found(f"no trial with id {trial}")
        if trial not in {t["id"] for t in self.store.trials()}:
            return self._not_found(f"no trial with id {trial}")
        try:
            self.store.mark_invalid(trial, str(form.get("reason", "")))
        except InvalidInputError as exc:
            return _page("Study", _errors([str(exc)]) + self._dashboard(settings), status=400)
        return RedirectResponse("/", status_code=303)

    def _dashboard(self, s: StudySettings) -> str:
        csrf = _hidden("csrf", self.token("experimenter"))
        failed = "".join(
            f"<li>{html.escape(text)}</li>" for _, text in sorted(self.failures.items())
        )
        notes = "".join(f"<li>{html.escape(text)}</li>" for _, text in sorted(self.notes.items()))
        where = getattr(self.runner, "describe", None)
        runs_on = where(s.backend) if where is not None else f"backend {s.backend}"
        parts = [
            f'<div class="errors" id="failures"><p>Trials that could not run:</p><ul>{failed}'
            "</ul></div>"
            if failed
            else "",
            f'<div class="errors" id="notes"><ul>{notes}</ul></div>' if notes else "",
            f"<p>{len(s.methods)} methods, {s.trials} trials per method, practice "
            f"{s.practice_time:g} s, time limit {s.max_time:g} s, "
            f"{s.participants} planned participants ({s.design} counterbalancing), "
            f"{len(s.items)} questionnaire items.</p>",
            f'<p id="runs-on">Trials run on {html.escape(runs_on)}.</p>',
            f'<form method="post" action="/enrol">{csrf}<label>Pseudonymous participant ID '
            '<input name="code" id="code"></label> <button id="enrol">Enrol</button></form>',
            "<h2>Participants</h2><table><tr><th>ID</th><th>next</th><th>page</th></tr>",
        ]
        for p in self.store.participants():
            step = self.store.next_step(p["code"])
            running = self.running.get(p["code"])
            now = _step_text(step)
            stop = ""
            if running is not None:
                control = self.controls[p["code"]]
                now = f"running {_step_text(running)}: {control.status()}"
                stop = (
                    f' <form method="post" action="/stop">{csrf}<button id="stop">Stop the '
                    "trial</button></form>"
                )
            code = html.escape(p["code"])
            parts.append(
                f'<tr><td>{code}</td><td id="next-{code}">{html.escape(now)}{stop}</td>'
                f'<td><a href="/p/{code}" id="open-{code}">participant page</a></td></tr>'
            )
        parts.append("</table><h2>Trials</h2><table><tr><th>ID</th><th>method</th><th>what</th>")
        parts.append("<th>time (s)</th><th>success</th><th>valid</th><th></th></tr>")
        for t in self.store.trials():
            m = t["metrics"]
            valid = "yes" if t["valid"] else f"no: {html.escape(str(t['invalid_reason']))}"
            mark = ""
            if t["valid"] and t["kind"] == "trial":
                mark = (
                    f'<form method="post" action="/trial/{t["id"]}/invalid">{csrf}'
                    f'<input name="reason" placeholder="reason" id="reason-{t["id"]}">'
                    f'<button id="invalid-{t["id"]}">mark invalid</button></form>'
                )
            parts.append(
                f"<tr><td>{html.escape(t['code'])}</td><td>method {t['label']}</td>"
                f"<td>{t['kind']} {t['index'] + 1} (attempt {t['attempt'] + 1})</td>"
                f"<td>{float(m.get('time', math.nan)):.1f}</td><td>{m.get('success')}</td>"
                f"<td>{valid}</td><td>{mark}</td></tr>"
            )
        parts.append("</table>")
        return "".join(parts)

    async def participant(self, request: Request) -> Response:
        code = request.path_params["code"]
        try:
            step = self.store.next_step(code)
            settings = self.store.settings()
        except InvalidInputError as exc:
            return _page("Not found", _errors([str(exc)]), status=404)
        assert settings is not None
        return self._participant_page(code, step, settings)

    def _participant_page(
        self,
        code: str,
        step: Step,
        settings: StudySettings,
        problems: list[str] | None = None,
        values: Mapping[str, str] | None = None,
        status: int = 200,
    ) -> Response:
        if code in self.running:
            running = self.running[code]
            return _page(
                f"Method {running.label}",
                f'<p id="running">{html.escape(_step_text(running))} is running. Use your '
                "controller; this page updates by itself.</p>",
                refresh=1,
            )
        failure = (
            '<div class="errors" id="failed"><p>The last run could not finish; the '
            "experimenter has been told. Press Start when they say so.</p></div>"
            if code in self.failures
            else ""
        )
        action = f"/p/{html.escape(code)}"
        csrf = _hidden("csrf", self.token(f"p:{code}"))
        if step.what == "consent":
            body = (
                "<p>You are taking part in a study of robot control methods. Your data are "
                "stored under a pseudonym only. You can stop at any time.</p>"
                f'<form method="post" action="{action}/consent">{csrf}<label><input '
                'type="checkbox" '
                'name="agree" value="yes" id="agree"> I agree to take part.</label> '
                '<button id="consent">Continue</button></form>'
            )
            return _page("Consent", _errors(problems or []) + body, status=status)
        if step.what in ("practice", "trial"):
            if step.what == "practice":
                title = f"Method {step.label}: practice"
                text = f"Practise with method {step.label} for {settings.practice_time:g} s."
            else:
                title = f"Method {step.label}: trial {step.index + 1} of {settings.trials}"
                text = "Pour into the bowl, then put the bottle back."
            body = (
                f'{failure}<p id="step">{html.escape(text)}</p><form method="post" '
                f'action="{action}/run">{csrf}<input type="hidden" name="what" '
                f'value="{step.what}">'
                f'<input type="hidden" name="label" value="{step.label}">'
                f'<input type="hidden" name="index" value="{step.index}">'
                f'<input type="hidden" name="attempt" value="{step.attempt}">'
                '<button id="start">Start</button></form>'
            )
            return _page(title, body)
        if step.what == "questionnaire":
            body = _questionnaire_form(
                action,
                step.label,
                list(settings.items),
                self._questionnaire_token(code, step.label),
                self.token(f"p:{code}"),
                values or {},
            )
            return _page(
                f"Method {step.label}: questionnaire",
                _errors(problems or []) + body,
                status=status,
            )
        return _page("Thank you", '<p id="done">The session is complete. Thank you!</p>')

    def _questionnaire_token(self, code: str, label: int) -> str:
        """The token of ``code``'s questionnaire about method ``label`` (stored with it)."""
        return self.token(f"q:{code}:{label}")

    async def _participant_post(self, request: Request) -> tuple[str, Any] | Response:
        """The code and form of a participant's post, or the refusal (unknown: 404)."""
        code = str(request.path_params["code"])
        form = await request.form()
        if not self._known(code):
            return self._not_found(f"no participant {code!r}")
        if (why := self.form_problem(request, form, f"p:{code}")) is not None:
            return self._refused(why)
        return code, form

    async def consent(self, request: Request) -> Response:
        got = await self._participant_post(request)
        if isinstance(got, Response):
            return got
        code, form = got
        if form.get("agree") != "yes":
            settings = self.store.settings()
            assert settings is not None
            return self._participant_page(
                code, Step("consent"), settings, ["please tick the consent box"], status=400
            )
        self.store.consent(code)
        return RedirectResponse(f"/p/{code}", status_code=303)

    async def run(self, request: Request) -> Response:
        got = await self._participant_post(request)
        if isinstance(got, Response):
            return got
        code, form = got
        step = self.store.next_step(code)
        asked = (str(form.get("what")), str(form.get("label")), str(form.get("index")))
        asked_attempt = str(form.get("attempt"))
        # A stale form (a double click, another tab) starts nothing.
        if asked == (step.what, str(step.label), str(step.index)) and asked_attempt == str(
            step.attempt
        ):
            self.start(code, step)
        return RedirectResponse(f"/p/{code}", status_code=303)

    async def questionnaire(self, request: Request) -> Response:
        got = await self._participant_post(request)
        if isinstance(got, Response):
            return got
        code, raw = got
        form = {k: str(v) for k, v in raw.items()}
        label = int(request.path_params["label"])
        settings = self.store.settings()
        assert settings is not None
        if not 1 <= label <= len(settings.methods):
            return self._not_found(f"no method {label}")
        if self.store.submitted(code, label):
            return _page(
                "Already submitted",
                f'<p id="already">The questionnaire of method {label} was already submitted; '
                f'nothing was changed.</p><p><a href="/p/{html.escape(code)}">Continue</a></p>',
                status=409,
            )
        step = self.store.next_step(code)
        if step != Step("questionnaire", label):
            return RedirectResponse(f"/p/{code}", status_code=303)
        answers, problems = check_answers(list(settings.items), form)
        token = self._questionnaire_token(code, label)
        if not hmac.compare_digest(form.get("token", "").encode(), token.encode()):
            problems.append("the form's token is not this questionnaire's; submit it again")
        if problems:
            return self._participant_page(code, step, settings, problems, form, status=400)
        if not self.store.submit(code, label, token, answers):
            return _page(
                "Already submitted",
                f'<p id="already">The questionnaire of method {label} was already submitted; '
                f'nothing was changed.</p><p><a href="/p/{html.escape(code)}">Continue</a></p>',
                status=409,
            )
        return RedirectResponse(f"/p/{code}", status_code=303)


def _remove(path: Path) -> None:
    """Delete a file or a folder (a bag) that a trial wrote, if it is there."""
    try:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        elif path.is_file() or path.is_symlink():
            path.unlink()
    except OSError as exc:  # the trial's own line says what failed; this one says what is left
        LOG.warning("session: could not remove %s: %s", path, exc)


def _step_text(step: Step) -> str:
    if step.what == "practice":
        return f"method {step.label}: practice"
    if step.what == "trial":
        return f"method {step.label}: trial {step.index + 1}"
    if step.what == "questionnaire":
        return f"method {step.label}: questionnaire"
    return step.what


def _field(name: str, label: str, value: str, default: str) -> str:
    v = html.escape(value or default)
    return f'<p><label>{label} <input name="{name}" id="{name}" value="{v}"></label></p>'


def _hidden(name: str, value: str) -> str:
    return f'<input type="hidden" name="{name}" value="{html.escape(value)}">'


def _create_form(form: Mapping[str, str], problems: list[str], csrf: str) -> str:
    g = form.get
    return (
        _errors(problems)
        + '<form method="post" action="/study">'
        + _hidden("csrf", csrf)
        + _field("name", "Study name", g("name", ""), "pilot")
        + _field("methods", "Methods (comma-separated)", g("methods", ""), "dmp,hindsight,direct")
        + _field("trials", "Trials per method", g("trials", ""), "5")
        + _field("practice_time", "Practice per method (s)", g("practice_time", ""), "120")
        + _field("max_time", "Time limit per trial (s)", g("max_time", ""), "180")
        + _field("participants", "Planned participants", g("participants", ""), "6")
        + _field("backend", "Simulation backend (kinematic, mujoco)", g("backend", ""), "mujoco")
        + _field(
            "questionnaire",
            "Questionnaire file (JSON; empty: the paper's four statements)",
            g("questionnaire", ""),
            "",
        )
        + '<p><label><input type="checkbox" name="nasa_tlx" value="yes" id="nasa_tlx"> '
        'raw NASA-TLX</label> <label><input type="checkbox" name="sus" value="yes" '
        'id="sus"> SUS</label></p><button id="create">Create study</button></form>'
    )


def _settings_from_form(form: Mapping[str, str]) -> StudySettings:
    from lfdassist.assist import CONTROLLERS
    from lfdassist.sim import BACKENDS

    def number(key: str, kind: type) -> Any:
        text = form.get(key, "").strip()
        try:
            value = kind(text)
        except ValueError:
            raise InvalidInputError(f"{key}: expected a number, got {text!r}") from None
        if not (math.isfinite(value) and value > 0):
            raise InvalidInputError(f"{key}: expected a positive number, got {text!r}")
        return value

    methods = tuple(m.strip() for m in form.get("methods", "").split(",") if m.strip())
    for m in methods:
        if m not in CONTROLLERS:
            raise InvalidInputError(
                f"methods: unknown method {m!r}; expected some of {', '.join(CONTROLLERS)}"
            )
    if len(methods) < 2 or len(set(methods)) != len(methods):
        raise InvalidInputError(f"methods: expected two or more distinct names, got {methods}")
    backend = form.get("backend", "").strip()
    if backend not in BACKENDS:
        raise InvalidInputError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    file = form.get("questionnaire", "").strip()
    tlx, sus = form.get("nasa_tlx") == "yes", form.get("sus") == "yes"
    if file:
        items = load_items(Path(file))
        items += [
            i for i in default_items(tlx, sus, False)[4:] if i.id not in {j.id for j in items}
        ]
    else:
        items = default_items(tlx, sus)
    return StudySettings(
        name=form.get("name", "").strip() or "study",
        methods=methods,
        trials=number("trials", int),
        practice_time=number("practice_time", float),
        max_time=number("max_time", float),
        participants=number("participants", int),
        backend=backend,
        items=tuple(items),
    )


def _questionnaire_form(
    action: str, label: int, items: list[Item], token: str, csrf: str, values: Mapping[str, str]
) -> str:
    parts = [
        f"<p>About method {label}. 1 = strongly disagree, 7 = strongly agree.</p>",
        f'<form method="post" action="{action}/questionnaire/{label}" id="questionnaire">',
        _hidden("token", token),
        _hidden("csrf", csrf),
    ]
    for item in items:
        text = html.escape(item.text)
        old = values.get(item.id, "")
        bounds = SCALES[item.scale]
        if bounds is None:
            parts.append(
                f'<fieldset><legend>{text}</legend><textarea name="{item.id}" id="{item.id}" '
                f'rows="3" cols="60">{html.escape(old)}</textarea></fieldset>'
            )
            continue
        low, high, step = bounds
        if item.scale == "tlx":
            parts.append(
                f"<fieldset><legend>{text} (0 = very low, 100 = very high)</legend>"
                f'<input type="number" name="{item.id}" id="{item.id}" min="0" max="100" '
                f'step="5" value="{html.escape(old)}"></fieldset>'
            )
            continue
        choices = "".join(
            f'<label><input type="radio" name="{item.id}" value="{v}" id="{item.id}-{v}"'
            f"{' checked' if old == str(v) else ''}> {v}</label> "
            for v in range(low, high + 1, step)
        )
        parts.append(f"<fieldset><legend>{text}</legend>{choices}</fieldset>")
    parts.append('<button id="submit">Submit</button></form>')
    return "".join(parts)


def make_app(
    store: SessionStore, runner: TrialRunner, hosts: Collection[str | None] = ()
) -> Starlette:
    """The Starlette app over ``store``, running trials with ``runner``.

    The temporary files of log writes that a killed server left are removed first.

    Parameters
    ----------
    store : SessionStore
    runner : TrialRunner
    hosts : collection of str, optional
        Host names besides :data:`LOCAL_HOSTS` that requests may name (the address
        served); None in it allows any.

    Returns
    -------
    starlette.applications.Starlette
        With the :class:`SessionApp` at ``app.state.session``.
    """
    for path in store.remove_partial_writes():
        if path.suffix == ".bag":
            LOG.warning("session: removed %s, the bag of a trial that was not stored", path.name)
        else:
            LOG.warning("session: removed %s, a log write that did not finish", path.name)
    session = SessionApp(store, runner, hosts)
    routes = [
        Route("/", session.home),
        Route("/study", session.create, methods=["POST"]),
        Route("/enrol", session.enrol, methods=["POST"]),
        Route("/trial/{trial:int}/invalid", session.invalid, methods=["POST"]),
        Route("/stop", session.stop_trial, methods=["POST"]),
        Route("/p/{code}", session.participant),
        Route("/p/{code}/consent", session.consent, methods=["POST"]),
        Route("/p/{code}/run", session.run, methods=["POST"]),
        Route("/p/{code}/questionnaire/{label:int}", session.questionnaire, methods=["POST"]),
    ]

    @contextlib.asynccontextmanager
    async def lifespan(app: Starlette) -> AsyncIterator[None]:
        yield
        # The server ends (SIGTERM, Ctrl-C): a running trial stops the arm first.
        await anyio.to_thread.run_sync(session.shutdown)

    app = Starlette(routes=routes, exception_handlers={Exception: _server_error}, lifespan=lifespan)
    app.state.session = session
    return app


async def _server_error(request: Request, exc: Exception) -> Response:
    """Any unexpected error: logged in full, a page without details (no server paths)."""
    LOG.error(
        "session: %s %s failed: %s: %s", request.method, request.url.path, type(exc).__name__, exc
    )
    return _page(
        "Error", _errors(["Something went wrong; please call the experimenter."]), status=500
    )
