"""Run predictors over evaluation sets and score them.

Each predictor is a controller of :func:`lfdassist.assist.make_controller`, built afresh
for each movement with the movement's skill and stepped over the movement's log by
:func:`lfdassist.assist.replay` (the recorded poses and the user's twist; the robot does
not move, so this measures prediction, not assistance). Its belief per row is scored by
:mod:`lfdassist.evaluate._metrics`; a set's scores are the means over its movements, each
movement weighing the same.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from lfdassist.assist import make_controller, replay
from lfdassist.command import CommandScale
from lfdassist.errors import DataFileError, InvalidInputError, LfdassistError
from lfdassist.evaluate._data import EvalSet, Movement
from lfdassist.evaluate._metrics import (
    CURVE_METRICS,
    FLOOR,
    MovementScores,
    calibration_table,
    expected_calibration_error,
    fractions,
    movement_curves,
    row_weights,
    score_movement,
    top_credit,
)
from lfdassist.evaluate._spec import PredictorSpec

__all__ = ["SUMMARY_COLUMNS", "Evaluation", "evaluate", "predict_movement"]

SUMMARY_COLUMNS = (
    "set",
    "predictor",
    "movements",
    "top1",
    "t_stay_s",
    "stay_fraction",
    "ends_wrong",
    "changes",
    "nll",
    "brier",
    "ece",
    "final_top1",
)
"""Columns of :attr:`Evaluation.summary`."""


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Scores of every predictor on every set.

    Attributes
    ----------
    summary : pandas.DataFrame
        One row per set and predictor (:data:`SUMMARY_COLUMNS`): ``movements``; the means
        over movements of ``top1`` (share of time with the true goal on top), ``t_stay_s``
        (time until the prediction stays on the true goal, s), ``stay_fraction``,
        ``changes`` (top-goal changes per movement), ``nll`` and ``brier``;
        ``ends_wrong`` (movements whose last top goal is not the true one, a count);
        ``ece`` (expected calibration error of the pooled rows) and ``final_top1`` (the
        top-1 credit at the end, mean over movements).
    movements : pandas.DataFrame
        One row per set, predictor and movement: its scores
        (:class:`~lfdassist.evaluate.MovementScores`) and tags.
    curves : pandas.DataFrame
        One row per set, predictor and fraction observed (``observed`` in ``[0, 1]``): the
        means over movements of :data:`~lfdassist.evaluate.CURVE_METRICS` and ``ece``
        (calibration over the movements at that fraction).
    calibration : pandas.DataFrame
        Per set and predictor, the bins of :func:`~lfdassist.evaluate.calibration_table`.
    floor : float
        Probability floor of ``nll``.
    bins : int
        Calibration bins.
    """

    summary: pd.DataFrame
    movements: pd.DataFrame
    curves: pd.DataFrame
    calibration: pd.DataFrame
    floor: float
    bins: int


def predict_movement(movement: Movement, spec: PredictorSpec, scale: CommandScale) -> np.ndarray:
    """The belief of ``spec``'s predictor over one movement.

    Parameters
    ----------
    movement : Movement
    spec : PredictorSpec
    scale : CommandScale
        Twist at full deflection (the log's twist divided by it is the command).

    Returns
    -------
    numpy.ndarray, shape (N, K)
        The belief after each row's step, over ``movement.goals``.

    Raises
    ------
    InvalidInputError
        Naming the predictor and the movement's source (and row) when the method cannot
        be built or stepped on it.
    """
    try:
        controller = make_controller(spec.method, movement.skill, spec.params, scale)
    except LfdassistError as exc:
        raise InvalidInputError(f"predictor {spec.label!r} on {movement.source}: {exc}") from exc
    try:
        table = replay(movement.log, movement.goals, controller, scale)
    except LfdassistError as exc:
        raise DataFileError(f"{movement.source}: predictor {spec.label!r}: {exc}") from exc
    belief = table[[f"p_{g.name}" for g in movement.goals]].to_numpy(dtype=float)
    if not np.all(np.isfinite(belief)):
        raise InvalidInputError(
            f"predictor {spec.label!r} on {movement.source}: returned a non-finite belief"
        )
    return belief


def _groups(evalset: EvalSet, by: str | None) -> list[tuple[str, list[int]]]:
    """The set's movements, whole and (with ``by``) per value of the tag ``by``."""
    groups = [(evalset.name, list(range(len(evalset.movements))))]
    if by is None or not any(by in m.tags for m in evalset.movements):
        return groups
    parts: dict[str, list[int]] = {}
    for i, m in enumerate(evalset.movements):
        if by not in m.tags:
            have = ", ".join(sorted(m.tags)) or "none"
            raise InvalidInputError(
                f"set {evalset.name!r}: movement {m.name!r} has no tag {by!r} (its tags: {have})"
            )
        parts.setdefault(str(m.tags[by]), []).append(i)
    return groups + [(f"{evalset.name}/{value}", idx) for value, idx in parts.items()]


_Result = tuple[MovementScores, dict[str, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


def _aggregate(
    results: list[_Result], observed: np.ndarray, bins: int
) -> tuple[dict[str, float | int], pd.DataFrame, pd.DataFrame]:
    """Summary row, mean curves and calibration table of some movements' results."""
    scores = [s for s, _, _ in results]
    curve_rows = [c for _, c, _ in results]
    pooled = [p for _, _, p in results]
    table = calibration_table(
        np.concatenate([c for c, _, _ in pooled]),
        np.concatenate([c for _, c, _ in pooled]),
        np.concatenate([w for _, _, w in pooled]),
        bins,
    )
    curve: dict[str, np.ndarray] = {"observed": observed}
    for metric in CURVE_METRICS:
        curve[metric] = np.mean([c[metric] for c in curve_rows], axis=0)
    confidence = np.array([c["confidence"] for c in curve_rows])
    credit = np.array([c["credit"] for c in curve_rows])
    curve["ece"] = np.array(
        [
            expected_calibration_error(
                calibration_table(confidence[:, i], credit[:, i], None, bins)
            )
            for i in range(observed.size)
        ]
    )
    row: dict[str, float | int] = {
        "movements": len(scores),
        "top1": float(np.mean([s.top1 for s in scores])),
        "t_stay_s": float(np.mean([s.t_stay for s in scores])),
        "stay_fraction": float(np.mean([s.stay_fraction for s in scores])),
        "ends_wrong": int(sum(s.ends_wrong for s in scores)),
        "changes": float(np.mean([s.changes for s in scores])),
        "nll": float(np.mean([s.nll for s in scores])),
        "brier": float(np.mean([s.brier for s in scores])),
        "ece": expected_calibration_error(table),
        "final_top1": float(curve["top1"][-1]),
    }
    return row, pd.DataFrame(curve), table


def evaluate(
    sets: Sequence[EvalSet],
    predictors: Sequence[PredictorSpec],
    floor: float = FLOOR,
    bins: int = 10,
    points: int = 101,
    progress: Callable[[str, str, int, int], None] | None = None,
    by: str | None = None,
) -> Evaluation:
    """Score every predictor on every movement of every set.

    Parameters
    ----------
    sets : sequence of EvalSet
        Names must differ.
    predictors : sequence of PredictorSpec
        Labels must differ.
    floor : float, optional
        Floor of the true goal's probability in the negative log-probability, in
        ``(0, 1)`` (default :data:`~lfdassist.evaluate.FLOOR`).
    bins : int, optional
        Calibration bins of the top belief.
    points : int, optional
        Points of the curves over the fraction observed.
    progress : callable, optional
        Called as ``progress(set, predictor, done, total)`` after each movement.
    by : str, optional
        A movement tag (``subtask``, ``population``, ``shape``, ...): each set whose
        movements have it is also scored per value of the tag, as the set
        ``<set>/<value>`` (from the same predictions). A set where only some movements
        have it is refused.

    Returns
    -------
    Evaluation
    """
    if not sets:
        raise InvalidInputError("evaluate: expected at least one evaluation set")
    if not predictors:
        raise InvalidInputError("evaluate: expected at least one predictor")
    for what, names in (
        ("set", [s.name for s in sets]),
        ("predictor", [p.label for p in predictors]),
    ):
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise InvalidInputError(f"evaluate: {what} name {repeated[0]!r} appears twice")
    if not 0.0 < floor < 1.0:
        raise InvalidInputError(f"probability floor: expected a number in (0, 1), got {floor}")
    observed = fractions(points)
    summary: list[dict[str, Any]] = []
    per_movement: list[dict[str, Any]] = []
    curves: list[pd.DataFrame] = []
    calibration: list[pd.DataFrame] = []
    for s_index, evalset in enumerate(sets):
        groups = _groups(evalset, by)
        for p_index, spec in enumerate(predictors):
            results = []
            for k, movement in enumerate(evalset.movements):
                belief = predict_movement(movement, spec, evalset.scale)
                t, j = movement.log.t, movement.true_index
                s = score_movement(t, belief, j, floor)
                per_movement.append(
                    {
                        "set": evalset.name,
                        "predictor": spec.label,
                        "movement": movement.name,
                        "intended": movement.intended,
                        **s.as_dict(),
                        **{f"tag_{key}": v for key, v in movement.tags.items()},
                    }
                )
                curve = movement_curves(t, belief, j, observed, floor)
                pooled = (belief.max(axis=1), top_credit(belief, j), row_weights(t))
                results.append((s, curve, pooled))
                if progress is not None:
                    progress(evalset.name, spec.label, k + 1, len(evalset.movements))
            for g_index, (group, members) in enumerate(groups):
                chosen = [results[i] for i in members]
                row, curve_frame, table = _aggregate(chosen, observed, bins)
                order = (s_index, g_index, p_index)
                summary.append({"order": order, "set": group, "predictor": spec.label, **row})
                curves.append(curve_frame.assign(set=group, predictor=spec.label))
                calibration.append(table.assign(set=group, predictor=spec.label))
    summary.sort(key=lambda r: tuple(r["order"]))
    first = ["set", "predictor", "observed"]
    curves_frame = pd.concat(curves, ignore_index=True)
    calibration_frame = pd.concat(calibration, ignore_index=True)
    return Evaluation(
        summary=pd.DataFrame(summary, columns=list(SUMMARY_COLUMNS)),
        movements=pd.DataFrame(per_movement),
        curves=curves_frame[first + [c for c in curves_frame.columns if c not in first]],
        calibration=calibration_frame[
            [
                "set",
                "predictor",
                *[c for c in calibration_frame.columns if c not in ("set", "predictor")],
            ]
        ],
        floor=floor,
        bins=bins,
    )
