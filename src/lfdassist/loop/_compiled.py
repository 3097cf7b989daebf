"""One trial in the compiled trial loop: the episode of ``run_episode``, faster.

:func:`run_compiled_episode` takes what :func:`lfdassist.loop.run_episode` takes, for the
combination the compiled trial loop (``loop._trial``) drives: a freshly reset
:class:`~lfdassist.sim.KinematicWorld` (stepped by its kernel inside the loop) or
:class:`~lfdassist.sim.MujocoWorld` (stepped by ``MujocoWorld.advance``, which the loop
calls back through a ctypes function pointer), a fresh
:class:`~lfdassist.users.SimulatedUser`, and controllers that the registry
(``loop._registry.REGISTRY``) runs as kernels. What happens a few times per trial stays
here, in the Python objects it belongs to: the plan of each subtask, the controller's
reset, the restart of the DMP controller's movements after a pause.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Mapping

import numpy as np
import pandas as pd

from lfdassist.assist import Controller, DirectController
from lfdassist.command import CommandScale
from lfdassist.errors import InvalidInputError
from lfdassist.loop import _log
from lfdassist.loop import _step as body
from lfdassist.loop import _trial as k
from lfdassist.loop._episode import Episode, plan_subtask
from lfdassist.loop._registry import ControllerSlot
from lfdassist.loop._stepper import LogBuffers
from lfdassist.sim import DT, KinematicWorld, MujocoWorld, Observation, gripper_opening
from lfdassist.spatial import Pose, pose_from_record
from lfdassist.tasks import SceneLayout
from lfdassist.users import SimulatedUser
from lfdassist.users.kernels import ACTION_NAMES

__all__ = ["run_compiled_episode", "warm_up"]


class _Loop:
    """The arrays of one compiled trial and the Python side of its events.

    The world's, the user's and the controllers' own records and arrays are the ones the
    compiled loop steps: at the end of a trial the objects hold its final state.
    """

    def __init__(
        self,
        world: KinematicWorld | MujocoWorld,
        user: SimulatedUser,
        controller_for: Callable[[str], Controller],
        max_time: float,
        scale: CommandScale,
        replan_after: float,
        goal_names: Mapping[str, str] | None,
    ) -> None:
        if world.state[0]["t"] != 0.0 or world.task.subtask.index != 0:
            raise InvalidInputError("compiled episode: the world must be freshly reset")
        if type(user) is not SimulatedUser or user.task is not None:
            raise InvalidInputError("compiled episode: expected a SimulatedUser not yet started")
        self.world = world
        self.layout: SceneLayout = world.layout
        self.user = user
        self.controller_for = controller_for
        self.goal_names = goal_names
        self.hand_in_bottle: Pose | None = None
        self.slot = ControllerSlot()
        self.subtasks: dict[int, _log.Subtask] = {}
        self.starts: list[float] = []
        external = isinstance(world, MujocoWorld)
        # The MuJoCo world steps in Python (a callback); kinematic constants stand in.
        self.W = world.kernel_arrays()
        self.U = user.kernel_arrays(DT)
        self.loop = np.zeros(1, body.LOOP_STATE)
        self.loop[0]["subtask"] = -1
        self.c = np.zeros(1, body.LOOP_CONSTANTS)
        self.c[0] = (
            DT, max_time, replan_after, gripper_opening(0.0), scale.linear, scale.angular,
            0, external, 0,
        )  # fmt: skip
        self._failure: BaseException | None = None
        if external:
            # The loop calls the MuJoCo step back through this C function.
            self._callback = ctypes.CFUNCTYPE(None)(self._world_callback)
            address = ctypes.cast(self._callback, ctypes.c_void_p).value
            self.c[0]["world_step"] = address
        from lfdassist.joystick.kernels import JOYSTICK_STATE

        self.joystick = np.zeros(1, JOYSTICK_STATE)  # translation mode, button up
        self.step = np.zeros(1, _log.STEP)
        self.step[0]["target"] = np.nan
        self.buffers = LogBuffers(int(max_time / DT) + 16)
        self.X = body.step_arrays(1)

    # --- events ------------------------------------------------------------------------------

    def observation(self) -> Observation:
        """The world now, as its ``step`` would have shown it."""
        loop = self.loop[0]
        previous = pose_from_record(loop["last_ee"]) if self.world.state[0]["t"] > 0 else None
        return self.world.observe(previous)

    def start_user(self, obs: Observation) -> None:
        """``SimulatedUser.start`` with the plan of the subtask of ``obs``."""
        plan, self.hand_in_bottle = plan_subtask(
            obs, self.layout, self.hand_in_bottle, self.goal_names
        )
        self.user.start(plan, obs.ee_pose, obs.t)
        self.U = self.user.kernel_arrays(DT)

    def start_subtask(self) -> None:
        """A new subtask: the user's plan, a new controller, reset at the pose now."""
        obs = self.observation()
        self.starts.append(obs.t)
        self.start_user(obs)
        if len(obs.candidates) > _log.N_BELIEF:
            raise InvalidInputError(
                f"compiled episode: {len(obs.candidates)} candidates; the log holds at most "
                f"{_log.N_BELIEF}"
            )
        self.slot.take(
            self.controller_for(obs.subtask.name), obs.candidates, obs.ee_pose,
            kernels="required",
        )  # fmt: skip
        self.subtasks[obs.subtask.index] = _log.Subtask.of(obs)
        self.X = body.step_arrays(len(obs.candidates))
        self.c[0]["kind"] = self.slot.kind

    def run(self) -> None:
        """Run the loop to the end of the trial."""
        self._world_step(np.zeros(6), 0.0)
        while True:
            event = k.advance(
                self.loop, self.c, self.W, self.U, self.user.rng, self.joystick, self.step,
                self.slot.bundles, self.X, self.buffers.LF, self.buffers.LI,
            )  # fmt: skip
            if event == k.EV_END:
                return
            elif event == k.EV_SUBTASK:
                self.start_subtask()
            elif event == k.EV_REPLAN:
                self.start_user(self.observation())
            elif event == k.EV_RESTART_TRIAL:
                self.slot.restart(pose_from_record(self.world.state[0]["ee"]))
            else:
                error = int(self.loop[0]["error"])
                if error == k.ERR_WORLD and self._failure is not None:
                    raise self._failure
                raise InvalidInputError(_ERRORS.get(error, "compiled episode failed"))

    def _world_callback(self) -> None:
        """The MuJoCo step the loop calls back; a failure is kept and raised by :meth:`run`."""
        try:
            self._world_step(self.X.twist, float(self.loop[0]["command"]))
        except BaseException as exc:  # raised again in run(), outside the compiled loop
            self._failure = exc
            self.loop[0]["error"] = k.ERR_WORLD

    def _world_step(self, twist: np.ndarray, command: float) -> None:
        """One step of the world: the kinematic world's kernel, or the MuJoCo world's own."""
        world = self.world
        if isinstance(world, MujocoWorld):
            self.loop[0]["last_ee"] = world.state[0]["ee"]
            world.advance(twist, command)
        elif k.world_step(self.loop, self.W, twist, command) != k.STEP_OK:
            raise InvalidInputError(_ERRORS[k.ERR_TWIST])

    def log(self) -> pd.DataFrame:
        """The step log, the same frame as ``run_episode``'s."""
        rows = int(self.loop[0]["rows"])
        return _log.log_frame(
            self.buffers.LF[:rows], self.buffers.LI[:rows], self.subtasks, "episode",
            ACTION_NAMES,
        )  # fmt: skip


_ERRORS = {
    **body.MESSAGES,
    k.ERR_TWIST: "twist: the executed command is not finite",
    k.ERR_SEEN: "compiled episode: the user's reaction delay holds too many poses",
}


def run_compiled_episode(
    world: KinematicWorld | MujocoWorld,
    layout: SceneLayout,
    operator: SimulatedUser,
    controller_for: Callable[[str], Controller],
    max_time: float = 240.0,
    scale: CommandScale | None = None,
    replan_after: float = 1.5,
    goal_names: Mapping[str, str] | None = None,
) -> Episode:
    """:func:`lfdassist.loop.run_episode` in the compiled loop (same arguments, same result).

    Parameters
    ----------
    world : KinematicWorld or MujocoWorld
        A world just reset (with ``layout``).
    layout : SceneLayout
        Its layout.
    operator : SimulatedUser
        A user not yet started; its noise generator is advanced as ``run_episode`` would.
    controller_for : callable
        ``subtask name -> Controller``; each controller must be one that the registry
        runs (:func:`lfdassist.loop.compiled_kind` is not None).
    max_time : float, optional
        Give up after this time, s.
    scale : CommandScale, optional
    replan_after : float, optional
        See ``run_episode``.
    goal_names : mapping, optional
        See ``run_episode``.

    Returns
    -------
    Episode
        The same log, final observation, subtask starts and outcome as ``run_episode``.

    Raises
    ------
    InvalidInputError
        If the world, the user or a controller is not one the compiled loop runs, or the
        run goes wrong where ``run_episode`` would raise (a non-finite command).
    """
    if type(world) not in (KinematicWorld, MujocoWorld):
        raise InvalidInputError(
            "compiled episode: expected a KinematicWorld or a MujocoWorld, got "
            f"{type(world).__name__}"
        )
    if layout is not world.layout:
        raise InvalidInputError("compiled episode: the layout must be the world's")
    loop = _Loop(
        world, operator, controller_for, max_time, scale or CommandScale(), replan_after,
        goal_names,
    )  # fmt: skip
    try:
        loop.run()
        final = loop.observation()
        log = loop.log()
    finally:
        loop.buffers.give_back()
    outcome = "success" if final.success else ("liquid lost" if final.lost else "timeout")
    return Episode(log, final, loop.starts, outcome)


def warm_up() -> None:
    """Load the compiled loop (compiling it the first time, then cached on disk).

    A tenth of a second of a trial with direct control; a study calls it before it forks
    its workers, so that they find the loop ready.
    """
    from lfdassist.tasks import paper_layout
    from lfdassist.users import population

    layout = paper_layout()
    world = KinematicWorld(layout)
    user = SimulatedUser(population("demo-like", 1, seed=0)[0], seed=0)
    run_compiled_episode(world, layout, user, lambda subtask: DirectController(), 0.1)
