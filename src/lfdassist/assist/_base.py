"""The interface that every assistance controller implements.

A controller is reset with the candidate goals of the current subtask and the robot's
pose, then called once per control step with the robot's pose, the user's command and the
period. The DMP method, the hindsight-optimization baseline and direct control all follow
it, so the study can swap them by name.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from lfdassist.goals import Goal
from lfdassist.spatial import Pose

__all__ = ["ControlOutput", "Controller", "notice_input", "owned_output"]


@dataclass(frozen=True, eq=False)
class ControlOutput:
    """What a controller did in one control step.

    Attributes
    ----------
    executed : numpy.ndarray, shape (m,)
        Command sent to the robot, command space (each axis in ``[-1, 1]``).
    assistive : numpy.ndarray, shape (m,)
        The assistive command ``u_a`` of the predicted goal, command space (zeros for
        direct control).
    belief : numpy.ndarray, shape (n_goals,)
        Probability of each candidate goal, sums to 1.
    alpha : float
        Blending factor in ``[0, 1]`` (0 = the user's command alone).
    goal : int
        Index of the predicted goal (the top belief) among the candidates.
    goal_name : str
        Name of the predicted goal.
    """

    executed: np.ndarray
    assistive: np.ndarray
    belief: np.ndarray
    alpha: float
    goal: int
    goal_name: str


def owned_output(
    executed: np.ndarray,
    assistive: np.ndarray,
    belief: np.ndarray,
    alpha: float,
    goal: int,
    goal_name: str,
) -> ControlOutput:
    """A :class:`ControlOutput` of arrays that the caller has just made for it, built fast.

    The same object as ``ControlOutput(...)`` with these fields, without the frozen
    dataclass's ``__init__`` (which sets each field through ``object.__setattr__``: a
    third of a microsecond a field); for a controller's step. The arrays become the
    output's: the caller must hold no other reference to them (so that nobody who reads
    the output can change the controller's state through it, nor the controller the
    output). Parameters and shapes as the class's attributes.
    """
    out = _new(ControlOutput)
    fields = out.__dict__
    fields["executed"] = executed
    fields["assistive"] = assistive
    fields["belief"] = belief
    fields["alpha"] = alpha
    fields["goal"] = goal
    fields["goal_name"] = goal_name
    return out


_new = object.__new__


@runtime_checkable
class Controller(Protocol):
    """A shared-control policy: user command in, robot command out.

    A controller may also have a ``notice_input()`` method, which the episode and teleop
    loops call when the user operates the joystick without a translation or rotation
    command (a press of the mode button, a finger command); the DMP controller uses it so
    that a mode switch or a grasp does not count as a pause.
    """

    def reset(self, goals: Sequence[Goal], pose: Pose) -> None:
        """Start a subtask with candidate ``goals`` from the robot's current ``pose``."""
        ...

    def step(self, pose: Pose, command: np.ndarray, dt: float) -> ControlOutput:
        """Run one control step.

        Parameters
        ----------
        pose : Pose
            The robot's current end-effector pose.
        command : numpy.ndarray, shape (m,)
            The user's command in command space: 6 axes ``(vx, vy, vz, wx, wy, wz)`` for
            poses with orientation, else one per position dimension.
        dt : float
            Control period, s.

        Returns
        -------
        ControlOutput
        """
        ...


def notice_input(controller: Controller) -> None:
    """Tell ``controller`` that the user operated the joystick, if it wants to know.

    The loops call it on a reading whose ``operated`` is set (a button press, a finger
    command).

    Calls its ``notice_input()`` method where it has one (see :class:`Controller`).
    """
    notice = getattr(controller, "notice_input", None)
    if notice is not None:
        notice()
