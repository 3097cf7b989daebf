"""The interface of both simulation backends: one control step in, an observation out.

A world runs at 100 Hz (``DT = 0.01`` s), like the kinova-ros driver's Cartesian velocity
interface: every :meth:`World.step` takes one twist (m/s, rad/s, base frame, for the
end-effector origin) and one finger command, and returns what the controllers and the
study see. ``step(None)`` is a command that did not arrive: the arm stops (zero twist,
fingers hold).

The task (grasp, liquid, subtasks) lives in :class:`lfdassist.tasks.TaskState` and the
fingers in :class:`~lfdassist.sim.Gripper`; both backends run the same kernels of theirs
(:mod:`lfdassist.tasks.kernels`, :mod:`lfdassist.sim.kernels`) in the same order, and
differ only in how the arm and the bottle move. :class:`TaskWorld` holds what they share:
the reset, the observation and the candidate goals.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from lfdassist._validation import FLOAT64 as _F64
from lfdassist._validation import finite_array
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.sim._gripper import Gripper, _kernels
from lfdassist.spatial import Pose, pose_velocity
from lfdassist.tasks import (
    LiquidState,
    SceneLayout,
    StreamLanding,
    Subtask,
    TaskConfig,
    TaskState,
    candidate_goals,
    paper_layout,
    random_layout,
)

__all__ = ["DT", "Observation", "TaskWorld", "World", "pose_velocity", "validate_command"]

DT = 0.01
"""Control period of every world, s (100 Hz)."""


@dataclass(frozen=True, eq=False)
class Observation:
    """What a world shows after a step.

    Attributes
    ----------
    t : float
        Time since reset, s.
    ee_pose : Pose
        End-effector pose, base frame (origin between the finger pads, z = approach,
        x = finger closing direction).
    ee_velocity : numpy.ndarray, shape (6,)
        Achieved end-effector twist over the last step, m/s and rad/s, base frame.
    joints : numpy.ndarray or None, shape (6,)
        Arm joint angles, rad (Kinova's physical angles); None in the kinematic backend.
    gripper : float
        Opening between the finger pads, m.
    grasped : bool
        Whether the bottle is held.
    objects : dict of str to Pose
        ``bottle``, ``cup`` and ``bowl`` frames (base centre, z up).
    subtask : Subtask
        The current subtask (index, name, intended goal).
    candidates : tuple of Goal
        Candidate goals of the current subtask.
    intended : str
        Name of the goal the current subtask asks for.
    done : tuple of bool
        Success of each subtask, in order.
    liquid : LiquidState
        Liquid in the bottle, poured, in the bowl, in the cup and spilled, ml.
    stream : StreamLanding or None
        The stream of this step (mouth, landing point, target), None when not pouring.
    lost : bool
        Whether the task can no longer be completed: too little liquid is left for the
        bowl to reach the pour target (:attr:`lfdassist.tasks.TaskState.lost`).
    """

    t: float
    ee_pose: Pose
    ee_velocity: np.ndarray
    joints: np.ndarray | None
    gripper: float
    grasped: bool
    objects: dict[str, Pose]
    subtask: Subtask
    candidates: tuple[Goal, ...]
    intended: str
    done: tuple[bool, ...]
    liquid: LiquidState
    stream: StreamLanding | None
    lost: bool = False

    @property
    def success(self) -> bool:
        """Whether every subtask is done."""
        return all(self.done)

    @property
    def poured(self) -> float:
        """Liquid that has left the bottle, ml."""
        return self.liquid.poured

    @property
    def spilled(self) -> float:
        """Liquid on the table, ml."""
        return self.liquid.spilled

    @property
    def in_bowl(self) -> float:
        """Liquid in the bowl, ml."""
        return self.liquid.in_bowl


@runtime_checkable
class World(Protocol):
    """A simulated Mico at the table (either backend)."""

    @property
    def layout(self) -> SceneLayout:
        """The scene of the current trial."""
        ...

    def reset(self, layout: SceneLayout | None = None, seed: int | None = None) -> Observation:
        """Start a trial: the arm at home, the objects at ``layout``'s places.

        ``layout=None`` with ``seed=None`` keeps the current layout; ``layout=None`` with a
        seed draws :func:`lfdassist.tasks.random_layout` from it.
        """
        ...

    def step(self, twist: npt.ArrayLike | None, gripper: float = 0.0) -> Observation:
        """Advance one control period (``DT``).

        Parameters
        ----------
        twist : array-like, shape (6,), or None
            ``(vx, vy, vz, wx, wy, wz)``, m/s and rad/s, base frame; None = no command
            arrived: the arm stops.
        gripper : float
            Finger command in ``[-1, 1]``, positive closes.
        """
        ...


def validate_command(twist: npt.ArrayLike | None, gripper: float) -> tuple[np.ndarray, float]:
    """Check a step's command; a missing twist becomes a stop.

    Returns
    -------
    tuple of numpy.ndarray, shape (6,), and float

    Raises
    ------
    InvalidInputError
        If the twist is not 6 finite numbers or the gripper command is not finite or
        leaves ``[-1, 1]``.
    """
    if twist is None:
        return np.zeros(6), 0.0
    if (
        type(twist) is np.ndarray
        and twist.shape == (6,)
        and twist.dtype is _F64
        and math.isfinite(sum(twist.tolist()))
        and type(gripper) is float
        and abs(gripper) <= 1.0
    ):
        # The common case, checked cheaply (a sum is finite when every term is).
        return twist.copy(), gripper
    v = finite_array(twist, "twist", (6,))
    try:
        g = float(gripper)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"gripper command: expected a number, got {gripper!r}") from exc
    if not np.isfinite(g) or abs(g) > 1.0 + 1e-9:
        raise InvalidInputError(f"gripper command: expected a number in [-1, 1], got {gripper}")
    return v, float(np.clip(g, -1.0, 1.0))


class WorldArrays(NamedTuple):
    """A world's records and constants, as ``sim.kernels.kinematic_step`` takes them.

    What a compiled loop steps (``world.kernel_arrays()``): the world's ``KINEMATIC_STATE``
    record (time, poses) and ``KINEMATIC_PARAMS``, the gripper's record and constants, the
    task's ``TASK_STATE`` and ``TASK_PARAMS``.
    """

    world: np.ndarray
    world_params: np.ndarray
    gripper: np.ndarray
    gripper_params: np.ndarray
    task: np.ndarray
    task_params: np.ndarray


class TaskWorld(abc.ABC):
    """What both backends share: the task, the gripper, the reset and the observation.

    Parameters
    ----------
    layout : SceneLayout, optional
        Default: :func:`lfdassist.tasks.paper_layout`.
    config : TaskConfig, optional
    """

    def __init__(self, layout: SceneLayout | None = None, config: TaskConfig | None = None):
        self._layout = layout or paper_layout()
        self._config = config or TaskConfig()
        self._gripper = Gripper()
        self._task = TaskState(self._layout, self._config)
        # The time and the poses of the end effector and the bottle (and a held bottle in
        # the hand frame): the kinematic world's kernels step it, the MuJoCo world mirrors
        # its physics in it; the compiled study loop reads both from here.
        self.state = np.zeros(1, _kernels().KINEMATIC_STATE)
        self._last_ee: Pose | None = None
        self._candidates_cache: (
            tuple[SceneLayout, Subtask, tuple[Goal, ...], tuple[tuple[str, bytes, bytes], ...]]
            | None
        ) = None

    @property
    def layout(self) -> SceneLayout:
        """The scene of the current trial."""
        return self._layout

    @property
    def task(self) -> TaskState:
        """The task state of the current trial (grasp, liquid, subtasks)."""
        return self._task

    @property
    def gripper(self) -> Gripper:
        """The gripper of the current trial."""
        return self._gripper

    def reset(self, layout: SceneLayout | None = None, seed: int | None = None) -> Observation:
        """Start a trial (see :meth:`World.reset`)."""
        if layout is None and seed is not None:
            layout = random_layout(seed)
        if layout is not None:
            if not isinstance(layout, SceneLayout):
                raise InvalidInputError(f"layout: expected a SceneLayout, got {layout!r}")
            self._layout = layout
        self._gripper = Gripper()
        self._task = TaskState(self._layout, self._config)
        self.state[0]["t"] = 0.0
        self._reset_backend()
        self._last_ee = None
        return self._observe()

    @abc.abstractmethod
    def step(self, twist: npt.ArrayLike | None, gripper: float = 0.0) -> Observation:
        """Advance one control period (see :meth:`World.step`)."""

    def observe(self, previous: Pose | None = None) -> Observation:
        """The world now, without stepping it.

        Parameters
        ----------
        previous : Pose, optional
            The end effector's pose one control period ago: ``ee_velocity`` is the
            velocity from it (zeros without it).
        """
        ee = self._ee_pose()
        velocity = np.zeros(6) if previous is None else pose_velocity(previous, ee, DT)
        objects = self._object_poses()
        task = self._task
        subtask = task.subtask
        return Observation(
            t=float(self.state[0]["t"]),
            ee_pose=ee,
            ee_velocity=velocity,
            joints=self._joints(),
            gripper=self._gripper.opening,
            grasped=task.grasped,
            objects=objects,
            subtask=subtask,
            candidates=self._candidates(subtask, objects),
            intended=subtask.intended,
            done=tuple(task.done),
            liquid=task.liquid,
            stream=task.stream,
            lost=task.lost,
        )

    def _observe(self) -> Observation:
        """The observation after a step: the velocity from the pose at the last one."""
        obs = self.observe(self._last_ee)
        self._last_ee = obs.ee_pose
        return obs

    def _candidates(self, subtask: Subtask, objects: dict[str, Pose]) -> tuple[Goal, ...]:
        """:func:`~lfdassist.tasks.candidate_goals`, reused while its inputs stay the same.

        A subtask's goals are the goal frames of the objects they are named after (or the
        layout's spots), so the last result holds while the subtask, the layout and the
        poses of those objects stay the same (most of the time: they stand still).
        """
        cached = self._candidates_cache
        if cached is not None and cached[0] is self._layout and cached[1] == subtask:
            for name, position, quaternion in cached[3]:
                pose = objects[name]
                if pose.position.tobytes() != position or pose.quaternion.tobytes() != quaternion:
                    break
            else:
                return cached[2]
        goals = candidate_goals(subtask, objects, self._layout)
        used = tuple(
            (g.name, objects[g.name].position.tobytes(), objects[g.name].quaternion.tobytes())
            for g in goals
            if g.name in objects
        )
        self._candidates_cache = (self._layout, subtask, goals, used)
        return goals

    def _object_poses(self) -> dict[str, Pose]:
        return {
            "bottle": self._bottle_pose(),
            "cup": self._layout.cup.pose,
            "bowl": self._layout.bowl.pose,
        }

    @abc.abstractmethod
    def _reset_backend(self) -> None:
        """Put the arm at home and the objects at the layout's places."""

    @abc.abstractmethod
    def _ee_pose(self) -> Pose:
        """End-effector pose now."""

    @abc.abstractmethod
    def _bottle_pose(self) -> Pose:
        """Bottle frame now."""

    @abc.abstractmethod
    def _joints(self) -> np.ndarray | None:
        """Arm joint angles now, rad, or None."""
