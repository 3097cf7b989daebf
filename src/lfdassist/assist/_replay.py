"""Offline prediction: a controller run over a recorded log."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from lfdassist.assist._base import Controller
from lfdassist.command import CommandScale
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.io import Trajectory

__all__ = ["replay"]


def replay(
    log: Trajectory, goals: Sequence[Goal], controller: Controller, scale: CommandScale
) -> pd.DataFrame:
    """Run ``controller`` over a recorded log and return what it predicted at each step.

    The controller is reset with ``goals`` at the log's first pose, then stepped once per
    row with the row's pose and the user's command (the recorded user twist in command
    space). The robot does not move: the poses are the recorded ones, whatever the
    controller executes, so this measures prediction, not assistance.

    Parameters
    ----------
    log : Trajectory
        The recording: times ``t`` (s, increasing), poses and the user's
        twist (``twist``: ``vx, vy, vz`` in m/s, and ``wx, wy, wz`` in rad/s for poses
        with orientation).
    goals : sequence of Goal
        The candidate goals.
    controller : Controller
        Any controller (:func:`lfdassist.assist.make_controller`).
    scale : CommandScale
        Twist at full deflection, to turn the twist into command-space axes in ``[-1, 1]``.

    Returns
    -------
    pandas.DataFrame
        One row per log row: ``t`` (s), ``p_<name>`` per goal (the belief, rows sum to 1),
        ``alpha`` (the blending factor in ``[0, 1]``) and ``goal`` (the top goal's name).
        The period of row ``i`` is ``t[i] - t[i - 1]``; the first row's is that of the
        second.

    Raises
    ------
    InvalidInputError
        If the log has no user twist, or a row's command leaves
        full deflection or does not fit the controller; the message names the row
        (1-based).
    """
    if log.twist is None:
        raise InvalidInputError(
            "missing user twist columns; expected vx, vy, vz (and wx, wy, wz with "
            "quaternion columns)"
        )
    commands = scale.to_command(log.twist)
    periods = np.diff(log.t, prepend=log.t[0] - (log.t[1] - log.t[0]))
    try:
        controller.reset(goals, log.pose(0))
    except InvalidInputError as exc:
        raise InvalidInputError(f"row 1: {exc}") from exc
    beliefs = np.empty((len(log), len(goals)))
    alphas = np.empty(len(log))
    top: list[str] = []
    for i in range(len(log)):
        try:
            output = controller.step(log.pose(i), commands[i], float(periods[i]))
        except InvalidInputError as exc:
            raise InvalidInputError(f"row {i + 1}: {exc}") from exc
        beliefs[i] = output.belief
        alphas[i] = output.alpha
        top.append(output.goal_name)
    table = pd.DataFrame({"t": log.t})
    for j, g in enumerate(goals):
        table[f"p_{g.name}"] = beliefs[:, j]
    table["alpha"] = alphas
    table["goal"] = top
    return table
