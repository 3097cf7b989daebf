"""One closed-loop run of the task: operator, joystick, controller and world at 100 Hz.

The operator (a simulated user or the demonstrator) reads the world and deflects the
Kinova joystick; the step body (``loop._step``, through a :class:`~lfdassist.loop.Stepper`)
reads the joystick, runs the shared-control controller of the current subtask (always
through its own ``step``: the reference that the compiled trial loop, which runs the
registry's kernels for the controllers it has, is held to), turns the executed command
into a twist and logs the step; the twist and the finger command go to
the world. When the world moves on to the next subtask, the controller is reset with the
new candidates (and the skill of that subtask) and the operator is given its new plan.
The log's columns: :data:`lfdassist.loop.COLUMNS`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pandas as pd

from lfdassist.assist import Controller
from lfdassist.command import CommandScale
from lfdassist.joystick import JoystickMode
from lfdassist.loop._step import replan_due
from lfdassist.loop._stepper import Stepper, closure
from lfdassist.sim import DT, Observation, World
from lfdassist.spatial import Pose
from lfdassist.tasks import CONDITIONS, SceneLayout
from lfdassist.users import UserAction, UserTask, subtask_plan

__all__ = [
    "Episode",
    "Operator",
    "closure",
    "plan_subtask",
    "run_episode",
]


class Operator(Protocol):
    """A simulated user or the demonstrator."""

    def start(self, plan: UserTask | list[UserTask], pose: Pose, t: float) -> None:
        """Take up a subtask's plan."""
        ...

    def act(
        self, t: float, pose: Pose, gripper: float, mode: JoystickMode, dt: float
    ) -> UserAction:
        """Joystick reading for this step."""
        ...


@dataclass(frozen=True, eq=False)
class Episode:
    """A finished run.

    Attributes
    ----------
    log : pandas.DataFrame
        One row per control step.
    final : Observation
        The world after the last step.
    subtask_starts : list of float
        Start time of each subtask reached, s.
    outcome : {"success", "timeout", "liquid lost"}
        How the run ended: every subtask done; ``max_time`` reached; or too little
        liquid left in the bottle to reach the pour target (poured elsewhere), which
        ends the run at once since the task can no longer be completed.
    """

    log: pd.DataFrame
    final: Observation
    subtask_starts: list[float]
    outcome: str = "success"


def plan_subtask(
    obs: Observation,
    layout: SceneLayout,
    hand_in_bottle: Pose | None,
    goal_names: Mapping[str, str] | None = None,
) -> tuple[list[UserTask], Pose | None]:
    """The operator's plan for the subtask of ``obs``, and the grasp.

    Parameters
    ----------
    obs : Observation
        The world now.
    layout : SceneLayout
    hand_in_bottle : Pose or None
        The grasp (hand pose in the bottle frame) once known; taken from ``obs`` when the
        bottle is held and it is not known yet.
    goal_names : mapping, optional
        Goal the operator goes for per subtask; default the world's intended goal.

    Returns
    -------
    plan : list of UserTask
        The steps of the subtask; a reach with the fingers more than half closed opens
        them first.
    hand_in_bottle : Pose or None
    """
    if obs.grasped and hand_in_bottle is None:
        hand_in_bottle = obs.ee_pose.relative_to(obs.objects["bottle"])
    goal = (goal_names or {}).get(obs.subtask.name, obs.intended)
    spots = layout.spot_poses()
    target = spots.get(goal) or next(g.pose for g in obs.candidates if g.name == goal)
    plan = subtask_plan(obs.subtask, goal, target, obs.ee_pose, layout, hand_in_bottle)
    if not obs.grasped and obs.subtask.name == "reach" and closure(obs) > 0.5:
        plan.insert(0, UserTask(obs.ee_pose, "open", goal))
    return plan, hand_in_bottle


def run_episode(
    world: World,
    layout: SceneLayout,
    operator: Operator,
    controller_for: Callable[[str], Controller],
    max_time: float = 240.0,
    scale: CommandScale | None = None,
    replan_after: float = 1.5,
    goal_names: Mapping[str, str] | None = None,
) -> Episode:
    """Run the three subtasks until success or ``max_time``.

    Parameters
    ----------
    world : World
        A world already reset.
    layout : SceneLayout
        Its layout.
    operator : Operator
    controller_for : callable
        ``subtask name -> Controller`` for that subtask (called at each subtask start).
    max_time : float, optional
        Give up after this time, s.
    scale : CommandScale, optional
    replan_after : float, optional
        An operator that has done its plan while the world has not moved on (a missed
        grasp, say) starts the subtask again after this long, s.
    goal_names : mapping, optional
        Goal the operator goes for per subtask; default the world's intended goal.

    Returns
    -------
    Episode
    """
    # Each controller through its own ``step``: the reference the compiled trial loop,
    # which runs the registry's kernels, is held to.
    stepper = Stepper(scale, rows=int(max_time / DT) + 16, kernels=False)
    obs = world.step(np.zeros(6), 0.0)
    starts: list[float] = []
    hand_in_bottle: Pose | None = None
    subtask = -1
    try:
        while not obs.success and obs.t < max_time and not obs.lost:
            if obs.subtask.index != subtask:
                subtask = obs.subtask.index
                starts.append(obs.t)
                plan, hand_in_bottle = plan_subtask(obs, layout, hand_in_bottle, goal_names)
                operator.start(plan, obs.ee_pose, obs.t)
                stepper.begin(controller_for(obs.subtask.name), obs)
                stepper.loop[0]["idle"] = False
            action = operator.act(obs.t, obs.ee_pose, closure(obs), stepper.mode, DT)
            done, condition = action.state == "done", CONDITIONS.index(obs.subtask.success)
            if replan_due(stepper.loop, obs.t, done, condition, replan_after):
                # The operator starts the subtask again; the controller goes on.
                plan, hand_in_bottle = plan_subtask(obs, layout, hand_in_bottle, goal_names)
                operator.start(plan, obs.ee_pose, obs.t)
            twist = stepper(obs, action.axes, action.button, action.state)
            obs = world.step(twist.copy(), stepper.gripper_command)
        log = stepper.frame("episode")
    finally:
        stepper.buffers.give_back()
    outcome = "success" if obs.success else ("liquid lost" if obs.lost else "timeout")
    return Episode(log, obs, starts, outcome)
