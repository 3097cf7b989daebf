"""Compiled kernels of a trial's measures: the per-row work, one pass over the step log.

``trial_metrics`` and the time budget compare the user's and the assistive command on
every row, measure the end effector's path and follow the predicted goal through each
subtask. As NumPy expressions that was a dozen passes over arrays of thousands of rows
(masks, norms, products, ``arccos``), each allocating its result; here each is one loop
that evaluates every row's terms in the order of operations of those expressions (sums
of three and six terms left to right, as NumPy reduces them across the columns of a
column-major matrix), so that the row values are the same bit for bit. The sums over
all rows (of angles, path segments, deflections) stay NumPy's (its pairwise summation),
taken of the arrays these kernels fill. ``tests/test_trial_costs.py`` holds them to the
NumPy forms they replace.

Imported on first use (the kernels are compiled once and cached, :mod:`lfdassist._compile`).
"""

from __future__ import annotations

import math

import numpy as np

from lfdassist._compile import compiled, kernel

__all__ = ["away_counts", "command_terms", "path_segments", "subtask_runs"]

EPS = 1e-9
"""Norms at or below this count as zero (no command, no assistance)."""


@kernel
def command_terms(
    user: np.ndarray, assist: np.ndarray, has_assist: bool, active: np.ndarray,
    angle: np.ndarray, angle_full: np.ndarray, apart: np.ndarray,
) -> None:  # fmt: skip
    """Per row: the user's command active, its angles to the assistance, their direction.

    Parameters
    ----------
    user, assist : numpy.ndarray, shape (N, 6)
        The user's and the assistive command, command space (``assist`` is not read
        unless ``has_assist``).
    has_assist : bool
    active : numpy.ndarray of bool, shape (N,)
        Filled: the user's command is not zero.
    angle, angle_full : numpy.ndarray, shape (N,)
        Filled (if ``has_assist``): the angle between the commands within the user's
        joystick mode (the assistance's half outside the non-zero halves of the user's
        command set to zero) and over all six components, rad; NaN where either
        command's norm is at most :data:`EPS`.
    apart : numpy.ndarray of bool, shape (N,)
        Filled (if ``has_assist``): both norms within the mode above :data:`EPS` and a
        negative product, i.e. the commands point apart.
    """
    n = user.shape[0]
    for i in range(n):
        moves = False
        turns = False
        for j in range(3):
            if user[i, j] != 0.0:
                moves = True
            if user[i, 3 + j] != 0.0:
                turns = True
        active[i] = moves or turns
        if not has_assist:
            continue
        su = 0.0
        sa = 0.0
        sm = 0.0
        da = 0.0
        dm = 0.0
        for j in range(6):
            u = user[i, j]
            a = assist[i, j]
            m = a if (moves if j < 3 else turns) else 0.0
            su += u * u
            sa += a * a
            sm += m * m
            da += u * a
            dm += u * m
        nu = math.sqrt(su)
        na = math.sqrt(sa)
        nm = math.sqrt(sm)
        ok = nu > EPS and nm > EPS
        apart[i] = ok and dm < 0.0
        angle[i] = _angle(dm, nu, nm) if ok else np.nan
        angle_full[i] = _angle(da, nu, na) if nu > EPS and na > EPS else np.nan


@kernel
def _angle(dot: float, nu: float, na: float) -> float:
    """``arccos(clip(dot / (nu * na), -1, 1))``, rad."""
    c = dot / (nu * na)
    if c < -1.0:
        c = -1.0
    elif c > 1.0:
        c = 1.0
    return math.acos(c)


@kernel
def path_segments(position: np.ndarray, out: np.ndarray) -> None:
    """The length of each step of a path, m: ``out[i] = |position[i + 1] - position[i]|``.

    ``position`` (N, 3), m; ``out`` (N - 1,).
    """
    for i in range(position.shape[0] - 1):
        s = 0.0
        for j in range(3):
            d = position[i + 1, j] - position[i, j]
            s += d * d
        out[i] = math.sqrt(s)


@compiled
def away_counts(
    user: np.ndarray, assist: np.ndarray, part: np.ndarray, parts: int,
    position: np.ndarray, radius: float,
) -> tuple[int, int]:  # fmt: skip
    """The translating rows far from their part's end, and those whose assistance points away.

    Parameters
    ----------
    user, assist : numpy.ndarray, shape (N, 6)
        The user's and the assistive command.
    part : numpy.ndarray of int, shape (N,)
        Each row's part (subtask) as a code in ``0 .. parts - 1``; a part ends at its
        last row, wherever its rows are.
    parts : int
    position : numpy.ndarray, shape (N, 3)
        The end effector's, m.
    radius : float
        Rows within this distance of their part's end are left out, m.

    Returns
    -------
    counted : int
        Rows with a translational user command farther than ``radius`` from the end.
    away : int
        Those of them on which the assistive translation has a negative product with
        the way to the end.
    """
    n = user.shape[0]
    last = np.empty(parts, dtype=np.int64)
    for i in range(n):
        last[part[i]] = i
    counted = 0
    away = 0
    for i in range(n):
        moves = user[i, 0] != 0.0 or user[i, 1] != 0.0 or user[i, 2] != 0.0
        if not moves:
            continue
        end = last[part[i]]
        d0 = position[end, 0] - position[i, 0]
        d1 = position[end, 1] - position[i, 1]
        d2 = position[end, 2] - position[i, 2]
        if not math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) > radius:
            continue
        counted += 1
        if assist[i, 0] * d0 + assist[i, 1] * d1 + assist[i, 2] * d2 < 0.0:
            away += 1
    return counted, away


@compiled
def subtask_runs(
    part: np.ndarray, parts: int, goal: np.ndarray, correct: np.ndarray, t: np.ndarray,
    switches: np.ndarray, stable: np.ndarray,
) -> None:  # fmt: skip
    """Per part (subtask), the changes of the predicted goal and when it became stable.

    Parameters
    ----------
    part : numpy.ndarray of int, shape (N,)
        Each row's part as a code in ``0 .. parts - 1`` (its rows in log order).
    parts : int
    goal : numpy.ndarray of int, shape (N,)
        The predicted goal's code; -1: missing (it differs from every goal, itself too).
    correct : numpy.ndarray of bool, shape (N,)
        Whether the row's predicted goal is the intended one.
    t : numpy.ndarray, shape (N,)
        Each row's time, s.
    switches : numpy.ndarray of int, shape (parts,)
        Filled: rows whose goal differs from the part's row before.
    stable : numpy.ndarray, shape (parts,)
        Filled: the time from the part's first row to the row after its last wrong one,
        s; 0 where no row is wrong, NaN where its last row is.
    """
    first = np.full(parts, -1, dtype=np.int64)
    previous = np.zeros(parts, dtype=np.int64)
    after = np.full(parts, -1, dtype=np.int64)
    pending = np.zeros(parts, dtype=np.bool_)
    wrong = np.zeros(parts, dtype=np.bool_)
    for k in range(parts):
        switches[k] = 0
    for i in range(part.shape[0]):
        k = part[i]
        g = goal[i]
        if first[k] < 0:
            first[k] = i
        elif g != previous[k] or g < 0:
            switches[k] += 1
        previous[k] = g
        if pending[k]:
            after[k] = i
            pending[k] = False
        if not correct[i]:
            wrong[k] = True
            pending[k] = True
    for k in range(parts):
        if not wrong[k]:
            stable[k] = 0.0
        elif pending[k]:
            stable[k] = np.nan
        else:
            stable[k] = t[after[k]] - t[first[k]]
