"""The state of one trial of the task: grasp, liquid, and which subtask is on.

A world (either simulation backend) owns the motion; each control step it asks the
task state where closing fingers would stop (:meth:`TaskState.grasp_stop`), reports how
the gripper moved (:meth:`TaskState.update_grasp`, which decides grasp and release),
and, once the bottle has moved, lets the task pour and advance
(:meth:`TaskState.advance`). A subtask is done when its condition (chosen by the task
definition, :class:`TaskConfig`'s ``task``) holds; the pouring task's are

- reach (``grasped``): the fingers have closed on the bottle;
- pour (``poured_into``): at least ``pour_target`` of the initial liquid is in the bowl;
- return (``placed_on``): the bottle has been let go and stands upright on its original
  spot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache
from types import ModuleType

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose
from lfdassist.tasks._conditions import TaskTolerances, condition_params
from lfdassist.tasks._default import POUR
from lfdassist.tasks._definition import TaskDefinition
from lfdassist.tasks._layout import SceneLayout
from lfdassist.tasks._liquid import GRAVITY, PourModel, StreamLanding, container_rows, pose_array
from lfdassist.tasks._subtasks import CONDITIONS, FAILURES, Subtask

__all__ = ["GraspEvent", "LiquidState", "TaskConfig", "TaskState", "task_params", "task_state"]


@cache
def _kernels() -> ModuleType:
    """The task's kernels, imported on first use (numba loads with them)."""
    from lfdassist.tasks import _kernels

    return _kernels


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
    task : TaskDefinition
        The subtasks, their conditions and failures (default the pouring task,
        :data:`lfdassist.tasks.POUR`).
    """

    pour: PourModel = field(default_factory=PourModel)
    tolerances: TaskTolerances = field(default_factory=TaskTolerances)
    pour_target: float = 0.8
    task: TaskDefinition = POUR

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
    """What :meth:`TaskState.update_grasp` decided: nothing, a grasp or a release."""

    NONE = "none"
    GRASP = "grasp"
    RELEASE = "release"


class TaskState:
    """Grasp, liquid and subtask progress of one trial.

    The state is a one-row :data:`lfdassist.tasks.kernels.TASK_STATE` record
    (:attr:`state`), the trial's constants a :data:`~lfdassist.tasks.kernels.TASK_PARAMS`
    record (:attr:`params`); the methods run the task's kernels on them
    (:mod:`lfdassist.tasks.kernels`), and the attributes below read them.

    Parameters
    ----------
    layout : SceneLayout
    config : TaskConfig, optional
    """

    def __init__(self, layout: SceneLayout, config: TaskConfig | None = None) -> None:
        self.layout = layout
        self.config = config or TaskConfig()
        self.params = task_params(layout, self.config)
        self.state = task_state(self.params)

    @property
    def grasped(self) -> bool:
        """Whether the bottle is held."""
        return bool(self.state[0]["grasped"])

    @property
    def done(self) -> list[bool]:
        """Success of each subtask of the task, in order."""
        return [bool(d) for d in self.state[0]["done"][: len(self.config.task.subtasks)]]

    @property
    def liquid(self) -> LiquidState:
        """Where the liquid is now."""
        return LiquidState(*self.state[0]["liquid"].tolist())

    @property
    def stream(self) -> StreamLanding | None:
        """The stream of the last step, None if nothing poured."""
        s = self.state[0]
        code = int(s["stream"])
        if code == _kernels().NO_STREAM:
            return None
        return StreamLanding(s["mouth"].copy(), s["landing"].copy(), _kernels().TARGETS[code])

    @property
    def subtask(self) -> Subtask:
        """The current subtask (the last one once everything is done)."""
        return self.config.task.subtasks[int(self.state[0]["subtask"])]

    @property
    def success(self) -> bool:
        """Whether all subtasks are done."""
        return bool(self.state[0]["done"].all())

    @property
    def lost(self) -> bool:
        """Whether the task can no longer succeed: a failure of the current subtask holds.

        ``lost`` (the pouring task's pour): the bowl and the bottle together hold less
        than ``pour_target`` of the liquid (it went into the cup or on the table);
        ``spill``: more than the task's ``spill_limit`` went on the table.
        """
        return bool(_kernels().lost(self.state, self.params))

    def grasp_stop(self, ee: Pose, bottle_pose: Pose) -> float | None:
        """Opening, m, at which closing fingers meet the bottle, or None if they miss it."""
        stop = _kernels().grasp_stop(
            self.state, self.params, pose_array(ee), pose_array(bottle_pose)
        )
        return None if math.isnan(stop) else float(stop)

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
        event = _kernels().update_grasp(self.state, self.params, bool(blocked), float(opening))
        return _EVENTS[event]

    def advance(self, bottle_pose: Pose, dt: float) -> None:
        """Pour for ``dt`` s from the bottle at ``bottle_pose`` and update the subtasks."""
        _kernels().advance_task(self.state, self.params, pose_array(bottle_pose), float(dt))


_EVENTS = (GraspEvent.NONE, GraspEvent.GRASP, GraspEvent.RELEASE)
"""The :class:`GraspEvent` of each event code of :func:`lfdassist.tasks.kernels.update_grasp`."""


def task_params(layout: SceneLayout, config: TaskConfig) -> np.ndarray:
    """The ``TASK_PARAMS`` record of a trial (:mod:`lfdassist.tasks.kernels`).

    Returns
    -------
    numpy.ndarray, shape (1,), dtype TASK_PARAMS
    """
    params = condition_params(layout.bottle, config.tolerances)
    p = params[0]
    pour = config.pour
    p["threshold_full"], p["threshold_empty"] = pour.threshold_full, pour.threshold_empty
    p["saturation"], p["max_flow"] = pour.saturation, pour.max_flow
    p["exit_speed"], p["gravity"] = pour.exit_speed, GRAVITY
    p["pour_target"] = config.pour_target
    names, rows = container_rows({"cup": layout.cup, "bowl": layout.bowl})
    p["containers"] = rows
    p["targets"] = [_kernels().TARGETS.index(name) for name in names]
    subtasks = config.task.subtasks
    p["n_subtasks"] = len(subtasks)
    for i, sub in enumerate(subtasks):
        p["conditions"][i] = CONDITIONS.index(sub.success)
        p["failures"][i] = sum(1 << FAILURES.index(f) for f in sub.failures)
    p["spill_limit"] = config.task.spill_limit
    return params


def task_state(params: np.ndarray) -> np.ndarray:
    """The ``TASK_STATE`` of a trial's start: nothing held, all the liquid in the bottle.

    Returns
    -------
    numpy.ndarray, shape (1,), dtype TASK_STATE
    """
    kernels = _kernels()
    state = np.zeros(1, kernels.TASK_STATE)
    state[0]["liquid"][0] = params[0]["liquid"]
    state[0]["stream"] = kernels.NO_STREAM
    # a task of fewer subtasks than the record holds: the rest count as done
    state[0]["done"][params[0]["n_subtasks"] :] = 1
    return state
