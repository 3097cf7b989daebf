"""A simulated joystick user driving in closed loop on what the robot actually does.

The user holds an intended target per subtask and looks at the robot's pose as it was a
reaction time ago. Each control step it decides which joystick mode it needs (translation
while the position is off, rotation while the orientation is off, the gripper mode for
the final grasp or release), switches modes with the button when needed (a switch costs a
dwell time with the handle released), and deflects the three axes of the active mode:
towards the next point of its own path (straight, or lifting like the demonstrations),
slowing down near the target, with coloured direction and magnitude noise, and with
spontaneous pauses. When the robot turns the wrist by itself (assistance), the user keeps
translating for a while instead of switching to rotation, so good assistance saves mode
switches.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.joystick import JoystickMode
from lfdassist.spatial import Pose
from lfdassist.users._arrays import UserArrays
from lfdassist.users._params import UserParams
from lfdassist.users._task import UserTask

__all__ = ["SimulatedUser", "UserAction"]


@dataclass(frozen=True, eq=False)
class UserAction:
    """One joystick reading.

    Attributes
    ----------
    axes : numpy.ndarray, shape (3,)
        Left-right, front-back and twist deflection, each in ``[-1, 1]``.
    button : bool
        Whether the mode button is pressed.
    state : str
        What the user is doing: ``moving``, ``switching``, ``pausing``, ``gripping`` or
        ``done``.
    """

    axes: np.ndarray
    button: bool
    state: str


def _kernels() -> ModuleType:
    """The user's kernels (importing them loads numba, so on first use)."""
    from lfdassist.users import _kernels as kernels

    return kernels


class SimulatedUser:
    """A joystick user with an individual style.

    Its state is a record of ``lfdassist.users.kernels.USER_STATE``, advanced by the
    compiled kernels ``user_start`` and ``user_act`` of that module.

    Parameters
    ----------
    params : UserParams
    seed : int, optional
        Seed of the user's noise, pauses and decisions.
    """

    def __init__(self, params: UserParams, seed: int = 0) -> None:
        k = _kernels()
        self.params = params
        self._rng = np.random.default_rng(seed)
        self._state = k.new_user_state(params, self._rng)
        # For the study's period of 10 ms; act builds them again for another.
        self._constants = k.user_params(params, 0.01)
        self._plan: list[UserTask] = []
        self._plan_f = np.zeros((0, k.PLAN_COLUMNS))
        self._plan_i = np.zeros((0, 3), dtype=np.int64)
        self._path = np.zeros((3, k.PATH_POINTS))
        self._segments = np.zeros(k.PATH_POINTS - 1)
        self._blocks = np.zeros((k.PATH_BLOCKS, 4))
        # 0.64 s of poses at 10 ms; act doubles the ring buffer when it is full.
        self._seen_t = np.zeros(64)
        self._seen_p = np.zeros((64, 7))
        self._pose = np.zeros(7)

    @property
    def task(self) -> UserTask | None:
        """The current intention."""
        step = int(self._state[0]["task"])
        return None if step < 0 else self._plan[step]

    def start(self, plan: UserTask | Sequence[UserTask], pose: Pose, t: float) -> None:
        """Take up a new subtask from the robot's pose ``pose`` at time ``t`` (s).

        Parameters
        ----------
        plan : UserTask or sequence of UserTask
            The steps of the subtask in order (e.g. above the bottle, at the grasp,
            close); the user moves on to the next step when one is reached. Targets have
            a 3-D position.
        pose : Pose
            The robot's pose now, with a 3-D position and an orientation.
        t : float
            Time, s.
        """
        k = _kernels()
        steps = [plan] if isinstance(plan, UserTask) else list(plan)
        if not steps:
            raise InvalidInputError("simulated user: expected a plan of at least one step")
        plan_f = np.zeros((len(steps), k.PLAN_COLUMNS))
        plan_i = np.zeros((len(steps), 3), dtype=np.int64)
        k.fill_plan(steps, self.params, plan_f, plan_i)
        self._plan, self._plan_f, self._plan_i = steps, plan_f, plan_i
        k.user_start(
            self._state, self._constants, plan_f, len(steps), self._path, self._segments,
            self._blocks, self._seen_t, self._seen_p, float(t), self._pose_array(pose),
        )  # fmt: skip

    def _pose_array(self, pose: Pose) -> np.ndarray:
        """``pose`` as position and quaternion, shape (7,) (a buffer reused every call)."""
        if pose.dim != 3 or pose.orientation is None:
            raise InvalidInputError(
                "simulated user: the robot's pose needs a 3-D position and an orientation, "
                f"got a {pose.dim}-D position"
                + ("" if pose.orientation is not None else " without orientation")
            )
        out = self._pose
        out[:3] = pose.position
        out[3:] = pose.orientation
        return out

    def act(
        self, t: float, pose: Pose, gripper: float, mode: JoystickMode, dt: float
    ) -> UserAction:
        """Read the joystick the user produces at time ``t``.

        Parameters
        ----------
        t : float
            Time, s.
        pose : Pose
            The robot's current end-effector pose (the user sees it delayed).
        gripper : float
            Finger closure in ``[0, 1]`` (0 open, 1 closed).
        mode : JoystickMode
            The joystick's active mode.
        dt : float
            Control period, s.

        Returns
        -------
        UserAction
        """
        k = _kernels()
        state = self._state
        if dt != self._constants[0]["dt"]:
            self._constants = k.user_params(self.params, dt)
        if state[0]["seen_count"] == self._seen_t.shape[0]:
            self._grow_seen()
        code = k.user_act(
            state, self._constants, self._plan_f, self._plan_i, self._path, self._segments,
            self._blocks, self._seen_t, self._seen_p, self._rng, float(t),
            self._pose_array(pose), float(gripper), mode.value, float(dt),
        )  # fmt: skip
        s = state[0]
        return UserAction(s["axes"].copy(), bool(s["button"]), k.ACTION_NAMES[code])

    def kernel_arrays(self, dt: float) -> UserArrays:
        """The arrays ``user_act`` works on, live, for a compiled loop that steps the user.

        A :class:`~lfdassist.users.kernels.UserArrays` (as :mod:`lfdassist.users.kernels`
        describes them), with the constants of the period
        ``dt`` (s) and room in the seen-pose buffer for the whole reaction delay (a
        compiled loop cannot grow it). The plan arrays are replaced at :meth:`start`;
        the generator is :attr:`rng`.
        """
        if dt != self._constants[0]["dt"]:
            self._constants = _kernels().user_params(self.params, dt)
        while self._seen_t.shape[0] < self.params.reaction_delay / dt + 4:
            self._grow_seen()
        return UserArrays(
            self._state, self._constants, self._plan_f, self._plan_i, self._path,
            self._segments, self._blocks, self._seen_t, self._seen_p,
        )  # fmt: skip

    @property
    def rng(self) -> np.random.Generator:
        """The generator of the user's noise, pauses and decisions."""
        return self._rng

    def _grow_seen(self) -> None:
        """Double the seen-pose ring buffer, its rows in order from the oldest."""
        s = self._state[0]
        cap = self._seen_t.shape[0]
        order = (s["seen_head"] + np.arange(cap)) % cap
        self._seen_t = np.concatenate([self._seen_t[order], np.zeros(cap)])
        self._seen_p = np.concatenate([self._seen_p[order], np.zeros((cap, 7))])
        s["seen_head"] = 0
