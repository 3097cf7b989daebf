"""The study protocol: users, methods in counterbalanced order, trials per method."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

from lfdassist.errors import InvalidInputError

__all__ = ["TrialSpec", "method_orders", "trial_plan"]


@dataclass(frozen=True)
class TrialSpec:
    """One trial of the study.

    Attributes
    ----------
    user : int
        Index of the user in the population.
    method : str
        Controller name.
    label : int
        The number the method is known by to this user (1-based position in their
        order), as the paper referred to "method 1", "method 2", ...
    trial : int
        Index of the trial within this user's trials of this method.
    order : int
        Position of the trial in the user's whole session.
    seed : int
        Seed of everything random in the trial (user noise, layout jitter).
    population : str
        The population the user is drawn from.
    """

    user: int
    method: str
    label: int
    trial: int
    order: int
    seed: int
    population: str = ""

    @property
    def key(self) -> str:
        """File-name key, unique in a study."""
        prefix = f"{self.population}_" if self.population else ""
        return f"{prefix}u{self.user:03d}_{self.method}_t{self.trial:02d}"


def method_orders(methods: Sequence[str]) -> list[tuple[str, ...]]:
    """All orders of the methods, in a fixed sequence (every position balanced).

    With 3 methods there are 6 orders; assigning user ``u`` the order ``u mod 6`` puts
    every method in every position equally often over each 6 users, and every method
    before every other one equally often (a complete counterbalancing).
    """
    if len(set(methods)) != len(methods) or not methods:
        raise InvalidInputError(f"methods: expected distinct names, got {list(methods)}")
    return list(itertools.permutations(methods))


def trial_plan(
    users: int, trials: int, methods: Sequence[str], seed: int = 0, population: str = ""
) -> list[TrialSpec]:
    """Every trial of the study in session order.

    Parameters
    ----------
    users : int
        Number of users.
    trials : int
        Trials per method per user (the paper: 5).
    methods : sequence of str
    seed : int, optional
        Study seed; each trial's seed derives from it, the user and the trial.
    population : str, optional
        Population name recorded in each spec (and its key).

    Returns
    -------
    list of TrialSpec
    """
    if users < 1 or trials < 1:
        raise InvalidInputError(f"study: need >= 1 user and >= 1 trial, got {users}, {trials}")
    orders = method_orders(methods)
    plan = []
    for u in range(users):
        order = orders[u % len(orders)]
        position = 0
        for label, method in enumerate(order, start=1):
            for k in range(trials):
                trial_seed = (
                    seed * 1_000_003 + u * 10_007 + methods.index(method) * 101 + k
                ) % 2**32
                plan.append(TrialSpec(u, method, label, k, position, trial_seed, population))
                position += 1
    return plan
