"""DMP goal prediction from the agreement of the user's command with each goal's DMP.

Paper eqs. 5-8: ``C_g = arccos(cos(u_h, u_a(g)))``, ``pi(u_h | g) = exp(-C_g^2)``, the
product over time and Bayes' rule with a uniform prior; computed in log space.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np
import numpy.typing as npt

from lfdassist._validation import finite_array
from lfdassist.errors import InvalidInputError
from lfdassist.predict._belief import LogBelief

__all__ = ["DEFAULT_ZERO_ASSIST_COST", "DMPCosinePredictor", "angle_costs"]

DEFAULT_ZERO_ASSIST_COST = float(np.pi / 2)
"""Cost of a goal whose assistive velocity is (near) zero: the angle of an orthogonal
command. Such a goal (the robot is at it, or its DMP has stopped) neither agrees nor
disagrees with the user."""


def angle_costs(
    command: np.ndarray,
    assistive: np.ndarray,
    mask: np.ndarray | None = None,
    zero_cost: float = DEFAULT_ZERO_ASSIST_COST,
) -> np.ndarray:
    """Angle between the user's command and each goal's assistive command, rad.

    Parameters
    ----------
    command : numpy.ndarray, shape (m,)
        User command ``u_h`` (command space), non-zero.
    assistive : numpy.ndarray, shape (n, m)
        Assistive command ``u_a(g)`` of each goal (command space).
    mask : numpy.ndarray of bool, shape (m,), optional
        Components to compare; default all.
    zero_cost : float, optional
        Cost of a goal whose (masked) assistive command is zero.

    Returns
    -------
    numpy.ndarray, shape (n,)
        ``C_g`` in ``[0, pi]``, or ``zero_cost`` where the (masked) command or assistive
        command has a norm below 1e-9; never NaN.

    Notes
    -----
    The predictor's compiled update (``predict.kernels.cosine_update``) with no weight
    on the evidence, so that the costs are computed once, there.
    """
    u = finite_array(command, "user command", (None,))
    a = finite_array(assistive, "assistive commands", (None, u.size))
    full = np.ones(u.size, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    if full.shape != u.shape:
        raise InvalidInputError(f"angle costs: mask has shape {full.shape}, the command {u.shape}")
    n = a.shape[0]
    costs = np.empty(n)
    _cosine_update()(
        u, a, full, False, float(zero_cost), np.zeros(n), np.inf, costs, np.empty(n), 0.0
    )
    return costs


@cache
def _cosine_update() -> Callable[..., int]:
    """The compiled update (``predict._kernels``, imported on first use)."""
    from lfdassist.predict import _kernels

    kernel: Callable[..., int] = _kernels.cosine_update
    return kernel


class DMPCosinePredictor:
    """Bayesian goal belief driven by command/DMP angles (paper eqs. 5-8).

    Parameters
    ----------
    n_goals : int
        Number of candidate goals (uniform prior).
    zero_cost : float, optional
        See :func:`angle_costs`.
    floor : float or None, optional
        Log-belief floor (see :class:`LogBelief`); ``None`` is the paper's form.
    """

    def __init__(
        self,
        n_goals: int,
        zero_cost: float = DEFAULT_ZERO_ASSIST_COST,
        floor: float | None = None,
    ) -> None:
        self._zero_cost = zero_cost
        self._floor = floor
        self.belief = LogBelief(n_goals, floor)

    def reset(self, n_goals: int) -> None:
        """Uniform belief over ``n_goals`` candidates."""
        self.belief = LogBelief(n_goals, self._floor)

    def update(
        self, command: npt.ArrayLike, assistive: npt.ArrayLike, mask: np.ndarray | None = None
    ) -> np.ndarray:
        """Fold one step's observation in; steps with zero command leave the belief as is.

        Parameters
        ----------
        command : array-like, shape (m,)
            User command, command space.
        assistive : array-like, shape (n, m)
            Each goal's assistive command, command space.
        mask : numpy.ndarray of bool, shape (m,), optional
            Components to compare.

        Returns
        -------
        numpy.ndarray, shape (n,)
            The cost ``C_g`` of each goal for this step (zeros when the command is zero).
        """
        u = finite_array(command, "user command", (None,))
        a = finite_array(assistive, "assistive commands", (None, u.size))
        return self._update(u, a, mask)

    def _update(self, u: np.ndarray, a: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
        """:meth:`update` on arrays already checked to be finite and of matching shapes."""
        if not np.any(u != 0.0):
            return np.zeros(a.shape[0])
        costs = np.empty(a.shape[0])
        full = np.ones(u.size, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        self._observe(u, a, full, False, costs, np.empty(a.shape[0]))
        return costs

    def _observe(
        self,
        u: np.ndarray,
        a: np.ndarray,
        mask: np.ndarray,
        by_mode: bool,
        costs: np.ndarray,
        belief: np.ndarray,
    ) -> int:
        """Fold in a non-zero command's observation (compiled); the index of the top goal.

        Parameters
        ----------
        u : numpy.ndarray, shape (m,)
            Checked, non-zero user command, command space.
        a : numpy.ndarray, shape (n, m)
            Checked assistive commands, command space.
        mask : numpy.ndarray of bool, shape (m,)
            Components compared.
        by_mode : bool
            Compare the active joystick mode's half of a 6-axis command instead of
            ``mask`` (see ``DMPAssistConfig.compare``).
        costs, belief : numpy.ndarray, shape (n,)
            Filled with ``C_g`` (as :func:`angle_costs`) and the beliefs after the update.
        """
        belief_state = self.belief
        return int(
            _cosine_update()(
                u, a, mask, by_mode, self._zero_cost, belief_state._log,
                belief_state._floor_value, costs, belief, 1.0,
            )
        )  # fmt: skip

    @property
    def probabilities(self) -> np.ndarray:
        """Current belief per goal, shape (n,)."""
        return self.belief.probabilities
