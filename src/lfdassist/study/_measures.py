"""The study's measures as they are shown: one figure, one name, one rounding rule each.

The console summary of ``lfdassist study``, ``report.md`` (Table I, the hypotheses, the
per-user and more-measures tables) and the generated parts of the docs
(:mod:`lfdassist.study._docs`) all take a measure's figure from here, so the same
quantity reads the same everywhere. Each of :data:`MEASURES` is, per population and
method, the mean over the users of each user's mean over their trials of the method (the
block value of the statistics; the success rate: the share of the trials, the same with
as many trials per user), from one column of ``summary.csv``; :data:`DECIMALS` and
:data:`PERCENT` give the rounding rule of every column of ``summary.csv`` that is shown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

__all__ = [
    "DECIMALS",
    "MEASURES",
    "METHOD_LABELS",
    "MISSING",
    "PERCENT",
    "Measure",
    "console_table",
    "method_label",
    "shown",
]

MISSING = "n/a"
"""What is shown for a value that does not exist (a measure without trials)."""


@dataclass(frozen=True)
class Measure:
    """A measure as the report, the console and the docs show it.

    Attributes
    ----------
    name : str
        Its name in the statistics and in ``summary.csv`` (``<name>_user_mean``).
    label : str
        Its name in tables, with the unit.
    column : str
        The column of ``summary.csv`` its figure comes from.
    definition : str
        What it is, in one sentence.
    """

    name: str
    label: str
    column: str
    definition: str


MEASURES: dict[str, Measure] = {
    m.name: m
    for m in (
        Measure(
            "time",
            "time (s)",
            "time_user_mean",
            "task completion time over every trial, a failed one at the time limit; s, 1 decimal",
        ),
        Measure(
            "success_rate",
            "success",
            "success_rate",
            "share of the trials that finished the task (each user has as many); %, no decimals",
        ),
        Measure(
            "time_success",
            "time of successful trials (s)",
            "time_success_user_mean",
            "task completion time over the successful trials only (a user without one has "
            "no value); s, 1 decimal",
        ),
        Measure(
            "inputs_success",
            "inputs, successful trials",
            "inputs_success_user_mean",
            "per-step joystick deflection magnitude in [0, 1] summed over the 100 Hz steps "
            "of a successful trial; 1 decimal",
        ),
        Measure(
            "angle",
            "angle (rad)",
            "angle_user_mean",
            "mean angle between the user's and the assistive command within the joystick "
            "mode in use, over every trial; assisted methods only; rad, 2 decimals",
        ),
        Measure(
            "mode_switches_success",
            "mode switches, successful trials",
            "mode_switches_success_user_mean",
            "joystick mode switches in a successful trial; 1 decimal",
        ),
    )
}
"""The measures shown per population and method: users' means (see the module)."""

PERCENT = {
    "success_rate",
    "liquid_lost_rate",
    "accuracy",
    "switching_share",
    "away_share",
}
"""Columns of ``summary.csv`` shown as a percentage (no decimals)."""

DECIMALS: dict[str, int] = {
    **{c: 1 for c in ("time_s", "time_success_s", "time_user_mean", "time_success_user_mean")},
    **{c: 1 for c in ("inputs", "inputs_success", "inputs_success_user_mean")},
    **{c: 2 for c in ("angle_rad", "angle_full_rad", "angle_user_mean")},
    **{c: 1 for c in ("mode_switches", "mode_switches_success")},
    "mode_switches_success_user_mean": 1,
    "input_seconds": 1,
    "input_seconds_success": 1,
    "duration_s": 1,
    "time_to_stable_s": 1,
    "prediction_switches": 1,
    "mean_alpha": 2,
    "spill": 1,
    "path_length_m": 2,
    "n_trials": 0,
    "n_success": 0,
    **{c: 1 for c in ("restarts", "restarts_switch", "restarts_plan", "restarts_pause")},
    **{c: 1 for c in ("against_s", "plan_s", "check_s", "look_s", "pause_s", "switch_s")},
    **{c: 1 for c in ("move_translation_s", "move_rotation_s", "gripper_s", "done_s")},
}
"""Decimals of each column of ``summary.csv`` where it is shown (seconds 1, rad 2,
inputs 1, counts per trial 1, m 2); :data:`PERCENT` columns are shown in % without
decimals."""

METHOD_LABELS = {"dmp": "DMP-based", "hindsight": "hindsight", "direct": "direct"}
"""How tables name the methods (others by their own name)."""


def method_label(method: str) -> str:
    """A method's name in tables (:data:`METHOD_LABELS`)."""
    return METHOD_LABELS.get(method, method)


def shown(value: float, column: str) -> str:
    """``value`` of the ``summary.csv`` column ``column`` as it is shown.

    Parameters
    ----------
    value : float
    column : str
        A column of :data:`DECIMALS` or :data:`PERCENT`, or a measure's name.

    Returns
    -------
    str
        ``87`` for a share of 0.867 (the caller adds the ``%``), ``117.8`` for a time;
        :data:`MISSING` for NaN.

    Raises
    ------
    KeyError
        For a column without a rounding rule.
    """
    if column in MEASURES:
        column = MEASURES[column].column
    if not math.isfinite(value):
        return MISSING
    if column in PERCENT:
        return f"{100 * value:.0f}"
    return f"{value:.{DECIMALS[column]}f}"


CONSOLE = ("time", "success_rate", "time_success", "inputs_success", "angle")
"""The measures of the console summary."""


def console_table(summary: pd.DataFrame) -> str:
    """The console summary of a study: per population and method, :data:`CONSOLE`.

    Parameters
    ----------
    summary : pandas.DataFrame
        ``summary.csv``.

    Returns
    -------
    str
        A fixed-width table, one line per row, the figures as :func:`shown` gives them.
    """
    head = ["population", "method", *(MEASURES[n].label for n in CONSOLE)]
    rows = [head]
    for row in summary.to_dict("records"):
        cells = [str(row["population"]), method_label(str(row["method"]))]
        for name in CONSOLE:
            text = shown(float(row[MEASURES[name].column]), name)
            cells.append(text + (" %" if name == "success_rate" and text != MISSING else ""))
        rows.append(cells)
    widths = [max(len(r[j]) for r in rows) for j in range(len(head))]
    lines = [
        "  ".join(
            c.ljust(w) if j < 2 else c.rjust(w)
            for j, (c, w) in enumerate(zip(r, widths, strict=True))
        )
        for r in rows
    ]
    return "\n".join(line.rstrip() for line in lines)
