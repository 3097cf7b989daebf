"""A simulated participant drives a whole session: consent, practice, trials, answers.

The trials run through the server's own trial path (:class:`lfdassist.session.SessionApp`
with a :class:`SimulatedRunner`), and the questionnaires are answered by a script
(:func:`scripted_answers`), then stored and checked as a submitted form would be.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.session._app import SessionApp, _step_text
from lfdassist.session._questionnaire import SCALES, Item, check_answers
from lfdassist.session._store import SessionStore, StudySettings
from lfdassist.session._trials import SimulatedRunner

__all__ = ["BASE_RATINGS", "scripted_answers", "simulate_session"]

BASE_RATINGS = {"dmp": 6, "hindsight": 4, "direct": 3, "distance": 4}
"""The rating a scripted participant gives each method's statements, before jitter."""


def scripted_answers(
    item_list: list[Item], method: str, position: int, seed: int = 0
) -> dict[str, str]:
    """Deterministic answers of participant ``position`` about ``method``.

    Likert items: :data:`BASE_RATINGS` of the method plus a jitter of -1, 0 or +1 drawn
    from ``(seed, position, method)``, clipped to the scale; TLX 50 +- 25; SUS 3 +- 1;
    the comment names the method's position only.
    """
    out: dict[str, str] = {}
    rng = np.random.default_rng([seed, position, sum(map(ord, method))])
    for item in item_list:
        bounds = SCALES[item.scale]
        if bounds is None:
            out[item.id] = f"scripted participant {position}"
            continue
        low, high, _ = bounds
        if item.scale == "likert7":
            value = BASE_RATINGS.get(method, 4) + int(rng.integers(-1, 2))
        elif item.scale == "tlx":
            value = 50 + 25 * int(rng.integers(-1, 2))
        else:
            value = 3 + int(rng.integers(-1, 2))
        out[item.id] = str(int(np.clip(value, low, high)))
    return out


def simulate_session(
    db: str | os.PathLike[str],
    population: str,
    participants: int,
    settings: StudySettings | None = None,
    seed: int = 0,
    answers: Callable[[list[Item], str, int], Mapping[str, str]] | None = None,
    say: Callable[[str], None] | None = None,
) -> list[str]:
    """Enrol ``participants`` simulated people and run each one's whole session.

    Parameters
    ----------
    db : path-like
        Session database (created; the study is created from ``settings`` when it has none).
    population : str
        Simulated population (:mod:`lfdassist.users`).
    participants : int
        How many to add.
    settings : StudySettings, optional
        The study, when the database has none yet.
    seed : int, optional
    answers : callable, optional
        ``(items, method, position) -> answers``; default :func:`scripted_answers`.
    say : callable, optional
        Called with a line as each participant starts and as each of their trials ends.

    Returns
    -------
    list of str
        The pseudonyms enrolled.
    """
    runner = SimulatedRunner(population, seed)  # checked before the database is created
    if participants < 1:
        raise InvalidInputError(f"participants: expected >= 1, got {participants}")
    store = SessionStore(db)
    try:
        if store.settings() is None:
            if settings is None:
                raise InvalidInputError(f"{db}: no study yet; give the study's settings")
            store.create_study(settings)
        study = store.settings()
        assert study is not None
        app = SessionApp(store, runner)
        start = len(store.participants())
        codes = []
        for k in range(participants):
            code = f"S{start + k + 1:03d}"
            position = store.enrol(code)
            store.consent(code)
            codes.append(code)
            if say is not None:
                say(f"{code} ({k + 1} of {participants})")
            while (step := store.next_step(code)).what != "done":
                if step.what in ("practice", "trial"):
                    started = time.perf_counter()
                    app.start(code, step)
                    app.wait()
                    if code in app.failures:
                        raise InvalidInputError(f"{code}: trial failed: {app.failures[code]}")
                    if say is not None:
                        took = time.perf_counter() - started
                        # "method 2: trial 3 of 5": the method's number alone ("trial 2",
                        # five times over) read as the trial's.
                        of = f" of {study.trials}" if step.what == "trial" else ""
                        say(f"  {code}: {_step_text(step)}{of} done ({took:.1f} s)")
                    continue
                method = store.method_of(code, step.label)
                given = (answers or (lambda i, m, p: scripted_answers(i, m, p, seed)))(
                    list(study.items), method, position
                )
                checked, problems = check_answers(list(study.items), given)
                if problems:
                    raise InvalidInputError(f"{code}: scripted answers refused: {problems}")
                store.submit(code, step.label, store.new_token(), checked)
        return codes
    finally:
        store.close()
