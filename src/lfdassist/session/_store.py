"""The session database: one study, its participants, the blinding key, trials, answers.

Stdlib :mod:`sqlite3`, one file. Every answer and every trial is committed in its own
transaction when it is given, so a browser refresh or a server restart finds the session
where it stood (:func:`next_step` derives it from the stored rows). The blinding key
(which method is "method 1, 2, 3" of each participant) lives in its own table,
``blinding_key``, read only by the trial runner and the analysis. ``meta`` holds the
schema version; a database written by a newer version is refused.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import sqlite3
import tempfile
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TypeVar

from lfdassist.errors import InvalidInputError
from lfdassist.session._design import method_order, order_design
from lfdassist.session._questionnaire import Item

__all__ = [
    "SCHEMA_VERSION",
    "SessionStore",
    "Step",
    "StudySettings",
]

SCHEMA_VERSION = 1
"""Version of the tables below; a database with a higher one is refused."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS study (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    settings TEXT NOT NULL,
    created TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS participant (
    id INTEGER PRIMARY KEY,
    code TEXT NOT NULL UNIQUE,
    position INTEGER NOT NULL UNIQUE,
    consent_at TEXT,
    created TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS blinding_key (
    participant_id INTEGER NOT NULL REFERENCES participant(id),
    label INTEGER NOT NULL,
    method TEXT NOT NULL,
    PRIMARY KEY (participant_id, label)
);
CREATE TABLE IF NOT EXISTS trial (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participant(id),
    label INTEGER NOT NULL,
    kind TEXT NOT NULL CHECK (kind IN ('practice', 'trial')),
    idx INTEGER NOT NULL,
    attempt INTEGER NOT NULL,
    valid INTEGER NOT NULL DEFAULT 1,
    invalid_reason TEXT,
    log_path TEXT NOT NULL,
    metrics TEXT NOT NULL,
    created TEXT NOT NULL,
    UNIQUE (participant_id, label, kind, idx, attempt)
);
CREATE TABLE IF NOT EXISTS submission (
    participant_id INTEGER NOT NULL REFERENCES participant(id),
    label INTEGER NOT NULL,
    token TEXT NOT NULL UNIQUE,
    submitted_at TEXT NOT NULL,
    PRIMARY KEY (participant_id, label)
);
CREATE TABLE IF NOT EXISTS answer (
    participant_id INTEGER NOT NULL REFERENCES participant(id),
    label INTEGER NOT NULL,
    item TEXT NOT NULL,
    value TEXT NOT NULL,
    PRIMARY KEY (participant_id, label, item)
);
"""


_F = TypeVar("_F", bound=Callable[..., Any])


def _locked(method: _F) -> _F:
    """Run a method of :class:`SessionStore` under its lock (the server's threads share it)."""

    def wrapper(self: SessionStore, *args: Any, **kwargs: Any) -> Any:
        with self._lock:
            return method(self, *args, **kwargs)

    wrapper.__doc__ = method.__doc__
    wrapper.__name__ = method.__name__
    return wrapper  # type: ignore[return-value]


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


@dataclass(frozen=True)
class StudySettings:
    """How a study runs.

    Attributes
    ----------
    name : str
    methods : tuple of str
        Controllers compared (their names never reach the participant's pages).
    trials : int
        Trials per method and participant (the paper: 5).
    practice_time : float
        Practice per method, s (the paper: 120).
    max_time : float
        A trial not finished by then ends as failed, s.
    participants : int
        Planned participants: complete counterbalancing when a multiple of ``k!``,
        else a Williams design.
    backend : str
        Simulation backend (``kinematic`` or ``mujoco``).
    items : tuple of Item
        The questionnaire after each method.
    """

    name: str
    methods: tuple[str, ...]
    trials: int
    practice_time: float
    max_time: float
    participants: int
    backend: str
    items: tuple[Item, ...]

    def to_json(self) -> str:
        """The settings as stored in the ``study`` table."""
        data: dict[str, Any] = {
            "name": self.name,
            "methods": list(self.methods),
            "trials": self.trials,
            "practice_time": self.practice_time,
            "max_time": self.max_time,
            "participants": self.participants,
            "backend": self.backend,
            "items": [vars(i) for i in self.items],
        }
        return json.dumps(data)

    @classmethod
    def from_json(cls, text: str) -> StudySettings:
        """The settings stored by :meth:`to_json`."""
        d = json.loads(text)
        return cls(
            d["name"],
            tuple(d["methods"]),
            int(d["trials"]),
            float(d["practice_time"]),
            float(d["max_time"]),
            int(d["participants"]),
            d["backend"],
            tuple(Item(**i) for i in d["items"]),
        )

    @property
    def design(self) -> str:
        """``complete`` or ``williams`` (see :func:`lfdassist.session.order_design`)."""
        return order_design(self.methods, self.participants)[0]


@dataclass(frozen=True)
class Step:
    """Where a participant stands: what comes next.

    Attributes
    ----------
    what : str
        ``consent``, ``practice``, ``trial``, ``questionnaire`` or ``done``.
    label : int
        The method's number for this participant (1-based; 0 for consent and done).
    index : int
        For a trial, its number within the method (from 0).
    attempt : int
        How many times this trial (or practice) has been run before.
    """

    what: str
    label: int = 0
    index: int = 0
    attempt: int = 0


class SessionStore:
    """The study database at ``path`` (created with the schema when missing).

    Parameters
    ----------
    path : path-like
    readonly : bool, optional
        Open read-only (analysis and export never write into the database, nor beside
        it): opened ``immutable``, or, while a write-ahead log (``-wal``) is there, a
        private copy of the database and its log is read. A database in a read-only
        folder or an archived copy reads the same.

    Raises
    ------
    InvalidInputError
        If the file is not a session database or comes from a newer version.
    """

    def __init__(self, path: str | os.PathLike[str], readonly: bool = False) -> None:
        self.path = Path(path)
        self.readonly = readonly
        self._lock = threading.RLock()
        self._copy: tempfile.TemporaryDirectory[str] | None = None
        if self.path.is_dir():
            raise InvalidInputError(f"{self.path}: is a folder; expected a session database file")
        if readonly and not self.path.is_file():
            raise InvalidInputError(f"{self.path}: no such session database")
        if not readonly and self.path.exists() and not os.access(self.path, os.W_OK):
            raise InvalidInputError(
                f"{self.path}: cannot write the session database (permission denied); "
                "analyse or export it, or copy it somewhere writable"
            )
        try:
            if readonly and self._wal().exists():
                # A server is writing (or was killed): its -wal holds committed rows, and
                # reading in place would leave -shm and -wal files beside the database.
                tables = self._open_copy()
            else:
                self._db = self._connect(self.path)
                tables = {r[0] for r in self._db.execute("SELECT name FROM sqlite_master")}
        except sqlite3.OperationalError:
            if hasattr(self, "_db"):
                self._db.close()
            if not readonly:
                raise InvalidInputError(
                    f"{self.path}: cannot open the session database for writing (is its "
                    "folder writable?)"
                ) from None
            # Not readable in place (a read-only folder where SQLite needs its -shm):
            # read a private copy instead.
            tables = self._open_copy()
        except sqlite3.DatabaseError as exc:
            raise InvalidInputError(f"{self.path}: not a session database: {exc}") from None
        if "meta" in tables:
            version = self._schema_version()
            if version > SCHEMA_VERSION:
                self.close()
                raise InvalidInputError(
                    f"{self.path}: the database has schema version {version}, newer than this "
                    f"lfdassist's {SCHEMA_VERSION}; open it with a newer lfdassist"
                )
            if version < 1:
                self.close()
                raise InvalidInputError(
                    f"{self.path}: 'meta' has no schema_version (1 to {SCHEMA_VERSION})"
                )
        elif tables and tables != {"sqlite_sequence"}:
            self.close()
            raise InvalidInputError(f"{self.path}: not a session database (no 'meta' table)")
        elif readonly:
            self.close()
            raise InvalidInputError(f"{self.path}: an empty database, no study in it")
        if not readonly:  # only a session database is ever changed, here to WAL mode
            try:
                self._db.execute("PRAGMA journal_mode = WAL")
            except sqlite3.OperationalError as exc:
                self.close()
                raise InvalidInputError(
                    f"{self.path}: cannot write the session database: {exc}"
                ) from None
        if "meta" not in tables:
            with self._write() as db:
                db.executescript(_SCHEMA)
                db.execute("INSERT INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))

    def _wal(self) -> Path:
        return self.path.with_name(self.path.name + "-wal")

    def _connect(self, path: Path, immutable: bool = True) -> sqlite3.Connection:
        """A connection to ``path``: read-write, or read-only and (``immutable``) lock-free.

        Read-only without a write-ahead log the file is opened ``immutable``: SQLite then
        creates nothing beside it (no ``-shm``), so a database in a read-only folder or an
        archived copy reads as it is.
        """
        uri = f"file:{path.resolve()}"
        if self.readonly:
            uri += "?mode=ro&immutable=1" if immutable else "?mode=ro"
        db = sqlite3.connect(uri, uri=True, check_same_thread=False, timeout=30)
        db.execute("PRAGMA foreign_keys = ON")
        return db

    def _open_copy(self) -> set[str]:
        """Read a copy of the database (and its write-ahead log) in a temporary folder."""
        self._copy = tempfile.TemporaryDirectory(prefix="lfdassist-session-")
        copy = Path(self._copy.name) / self.path.name
        try:
            shutil.copyfile(self.path, copy)
            wal = self._wal()
            if wal.is_file():
                shutil.copyfile(wal, copy.with_name(copy.name + "-wal"))
            self._db = self._connect(copy, immutable=False)
            return {r[0] for r in self._db.execute("SELECT name FROM sqlite_master")}
        except OSError as exc:
            self._copy.cleanup()
            raise InvalidInputError(
                f"{self.path}: cannot read the session database ({exc.strerror})"
            ) from None
        except sqlite3.DatabaseError as exc:
            self._copy.cleanup()
            raise InvalidInputError(f"{self.path}: not a session database: {exc}") from None

    def _schema_version(self) -> int:
        row = self._db.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()
        if row is None:
            return 0
        try:
            return int(str(row[0]))
        except (TypeError, ValueError):
            self.close()
            raise InvalidInputError(
                f"{self.path}: meta: schema_version {row[0]!r} is not a whole number"
            ) from None

    @property
    def logs_folder(self) -> Path:
        """Where the step logs go: ``<db name>.logs/`` beside the database."""
        return self.path.with_name(self.path.name + ".logs")

    @staticmethod
    def bag_of(log: Path) -> Path:
        """The MCAP bag folder of the step log ``<name>.parquet``: ``<name>.bag`` beside it."""
        return log.with_suffix(".bag")

    @staticmethod
    def new_bag(log: Path) -> Path:
        """A hidden folder name, not used yet, where the run of ``log`` records its bag.

        ``.<name>.bag.<token>.tmp.bag`` beside the log; it becomes :meth:`bag_of` when the
        trial is stored, and a killed server's is removed at the next start
        (:meth:`remove_partial_writes`).
        """
        bag = SessionStore.bag_of(log)
        return bag.with_name(f".{bag.name}.{secrets.token_hex(4)}.tmp.bag")

    @_locked
    def remove_partial_writes(self) -> list[Path]:
        """Delete what a killed server left of trials that were not stored; those paths.

        In the participants' folders of :attr:`logs_folder`: the hidden temporary files of
        atomic log writes (``.<name>.<token>.tmp.parquet``), the hidden folders of bags
        being recorded (:meth:`new_bag`), and a bag (:meth:`bag_of`) whose trial has no
        row (the server was killed between naming it and storing the row). A stored log,
        and the bag of a stored trial, are never touched.
        """
        removed = []
        for path in sorted(self.logs_folder.glob("*/.*.tmp.parquet")):
            path.unlink(missing_ok=True)
            removed.append(path)
        stored = {r[0] for r in self._db.execute("SELECT log_path FROM trial")}
        base = self.path.parent
        bags = set(self.logs_folder.glob("*/*.bag")) | set(self.logs_folder.glob("*/.*.tmp.bag"))
        for path in sorted(bags):
            hidden = path.name.startswith(".")
            if path.is_symlink() or not path.is_dir():
                continue
            if hidden or str(path.with_suffix(".parquet").relative_to(base)) not in stored:
                shutil.rmtree(path, ignore_errors=True)
                removed.append(path)
        return removed

    @_locked
    def close(self) -> None:
        """Close the connection (and remove the private copy of a read-only folder's)."""
        self._db.close()
        if self._copy is not None:
            self._copy.cleanup()
            self._copy = None

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        if self.readonly:
            raise InvalidInputError(f"{self.path}: opened read-only")
        try:
            with self._db:  # one transaction, committed on leaving
                yield self._db
        except sqlite3.OperationalError as exc:  # read-only file, full disk, locked
            raise InvalidInputError(
                f"{self.path}: cannot write the session database: {exc}"
            ) from None

    # The study -------------------------------------------------------------------------

    @_locked
    def settings(self) -> StudySettings | None:
        """The study's settings; None before one is created."""
        row = self._db.execute("SELECT settings FROM study WHERE id = 1").fetchone()
        if row is None:
            return None
        try:
            return StudySettings.from_json(row[0])
        except (TypeError, ValueError, KeyError, AttributeError) as exc:  # JSONDecodeError too
            what = f"no {exc}" if isinstance(exc, KeyError) else "not the settings' JSON"
            raise InvalidInputError(f"{self.path}: study: the stored settings are {what}") from None

    @_locked
    def create_study(self, settings: StudySettings) -> None:
        """Store the study (once per database)."""
        order_design(settings.methods, settings.participants)  # checks them
        try:
            with self._write() as db:
                db.execute("INSERT INTO study VALUES (1, ?, ?)", (settings.to_json(), _now()))
        except sqlite3.IntegrityError as exc:
            raise InvalidInputError(f"{self.path}: already holds a study") from exc

    def _study(self) -> StudySettings:
        s = self.settings()
        if s is None:
            raise InvalidInputError(f"{self.path}: no study created yet")
        return s

    # Participants ----------------------------------------------------------------------

    @_locked
    def enrol(self, code: str) -> int:
        """Enrol a participant under the pseudonym ``code``; their method order is saved.

        Returns
        -------
        int
            Their position (from 0), which picks their order.
        """
        settings = self._study()
        code = code.strip()
        if not code or len(code) > 40 or not all(c.isalnum() or c in "-_" for c in code):
            raise InvalidInputError(
                f"participant ID {code!r}: use 1-40 letters, digits, '-' or '_' (a pseudonym)"
            )
        try:
            with self._write() as db:
                (count,) = db.execute("SELECT COUNT(*) FROM participant").fetchone()
                cur = db.execute(
                    "INSERT INTO participant (code, position, created) VALUES (?, ?, ?)",
                    (code, count, _now()),
                )
                order = method_order(settings.methods, settings.participants, count)
                db.executemany(
                    "INSERT INTO blinding_key VALUES (?, ?, ?)",
                    [(cur.lastrowid, k + 1, m) for k, m in enumerate(order)],
                )
        except sqlite3.IntegrityError as exc:
            raise InvalidInputError(f"participant ID {code!r} is already enrolled") from exc
        return int(count)

    @_locked
    def participants(self) -> list[dict[str, Any]]:
        """Every participant: ``id, code, position, consent_at``, in enrolment order."""
        rows = self._db.execute(
            "SELECT id, code, position, consent_at FROM participant ORDER BY position"
        ).fetchall()
        return [dict(zip(("id", "code", "position", "consent_at"), r, strict=True)) for r in rows]

    @_locked
    def participant(self, code: str) -> dict[str, Any]:
        """One participant by pseudonym."""
        for p in self.participants():
            if p["code"] == code:
                return p
        raise InvalidInputError(f"no participant {code!r}")

    @_locked
    def consent(self, code: str) -> None:
        """Record the participant's consent (the first one counts)."""
        p = self.participant(code)
        with self._write() as db:
            db.execute(
                "UPDATE participant SET consent_at = ? WHERE id = ? AND consent_at IS NULL",
                (_now(), p["id"]),
            )

    @_locked
    def method_of(self, code: str, label: int) -> str:
        """The blinding key: the method behind ``label`` for this participant."""
        p = self.participant(code)
        row = self._db.execute(
            "SELECT method FROM blinding_key WHERE participant_id = ? AND label = ?",
            (p["id"], label),
        ).fetchone()
        if row is None:
            raise InvalidInputError(f"participant {code!r} has no method {label}")
        return str(row[0])

    @_locked
    def blinding_key(self) -> list[tuple[str, int, str]]:
        """``(code, label, method)`` of every participant (for the analysis)."""
        rows = self._db.execute(
            "SELECT p.code, k.label, k.method FROM blinding_key k "
            "JOIN participant p ON p.id = k.participant_id ORDER BY p.position, k.label"
        ).fetchall()
        return [(str(a), int(b), str(c)) for a, b, c in rows]

    # Trials ----------------------------------------------------------------------------

    @_locked
    def trials(self, code: str | None = None) -> list[dict[str, Any]]:
        """Trial rows (of one participant, or all), oldest first; ``metrics`` parsed."""
        sql = (
            "SELECT t.id, p.code, p.position, t.label, t.kind, t.idx, t.attempt, t.valid, "
            "t.invalid_reason, t.log_path, t.metrics, t.created FROM trial t "
            "JOIN participant p ON p.id = t.participant_id"
        )
        args: tuple[object, ...] = ()
        if code is not None:
            sql += " WHERE p.code = ?"
            args = (code,)
        names = (
            *("id", "code", "position", "label", "kind", "index", "attempt", "valid"),
            *("invalid_reason", "log_path", "metrics", "created"),
        )
        out = []
        for r in self._db.execute(sql + " ORDER BY t.id", args).fetchall():
            row = dict(zip(names, r, strict=True))
            try:
                row["metrics"] = json.loads(row["metrics"])
            except (TypeError, json.JSONDecodeError):
                row["metrics"] = None
            if not isinstance(row["metrics"], dict):
                raise InvalidInputError(
                    f"{self.path}: trial {row['id']}: metrics are not a JSON object of "
                    f"measures, got {str(r[10])[:40]!r}"
                )
            row["valid"] = bool(row["valid"])
            out.append(row)
        return out

    def log_file(self, log_path: str, trial: object = "?") -> Path:
        """The step log that a trial row names, confined to the session's folder.

        The session's folder is the database's: the logs are in :attr:`logs_folder`, and
        a renamed or moved copy of the database with its logs folder still reads.

        Parameters
        ----------
        log_path : str
            The row's ``log_path``: relative to the database's folder.
        trial : object, optional
            The row's id, for the message.

        Raises
        ------
        InvalidInputError
            If the path leads outside that folder (absolute, ``..``, a link out) or is the
            folder itself.
        """
        base = self.path.parent.resolve()
        path = (base / str(log_path)).resolve()
        if not path.is_relative_to(base) or path == base:
            raise InvalidInputError(
                f"{self.path}: trial {trial}: log_path {str(log_path)[:80]!r} is outside the "
                "session's folder (the database's)"
            )
        return path

    @_locked
    def add_trial(
        self,
        code: str,
        step: Step,
        log_path: str,
        metrics: dict[str, object],
        invalid_reason: str | None = None,
    ) -> bool:
        """Store a finished trial or practice of ``step``; False if it was stored already.

        ``log_path`` is relative to the database's folder and inside :attr:`logs_folder`;
        with ``invalid_reason`` (a trial the experimenter stopped) the row is stored
        invalid with that reason, so the trial is run again.
        """
        p = self.participant(code)
        self.log_file(log_path)
        reason = None if invalid_reason is None else invalid_reason.strip()[:500] or "invalid"
        try:
            with self._write() as db:
                db.execute(
                    "INSERT INTO trial (participant_id, label, kind, idx, attempt, valid, "
                    "invalid_reason, log_path, metrics, created) "
                    "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        p["id"],
                        step.label,
                        step.what,
                        step.index,
                        step.attempt,
                        int(reason is None),
                        reason,
                        log_path,
                        json.dumps(metrics, allow_nan=True),
                        _now(),
                    ),
                )
        except sqlite3.IntegrityError:
            return False
        return True

    @_locked
    def mark_invalid(self, trial_id: int, reason: str) -> None:
        """Mark a trial invalid (it is run again); ``reason`` is required."""
        reason = reason.strip()
        if not reason:
            raise InvalidInputError("marking a trial invalid needs a reason")
        with self._write() as db:
            cur = db.execute(
                "UPDATE trial SET valid = 0, invalid_reason = ? WHERE id = ? AND kind = 'trial'",
                (reason[:500], int(trial_id)),
            )
            if cur.rowcount != 1:
                raise InvalidInputError(f"no trial with id {trial_id}")

    # Questionnaires --------------------------------------------------------------------

    @_locked
    def new_token(self) -> str:
        """A fresh per-form token (a form can be submitted once)."""
        return secrets.token_urlsafe(16)

    @_locked
    def submitted(self, code: str, label: int) -> bool:
        """Whether the questionnaire of ``label`` was submitted."""
        p = self.participant(code)
        row = self._db.execute(
            "SELECT 1 FROM submission WHERE participant_id = ? AND label = ?", (p["id"], label)
        ).fetchone()
        return row is not None

    @_locked
    def submit(self, code: str, label: int, token: str, answers: dict[str, str]) -> bool:
        """Store a questionnaire's answers in one transaction; False if already submitted."""
        p = self.participant(code)
        try:
            with self._write() as db:
                db.execute(
                    "INSERT INTO submission VALUES (?, ?, ?, ?)", (p["id"], label, token, _now())
                )
                db.executemany(
                    "INSERT INTO answer VALUES (?, ?, ?, ?)",
                    [(p["id"], label, k, v) for k, v in answers.items()],
                )
        except sqlite3.IntegrityError:
            return False
        return True

    @_locked
    def answers(self) -> list[tuple[str, int, str, str]]:
        """``(code, label, item, value)`` of every stored answer."""
        rows = self._db.execute(
            "SELECT p.code, a.label, a.item, a.value FROM answer a "
            "JOIN participant p ON p.id = a.participant_id ORDER BY p.position, a.label"
        ).fetchall()
        return [(str(a), int(b), str(c), str(d)) for a, b, c, d in rows]

    # Where a participant stands --------------------------------------------------------

    @_locked
    def next_step(self, code: str) -> Step:
        """What comes next for ``code``, from the stored rows alone."""
        settings = self._study()
        p = self.participant(code)
        if p["consent_at"] is None:
            return Step("consent")
        rows = self.trials(code)
        for label in range(1, len(settings.methods) + 1):
            mine = [r for r in rows if r["label"] == label]
            if not [r for r in mine if r["kind"] == "practice"]:
                return Step("practice", label)
            valid = [r for r in mine if r["kind"] == "trial" and r["valid"]]
            if len(valid) < settings.trials:
                index = len(valid)
                tried = [r for r in mine if r["kind"] == "trial" and r["index"] == index]
                return Step("trial", label, index, len(tried))
            if not self.submitted(code, label):
                return Step("questionnaire", label)
        return Step("done")
