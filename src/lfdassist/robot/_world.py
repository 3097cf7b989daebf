"""The real arm behind the world interface: a twist per 100 Hz step in, an observation out.

:class:`RobotWorld` is a :class:`lfdassist.sim.TaskWorld` whose arm is a real one behind
a :class:`~lfdassist.robot.RobotBackend`: every :meth:`RobotWorld.step` publishes one
twist through :func:`~lfdassist.robot.safe_twist` and returns the observation built from
the newest state the robot sent (the end-effector pose, the finger opening). Teleop, every
controller and the recording run on it unchanged.

The task (grasp, liquid, subtasks) is the simulated worlds' task model run on the measured
poses: the objects stand where the goals file or tf says; a closing finger command where
the hand fits the bottle grasps it (the fingers are sent to the bottle's diameter), and a
grasped bottle moves rigidly with the measured hand.

Safety (see ``docs/robot.md``): a twist or finger command that is not finite is replaced by
zero and logged, never published; a pose that would be ``state_stale`` s (200 ms) old
within :data:`STATE_LEAD` publishes zero and reports it (the arm never moves on a pose
older than the limit); :meth:`RobotWorld.close` publishes zero twists before it releases the
node.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from lfdassist.errors import InvalidInputError, LfdassistError
from lfdassist.goals import Goal
from lfdassist.robot._backend import RobotBackend, RobotState
from lfdassist.robot._safety import SafetyLimits, safe_twist
from lfdassist.sim import DT, Observation, TaskWorld
from lfdassist.sim.kernels import attach, gripper_step, kinematic_params, release
from lfdassist.spatial import Pose
from lfdassist.tasks import SceneLayout, TaskConfig, paper_layout
from lfdassist.tasks.kernels import (
    EVENT_GRASP,
    EVENT_RELEASE,
    advance_task,
    grasp_stop,
    task_params,
    update_grasp,
)

__all__ = [
    "OBJECTS",
    "STATE_LEAD",
    "TABLE_TOLERANCE",
    "RobotError",
    "RobotWorld",
    "goal_problem",
    "layout_from_goals",
]

LOG = logging.getLogger("lfdassist.robot")

OBJECTS = ("bottle", "cup", "bowl")
"""The task's objects, by the names of their goals (file) or tf frames."""

STATE_LEAD = 2 * DT
"""How long past a step the robot's pose must stay within ``SafetyLimits.state_stale``, s.

A step's twist holds until the next step, a period on, and in real time a step may wake
up a period late; so the first zero twist goes out between ``state_stale - STATE_LEAD``
and ``state_stale`` after the last pose arrived (as the teleop loop's ``STOP_LEAD`` does
for the input).
"""

_FINGER_PERIOD = 0.05
"""Shortest time between two finger goals, s."""
_FINGER_STEP = 0.0005
"""Smallest change of the finger goal worth sending, m."""


TABLE_TOLERANCE = 0.05
"""How far below the table top (z = 0 of the base frame) an object may stand, m."""


def goal_problem(name: str, pose: Pose, limits: SafetyLimits | None = None) -> str | None:
    """What is wrong with an object's place for the arm, or None when it is in reach.

    Parameters
    ----------
    name : str
        The goal's (or tf frame's) name, for the message.
    pose : Pose
        Where it stands, base frame, m.
    limits : SafetyLimits, optional
        Whose workspace box the object must stand in (``x``, ``y`` within the box, ``z``
        from :data:`TABLE_TOLERANCE` below the table top to the box's top); default
        :class:`SafetyLimits`'s.
    """
    box = limits or SafetyLimits()
    p = np.asarray(pose.position, dtype=float)
    if p.shape != (3,):
        return f"goal {name!r}: expected a 3-D position, got {p.size} values"
    lower = (box.lower[0], box.lower[1], -TABLE_TOLERANCE)
    upper = box.upper
    if not np.all(np.isfinite(p)) or np.any(p < lower) or np.any(p > upper):
        where = ", ".join(f"{v:.3g}" for v in p)
        return (
            f"goal {name!r} at ({where}) m is outside the workspace box x, y in "
            f"[{lower[0]:g}, {upper[0]:g}] x [{lower[1]:g}, {upper[1]:g}], z in "
            f"[{lower[2]:g}, {upper[2]:g}] (the table top is z = 0 of the base frame)"
        )
    return None


class RobotError(LfdassistError):
    """The robot does not answer (no state), or a request to it failed."""


def layout_from_goals(
    goals: Sequence[Goal] | dict[str, Pose], base: SceneLayout | None = None
) -> SceneLayout:
    """The scene with the objects where the goals (or tf frames) put them.

    Parameters
    ----------
    goals : sequence of Goal, or dict of str to Pose
        Must name ``bottle``, ``cup`` and ``bowl``; ``free_spot_1``, ``free_spot_2``, ...
        optionally (else ``base``'s). Only the x-y positions are used (the objects stand on
        the table, z = 0).
    base : SceneLayout, optional
        Sizes and free spots; default :func:`lfdassist.tasks.paper_layout`.

    Raises
    ------
    InvalidInputError
        If an object is missing, naming it and the names found, or stands outside the
        workspace box (:func:`goal_problem`).
    """
    base = base or paper_layout()
    poses = goals if isinstance(goals, dict) else {g.name: g.pose for g in goals}
    missing = [n for n in OBJECTS if n not in poses]
    if missing:
        raise InvalidInputError(
            f"goals: missing {', '.join(missing)} (found {', '.join(sorted(poses)) or 'none'}); "
            "the task needs bottle, cup and bowl"
        )
    for name, pose in poses.items():
        if name in OBJECTS or name.startswith("free_spot_"):
            problem = goal_problem(name, pose)
            if problem is not None:
                raise InvalidInputError(f"goals: {problem}")

    def xy(name: str) -> np.ndarray:
        return np.asarray(poses[name].position[:2], dtype=float)

    spots = []
    k = 1
    while f"free_spot_{k}" in poses:
        spots.append(xy(f"free_spot_{k}"))
        k += 1
    return replace(
        base,
        bottle=replace(base.bottle, xy=xy("bottle")),
        cup=replace(base.cup, xy=xy("cup")),
        bowl=replace(base.bowl, xy=xy("bowl")),
        free_spots=tuple(spots) if len(spots) >= 2 else base.free_spots,
    )


class RobotWorld(TaskWorld):
    """A real arm as a world (see the module docstring).

    Parameters
    ----------
    backend : RobotBackend
    layout : SceneLayout, optional
        Where the objects stand (:func:`layout_from_goals`); default
        :func:`lfdassist.tasks.paper_layout`.
    limits : SafetyLimits, optional
    tf_objects : bool, optional
        Read the objects' poses from tf frames named ``bottle``, ``cup``, ``bowl`` at the
        start of the trial and of each subtask (objects that tf does not know keep their
        place).
    home : bool, optional
        Send the arm home at each reset.
    wait : float, optional
        How long a reset waits for the first state, s.
    clock : callable, optional
        Time source, s (default :func:`time.monotonic`, the backends' clock).
    config : TaskConfig, optional
    on_publish : callable, optional
        Called with each published twist (for bags and measurements).
    cancel : threading.Event, optional
        Set by another thread to end a reset's wait for the first state at once (a
        :class:`RobotError` that says so), as a session's stop does while a trial is still
        connecting.
    """

    def __init__(
        self,
        backend: RobotBackend,
        layout: SceneLayout | None = None,
        limits: SafetyLimits | None = None,
        tf_objects: bool = False,
        home: bool = False,
        wait: float = 5.0,
        clock: Callable[[], float] | None = None,
        config: TaskConfig | None = None,
        on_publish: Callable[[np.ndarray], None] | None = None,
        cancel: threading.Event | None = None,
    ) -> None:
        super().__init__(layout, config)
        self.cancel = cancel
        self.backend = backend
        self.limits = limits or SafetyLimits()
        self.tf_objects = bool(tf_objects)
        self.home_at_reset = bool(home)
        self.wait = float(wait)
        self._clock = clock or time.monotonic
        self._on_publish = on_publish
        self.stale = False
        """Whether the last step found the robot's state stale (and stopped the arm)."""
        self.nonfinite = 0
        """How many commands were not finite (replaced by zero)."""
        self.published = 0
        """How many twists were published."""
        self.last_twist = np.zeros(6)
        """The last twist published, m/s and rad/s."""
        self._sent_opening: float | None = None
        self._sent_at = -math.inf
        self._last_target = math.nan
        self._subtask = 0
        self._closed = False

    # -- the world interface ------------------------------------------------------------------

    def _reset_backend(self) -> None:
        since = -math.inf
        if self.home_at_reset:
            self.backend.home(timeout=30.0)
            since = time.monotonic()
        if self.tf_objects:
            self._read_objects(moving=True)
        state = self._wait_for_state(since)
        assert state.pose is not None
        s = self.state[0]
        s["ee"] = state.pose.as_array()
        s["bottle"] = self._layout.bottle.pose.as_array()
        s["held"] = 0.0
        s["holding"] = False
        if state.opening is not None:
            self._gripper.state[0]["opening"] = state.opening
        self._subtask = 0
        self._sent_opening = None

    def _wait_for_state(self, since: float = -math.inf) -> RobotState:
        """The first state with a pose that arrived after ``since`` (monotonic s)."""
        deadline = time.monotonic() + self.wait
        cancel = self.cancel or threading.Event()  # never set: 10 ms sleeps
        while True:
            state = self.backend.state()
            if state.pose is not None and state.pose_time is not None and state.pose_time > since:
                return state
            if time.monotonic() > deadline:
                raise RobotError(
                    f"{self.backend.name}: no end-effector pose within {self.wait:g} s; "
                    "is the driver running and the ROS graph reachable?"
                )
            if cancel.wait(0.01):
                raise RobotError(f"{self.backend.name}: stopped while waiting for the pose")

    def step(self, twist: npt.ArrayLike | None, gripper: float = 0.0) -> Observation:
        """Publish one twist (made safe) and the fingers; observe the newest state.

        Parameters
        ----------
        twist : array-like, shape (6,), or None
            ``(vx, vy, vz, wx, wy, wz)``, m/s and rad/s, base frame; None publishes zero.
        gripper : float
            Finger command in ``[-1, 1]``, positive closes.

        Returns
        -------
        Observation
        """
        if self._closed:
            raise RobotError(f"{self.backend.name}: the robot world is closed")
        state = self.backend.state()
        now = self._clock()
        age = math.inf if state.pose_time is None else now - state.pose_time
        s = self.state[0]
        # This step's twist holds until the next step, which may wake up late: the pose
        # must stay within the limit for STATE_LEAD more.
        if state.pose is None or age + STATE_LEAD > self.limits.state_stale:
            if not self.stale:
                LOG.error(
                    "%s: no robot state for %.0f ms (limit %.0f ms, stopping %.0f ms "
                    "before it): the arm is stopped",
                    self.backend.name,
                    1000 * min(age, 1e9),
                    1000 * self.limits.state_stale,
                    1000 * STATE_LEAD,
                )
            self.stale = True
            self._publish(np.zeros(6))
            g = 0.0
        else:
            if self.stale:
                LOG.warning("%s: robot state is back", self.backend.name)
            self.stale = False
            s["ee"] = state.pose.as_array()
            # The pose read is about a period old: the twist published last is still
            # carrying the arm. The box's cut takes the position that twist leads to, or
            # the arm would pass a face by one step's motion (1.3 mm at 0.2 m/s).
            ahead = s["ee"][:3] + self.last_twist[:3] * DT
            v, bad = safe_twist(twist, ahead, self.limits, DT)
            if bad:
                self.nonfinite += 1
                LOG.error("%s: a twist that is not finite (%r) -> zero", self.backend.name, twist)
            self._publish(v)
            checked = _finger_command(gripper)
            g = 0.0 if checked is None else checked
            if checked is None:
                self.nonfinite += 1
                LOG.error(
                    "%s: a finger command that is not finite in [-1, 1] (%r) -> 0",
                    self.backend.name,
                    gripper,
                )
                g = 0.0
        self._step_fingers(g, now)
        self._carry()
        s["t"] += DT
        advance_task(self._task.state, self._task.params, s["bottle"], DT)
        obs = self._observe()
        if obs.subtask.index != self._subtask:
            self._subtask = obs.subtask.index
            if self.tf_objects:
                self._read_objects(moving=False)
                obs = self.observe(obs.ee_pose)
        if state.opening is not None:
            obs = replace(obs, gripper=float(state.opening))
        return obs

    # -- the parts of a step -----------------------------------------------------------------

    def _publish(self, twist: np.ndarray) -> None:
        self.backend.publish(twist)
        self.last_twist = twist
        self.published += 1
        if self._on_publish is not None:
            self._on_publish(twist)

    def _step_fingers(self, command: float, now: float) -> None:
        """The gripper model's target under ``command``; a new finger goal when it moved."""
        k, s = self._task, self.state[0]
        stop = grasp_stop(k.state, k.params, s["ee"], s["bottle"])
        blocked = gripper_step(self._gripper.state, self._gripper.params, command, DT, stop)
        event = update_grasp(k.state, k.params, blocked, float(self._gripper.state[0]["opening"]))
        if event == EVENT_GRASP:
            attach(self.state)
        elif event == EVENT_RELEASE:
            release(self.state, kinematic_params(self._layout))
        target = float(self._gripper.state[0]["opening"])
        settled = target == self._last_target  # the model's fingers stopped: send where
        self._last_target = target
        sent = self._sent_opening
        if (
            (sent is None and command != 0.0)
            or (sent is not None and settled and abs(target - sent) > 1e-6)
            or (
                sent is not None
                and abs(target - sent) >= _FINGER_STEP
                and now - self._sent_at >= _FINGER_PERIOD
            )
        ):
            self.backend.set_fingers(target)
            self._sent_opening = target
            self._sent_at = now

    def _carry(self) -> None:
        """A held bottle keeps its pose in the hand frame."""
        s = self.state[0]
        if s["holding"]:
            hand = Pose.from_array(s["ee"])
            held = Pose.from_array(s["held"])
            s["bottle"] = hand.compose(held).as_array()

    def _read_objects(self, moving: bool) -> None:
        """Move the objects to where tf has them (the held bottle stays in the hand)."""
        names = [n for n in OBJECTS if moving or not (n == "bottle" and self._task.grasped)]
        found = self.backend.object_poses(names)
        for name, pose in list(found.items()):
            problem = goal_problem(name, pose)
            if problem is not None:  # a tf frame out of reach: the object keeps its place
                LOG.warning("tf: %s; ignored", problem)
                del found[name]
        if not found:
            return
        poses = {
            "bottle": self._layout.bottle.pose,
            "cup": self._layout.cup.pose,
            "bowl": self._layout.bowl.pose,
            **found,
        }
        layout = layout_from_goals(poses, self._layout)
        self._layout = layout
        self._task.layout = layout
        self._task.params[0] = task_params(layout, self._task.config)[0]
        if "bottle" in found and not self.state[0]["holding"]:
            self.state[0]["bottle"] = layout.bottle.pose.as_array()
        self._candidates_cache = None

    # -- TaskWorld's poses --------------------------------------------------------------------

    def _ee_pose(self) -> Pose:
        return Pose.from_array(self.state[0]["ee"])

    def _bottle_pose(self) -> Pose:
        return Pose.from_array(self.state[0]["bottle"])

    def _joints(self) -> np.ndarray | None:
        return None

    def stop(self, repeats: int = 5) -> None:
        """Publish zero twists ``repeats`` times, one control period apart."""
        for k in range(repeats):
            self._publish(np.zeros(6))
            if k + 1 < repeats:
                time.sleep(DT)

    def close(self) -> None:
        """Stop the arm (zero twists) and release the backend; safe to call twice."""
        if self._closed:
            return
        self._closed = True
        try:
            self.stop()
        finally:
            self.backend.close()


def _finger_command(gripper: float) -> float | None:
    """``gripper`` as a float in ``[-1, 1]``, or None if it is not one."""
    try:
        g = float(gripper)
    except (TypeError, ValueError):
        return None
    if not math.isfinite(g) or abs(g) > 1.0 + 1e-9:
        return None
    return min(max(g, -1.0), 1.0)
