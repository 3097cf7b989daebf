"""Scores of a goal belief over one movement against its true goal.

One movement is a sequence of beliefs ``P`` of shape ``(N, K)`` (row ``i``: the belief
after the controller's step at time ``t[i]``, rows sum to 1) over ``K`` candidates, one of
which, ``j*``, is the true goal. Row ``i``'s belief holds from ``t[i]`` to ``t[i + 1]``,
so it is weighted by ``w[i] = t[i + 1] - t[i]``; the last row has weight 0 and the weights
sum to the movement's duration ``D = t[N - 1] - t[0]``. Time averages are
``sum(w * x) / D``.

- **Top-1 credit** of a row: 1 when the true goal has the largest belief alone; ``1/m``
  when it shares the largest belief with ``m - 1`` others (a tie, as the uniform prior at
  the start, so that the order of the goals earns nothing); 0 otherwise. Beliefs within
  :data:`TIE` of the largest count as tied.
- **Top goal** of a row: the goal with the largest belief when it is unique, else none.
- **Share on top** (``top1``): the time average of the top-1 credit.
- **Changes**: how often the top goal changes from one goal to another over the movement
  (rows without a top goal are skipped; the first top goal after the uniform start is not
  a change).
- **Time to stay** (``t_stay``, s): when the last row's top goal is the true one, the time
  from the start to the first row of the last run of rows whose top goal is the true one
  (0 when it is on top from the first row); otherwise the movement's duration ``D``, and
  the movement counts as *ending wrong*. ``stay_fraction = t_stay / D``.
- **Negative log-probability** (``nll``): the time average of ``-ln(max(P[i, j*], floor))``,
  with ``floor`` = :data:`FLOOR` by default (so a confident mistake costs at most
  ``-ln(1e-6) = 13.8``).
- **Brier score** (``brier``): the time average of ``sum_j (P[i, j] - [j = j*])**2``
  (0 perfect, 2 certain of a wrong goal).

Curves over the fraction of the movement observed: at each fraction ``f`` (default
101 points, 0 to 1), the row ``r(f)``, the last with ``t[r] - t[0] <= f * D``; the curve of
top-1 credit, ``P[r, j*]``, its negative log (floored), the Brier term, the changes so far
(rows up to ``r``) and *stayed* (1 when the movement does not end wrong and
``t_stay <= f * D``).

Calibration: rows pooled over movements, binned by their top belief ``max_j P[i, j]`` in
``bins`` equal bins of ``[0, 1]``; per bin the weighted mean top belief (confidence), the
weighted mean top-1 credit (accuracy), the number of rows and their time. The expected
calibration error is ``sum_b (W_b / W) |accuracy_b - confidence_b|`` over the bins.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import numpy.typing as npt
import pandas as pd

from lfdassist._validation import finite_array
from lfdassist.errors import InvalidInputError

__all__ = [
    "CURVE_METRICS",
    "FLOOR",
    "TIE",
    "MovementScores",
    "calibration_table",
    "expected_calibration_error",
    "fractions",
    "movement_curves",
    "row_weights",
    "score_movement",
    "top_credit",
    "top_goal",
]

FLOOR = 1e-6
"""Default floor of the true goal's probability in the negative log-probability."""

TIE = 1e-12
"""Beliefs this close to the largest count as tied with it."""

CURVE_METRICS = ("top1", "p_true", "nll", "brier", "changes", "stayed")
"""The curves of :func:`movement_curves`, in order."""


@dataclass(frozen=True)
class MovementScores:
    """The scores of one movement (see the module docstring).

    Attributes
    ----------
    duration : float
        ``D``, s.
    rows : int
        ``N``.
    top1 : float
        Share of time with the true goal on top, in ``[0, 1]``.
    t_stay : float
        Time until the prediction stays on the true goal, s (``D`` when it ends wrong).
    stay_fraction : float
        ``t_stay / D``.
    ends_wrong : bool
        Whether the last row's top goal is not the true one.
    changes : int
        Top-goal changes.
    nll : float
        Time-averaged negative log-probability of the true goal.
    brier : float
        Time-averaged Brier score.
    final_p_true : float
        The true goal's belief in the last row.
    """

    duration: float
    rows: int
    top1: float
    t_stay: float
    stay_fraction: float
    ends_wrong: bool
    changes: int
    nll: float
    brier: float
    final_p_true: float

    def as_dict(self) -> dict[str, float | int | bool]:
        """The scores by name."""
        return asdict(self)


def _check(t: npt.ArrayLike, belief: npt.ArrayLike, true_index: int) -> tuple[np.ndarray, ...]:
    times = finite_array(t, "t", (None,))
    if times.size < 2 or not np.all(np.diff(times) > 0):
        raise InvalidInputError("t: expected at least 2 strictly increasing times, s")
    p = finite_array(belief, "belief", (times.size, None))
    if p.shape[1] < 1 or not 0 <= true_index < p.shape[1]:
        raise InvalidInputError(
            f"true goal index {true_index}: expected one of 0..{p.shape[1] - 1}"
        )
    return times, p


def row_weights(t: npt.ArrayLike) -> np.ndarray:
    """Weights ``w[i] = t[i + 1] - t[i]`` and ``w[N - 1] = 0``, s; shape (N,)."""
    times = np.asarray(t, dtype=float)
    return np.append(np.diff(times), 0.0)


def _ties(p: np.ndarray) -> np.ndarray:
    """Rows × goals: whether each belief ties the row's largest (within :data:`TIE`)."""
    return p >= p.max(axis=1, keepdims=True) - TIE


def top_credit(belief: npt.ArrayLike, true_index: int) -> np.ndarray:
    """Top-1 credit of each row, shape (N,): 1, ``1/m`` in an ``m``-way tie, or 0."""
    p = np.asarray(belief, dtype=float)
    tied = _ties(p)
    return np.where(tied[:, true_index], 1.0 / tied.sum(axis=1), 0.0)


def top_goal(belief: npt.ArrayLike) -> np.ndarray:
    """Index of each row's unique largest belief, or -1 for a tie; shape (N,), int."""
    p = np.asarray(belief, dtype=float)
    tied = _ties(p)
    return np.where(tied.sum(axis=1) == 1, np.argmax(p, axis=1), -1)


def _changes(top: np.ndarray) -> np.ndarray:
    """Per row, 1 where the top goal changes from the previous top goal to another."""
    known = top >= 0
    out = np.zeros(top.size, dtype=np.int64)
    idx = np.flatnonzero(known)
    if idx.size > 1:
        out[idx[1:]] = top[idx[1:]] != top[idx[:-1]]
    return out


def _stay_row(top: np.ndarray, true_index: int) -> int | None:
    """First row of the last run of rows whose top goal is the true one; None if it ends wrong."""
    if top[-1] != true_index:
        return None
    off = np.flatnonzero(top != true_index)
    return 0 if off.size == 0 else int(off[-1]) + 1


def score_movement(
    t: npt.ArrayLike, belief: npt.ArrayLike, true_index: int, floor: float = FLOOR
) -> MovementScores:
    """Score one movement's belief against its true goal.

    Parameters
    ----------
    t : array-like, shape (N,)
        Times of the rows, s, strictly increasing, ``N >= 2``.
    belief : array-like, shape (N, K)
        Belief per row over the candidates.
    true_index : int
        Column of the true goal.
    floor : float, optional
        Floor of the true goal's probability in the negative log-probability.

    Returns
    -------
    MovementScores
    """
    times, p = _check(t, belief, true_index)
    w = row_weights(times)
    duration = float(times[-1] - times[0])
    top = top_goal(p)
    stay = _stay_row(top, true_index)
    t_stay = duration if stay is None else float(times[stay] - times[0])
    onehot = np.zeros(p.shape[1])
    onehot[true_index] = 1.0
    nll = -np.log(np.maximum(p[:, true_index], floor))
    brier = np.sum((p - onehot) ** 2, axis=1)
    return MovementScores(
        duration=duration,
        rows=int(times.size),
        top1=float(np.dot(w, top_credit(p, true_index)) / duration),
        t_stay=t_stay,
        stay_fraction=t_stay / duration,
        ends_wrong=stay is None,
        changes=int(_changes(top).sum()),
        nll=float(np.dot(w, nll) / duration),
        brier=float(np.dot(w, brier) / duration),
        final_p_true=float(p[-1, true_index]),
    )


def fractions(points: int = 101) -> np.ndarray:
    """``points`` equally spaced fractions of the movement observed, 0 to 1; shape (points,)."""
    if points < 2:
        raise InvalidInputError(f"curve points: expected at least 2, got {points}")
    return np.linspace(0.0, 1.0, points)


def movement_curves(
    t: npt.ArrayLike,
    belief: npt.ArrayLike,
    true_index: int,
    observed: npt.ArrayLike,
    floor: float = FLOOR,
) -> dict[str, np.ndarray]:
    """The metrics of one movement as curves over the fraction observed.

    Parameters
    ----------
    t : array-like, shape (N,)
        s.
    belief : array-like, shape (N, K)
    true_index : int
    observed : array-like, shape (M,)
        Fractions of the movement observed, in ``[0, 1]``.
    floor : float, optional

    Returns
    -------
    dict of str to numpy.ndarray, shape (M,) each
        :data:`CURVE_METRICS` (see the module docstring); ``confidence`` (the top belief)
        and ``credit`` (the top-1 credit, as ``top1``) for calibration per fraction.
    """
    times, p = _check(t, belief, true_index)
    f = np.asarray(observed, dtype=float)
    duration = times[-1] - times[0]
    elapsed = times - times[0]
    rows = np.searchsorted(elapsed, f * duration + 1e-9 * duration, side="right") - 1
    rows = np.clip(rows, 0, times.size - 1)
    top = top_goal(p)
    credit = top_credit(p, true_index)
    onehot = np.zeros(p.shape[1])
    onehot[true_index] = 1.0
    stay = _stay_row(top, true_index)
    t_stay = np.inf if stay is None else elapsed[stay]
    p_true = p[rows, true_index]
    return {
        "top1": credit[rows],
        "p_true": p_true,
        "nll": -np.log(np.maximum(p_true, floor)),
        "brier": np.sum((p[rows] - onehot) ** 2, axis=1),
        "changes": np.cumsum(_changes(top))[rows].astype(float),
        "stayed": (t_stay <= f * duration + 1e-9 * duration).astype(float),
        "confidence": p[rows].max(axis=1),
        "credit": credit[rows],
    }


def calibration_table(
    confidence: npt.ArrayLike,
    correct: npt.ArrayLike,
    weight: npt.ArrayLike | None = None,
    bins: int = 10,
) -> pd.DataFrame:
    """Reliability of the top belief: accuracy against confidence in equal bins.

    Parameters
    ----------
    confidence : array-like, shape (R,)
        Top belief of each row, in ``[0, 1]``.
    correct : array-like, shape (R,)
        Top-1 credit of each row, in ``[0, 1]``.
    weight : array-like, shape (R,), optional
        Weight (time, s) of each row; default 1 each.
    bins : int, optional
        Equal bins of ``[0, 1]`` (the last one closed).

    Returns
    -------
    pandas.DataFrame
        One row per bin: ``lo``, ``hi``, ``confidence`` and ``accuracy`` (weighted means;
        NaN in an empty bin), ``count`` (rows) and ``weight`` (their total weight).
    """
    if bins < 1:
        raise InvalidInputError(f"calibration bins: expected at least 1, got {bins}")
    conf = np.asarray(confidence, dtype=float)
    ok = np.asarray(correct, dtype=float)
    w = np.ones_like(conf) if weight is None else np.asarray(weight, dtype=float)
    index = np.clip((conf * bins).astype(int), 0, bins - 1)
    total = np.bincount(index, weights=w, minlength=bins)
    count = np.bincount(index, minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_conf = np.bincount(index, weights=w * conf, minlength=bins) / total
        accuracy = np.bincount(index, weights=w * ok, minlength=bins) / total
    empty = total <= 0
    mean_conf[empty] = np.nan
    accuracy[empty] = np.nan
    edges = np.linspace(0.0, 1.0, bins + 1)
    return pd.DataFrame(
        {
            "lo": edges[:-1],
            "hi": edges[1:],
            "confidence": mean_conf,
            "accuracy": accuracy,
            "count": count.astype(int),
            "weight": total,
        }
    )


def expected_calibration_error(table: pd.DataFrame) -> float:
    """``sum_b (W_b / W) |accuracy_b - confidence_b|`` of a :func:`calibration_table`."""
    used = table["weight"] > 0
    total = float(table.loc[used, "weight"].sum())
    if total <= 0:
        return float("nan")
    gap = (table.loc[used, "accuracy"] - table.loc[used, "confidence"]).abs()
    return float((table.loc[used, "weight"] * gap).sum() / total)
