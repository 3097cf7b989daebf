"""The state of one trial of the task: grasp, liquid, and which subtask is on.

A world (either simulation backend) owns the motion; each control step it asks the
episode where closing fingers would stop (:meth:`TaskEpisode.grasp_stop`), reports how
the gripper moved (:meth:`TaskEpisode.update_grasp`, which decides grasp and release),
and, once the bottle has moved, lets the episode pour and advance
(:meth:`TaskEpisode.advance`). A subtask is done when its condition holds:

- reach: the fingers have closed on the bottle;
- pour: at least ``pour_target`` of the initial liquid is in the bowl;
- return: the bottle has been let go and stands upright on its original spot.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose
from lfdassist.tasks._conditions import TaskTolerances, grasp_fits, placed_on
from lfdassist.tasks._layout import SceneLayout
from lfdassist.tasks._liquid import PourModel, StreamLanding, bottle_tilt
from lfdassist.tasks._subtasks import SUBTASKS, Subtask

__all__ = ["GraspEvent", "LiquidState", "TaskConfig", "TaskEpisode"]


@dataclass(frozen=True)
class TaskConfig:
    """Parameters of the task.

    Parameters
    ----------
    pour : PourModel
        The liquid model.
    tolerances : TaskTolerances
        Condition tolerances.
    pour_target : float
        Fraction of the initial liquid that must be in the bowl for the pour subtask to
        succeed (default 0.8).
    """

    pour: PourModel = field(default_factory=PourModel)
    tolerances: TaskTolerances = field(default_factory=TaskTolerances)
    pour_target: float = 0.8

    def __post_init__(self) -> None:
        if not (0.0 < self.pour_target <= 1.0):
            raise InvalidInputError(f"pour target: expected in (0, 1], got {self.pour_target}")


@dataclass(frozen=True)
class LiquidState:
    """Where the liquid is, ml.

    Attributes
    ----------
    in_bottle, poured, in_bowl, in_cup, spilled : float
        ``poured = in_bowl + in_cup + spilled``.
    """

    in_bottle: float
    poured: float = 0.0
    in_bowl: float = 0.0
    in_cup: float = 0.0
    spilled: float = 0.0


class GraspEvent:
    """What :meth:`TaskEpisode.update_grasp` decided: nothing, a grasp or a release."""

    NONE = "none"
    GRASP = "grasp"
    RELEASE = "release"


class TaskEpisode:
    """Grasp, liquid and subtask progress of one trial.

    Parameters
    ----------
    layout : SceneLayout
    config : TaskConfig, optional
    """

    def __init__(self, layout: SceneLayout, config: TaskConfig | None = None) -> None:
        self.layout = layout
        self.config = config or TaskConfig()
        self.grasped = False
        self.done = [False] * len(SUBTASKS)
        self.liquid = LiquidState(in_bottle=layout.bottle.liquid)
        self.stream: StreamLanding | None = None
        self._subtask = 0

    @property
    def subtask(self) -> Subtask:
        """The current subtask (the last one once everything is done)."""
        return SUBTASKS[self._subtask]

    @property
    def success(self) -> bool:
        """Whether all subtasks are done."""
        return all(self.done)

    def grasp_stop(self, ee: Pose, bottle_pose: Pose) -> float | None:
        """Opening, m, at which closing fingers meet the bottle, or None if they miss it."""
        bottle = self.layout.bottle
        if self.grasped or grasp_fits(ee, bottle_pose, bottle, self.config.tolerances):
            return 2.0 * bottle.radius
        return None

    def update_grasp(self, blocked: bool, opening: float) -> str:
        """Decide grasp and release after the gripper moved.

        Parameters
        ----------
        blocked : bool
            Whether closing fingers were stopped by the bottle this step.
        opening : float
            The gripper's opening now, m.

        Returns
        -------
        str
            A :class:`GraspEvent` value.
        """
        diameter = 2.0 * self.layout.bottle.radius
        if not self.grasped and blocked:
            self.grasped = True
            return GraspEvent.GRASP
        if self.grasped and opening > diameter + self.config.tolerances.release_margin:
            self.grasped = False
            return GraspEvent.RELEASE
        return GraspEvent.NONE

    def advance(self, bottle_pose: Pose, dt: float) -> None:
        """Pour for ``dt`` s from the bottle at ``bottle_pose`` and update the subtasks."""
        self._pour(bottle_pose, dt)
        if self._subtask == 0 and self.grasped:
            self._finish()
        elif self._subtask == 1:
            if self.liquid.in_bowl >= self._pour_needed():
                self._finish()
        elif self._subtask == 2 and not self.done[2] and not self.grasped:
            home = self.layout.bottle.pose
            if placed_on(bottle_pose, home, self.config.tolerances):
                self.done[2] = True

    @property
    def lost(self) -> bool:
        """Whether the pour can no longer succeed.

        True in the pour subtask once the bowl and the bottle together hold less than
        ``pour_target`` of the liquid (it went into the cup or on the table).
        """
        if self._subtask != 1:
            return False
        return self.liquid.in_bowl + self.liquid.in_bottle < self._pour_needed()

    def _pour_needed(self) -> float:
        """Liquid the bowl must hold to finish the pour, ml (less a rounding margin)."""
        return self.config.pour_target * self.layout.bottle.liquid - 1e-9

    def _finish(self) -> None:
        self.done[self._subtask] = True
        self._subtask = min(self._subtask + 1, len(SUBTASKS) - 1)

    def _pour(self, bottle_pose: Pose, dt: float) -> None:
        bottle = self.layout.bottle
        state = self.liquid
        fill = state.in_bottle / bottle.liquid
        volume = min(self.config.pour.flow(bottle_tilt(bottle_pose), fill) * dt, state.in_bottle)
        if volume <= 0.0:
            self.stream = None
            return
        landing = self.config.pour.landing(
            bottle_pose, bottle.height, {"cup": self.layout.cup, "bowl": self.layout.bowl}
        )
        self.stream = landing
        self.liquid = LiquidState(
            in_bottle=max(state.in_bottle - volume, 0.0),
            poured=state.poured + volume,
            in_bowl=state.in_bowl + (volume if landing.target == "bowl" else 0.0),
            in_cup=state.in_cup + (volume if landing.target == "cup" else 0.0),
            spilled=state.spilled + (volume if landing.target == "table" else 0.0),
        )

    def fill(self) -> float:
        """Fraction of the initial liquid still in the bottle."""
        return float(np.clip(self.liquid.in_bottle / self.layout.bottle.liquid, 0.0, 1.0))
