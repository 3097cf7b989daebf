"""The hindsight-optimization (POMDP) assistance baseline behind the controller interface.

Each step: update the goal belief (:class:`~lfdassist.predict._hindsight.HindsightPredictor`),
form the net assistance ``u_a = sum_g b(g) a_g`` (policy ``"hindsight"``) or the top goal's
``a_g`` when its belief leads the second by more than ``params.blend_margin`` (policy
``"blend"``, else the user's command alone), execute ``u_h + u_a`` and, with
``params.fix_magnitude``, rescale it to ``|u_h|``. Sums and norms are taken in command
space, where metres and radians are commensurate. Zero user input gives a zero executed command.

The reported ``alpha`` is the weight of the assistance in the executed direction:
``alpha = |u_a| / (|u_h| + |u_a|)`` (command-space norms), because
``u_h + u_a = (|u_h| + |u_a|) ((1 - alpha) u_h/|u_h| + alpha u_a/|u_a|)``, the
direction-weighted blend of the DMP method; it is 0 when no assistance is executed.

After the predictor's compiled update, the net assistance and the executed command are
one compiled call too (``_act``, plain Python that numba compiles on first use), because
in NumPy the per-call cost of their few small operations is most of their work.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import cache
from typing import Literal

import numpy as np

from lfdassist.assist._base import ControlOutput
from lfdassist.command import CommandScale
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.predict import HindsightParams, HindsightPredictor, TargetsFn
from lfdassist.spatial import Pose

__all__ = ["HindsightController", "HindsightPolicy"]

HindsightPolicy = Literal["hindsight", "blend"]


class HindsightController:
    """Shared control by hindsight optimization with a distance cost (Javdani et al.).

    Parameters
    ----------
    params : HindsightParams, optional
        Model constants; default the ``fixed-magnitude`` preset (the study's).
    policy : {"hindsight", "blend"}, optional
        ``hindsight``: belief-weighted assistance over all goals, always on.
        ``blend``: the top goal's assistance, only while its belief leads the second by
        more than ``params.blend_margin`` (always with a single goal).
    scale : CommandScale, optional
        Maps commands to twists (default 0.2 m/s, 0.4 rad/s).
    targets : callable, optional
        ``Goal -> sequence of Pose``, the target end-effector poses of each goal; default
        the goal's pose. Several targets: the one of smallest value counts.
    """

    def __init__(
        self,
        params: HindsightParams | None = None,
        policy: HindsightPolicy = "hindsight",
        scale: CommandScale | None = None,
        targets: TargetsFn | None = None,
    ) -> None:
        if policy not in ("hindsight", "blend"):
            raise InvalidInputError(
                f"hindsight controller policy: expected 'hindsight' or 'blend', got {policy!r}"
            )
        self.params = HindsightParams() if params is None else params
        self.policy: HindsightPolicy = policy
        self.scale = CommandScale() if scale is None else scale
        self.predictor = HindsightPredictor(self.params, self.scale, targets)

    def reset(self, goals: Sequence[Goal], pose: Pose) -> None:
        """Start a subtask with candidate ``goals`` from the robot's current ``pose``."""
        self.predictor.reset(goals, pose)

    def step(self, pose: Pose, command: np.ndarray, dt: float) -> ControlOutput:
        """Run one control step.

        Parameters
        ----------
        pose : Pose
            The robot's current end-effector pose.
        command : numpy.ndarray, shape (m,)
            The user's command, command space (6 axes with orientation, else one per
            position dimension).
        dt : float
            Control period, s.

        Returns
        -------
        ControlOutput
            ``executed`` within the unit box; ``assistive`` the assistance ``u_a`` in
            command space (for ``blend``, the top goal's, also while it is not applied;
            it may leave the unit box); ``alpha`` as in the module docstring.
        """
        u_h, belief = self.predictor.update_checked(pose, command, dt)  # validates the inputs
        ev = self.predictor.evaluation
        assert ev is not None  # set by update
        u_a = np.empty(u_h.size)
        executed = np.empty(u_h.size)
        top = int(belief.argmax())
        alpha = _compiled()(
            belief,
            top,
            ev.assistance,
            self.predictor.scale_vector,
            u_h,
            self.policy == "blend",
            self.params.blend_margin,
            self.params.fix_magnitude,
            u_a,
            executed,
        )
        return ControlOutput(
            executed=executed,
            assistive=u_a,
            belief=belief,
            alpha=alpha,
            goal=top,
            goal_name=self.predictor.goals[top].name,
        )


@cache
def _compiled() -> Callable[..., float]:
    """The compiled :func:`_act` (also called by ``lfdassist.engine``'s loop)."""
    from lfdassist._compile import kernel

    return kernel(_act)


def _act(
    belief: np.ndarray,
    top: int,
    assistance: np.ndarray,
    scale: np.ndarray,
    u_h: np.ndarray,
    blend_policy: bool,
    margin: float,
    fix_magnitude: bool,
    u_a: np.ndarray,
    executed: np.ndarray,
) -> float:
    """Net assistance and executed command of one step (compiled by numba).

    Parameters
    ----------
    belief : numpy.ndarray, shape (n,)
        Beliefs after this step's update; ``top`` the index of the largest.
    assistance : numpy.ndarray, shape (n, m)
        Per-goal assistive twists, m/s and rad/s.
    scale : numpy.ndarray, shape (m,)
        Command scale per axis.
    u_h : numpy.ndarray, shape (m,)
        The user's command, command space.
    blend_policy : bool
        The ``blend`` policy (else ``hindsight``).
    margin : float
        ``params.blend_margin``.
    fix_magnitude : bool
        Rescale ``u_h + u_a`` to ``|u_h|``.
    u_a, executed : numpy.ndarray, shape (m,)
        Filled with the assistance (command space) and the executed command (in the unit
        box).

    Returns
    -------
    float
        ``alpha = |u_a| / (|u_h| + |u_a|)`` when assistance is executed, else 0.
    """
    n, m = assistance.shape
    applied = True
    for i in range(m):
        if blend_policy:
            net = assistance[top, i]
        else:
            net = 0.0
            for g in range(n):
                net += belief[g] * assistance[g, i]
        u_a[i] = net / scale[i]
    if blend_policy and n > 1:
        runner_up = -1.0
        for g in range(n):
            if g != top:
                runner_up = max(runner_up, belief[g])
        applied = belief[top] - runner_up > margin
    hh = 0.0
    aa = 0.0
    for i in range(m):
        hh += u_h[i] * u_h[i]
        aa += u_a[i] * u_a[i]
    n_h, n_a = math.sqrt(hh), math.sqrt(aa)
    if n_h == 0.0:
        for i in range(m):
            executed[i] = 0.0
        return 0.0
    if not applied:
        for i in range(m):
            executed[i] = u_h[i]
        return 0.0
    tt = 0.0
    for i in range(m):
        executed[i] = u_h[i] + u_a[i]
        tt += executed[i] * executed[i]
    if fix_magnitude:
        n_t = math.sqrt(tt)
        # u_a exactly cancelling u_h leaves no direction to keep: stand still.
        for i in range(m):
            executed[i] = executed[i] * (n_h / n_t) if n_t > 0.0 else 0.0
    # Scale down uniformly so that no axis exceeds 1, as command.limit_to_unit_box.
    peak = 0.0
    for i in range(m):
        peak = max(peak, abs(executed[i]))
    if peak > 1.0:
        for i in range(m):
            executed[i] = executed[i] / peak
    return n_a / (n_h + n_a)
