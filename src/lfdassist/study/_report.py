"""The study's report: Table I, statistics, figures and the hypotheses, per population."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Hashable, Mapping, Sequence
from pathlib import Path
from typing import Literal, cast

import numpy as np
import pandas as pd

from lfdassist.errors import InvalidInputError
from lfdassist.io import write_table, write_text_atomic
from lfdassist.study._budget import BUDGET, BUDGET_LABELS
from lfdassist.study._figures import box_plot, budget_plot
from lfdassist.study._measures import DECIMALS, MEASURES, PERCENT, method_label, shown
from lfdassist.study._stats import FriedmanResult, block_matrix, friedman_conover, mean_ci
from lfdassist.study._version import code_version, describe_code
from lfdassist.users import PEOPLE_SOURCES

__all__ = [
    "BUDGET_SUMMARY",
    "EFFORT",
    "PAPER_TABLE_I",
    "USER_MEASURES",
    "caveats",
    "hypotheses",
    "markdown_table",
    "order_effect",
    "per_user_table",
    "study_statistics",
    "summary_table",
    "write_report",
]

PAPER_TABLE_I = {
    "dmp": {"time": 39.0, "inputs": 1101.0, "angle": 1.39},
    "hindsight": {"time": 46.0, "inputs": 1211.0, "angle": 1.82},
    "direct": {"time": 103.0, "inputs": 2612.0, "angle": float("nan")},
}
"""The paper's Table I (average objective measures): s, total joystick inputs, rad."""

METRICS = {
    "time": ("Task completion time", "time (s)"),
    "inputs": ("Total joystick inputs", "total input (deflection x steps)"),
    "angle": ("Angular difference", "angle (rad)"),
}
ALPHA = 0.05

EFFORT = ("inputs", "input_seconds", "mode_switches")
"""Effort measures that are totals over a trial: compared on successful trials only.

A trial that fails ends early when the liquid is lost, so its totals cover part of the
task; a timed-out trial's totals stop at the time limit. Averages over a trial's steps
(the angle, shares, the blending factor) are not truncated that way and use every trial.
"""

USER_MEASURES: dict[str, tuple[str, bool]] = {
    "time": ("time", False),
    "success_rate": ("success", False),
    "time_success": ("time", True),
    "inputs_success": ("inputs", True),
    "mode_switches_success": ("mode_switches", True),
    "angle": ("angle", False),
}
"""Measures given with SD and 95 % CI over users: name -> (column, successful trials only).

Each user's mean over their trials of a method (the statistics' block value) is one
value; ``summary.csv`` gets ``<name>_user_mean``, ``<name>_user_sd``, ``<name>_users``
(n), ``<name>_ci_low`` and ``<name>_ci_high`` (t-interval) per population and method.
"""

BUDGET_SUMMARY = {
    **{c: c for c in BUDGET},
    "against_s": "against_s",
    "restarts": "restarts",
    "restarts_switch": "restarts_switch",
    "restarts_plan": "restarts_plan",
    "restarts_pause": "restarts_pause",
    "away_share": "away_share",
    "path_length": "path_length_m",
}
"""The time budget in ``summary.csv``: trial column -> summary column (trial means)."""

BUDGET_FIGURE = "figures/time_budget.png"
"""The stacked-bar figure of the time budget, relative to the study folder."""

Effort = Literal["success", "all"]


def draw_budget(
    summary: pd.DataFrame, methods: Sequence[str], path: str | os.PathLike[str]
) -> bool:
    """Draw the time budget's stacked bars (the report's ``figures/time_budget.png``).

    Parameters
    ----------
    summary : pandas.DataFrame
        ``summary.csv``: one row per population and method.
    methods : sequence of str
        The study's methods, in its order.
    path : path-like
        PNG to write (atomically).

    Returns
    -------
    bool
        Whether it was drawn (False: the summary has no budget, nothing written).
    """
    budget = [BUDGET_SUMMARY[c] for c in BUDGET]
    if summary.empty or not set(budget) <= set(summary.columns):
        return False
    if not summary[budget].notna().any().any():
        return False
    labels = {BUDGET_SUMMARY[c]: label for c, label in BUDGET_LABELS.items()}
    budget_plot(summary, budget, labels, methods, path)
    return True


def summary_table(trials: pd.DataFrame, methods: Sequence[str]) -> pd.DataFrame:
    """Table I layout per population and method: mean time, inputs, angle, and more."""
    rows = []
    for population, part in trials.groupby("population", sort=True):
        for m in methods:
            d = part[part["method"] == m]
            if d.empty:
                continue
            rows.append(
                {
                    "population": population,
                    "method": m,
                    "time_s": d["time"].mean(),
                    "inputs": d["inputs"].mean(),
                    "input_seconds": d["input_seconds"].mean(),
                    "time_success_s": d.loc[d["success"].astype(bool), "time"].mean(),
                    "angle_rad": d["angle"].mean(),
                    "angle_full_rad": d["angle_full"].mean(),
                    "success_rate": d["success"].mean(),
                    "liquid_lost_rate": (
                        (d["outcome"] == "liquid lost").mean() if "outcome" in d else np.nan
                    ),
                    "mode_switches": d["mode_switches"].mean(),
                    "switching_share": d["switching_share"].mean(),
                    "accuracy": d["accuracy"].mean(),
                    "time_to_stable_s": d["time_to_stable"].mean(),
                    "prediction_switches": (
                        d["prediction_switches"].mean() if "prediction_switches" in d else np.nan
                    ),
                    "mean_alpha": d["mean_alpha"].mean() if "mean_alpha" in d else np.nan,
                    "spill": d["spill"].mean(),
                    "duration_s": d["duration"].mean() if "duration" in d else np.nan,
                    **{
                        name: d[column].astype(float).mean() if column in d else np.nan
                        for column, name in BUDGET_SUMMARY.items()
                    },
                    "n_trials": len(d),
                    **_success_columns(d),
                    **_user_columns(d),
                }
            )
    return pd.DataFrame(rows)


def _successful(d: pd.DataFrame) -> pd.DataFrame:
    return d[d["success"].astype(bool)]


def _success_columns(d: pd.DataFrame) -> dict[str, float]:
    """Trial means of the effort measures over the successful trials, and their count."""
    ok = _successful(d)
    out: dict[str, float] = {"n_success": float(len(ok))}
    for column in EFFORT:
        out[f"{column}_success"] = float(ok[column].mean()) if column in ok else np.nan
    return out


def _user_means(d: pd.DataFrame, column: str, successful_only: bool) -> pd.Series:
    """Each user's mean of ``column`` (over their successful trials only, when asked)."""
    part = _successful(d) if successful_only else d
    values = part[column].astype(float)
    return values.groupby(part["user"]).mean().dropna()


def _user_columns(d: pd.DataFrame) -> dict[str, float]:
    out: dict[str, float] = {}
    for name, (column, successful_only) in USER_MEASURES.items():
        if column not in d:
            mean, sd, n, low, high = np.nan, np.nan, 0, np.nan, np.nan
        else:
            mean, sd, n, low, high = mean_ci(_user_means(d, column, successful_only).to_numpy())
        out |= {
            f"{name}_user_mean": mean,
            f"{name}_user_sd": sd,
            f"{name}_users": float(n),
            f"{name}_ci_low": low,
            f"{name}_ci_high": high,
        }
    return out


def per_user_table(trials: pd.DataFrame, methods: Sequence[str]) -> pd.DataFrame:
    """Each user's results per method: the rows behind the statistics' blocks.

    Parameters
    ----------
    trials : pandas.DataFrame
        The per-trial table (``population, user, method, success, time, inputs`` and,
        for the position, ``order``).
    methods : sequence of str

    Returns
    -------
    pandas.DataFrame
        Per population, user and method: ``position`` (1-based place of the method in
        the user's session, NaN without an ``order`` column), ``trials``,
        ``successes``, ``success_rate``, ``time_s`` (all trials, failed ones at the time
        limit), ``time_success_s`` and ``inputs_success`` (successful trials only).
    """
    positions = _positions(trials)
    order = {m: i for i, m in enumerate(methods)}
    rows = []
    for (population, user, method), d in trials.groupby(["population", "user", "method"]):
        if method not in order:
            continue
        ok = _successful(d)
        rows.append(
            {
                "population": population,
                "user": user,
                "method": method,
                "position": positions.get((population, user, method), np.nan),
                "trials": len(d),
                "successes": len(ok),
                "success_rate": float(d["success"].astype(bool).mean()),
                "time_s": float(d["time"].mean()),
                "time_success_s": float(ok["time"].mean()) if len(ok) else np.nan,
                "inputs_success": float(ok["inputs"].mean()) if len(ok) else np.nan,
            }
        )
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    table["_m"] = table["method"].map(order)
    return table.sort_values(["population", "user", "_m"]).drop(columns="_m").reset_index(drop=True)


def _positions(trials: pd.DataFrame) -> dict[tuple[object, object, object], float]:
    """Place (1, 2, ...) of each method in each user's session, from the trials' order."""
    if "order" not in trials:
        return {}
    first = trials.groupby(["population", "user", "method"])["order"].min()
    ranks = first.groupby(level=["population", "user"]).rank(method="dense")
    return {cast(tuple[object, object, object], key): float(v) for key, v in ranks.items()}


def order_effect(
    trials: pd.DataFrame, methods: Sequence[str], metric: str = "time"
) -> dict[str, FriedmanResult]:
    """The metric by position in the counterbalanced method order, per population.

    Each user's mean of the metric over the trials of the method they used first,
    second, ...: Friedman test across positions (users as blocks; the "methods" of the
    result are the positions ``"1"``, ``"2"``, ...). A population is left out where
    fewer than two users have every position, or without an ``order`` column.
    """
    positions = _positions(trials)
    if not positions or len(methods) < 2:
        return {}
    out: dict[str, FriedmanResult] = {}
    data = trials[trials["method"].isin(methods)].copy()
    keys = zip(data["population"], data["user"], data["method"], strict=True)
    data["position"] = [positions.get(k, np.nan) for k in keys]
    data = data.dropna(subset=["position"])
    names = [str(i) for i in range(1, len(methods) + 1)]
    for population, part in data.groupby("population", sort=True):
        frame = pd.DataFrame(
            {
                "user": part["user"].to_numpy(),
                "method": part["position"].astype(int).astype(str).to_numpy(),
                "trial": part["trial"].to_numpy() if "trial" in part else 0,
                metric: part[metric].to_numpy(dtype=float),
            }
        )
        if len(block_matrix(frame, metric, names)) >= 2:
            out[str(population)] = friedman_conover(frame, metric, names)
    return out


def study_statistics(
    trials: pd.DataFrame, methods: Sequence[str], effort: Effort = "success"
) -> dict[str, dict[str, FriedmanResult]]:
    """Friedman + Conover per population and metric (angle: assisted methods only).

    Metrics: ``time`` (every trial, failed ones at the time limit), ``inputs``, ``angle``
    and ``time_success`` (the time of the successful trials only, to set beside
    ``time`` where the methods' success differs). A metric is left out where fewer than
    two users have it for every method compared (no test is possible with one block).

    Parameters
    ----------
    trials : pandas.DataFrame
    methods : sequence of str
    effort : {"success", "all"}, optional
        Which trials the effort measures (:data:`EFFORT`: ``inputs``) are compared on:
        the successful ones (default; a user without a successful trial of some method
        drops out of that test) or every trial, failed ones with the totals they had
        when they ended (the form that compares a trial ended early as if complete).
    """
    if effort not in ("success", "all"):
        raise InvalidInputError(f"effort: expected 'success' or 'all', got {effort!r}")
    out: dict[str, dict[str, FriedmanResult]] = {}
    for population, part in trials.groupby("population", sort=True):
        res: dict[str, FriedmanResult] = {}
        assisted = [m for m in methods if m != "direct"]
        ok = _successful(part)
        tests = (
            ("time", "time", methods, part),
            ("inputs", "inputs", methods, ok if effort == "success" else part),
            ("angle", "angle", assisted, part),
            ("time_success", "time", methods, ok),
        )
        for name, column, compared, data in tests:
            if len(compared) >= 2 and len(block_matrix(data, column, compared)) >= 2:
                r = friedman_conover(data, column, compared)
                res[name] = r if name == column else dataclasses.replace(r, metric=name)
        out[str(population)] = res
    return out


def _p(value: float) -> str:
    return "n/a" if not math.isfinite(value) else (f"{value:.2g}" if value >= 0.001 else "< 0.001")


def hypotheses(stats: dict[str, FriedmanResult]) -> dict[str, tuple[bool | None, str]]:
    """Whether H1 and H2 hold in one population, with the reason in words.

    H1: direct control takes longer and needs more input than each assisted method
    (means; Friedman p < 0.05 for time and for inputs, and Conover p < 0.05 for direct
    vs each). H2: the DMP method's angular difference is lower than hindsight
    optimization's (means; Friedman and Conover p < 0.05). A post-hoc difference after a
    Friedman test that finds none does not count.
    """
    verdict: dict[str, tuple[bool | None, str]] = {}
    time, inputs = stats.get("time"), stats.get("inputs")
    if time is not None and inputs is not None and "direct" in time.methods:
        others = [m for m in time.methods if m != "direct"]
        parts, ok = [], time.pvalue < ALPHA and inputs.pvalue < ALPHA
        for res, name in ((time, "time"), (inputs, "inputs")):
            for m in others:
                longer = res.means["direct"] > res.means[m]
                p = res.posthoc[("direct", m)]
                ok &= longer and p < ALPHA
                parts.append(
                    f"{name}: direct {res.means['direct']:.1f} vs {m} {res.means[m]:.1f} "
                    f"(Conover p {_p(p)})"
                )
        parts.insert(0, f"Friedman p: time {_p(time.pvalue)}, inputs {_p(inputs.pvalue)}")
        slower = [m for m in others if time.means["direct"] > time.means[m]]
        if not slower:
            parts.insert(0, "direct control is faster than every assisted method")
        elif len(slower) < len(others):
            faster = [m for m in others if m not in slower]
            parts.insert(
                0,
                f"direct control is slower than {', '.join(slower)} only, not {', '.join(faster)}",
            )
        verdict["H1"] = (bool(ok), "; ".join(parts))
    elif time is not None and "direct" in time.methods:
        # Time could be tested but inputs not: too few users succeeded with every method.
        means = ", ".join(f"{m} {time.means[m]:.1f}" for m in time.methods)
        verdict["H1"] = (
            None,
            "the inputs of successful trials need at least 2 users who succeeded with every "
            f"method; time: {means} s (Friedman p {_p(time.pvalue)})",
        )
    else:
        verdict["H1"] = (None, "needs direct control, an assisted method and at least 2 users")
    angle = stats.get("angle")
    if angle is not None and {"dmp", "hindsight"} <= set(angle.methods):
        lower = angle.means["dmp"] < angle.means["hindsight"]
        p = angle.posthoc[("dmp", "hindsight")]
        holds = bool(lower and angle.pvalue < ALPHA and p < ALPHA)
        reason = "" if holds else ("not significantly; " if lower else "it is not lower; ")
        verdict["H2"] = (
            holds,
            f"{reason}angle: dmp {angle.means['dmp']:.2f} rad vs hindsight "
            f"{angle.means['hindsight']:.2f} rad (Friedman p {_p(angle.pvalue)}, "
            f"Conover p {_p(p)})",
        )
    else:
        verdict["H2"] = (None, "needs the dmp and hindsight methods and at least 2 users")
    return verdict


def caveats(
    trials: pd.DataFrame,
    methods: Sequence[str],
    stats: Mapping[str, Mapping[str, FriedmanResult]],
    order: Mapping[str, FriedmanResult] | None = None,
    code_earlier: Sequence[Mapping[str, object]] = (),
) -> list[str]:
    """What limits the study's conclusions, in words, from the run's own numbers.

    Per population: the methods' failures and how many trials their effort measures rest
    on; pairs of methods whose success differs by 20 percentage points or more (their
    time comparison mixes speed and failure); tests with Kendall's W under 0.3 (the
    users agree little on the ranking); the smallest Friedman p the number of users can
    give; effort tests that lost users; an order effect with p < 0.05; an incomplete
    counterbalancing; one trial per method. Then trials run by other code versions.

    Parameters
    ----------
    trials : pandas.DataFrame
    methods : sequence of str
    stats : mapping
        :func:`study_statistics`'s result.
    order : mapping, optional
        :func:`order_effect`'s result.
    code_earlier : sequence of mapping, optional
        Code versions (:func:`lfdassist.study.code_version`) that ran earlier parts of a
        resumed study.

    Returns
    -------
    list of str
        One sentence per caveat, without the final full stop.
    """
    notes: list[str] = []
    order = order or {}
    for population, part in trials.groupby("population", sort=True):
        pop = str(population)
        res = stats.get(pop, {})
        rates: dict[str, float] = {}
        for m in methods:
            d = part[part["method"] == m]
            if d.empty:
                continue
            ok = d["success"].astype(bool)
            rates[m] = float(ok.mean())
            failed = int((~ok).sum())
            if failed:
                how = d.loc[~ok, "outcome"].value_counts() if "outcome" in d else pd.Series()
                why = ", ".join(f"{k} {v}" for k, v in how.items())
                notes.append(
                    f"{pop}: {m} failed {failed} of {len(d)} trials "
                    f"({100 * failed / len(d):.0f} %{': ' + why if why else ''}); they count "
                    f"at the time limit in its time, and its inputs and mode switches rest on "
                    f"its {_trials_word(len(d) - failed, 'successful trial')}"
                )
        differ = [
            f"{a} ({100 * rates[a]:.0f} %) and {b} ({100 * rates[b]:.0f} %)"
            for i, a in enumerate(methods)
            for b in methods[i + 1 :]
            if a in rates and b in rates and abs(rates[a] - rates[b]) >= 0.2 - 1e-12
        ]
        if differ:
            notes.append(
                f"{pop}: success differs between {'; '.join(differ)}: their time comparison "
                "mixes speed and failure (see the time of successful trials only)"
            )
        for metric, r in res.items():
            if math.isfinite(r.kendall_w) and r.kendall_w < 0.3:
                notes.append(
                    f"{pop}, {metric}: Kendall's W = {r.kendall_w:.2f} (< 0.3): the users "
                    "agree little on how the methods rank"
                )
        time = res.get("time")
        if time is not None:
            k = len(time.methods)
            text = (
                f"{pop}: with n = {time.n_blocks} users and {k} methods the smallest Friedman "
                f"p reachable is {time.min_pvalue:.2g} (all users ranking the methods alike)"
            )
            if time.min_pvalue >= ALPHA:
                text += "; no test can reach p < 0.05"
            notes.append(text)
            inputs = res.get("inputs")
            if inputs is None:
                notes.append(
                    f"{pop}: inputs not tested: fewer than 2 users succeeded with every method"
                )
            elif inputs.n_blocks < time.n_blocks:
                notes.append(
                    f"{pop}: the inputs test rests on {inputs.n_blocks} of {time.n_blocks} users "
                    "(the others have no successful trial with some method)"
                )
        effect = order.get(pop)
        if effect is not None and math.isfinite(effect.pvalue) and effect.pvalue < ALPHA:
            means = ", ".join(f"{effect.means[n]:.1f}" for n in effect.methods)
            notes.append(
                f"{pop}: time depends on the position in the session (means by position "
                f"{means} s; Friedman p {_p(effect.pvalue)}): methods compare fairly only "
                "where every order is used equally often"
            )
        users = part["user"].nunique()
        orders = math.factorial(len(methods))
        if len(methods) >= 2 and users % orders:
            notes.append(
                f"{pop}: {users} users do not use each of the {orders} method orders equally "
                "often: the counterbalancing is incomplete"
            )
        if "trial" in part and part.groupby(["user", "method"]).size().max() == 1:
            notes.append(f"{pop}: one trial per method and user: each user's value is one trial")
    for code in code_earlier:
        notes.append(f"some trials of this study were run by other code: {describe_code(code)}")
    return notes


def write_report(
    trials: pd.DataFrame,
    methods: Sequence[str],
    out: str | os.PathLike[str],
    settings: dict[str, object],
    belief_figures: Sequence[tuple[str, str]] = (),
    heading: str = "Simulated pilot study",
    code: Mapping[str, object] | None = None,
    code_earlier: Sequence[Mapping[str, object]] = (),
) -> dict[str, dict[str, FriedmanResult]]:
    """Write ``summary.csv``, ``users.csv``, ``stats.json``, the box plots and ``report.md``.

    Parameters
    ----------
    trials : pandas.DataFrame
        The per-trial table, with a ``population`` column.
    methods : sequence of str
    out : path-like
    settings : dict
        How the study was run (shown in the report).
    belief_figures : sequence of (title, relative path)
        Belief-over-time figures already written, to embed.
    heading : str, optional
        The report's title.
    code : mapping, optional
        The code version that ran the trials (:func:`lfdassist.study.code_version`);
        default: the running one.
    code_earlier : sequence of mapping, optional
        Other code versions that ran part of the trials (a resumed study).

    Returns
    -------
    dict
        The statistics per population and metric.
    """
    folder = Path(out)
    summary = summary_table(trials, methods)
    write_table(summary, folder / "summary.csv")
    users = per_user_table(trials, methods)
    write_table(users, folder / "users.csv")
    stats = study_statistics(trials, methods)
    order = order_effect(trials, methods)
    verdicts = {pop: hypotheses(res) for pop, res in stats.items()}
    payload = {
        pop: {
            "statistics": {metric: r.to_dict() for metric, r in res.items()},
            "hypotheses": {h: {"holds": v[0], "evidence": v[1]} for h, v in verdicts[pop].items()},
            **({"order_effect": order[pop].to_dict()} if pop in order else {}),
        }
        for pop, res in stats.items()
    }
    write_text_atomic(folder / "stats.json", json.dumps(payload, indent=1, allow_nan=True) + "\n")
    figures: list[tuple[object, str, str]] = []
    for population, part in trials.groupby("population", sort=True):
        for metric, (title, ylabel) in METRICS.items():
            shown = [m for m in methods if metric != "angle" or m != "direct"]
            if not shown:
                continue
            name = f"figures/{metric}_{population}.png"
            # Time and inputs: the box over successful trials, failed ones marked apart.
            split = "success" if metric in ("time", "inputs") else None
            note = (
                "failed trial (at the time limit; not in the box)"
                if metric == "time"
                else "failed trial (not in the box)"
            )
            box_plot(
                part, metric, shown, folder / name, f"{title} ({population})", ylabel, split, note
            )
            figures.append((str(population), metric, name))
    budget_figure = BUDGET_FIGURE if draw_budget(summary, methods, folder / BUDGET_FIGURE) else None
    outcomes = _outcomes(trials, methods)
    notes = caveats(trials, methods, stats, order, code_earlier)
    text = _markdown(
        summary,
        stats,
        verdicts,
        settings,
        methods,
        figures,
        belief_figures,
        outcomes,
        heading,
        users,
        order,
        notes,
        describe_code(code if code is not None else code_version()),
        budget_figure,
    )
    write_text_atomic(folder / "report.md", text)
    return stats


def _ci(row: Mapping[Hashable, object], name: str) -> str:
    """``mean ± SD [low, high]`` of a user-level measure of a summary row, by its rule."""
    digits = DECIMALS[MEASURES[name].column]
    mean = float(row[f"{name}_user_mean"])  # type: ignore[arg-type]
    sd = float(row[f"{name}_user_sd"])  # type: ignore[arg-type]
    low = float(row[f"{name}_ci_low"])  # type: ignore[arg-type]
    high = float(row[f"{name}_ci_high"])  # type: ignore[arg-type]
    if not math.isfinite(mean):
        return "n/a"
    text = f"{mean:.{digits}f}"
    if math.isfinite(sd):
        text += f" ± {sd:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"
    return text


def _markdown(
    summary: pd.DataFrame,
    stats: Mapping[str, Mapping[str, FriedmanResult]],
    verdicts: dict[str, dict[str, tuple[bool | None, str]]],
    settings: dict[str, object],
    methods: Sequence[str],
    figures: Sequence[tuple[object, str, str]],
    belief_figures: Sequence[tuple[str, str]],
    outcomes: pd.DataFrame | None,
    heading: str,
    users: pd.DataFrame,
    order: Mapping[str, FriedmanResult],
    notes: Sequence[str],
    code: str,
    budget_figure: str | None = None,
) -> str:
    lines = [f"# {heading}", ""]
    lines += ["Settings: " + ", ".join(f"{k} = {v}" for k, v in settings.items()), ""]
    lines += [f"Code: {code}.", ""]
    lines += ["## Hypotheses", ""]
    lines += [
        "- **H1**: direct control takes much longer with more input than the assisted "
        "methods (the time of every trial, the inputs of the successful trials).",
        "- **H2**: the DMP method has a lower angular difference between user input and "
        "assistive motion than hindsight optimization.",
        "",
        "Significance level 0.05; Friedman test across methods with users as blocks, "
        "Conover post-hoc. Inputs are compared on successful trials only (a failed "
        "trial's totals stop when it ends). The means in each verdict are the users' "
        "means over the users in its test (those with a value for every method compared; "
        "Table I's, where no user drops out), rounded as in Table I.",
        "",
        "### Verdicts",
        "",
    ]
    for pop, verdict in verdicts.items():
        for h, (holds, why) in verdict.items():
            word = {True: "holds", False: "does not hold", None: "not tested"}[holds]
            lines.append(f"- **{h} in the population `{pop}`: {word}.** {why}.")
    lines.append("")
    if "people" in verdicts:
        lines += [_assumptions_text(), ""]
    lines += ["## Caveats", ""]
    lines += [f"- {n}." for n in notes] if notes else ["- none found in this run."]
    lines.append("")
    lines += ["## Table I, side by side with the paper", ""]
    head = [
        *("population", "method", "users", MEASURES["time"].label, "paper"),
        *(MEASURES["success_rate"].label, MEASURES["time_success"].label),
        *(MEASURES["inputs_success"].label, "paper", MEASURES["angle"].label, "paper"),
    ]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("| " + " | ".join("---" for _ in head) + " |")
    for row in summary.to_dict("records"):
        method = str(row["method"])
        ref = PAPER_TABLE_I.get(method, {})
        n_ok, n_all = int(row["n_success"]), int(row["n_trials"])
        cells = [
            str(row["population"]),
            method_label(method),
            f"{int(row['time_users'])}",
            _ci(row, "time"),
            _num(ref.get("time", np.nan), 0),
            f"{shown(float(row['success_rate']), 'success_rate')} % ({n_ok}/{n_all})",
            _ci(row, "time_success") + f" ({_trials_word(n_ok)}, {_users(row)})",
            _ci(row, "inputs_success") + f" ({_trials_word(n_ok)}, {_users(row)})",
            _num(ref.get("inputs", np.nan), 0),
            _ci(row, "angle"),
            _num(ref.get("angle", np.nan)),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "Each cell: mean ± SD over the users [95 % confidence interval of the mean, "
        "t-interval over the users' means] — a user's mean over their trials of the method "
        "is one value, as the statistics' blocks; the console summary and the docs show "
        "the same means, rounded the same way. `hindsight` is hindsight optimization, "
        'the paper\'s Table I calls it "POMDP-based". The measures, each with its '
        "rounding rule:",
        "",
        *(f"- {MEASURES[n].label}: {MEASURES[n].definition}." for n in _TABLE_I),
        "",
        "The paper's unit of inputs is not stated; its 2612 inputs in 103 s would be a "
        "mean deflection of 0.25 at 100 Hz.",
        "",
    ]
    lines += ["## Test statistics and effect sizes", ""]
    lines += _statistics_markdown(stats)
    if outcomes is not None and not outcomes.empty:
        lines += [
            "## How the trials ended",
            "",
            "A failed trial counts with the time limit as its completion time. `liquid lost`:"
            " less than the pour target left for the bowl (poured into the cup or spilled);"
            " the trial ends there.",
            "",
            markdown_table(outcomes),
            "",
        ]
    lines += _budget_markdown(summary, methods, budget_figure)
    lines += _users_markdown(users, methods, order)
    lines += ["## More measures", ""]
    lines += [
        "Means over every trial (columns of `summary.csv`, docs/study.md defines them; "
        "shares and rates in %). The measures of Table I are not repeated here: their "
        "users' means are in Table I.",
        "",
        _rounded_table(summary[_MORE]),
        "",
        "All measures with their SDs and intervals: `summary.csv`; each user's: `users.csv`.",
        "",
    ]
    lines += ["## Figures", ""]
    lines += [
        "Box plots: time and inputs over the successful trials, each failed trial a red "
        "cross (at the time limit for time); n under each method is the trials in its box.",
        "",
    ]
    for group, metric, figure in figures:
        lines.append(f"![{metric} {group}]({figure})")
    for title, figure in belief_figures:
        lines += ["", f"![{title}]({figure})"]
    lines.append("")
    return "\n".join(lines)


_MORE = [
    *("population", "method", "angle_full_rad", "liquid_lost_rate"),
    *("mode_switches", "switching_share", "accuracy", "time_to_stable_s"),
    *("prediction_switches", "mean_alpha", "spill", "n_trials", "n_success"),
]
"""The summary's columns shown under "More measures" (trial means; none that Table I
shows as users' means)."""

_TABLE_I = ("time", "success_rate", "time_success", "inputs_success", "angle")
"""The measures of Table I (:data:`lfdassist.study._measures.MEASURES`)."""


def _rounded_table(frame: pd.DataFrame) -> str:
    """``summary.csv`` columns as a Markdown table, each rounded by its rule (text as is)."""
    cells = pd.DataFrame(
        {
            c: [shown(float(v), c) for v in frame[c]] if c in DECIMALS or c in PERCENT else frame[c]
            for c in frame.columns
        }
    )
    return markdown_table(cells)


def _budget_markdown(
    summary: pd.DataFrame, methods: Sequence[str], figure: str | None
) -> list[str]:
    """The "Where the time goes" section: the budget's table, a reading, the figure."""
    lines = ["## Where the time goes", ""]
    shown = [
        BUDGET_SUMMARY[c]
        for c in BUDGET
        if BUDGET_SUMMARY[c] in summary and summary[BUDGET_SUMMARY[c]].notna().any()
    ]
    if summary.empty or not shown:
        return [*lines, "No time budget: the trials' rows have none.", ""]
    names = {BUDGET_SUMMARY[c]: label for c, label in BUDGET_LABELS.items()}
    rows = []
    for row in summary.to_dict("records"):
        cells: dict[str, object] = {
            "population": row["population"],
            "method": row["method"],
            "duration (s)": _shown(float(np.nansum([row[c] for c in shown])), "duration_s"),
        }
        cells |= {f"{names[c]} (s)": _shown(float(row[c]), c) for c in shown}
        cells["against (s)"] = _shown(float(row["against_s"]), "against_s")
        cells["restarts (switch / plan / pause)"] = _restarts_text(row)
        cells["path (m)"] = _shown(float(row["path_length_m"]), "path_length_m")
        away = _shown(float(row["away_share"]), "away_share")
        cells["away share (%)"] = away
        rows.append(cells)
    lines += [markdown_table(pd.DataFrame(rows)), ""]
    lines += [
        "Mean seconds per trial over every trial (a failed one until it ended, not at the "
        "time limit): each step of a trial counts once, under what the user was doing "
        "(the pauses: planning before a new sub-goal, checking after a move, looking "
        "before leaving a mode, pausing otherwise; a category the logs do not tell apart "
        "is left out, its steps under pausing). Against: the moving steps with alpha > "
        "0.05 on which the user's and the assistive command point apart (negative cosine "
        "within the user's mode), a part of the moving time. Restarts: the DMP "
        "controller's restarts of its movements per trial, by what came before each "
        "(a mode switch, a planning pause, another pause). Away share: of the steps with "
        "a translational command farther than 5 cm from the subtask's end, the share on "
        "which the assistive translation points away from it. Path: the end effector's "
        "path length.",
        "",
    ]
    lines += _budget_reading(summary, methods, shown, names)
    if figure is not None:
        lines += [f"![time budget]({figure})", ""]
    return lines


def _assumptions_text() -> str:
    """The unsourced user behaviour the ``people`` verdicts depend on, in one paragraph."""
    unsourced = [
        name
        for name, source in PEOPLE_SOURCES.items()
        if source.startswith(("FITTED", "no published", "chosen"))
    ]
    return (
        "The `people` verdicts depend on assumptions about the simulated users that no "
        'published number supports (docs/users.md, "What is sourced"): '
        + ", ".join(f"`{n}`" for n in unsourced)
        + ". Of these, the planning pause at every sub-goal (`plan_pause`, fitted to direct "
        "control's time) and the time of one mode switch (`switch_dwell`, fitted to the "
        "share of time switching) make the part of each trial that no assistance changes; "
        "`make sensitivity` gives the verdicts over them."
    )


def _restarts_text(row: Mapping[Hashable, object]) -> str:
    values = [
        float(row[c])  # type: ignore[arg-type]
        for c in ("restarts", "restarts_switch", "restarts_plan", "restarts_pause")
    ]
    if not math.isfinite(values[0]):
        return "n/a"
    return f"{_num(values[0], 1)} ({' / '.join(_num(v, 1) for v in values[1:])})"


def _budget_reading(
    summary: pd.DataFrame, methods: Sequence[str], shown: Sequence[str], names: Mapping[str, str]
) -> list[str]:
    """Per population, a sentence: each method's largest parts, and where they differ most."""
    lines = []
    for population, part in summary.groupby("population", sort=True):
        present = [m for m in methods if m in set(part["method"])]
        seconds = {
            m: np.nan_to_num(part.loc[part["method"] == m, list(shown)].to_numpy(float)[0])
            for m in present
        }
        texts = []
        for m in present:
            total = float(seconds[m].sum())
            if total <= 0.0:
                continue
            top = np.argsort(-seconds[m], kind="stable")[:3]
            biggest = ", ".join(
                f"{names[shown[j]]} {seconds[m][j]:.1f} s ({100 * seconds[m][j] / total:.0f} %)"
                for j in top
            )
            texts.append(f"{m} {total:.1f} s, most in {biggest}")
        if not texts:
            continue
        text = f"**{population}**: " + "; ".join(texts) + "."
        if len(present) >= 2:
            table = np.stack([seconds[m] for m in present])
            widest = int(np.argmax(table.max(axis=0) - table.min(axis=0)))
            values = ", ".join(f"{m} {seconds[m][widest]:.1f} s" for m in present)
            text += f" The methods differ most in {names[shown[widest]]}: {values}."
        lines += [text, ""]
    return lines


def _statistics_markdown(stats: Mapping[str, Mapping[str, FriedmanResult]]) -> list[str]:
    tests, pairs = [], []
    for pop, res in stats.items():
        for metric, r in res.items():
            tests.append(
                {
                    "population": pop,
                    "measure": metric,
                    "users": r.n_blocks,
                    "Friedman chi2": r.statistic,
                    "df": r.df,
                    "p": _p(r.pvalue),
                    "smallest p possible": f"{r.min_pvalue:.2g}",
                    "Kendall's W": r.kendall_w,
                }
            )
            for i, a in enumerate(r.methods):
                for b in r.methods[i + 1 :]:
                    mean, low, high = r.differences[(a, b)]
                    pairs.append(
                        {
                            "population": pop,
                            "measure": metric,
                            "pair": f"{a} - {b}",
                            "mean difference [95 % CI]": _interval(
                                mean, low, high, _digits(metric)
                            ),
                            "rank-biserial r": r.rank_biserial[(a, b)],
                            "Conover p": _p(r.posthoc[(a, b)]),
                        }
                    )
    if not tests:
        return ["No test: needs at least 2 users with every method compared.", ""]
    return [
        markdown_table(pd.DataFrame(tests)),
        "",
        "Kendall's W = chi2 / (n (k - 1)) (0: the users rank the methods at random, 1: all "
        "alike). `time_success`: the time of successful trials only. Per pair, on the "
        "users' means: the mean paired difference with its t-interval and the matched-"
        "pairs rank-biserial correlation (+1: the first method larger for every user, -1: "
        "smaller for every user), next to the Conover p.",
        "",
        markdown_table(pd.DataFrame(pairs)),
        "",
    ]


def _interval(mean: float, low: float, high: float, digits: int) -> str:
    """``mean [low, high]``, each with ``digits`` decimals (the measure's rule)."""
    if not math.isfinite(mean):
        return "n/a"
    if not (math.isfinite(low) and math.isfinite(high)):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def _digits(metric: str) -> int:
    """Decimals of a tested metric (``time``, ``inputs``, ``angle``, ``time_success``)."""
    name = {"inputs": "inputs_success"}.get(metric, metric)
    return DECIMALS[MEASURES[name].column] if name in MEASURES else 3


def _shown(value: float, column: str) -> str:
    """A budget or summary figure by its column's rule."""
    return shown(value, column)


def _users_markdown(
    users: pd.DataFrame, methods: Sequence[str], order: Mapping[str, FriedmanResult]
) -> list[str]:
    if users.empty:
        return []
    lines = [
        "## Per user",
        "",
        "Each user's mean time per method (s; every trial, failed ones at the time limit) "
        "and successful trials; the order is the user's method order.",
        "",
    ]
    rows = []
    for (pop, user), part in users.groupby(["population", "user"], sort=False):
        by = part.set_index("method")
        sequence: list[str] = (
            [str(m) for m in part.sort_values("position")["method"]]
            if part["position"].notna().all()
            else []
        )
        row: dict[str, object] = {"population": pop, "user": user, "order": ", ".join(sequence)}
        for m in methods:
            if m in by.index:
                time, ok, n = by.loc[m, ["time_s", "successes", "trials"]].to_numpy(float)
                row[m] = f"{time:.1f} ({ok:.0f}/{n:.0f})"
            else:
                row[m] = "n/a"
        rows.append(row)
    lines += [markdown_table(pd.DataFrame(rows)), ""]
    lines += ["### Order effect", ""]
    if not order:
        lines += ["Not tested: needs at least 2 users with every position.", ""]
        return lines
    lines += [
        "Each user's mean time with the method they used first, second, ...: Friedman "
        "test across the positions, users as blocks.",
        "",
    ]
    effect_rows = []
    for pop, effect in order.items():
        cells: dict[str, object] = {"population": pop, "users": effect.n_blocks}
        cells |= {f"position {n} (s)": _ci_text(effect, n) for n in effect.methods}
        cells |= {
            "Friedman chi2": effect.statistic,
            "p": _p(effect.pvalue),
            "Kendall's W": effect.kendall_w,
        }
        effect_rows.append(cells)
    lines += [markdown_table(pd.DataFrame(effect_rows)), ""]
    return lines


def _ci_text(r: FriedmanResult, name: str) -> str:
    low, high = r.cis.get(name, (np.nan, np.nan))
    return _interval(r.means[name], low, high, _digits("time"))


def _outcomes(trials: pd.DataFrame, methods: Sequence[str]) -> pd.DataFrame | None:
    """Trials per population, method and outcome (success, timeout, liquid lost)."""
    if "outcome" not in trials:
        return None
    table = trials.groupby(["population", "method", "outcome"]).size().unstack(fill_value=0)
    order = {m: i for i, m in enumerate(methods)}
    table = table.reset_index().rename_axis(columns=None)
    return table.sort_values(
        ["population", "method"], key=lambda c: c.map(order) if c.name == "method" else c
    ).reset_index(drop=True)


def _users(row: Mapping[Hashable, object]) -> str:
    n = int(float(row["time_success_users"]))  # type: ignore[arg-type]
    return f"{n} user" + ("" if n == 1 else "s")


def _trials_word(n: int, word: str = "trial") -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _num(value: float, digits: int = 2) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.{digits}f}"


def markdown_table(frame: pd.DataFrame) -> str:
    """A data frame as a Markdown table (numbers to 3 significant digits)."""

    def cell(value: object) -> str:
        if isinstance(value, float):
            return "n/a" if not math.isfinite(value) else f"{value:.3g}"
        return str(value)

    head = "| " + " | ".join(map(str, frame.columns)) + " |"
    rule = "| " + " | ".join("---" for _ in frame.columns) + " |"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([head, rule, *body])
