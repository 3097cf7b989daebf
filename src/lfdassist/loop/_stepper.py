"""The step body for loops driven from Python: :func:`run_episode` and teleoperation.

A :class:`Stepper` holds what the step body (``loop._step.step_body``) works on: the
joystick's record, the current controller (a :class:`~lfdassist.loop._registry.ControllerSlot`),
the working arrays and the log buffers. Its driver gives it, per step, the world before
the step and the operator's reading of the handle, and sends the twist it returns to the
world; it answers the step body's events (a restart of the controller's movements, the
step of a controller in Python) itself.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import Literal

import numpy as np
import numpy.typing as npt
import pandas as pd

from lfdassist.assist import Controller, ControlOutput
from lfdassist.command import CommandScale
from lfdassist.errors import InvalidInputError
from lfdassist.joystick import JoystickMode, JoystickOutput, KinovaJoystick, check_axes
from lfdassist.loop import _log
from lfdassist.loop import _step as body
from lfdassist.loop._registry import ControllerSlot
from lfdassist.sim import DT, Observation, gripper_opening
from lfdassist.spatial import Pose

__all__ = ["LogBuffers", "Stepper"]

_OPEN = gripper_opening(0.0)

_POOL = threading.local()
"""Per thread, the log buffers of the last finished run (``_POOL.free``)."""


class LogBuffers:
    """The log's float and integer buffers, grown as rows are written.

    Reuses the last finished run's buffers in this thread (their pages stay mapped: new
    ones cost a page fault per 4 KiB written) until :meth:`give_back`; runs at the same
    time, in other threads or inside one another, never share them.
    """

    def __init__(self, rows: int) -> None:
        free = getattr(_POOL, "free", None)
        if free is not None and free[0].shape[0] >= rows:
            _POOL.free = None
            self.LF, self.LI = free
        else:
            self.LF = np.empty((rows, _log.N_LOG))
            self.LI = np.empty((rows, _log.N_LOG_INT), dtype=np.int64)

    def ensure(self, rows: int) -> None:
        """Room for ``rows`` rows (doubling), the rows written kept."""
        if rows <= self.LF.shape[0]:
            return
        size = max(rows, 2 * self.LF.shape[0])
        LF = np.empty((size, _log.N_LOG))
        LI = np.empty((size, _log.N_LOG_INT), dtype=np.int64)
        LF[: self.LF.shape[0]] = self.LF
        LI[: self.LI.shape[0]] = self.LI
        self.LF, self.LI = LF, LI

    def give_back(self) -> None:
        """Leave the buffers to the next run in this thread (the larger are kept)."""
        free = getattr(_POOL, "free", None)
        if free is None or free[0].shape[0] < self.LF.shape[0]:
            _POOL.free = (self.LF, self.LI)


def closure(obs: Observation) -> float:
    """Finger closure as the operator perceives it: 1 holding the bottle, 0 fully open."""
    return float(body.finger_closure(bool(obs.grasped), float(obs.gripper), _OPEN))


class Stepper:
    """The step body of a loop driven from Python, with its state and log.

    Parameters
    ----------
    scale : CommandScale, optional
    rows : int, optional
        Log rows to make room for at first (more are added as needed).
    kernels : bool, optional
        Run the controllers that the registry (``loop._registry.REGISTRY``) runs by
        their kernels (default); False runs every controller through its own ``step``.
    """

    def __init__(
        self, scale: CommandScale | None = None, rows: int = 1024, kernels: bool = True
    ) -> None:
        self._kernels: Literal["use", "never"] = "use" if kernels else "never"
        scale = scale or CommandScale()
        self.scale = scale
        self.joystick = KinovaJoystick()
        self._joystick = self.joystick.kernel_arrays()
        self.loop = np.zeros(1, body.LOOP_STATE)
        self.loop[0]["subtask"] = -1
        self.constants = np.zeros(1, body.LOOP_CONSTANTS)
        c = self.constants[0]
        c["dt"], c["linear"], c["angular"] = DT, scale.linear, scale.angular
        self.step = np.zeros(1, _log.STEP)
        self.slot = ControllerSlot()
        self.arrays = body.step_arrays(1)
        self.buffers = LogBuffers(rows)
        self.subtasks: dict[int, _log.Subtask] = {}
        self.actions: list[str] = []

    @property
    def mode(self) -> JoystickMode:
        """The joystick's active mode."""
        return self.joystick.mode

    @property
    def rows(self) -> int:
        """Log rows written."""
        return int(self.loop[0]["rows"])

    def begin(self, controller: Controller, obs: Observation) -> None:
        """A new subtask: ``controller`` reset with its candidates, at the pose of ``obs``."""
        self.slot.take(controller, obs.candidates, obs.ee_pose, self._kernels)
        self.constants[0]["kind"] = self.slot.kind
        self.arrays = body.step_arrays(len(obs.candidates))
        self.subtasks[obs.subtask.index] = _log.Subtask.of(obs)

    def __call__(
        self,
        obs: Observation,
        axes: npt.ArrayLike,
        button: bool,
        action: str,
        stopped: bool = False,
        trial: int = 0,
        target: Pose | None = None,
    ) -> np.ndarray:
        """One step from the world ``obs`` and the handle's reading: the twist to execute.

        Parameters
        ----------
        obs : Observation
            The world before the step.
        axes : array-like, shape (3,)
            The handle's axes, each in ``[-1, 1]`` (ignored when ``stopped``).
        button : bool
            Whether the mode button is held.
        action : str
            The operator's action (the log's ``state``).
        stopped : bool, optional
            The safety rule stops the arm: no reading, no controller step, a zero twist.
        trial : int, optional
            The trial number (the teleoperation log's).
        target : Pose, optional
            The intended goal's frame (the teleoperation log's; NaN if None).

        Returns
        -------
        numpy.ndarray, shape (6,)
            The twist, m/s and rad/s (the step's working array: copy it to keep it).

        Raises
        ------
        InvalidInputError
            If the axes are not three finite numbers in ``[-1, 1]``, or the controller's
            step fails.
        """
        if self.slot.controller is None:
            raise InvalidInputError("step: call begin(controller, obs) first")
        s = self.step[0]
        pose = obs.ee_pose
        s["t"] = obs.t
        s["ee"][:3] = pose.position
        s["ee"][3:] = pose.quaternion
        s["closure"] = closure(obs)
        s["in_bowl"] = obs.in_bowl
        s["spilled"] = obs.spilled
        s["subtask"] = obs.subtask.index
        if action not in self.actions:
            self.actions.append(action)
        s["action"] = self.actions.index(action)
        s["trial"] = trial
        s["target"][:3] = np.nan if target is None else target.position
        s["target"][3:] = np.nan if target is None else target.quaternion
        s["stopped"] = stopped
        if not stopped:
            s["axes"] = check_axes(axes)
            s["button"] = bool(button)
        self.buffers.ensure(self.rows + 1)
        X, loop = self.arrays, self.loop
        while True:
            event = body.step_body(
                loop, self.constants, self.step, self._joystick, self.slot.bundles, X,
                self.buffers.LF, self.buffers.LI,
            )  # fmt: skip
            if event == body.EV_STEP:
                return X.twist
            if event == body.EV_RESTART:
                self.slot.restart(pose)
            elif event == body.EV_CONTROL:
                operated = bool(self._joystick[0]["operated"])
                self.slot.python_step(pose, X.u, operated, DT, X.top_a, X.executed, X.shown, loop)
            else:
                raise InvalidInputError(body.MESSAGES.get(int(loop[0]["error"]), "step failed"))

    @property
    def gripper_command(self) -> float:
        """The finger command of the last step's reading, in ``[-1, 1]``."""
        return float(self._joystick[0]["gripper"])

    def reading(self) -> JoystickOutput:
        """The joystick's reading of the last step (copies)."""
        j = self._joystick[0]
        return JoystickOutput(
            self.arrays.u.copy(), float(j["gripper"]), self.joystick.mode, bool(j["switched"]),
            bool(j["operated"]),
        )  # fmt: skip

    def output(self) -> ControlOutput:
        """The controller's output of the last step (copies)."""
        X = self.arrays
        return self.slot.output(X.top_a, X.executed, X.shown, self.loop)

    def frame(
        self,
        record: Literal["episode", "teleop"] = "episode",
        action_names: Sequence[str] | None = None,
        extra: Sequence[str] = (),
    ) -> pd.DataFrame:
        """The log so far (the columns of ``record``, then those of ``extra``)."""
        rows = self.rows
        return _log.log_frame(
            self.buffers.LF[:rows], self.buffers.LI[:rows], self.subtasks, record,
            self.actions if action_names is None else action_names, extra,
        )  # fmt: skip
