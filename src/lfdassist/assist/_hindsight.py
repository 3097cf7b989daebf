"""The hindsight-optimization (POMDP) assistance baseline behind the controller interface.

Each step: update the goal belief (:class:`~lfdassist.predict._hindsight.HindsightPredictor`),
form the net assistance ``u_a = sum_g b(g) a_g`` (policy ``"hindsight"``) or the top goal's
``a_g`` when its belief leads the second by more than ``params.blend_margin`` (policy
``"blend"``, else the user's command alone), execute ``u_h + u_a`` and, with
``params.fix_magnitude``, rescale it to ``|u_h|``. Sums and norms are taken in command
space (DESIGN §2). Zero user input gives a zero executed command.

The reported ``alpha`` is the weight of the assistance in the executed direction:
``alpha = |u_a| / (|u_h| + |u_a|)`` (command-space norms), because
``u_h + u_a = (|u_h| + |u_a|) ((1 - alpha) u_h/|u_h| + alpha u_a/|u_a|)``, the
direction-weighted blend of the DMP method; it is 0 when no assistance is executed.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from lfdassist.assist._base import ControlOutput, Goal
from lfdassist.command import CommandScale, limit_to_unit_box
from lfdassist.errors import InvalidInputError
from lfdassist.predict._hindsight import HindsightParams, HindsightPredictor, TargetsFn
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
        belief = self.predictor.update(pose, command, dt)  # validates the inputs
        ev = self.predictor.evaluation
        assert ev is not None  # set by update
        u_h = np.asarray(command, dtype=float)
        top = int(np.argmax(belief))
        if self.policy == "hindsight":
            weights = belief
            applied = True
        else:
            weights = np.zeros_like(belief)
            weights[top] = 1.0
            ranked = np.sort(belief)
            applied = belief.size == 1 or bool(ranked[-1] - ranked[-2] > self.params.blend_margin)
        u_a = self.scale.to_command(weights @ ev.assistance)
        executed, alpha = self._combine(u_h, u_a, applied)
        return ControlOutput(
            executed=executed,
            assistive=u_a,
            belief=belief,
            alpha=alpha,
            goal=top,
            goal_name=self.predictor.goals[top].name,
        )

    def _combine(self, u_h: np.ndarray, u_a: np.ndarray, applied: bool) -> tuple[np.ndarray, float]:
        """Return the executed command (in the unit box) and the assistance weight."""
        n_h = float(np.linalg.norm(u_h))
        if n_h == 0.0:
            return np.zeros_like(u_h), 0.0
        if not applied:
            return u_h.copy(), 0.0
        n_a = float(np.linalg.norm(u_a))
        total = u_h + u_a
        if self.params.fix_magnitude:
            n_t = float(np.linalg.norm(total))
            # u_a exactly cancelling u_h leaves no direction to keep: stand still.
            total = total * (n_h / n_t) if n_t > 0.0 else np.zeros_like(total)
        return limit_to_unit_box(total), n_a / (n_h + n_a)
