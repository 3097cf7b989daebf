"""Running the study with people: a local web app with blinded, counterbalanced methods.

:func:`make_app` serves the experimenter's and the participant's pages over a
:class:`SessionStore` (one SQLite file); every trial runs through the live teleoperation
loop (:class:`DeviceRunner`) or a simulated participant (:class:`SimulatedRunner`);
:func:`analyse_sessions` writes the study's report of the sessions with the
questionnaire's measures (Table II, H3). See ``docs/session.md``.

The names are loaded on first use: the CLI registers ``lfdassist session`` at start-up,
and the web framework (the optional ``session`` extra) and the study's analysis load
only when a command uses them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from lfdassist.session._analyse import (
        POPULATION,
        SessionAnalysis,
        analyse_sessions,
        export_tables,
        h3_verdict,
        table_ii,
    )
    from lfdassist.session._app import SessionApp, make_app
    from lfdassist.session._design import method_order, order_design, williams_design
    from lfdassist.session._questionnaire import (
        PAPER_ITEMS,
        SCALES,
        Item,
        check_answers,
        default_items,
        load_items,
    )
    from lfdassist.session._simulate import BASE_RATINGS, scripted_answers, simulate_session
    from lfdassist.session._store import SCHEMA_VERSION, SessionStore, Step, StudySettings
    from lfdassist.session._trials import (
        DeviceRunner,
        RobotRunner,
        SimulatedRunner,
        TrialControl,
        TrialError,
        TrialOutcome,
        TrialRunner,
    )

_WHERE = {
    **dict.fromkeys(
        (
            *("POPULATION", "SessionAnalysis", "analyse_sessions", "export_tables"),
            *("h3_verdict", "table_ii"),
        ),
        "_analyse",
    ),
    **dict.fromkeys(("SessionApp", "make_app"), "_app"),
    **dict.fromkeys(("method_order", "order_design", "williams_design"), "_design"),
    **dict.fromkeys(
        ("PAPER_ITEMS", "SCALES", "Item", "check_answers", "default_items", "load_items"),
        "_questionnaire",
    ),
    **dict.fromkeys(("BASE_RATINGS", "scripted_answers", "simulate_session"), "_simulate"),
    **dict.fromkeys(("SCHEMA_VERSION", "SessionStore", "Step", "StudySettings"), "_store"),
    **dict.fromkeys(
        (
            *("DeviceRunner", "RobotRunner", "SimulatedRunner", "TrialControl", "TrialError"),
            *("TrialOutcome", "TrialRunner"),
        ),
        "_trials",
    ),
}
"""The module of each name served by :func:`__getattr__`."""


def __getattr__(name: str) -> object:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'lfdassist.session' has no attribute {name!r}")
    return getattr(importlib.import_module(f"lfdassist.session.{module}"), name)


__all__ = [
    "BASE_RATINGS",
    "PAPER_ITEMS",
    "POPULATION",
    "SCALES",
    "SCHEMA_VERSION",
    "DeviceRunner",
    "Item",
    "RobotRunner",
    "SessionAnalysis",
    "SessionApp",
    "SessionStore",
    "SimulatedRunner",
    "Step",
    "StudySettings",
    "TrialControl",
    "TrialError",
    "TrialOutcome",
    "TrialRunner",
    "analyse_sessions",
    "check_answers",
    "default_items",
    "export_tables",
    "h3_verdict",
    "load_items",
    "make_app",
    "method_order",
    "order_design",
    "scripted_answers",
    "simulate_session",
    "table_ii",
    "williams_design",
]
