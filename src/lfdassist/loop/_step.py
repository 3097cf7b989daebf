"""The step body of the closed loop: the one implementation that every driver runs.

Per control step, from what the driver gives it (a :data:`~lfdassist.loop._log.STEP`
record: the world before the step, the operator's reading of the handle), :func:`step_body`

1. reads the Kinova joystick (``joystick.kernels.read_joystick``): the user's command in
   command space, or a mode switch;
2. lets the current controller act on that reading (``_registry.before_control``: the
   DMP controller's notice of an operation and its phase clock); when a pause has ended
   its movements it returns :data:`EV_RESTART`, the driver restarts them
   (``ControllerSlot.restart``) and calls again;
3. runs the controller's step (``_registry.control``), or, for a controller in Python,
   returns :data:`EV_CONTROL`, the driver calls ``controller.step``
   (``ControllerSlot.python_step``) and calls again;
4. refuses an executed command that is not finite (``EV_ERROR``: no twist, no row; NaN
   never reaches an arm, whichever driver and world), and turns it into a twist
   (``CommandScale.to_twist``: m/s and rad/s at full deflection);
5. writes the step's log row (``_log.write_row``).

A step in which the driver's safety rule stops the arm (``step["stopped"]``) reads no
joystick and runs no controller: its row has a zero command, no predicted goal and no
belief, and its twist is zero. The drivers: the compiled trial loop (``loop._trial``),
:func:`lfdassist.loop.run_episode` and the teleoperation loop, through
:class:`lfdassist.loop.Stepper`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from lfdassist._compile import kernel
from lfdassist.joystick.kernels import read_joystick
from lfdassist.loop._log import write_row
from lfdassist.loop._registry import ERR_BELIEF, PYTHON, Bundles, before_control, control
from lfdassist.tasks.kernels import COND_POURED_INTO

__all__ = [
    "EV_CONTROL",
    "EV_ERROR",
    "EV_RESTART",
    "EV_STEP",
    "LOOP_CONSTANTS",
    "LOOP_STATE",
    "MESSAGES",
    "StepArrays",
    "finger_closure",
    "replan_due",
    "step_body",
]

EV_STEP = 0
"""The step is done: the twist is in ``X.twist``, the row written."""
EV_RESTART = 1
"""Restart the controller's movements at the pose now, then call again."""
EV_CONTROL = 2
"""Run the Python controller's step (``ControllerSlot.python_step``), then call again."""
EV_ERROR = 3
"""``loop["error"]`` says what went wrong."""

ERR_ROWS = 4
"""No room left in the log buffers."""

ERR_COMMAND = 7
"""The controller's executed command was not finite."""

MESSAGES = {
    ERR_COMMAND: "executed command: not finite (the controller's output); the arm was not moved",
    ERR_ROWS: "step log: no room left (more steps than the run allows)",
    ERR_BELIEF: "log-belief: contains NaN or Inf; expected finite numbers",
}
"""What each of the step body's error codes (``loop["error"]``) means."""

LOOP_STATE = np.dtype(
    [
        ("stage", np.int64),
        ("body", np.int64),
        ("rows", np.int64),
        ("subtask", np.int64),
        ("idle", np.bool_),
        ("idle_since", np.float64),
        ("top", np.int64),
        ("alpha", np.float64),
        ("error", np.int64),
        ("last_ee", np.float64, (7,)),
        ("command", np.float64),
        ("restarted", np.bool_),
    ]
)
"""The loop's own state: where the trial loop goes on (``stage``) and where the step body
does (``body``), the log rows written, the subtask the controller was reset for, since
when the operator has been done (``idle``, ``idle_since``, s), the predicted goal and
alpha of the step, an error code, the end effector before the last world step (for the
observed velocity), the finger command of a world step that Python does, and whether the
controller's movements restarted on this step."""

LOOP_CONSTANTS = np.dtype(
    [
        ("dt", np.float64),
        ("max_time", np.float64),
        ("replan_after", np.float64),
        ("open", np.float64),
        ("linear", np.float64),
        ("angular", np.float64),
        ("kind", np.int64),
        ("external", np.bool_),
        ("world_step", np.int64),
    ]
)
"""The control period, the time limit and the replan delay (s); the opening of the open
hand (m); the command scale (m/s, rad/s at full deflection); the controller's registry
code (``_registry``); whether Python steps the world (the MuJoCo world) instead of the
kinematic world's kernel, and then the C address of the function that does it."""


class StepArrays(NamedTuple):
    """The step body's working arrays (the driver's, read after the step)."""

    axes: np.ndarray
    """(3,) the handle's reading."""
    u: np.ndarray
    """(6,) the user's command, command space."""
    top_a: np.ndarray
    """(6,) the predicted goal's assistive command."""
    executed: np.ndarray
    """(6,) the executed command."""
    twist: np.ndarray
    """(6,) the executed command as a twist, m/s and rad/s."""
    shown: np.ndarray
    """(n,) the belief over the candidates."""
    pose: np.ndarray
    """(7,) the pose the operator saw (the trial loop's)."""


@kernel
def finger_closure(grasped: bool, opening: float, open_hand: float) -> float:
    """Finger closure as the operator perceives it: 1 holding the bottle, 0 fully open.

    Without the bottle, from the fingers' ``opening`` (m) against the open hand's (m).
    """
    return 1.0 if grasped else min(max(1.0 - opening / open_hand, 0.0), 1.0)


@kernel
def replan_due(loop: np.ndarray, t: float, done: bool, condition: int, replan_after: float) -> bool:
    """Whether an operator done with its plan (``done``) should plan the subtask again.

    After ``replan_after`` s of being done while the subtask goes on, never in a pour (a
    subtask whose success ``condition``, a code of :data:`lfdassist.tasks.CONDITIONS`, is
    ``poured_into``: the stream goes on after the hand is in place); keeps
    ``loop["idle"]`` and ``loop["idle_since"]`` (s).
    """
    pour = condition == COND_POURED_INTO
    s = loop[0]
    if not done:
        s["idle"] = False
        return False
    if not s["idle"]:
        s["idle"] = True
        s["idle_since"] = t
    if t - s["idle_since"] > replan_after and not pour:
        s["idle"] = False
        return True
    return False


def step_arrays(n: int) -> StepArrays:
    """Fresh :class:`StepArrays` for ``n`` candidates."""
    axes, u, top_a, executed, twist = (np.zeros(m) for m in (3, 6, 6, 6, 6))
    return StepArrays(axes, u, top_a, executed, twist, np.zeros(n), np.zeros(7))


@kernel
def step_body(
    loop: np.ndarray, c: np.ndarray, step: np.ndarray, joystick: np.ndarray, B: Bundles,
    X: StepArrays, LF: np.ndarray, LI: np.ndarray,
) -> int:  # fmt: skip
    """One control step (or the rest of one, after an ``EV_RESTART`` or ``EV_CONTROL``).

    ``loop`` and ``c`` are ``LOOP_STATE`` and ``LOOP_CONSTANTS`` records, ``step`` the
    step's ``_log.STEP`` record, ``joystick`` a ``JOYSTICK_STATE`` record, ``B`` the
    controllers' bundles, ``X`` the working arrays, ``LF`` and ``LI`` the log buffers.

    Returns
    -------
    int
        ``EV_STEP``, ``EV_RESTART``, ``EV_CONTROL`` or ``EV_ERROR``.
    """
    s, k = loop[0], c[0]
    st = step[0]
    kind = k["kind"]
    stopped = st["stopped"]
    if s["body"] == 0:
        if stopped:
            j0 = joystick[0]
            j0["switched"] = False
            j0["gripper"] = 0.0
            for j in range(3):
                X.axes[j] = 0.0
            for j in range(6):
                X.u[j] = 0.0
                X.top_a[j] = 0.0
                X.executed[j] = 0.0
            for g in range(X.shown.size):
                X.shown[g] = np.nan
            s["top"] = -1
            s["alpha"] = 0.0
        else:
            for j in range(3):
                X.axes[j] = st["axes"][j]
            read_joystick(joystick, X.axes, st["button"], X.u)
            if before_control(kind, B, joystick[0]["operated"], X.u, k["dt"]):
                s["body"] = 1
                s["restarted"] = True
                return EV_RESTART
            if kind == PYTHON:
                s["body"] = 2
                return EV_CONTROL
        s["body"] = 1
    if s["body"] == 1 and not stopped and kind != PYTHON:
        s["alpha"] = control(kind, B, st["ee"], X.u, k["dt"], X.top_a, X.executed, X.shown, loop)
        if s["error"]:
            return EV_ERROR
    # NaN never reaches an arm: a non-finite command ends the step before its twist exists.
    square = 0.0
    for j in range(6):
        square += X.executed[j] * X.executed[j]
    if not math.isfinite(square):
        s["error"] = ERR_COMMAND
        return EV_ERROR
    row = s["rows"]
    if row >= LF.shape[0]:
        s["error"] = ERR_ROWS
        return EV_ERROR
    write_row(
        LF, LI, row, step, joystick, X.axes, X.u, X.top_a, X.executed, X.shown, s["alpha"],
        s["top"], s["restarted"], k["linear"], k["angular"],
    )  # fmt: skip
    for j in range(6):  # CommandScale.to_twist of the executed command
        X.twist[j] = X.executed[j] * (k["linear"] if j < 3 else k["angular"])
    s["restarted"] = False
    s["rows"] = row + 1
    s["body"] = 0
    return EV_STEP
