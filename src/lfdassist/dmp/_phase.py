"""Real-time phase estimation from the robot's progress (paper eqs. 3-4, Algorithm 1).

The paper's eq. 4 and Algorithm 1 disagree and, read literally, run the phase backwards.
lfdassist implements their self-consistent reading, per candidate goal ``g``:

- ``r_g = d(y_s, g) / d(y_0, g)`` clipped to ``[0, 1]`` (fraction of distance to go),
- ``t_togo = r_g T`` (eq. 3),
- ``t_e`` = elapsed time of *active* input (only steps with non-zero user input count),
- progress ``s_g = t_e / (t_e + t_togo)`` (1 when both are 0),
- ``x_g = exp(-alpha_x s_g)``.

A user moving along a demonstration at its own pace (distance falling linearly in time)
has ``t_e = (1 - r_g) T``, so ``s_g = 1 - r_g``: the estimate equals the true phase.
When the input resumes after a pause of more than the pause limit (1 s) in which the user
did not operate the device (a mode switch or a finger command is operating it), ``t_e``
restarts from 0; the owner of the estimator then makes the current pose the new start.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfdassist.dmp._basis import DEFAULT_ALPHA_X
from lfdassist.errors import InvalidInputError

__all__ = ["PhaseEstimator", "estimate_phase"]

PHASE_CLOCK = np.dtype([("elapsed", np.float64), ("paused", np.float64), ("operated", np.bool_)])
"""The clock of :class:`PhaseEstimator` (``dmp.kernels.phase_clock`` runs it)."""


def estimate_phase(
    distance: npt.ArrayLike,
    start_distance: npt.ArrayLike,
    elapsed: float,
    duration: float,
    alpha_x: float = DEFAULT_ALPHA_X,
    mode: str = "progress",
) -> np.ndarray:
    """Phase of each goal's DMP from the robot's progress towards it.

    The compiled estimate of the DMP controller (``dmp.kernels`` ``phase_of``), on
    arrays.

    Parameters
    ----------
    distance : array-like, shape (n,)
        ``d(y_s, g)``: current distance to each goal, m.
    start_distance : array-like, shape (n,)
        ``d(y_0, g)``: distance from the movement's start to each goal, m (broadcast
        against ``distance``).
    elapsed : float
        ``t_e``: active time since the movement started, s.
    duration : float
        ``T``: the skill's duration, s (> 0).
    alpha_x : float, optional
        Phase decay constant.
    mode : {"progress", "clock", "leading"}, optional
        ``progress`` (default): eqs. 3-4 as above, ``s_g = t_e / (t_e + t_togo)``;
        ``clock``: ``s = t_e / T`` for every goal, past 1 after ``T``; ``leading``: the
        larger of the two (the controller's ``DMPAssistConfig.phase``).

    Returns
    -------
    numpy.ndarray, shape (n,)
        ``x_g = exp(-alpha_x s_g)``, in ``[exp(-alpha_x), 1]`` for ``progress``.

    Raises
    ------
    InvalidInputError
        If ``mode`` is not one of the three or ``duration`` is not positive.
    """
    from lfdassist.dmp._kernels import PHASE_MODES, phases_into

    if mode not in PHASE_MODES:
        raise InvalidInputError(
            f"phase mode: expected one of {', '.join(PHASE_MODES)}, got {mode!r}"
        )
    if not (np.isfinite(duration) and duration > 0):
        raise InvalidInputError(f"phase: duration must be a positive number of s, got {duration}")
    d, d0 = np.broadcast_arrays(
        np.asarray(distance, dtype=float), np.asarray(start_distance, dtype=float)
    )
    out = np.empty(d.shape)
    phases_into(
        np.ascontiguousarray(d).reshape(-1), np.ascontiguousarray(d0).reshape(-1),
        float(elapsed), float(duration), float(alpha_x), PHASE_MODES[mode], out.reshape(-1),
    )  # fmt: skip
    return out


class PhaseEstimator:
    """Keeps the active elapsed time and the pause timer of Algorithm 1.

    Parameters
    ----------
    duration : float
        ``T``, the skill's duration, s.
    alpha_x : float, optional
        Phase decay constant.
    pause_limit : float, optional
        Zero input for longer than this (s) restarts the movement (default 1 s).
    restart_on_pause : bool, optional
        Whether such a pause restarts the movement (default True, Algorithm 1); without
        it the active time is kept through any pause.
    """

    def __init__(
        self,
        duration: float,
        alpha_x: float = DEFAULT_ALPHA_X,
        pause_limit: float = 1.0,
        restart_on_pause: bool = True,
    ) -> None:
        if not (np.isfinite(duration) and duration > 0):
            raise InvalidInputError(
                f"phase: duration must be a positive number of s, got {duration}"
            )
        if not (np.isfinite(pause_limit) and pause_limit > 0):
            raise InvalidInputError(f"phase: pause limit must be > 0 s, got {pause_limit}")
        self.duration = float(duration)
        self.alpha_x = float(alpha_x)
        self.pause_limit = float(pause_limit)
        self.restart_on_pause = bool(restart_on_pause)
        self._clock = np.zeros(1, PHASE_CLOCK)

    def reset(self) -> None:
        """Restart: no elapsed time, no pause."""
        self._clock[0] = (0.0, 0.0, False)

    def advance(self, active: bool, dt: float) -> bool:
        """Account for one control period.

        Parameters
        ----------
        active : bool
            Whether the user's input was non-zero in this period.
        dt : float
            Period, s.

        Returns
        -------
        bool
            True when this period's input ends a pause longer than the limit without an
            operation of the device (never without ``restart_on_pause``); the caller then
            makes the current pose the new start of every goal's DMP.
        """
        from lfdassist.dmp._kernels import phase_clock

        return bool(
            phase_clock(
                self._clock, self.pause_limit, bool(active), float(dt), self.restart_on_pause
            )
        )

    def notice_operation(self) -> None:
        """The user operated the device (a mode switch, a finger command) in this period.

        The spell without input it falls in is then no pause: a mode switch, from the
        release of the handle to the first deflection in the new mode, is the user at work.
        """
        from lfdassist.dmp._kernels import notice_operation

        notice_operation(self._clock)

    @property
    def elapsed(self) -> float:
        """``t_e``: active time since the movement (re)started, s."""
        return float(self._clock[0]["elapsed"])

    @property
    def paused(self) -> float:
        """Time since the last input, s."""
        return float(self._clock[0]["paused"])

    @paused.setter
    def paused(self, value: float) -> None:
        self._clock[0]["paused"] = value

    def phases(
        self, distance: npt.ArrayLike, start_distance: npt.ArrayLike, mode: str = "progress"
    ) -> np.ndarray:
        """Current phase of each goal's DMP, shape (n,); see :func:`estimate_phase`."""
        return estimate_phase(
            distance, start_distance, self.elapsed, self.duration, self.alpha_x, mode
        )
