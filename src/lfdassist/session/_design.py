"""Counterbalanced method orders: complete counterbalancing, or a Williams design."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

from lfdassist.errors import InvalidInputError

__all__ = ["method_order", "order_design", "williams_design"]


def williams_design(k: int) -> list[list[int]]:
    """Rows of a Williams Latin square over ``k`` conditions (indices ``0 .. k-1``).

    Every condition appears once in every position of each block of rows and follows
    every other condition equally often (first-order carry-over balance): ``k`` rows for
    an even ``k``, ``2 k`` (the square and its mirror) for an odd ``k``.

    Parameters
    ----------
    k : int
        Number of conditions, >= 1.

    Returns
    -------
    list of list of int
    """
    if k < 1:
        raise InvalidInputError(f"williams design: need >= 1 condition, got {k}")
    # First row 0, 1, k-1, 2, k-2, ...; row r adds r (mod k).
    first = [0]
    low, high = 1, k - 1
    while len(first) < k:
        first.append(low)
        low += 1
        if len(first) < k:
            first.append(high)
            high -= 1
    rows = [[(c + r) % k for c in first] for r in range(k)]
    if k % 2 == 1:
        rows += [list(reversed(row)) for row in rows]
    return rows


def order_design(methods: Sequence[str], participants: int) -> tuple[str, list[tuple[str, ...]]]:
    """The design's orders for a planned number of participants.

    Complete counterbalancing (every permutation, each equally often) when
    ``participants`` is a multiple of ``k!``; otherwise a Williams design.

    Parameters
    ----------
    methods : sequence of str
    participants : int
        Planned number of participants, >= 1.

    Returns
    -------
    (str, list of tuple of str)
        ``"complete"`` or ``"williams"``, and the orders (participant ``i`` gets
        ``orders[i % len(orders)]``).
    """
    if participants < 1:
        raise InvalidInputError(f"participants: expected >= 1, got {participants}")
    if not methods or len(set(methods)) != len(methods):
        raise InvalidInputError(f"methods: expected distinct names, got {list(methods)}")
    if participants % math.factorial(len(methods)) == 0:
        return "complete", list(itertools.permutations(methods))
    rows = williams_design(len(methods))
    return "williams", [tuple(methods[i] for i in row) for row in rows]


def method_order(methods: Sequence[str], participants: int, position: int) -> tuple[str, ...]:
    """The method order of the participant enrolled at ``position`` (from 0)."""
    _, orders = order_design(methods, participants)
    return orders[position % len(orders)]
