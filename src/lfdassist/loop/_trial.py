"""The compiled trial loop: a simulated user, the step body and the kinematic world.

The driver of a study trial in compiled code. Per step it checks the end of the trial
and the start of a subtask, runs the simulated user (``users.kernels.user_act``) on the
world it sees, gives the step body (``loop._step.step_body``: joystick, controller,
twist, log row) the user's reading, and steps the world (the kinematic world's kernel
``sim.kernels.kinematic_step``, or the MuJoCo world through a C callback). Each component
works on its own records and arrays, taken from the Python objects (``kernel_arrays()``,
``world.state`` ...), so that the objects show the trial's state when it ends.

What happens a few times per trial stays in Python (``loop._compiled``): the plan of a
subtask, a controller's reset and the restart of its movements after a pause (and the
step of a controller in Python). :func:`advance` returns to Python with an event code
when one is due, and is called again to go on from where it stopped (``loop["stage"]``).
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from lfdassist._compile import jit_disabled, kernel
from lfdassist.loop._registry import Bundles
from lfdassist.loop._step import (
    EV_CONTROL,
    EV_RESTART,
    EV_STEP,
    StepArrays,
    finger_closure,
    replan_due,
    step_body,
)
from lfdassist.sim.kernels import STEP_OK, WorldArrays, kinematic_step
from lfdassist.tasks.kernels import lost
from lfdassist.users.kernels import DONE as USER_DONE
from lfdassist.users.kernels import ERROR_SEEN, UserArrays, user_act

__all__ = ["STEP_OK", "advance", "world_step"]


@intrinsic
def _call_intrinsic(typingctx, address):  # type: ignore[no-untyped-def]
    """Call the C function ``void f(void)`` at ``address`` (an int64)."""
    del typingctx, address
    sig = types.void(types.int64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        function = builder.inttoptr(args[0], ir.FunctionType(ir.VoidType(), []).as_pointer())
        builder.call(function, [])

    return sig, codegen


def _call_python(address: int) -> None:
    """:func:`_call_intrinsic` without the compiler: the same call through ctypes."""
    ctypes.CFUNCTYPE(None)(int(address))()


# The world step of a MuJoCo trial is a Python function that the loop calls through its
# C address (a ctypes callback): the address is an argument, so the loop stays cacheable,
# and the loop goes on without returning to Python (and numba typing its arguments again).
_call: Callable[[int], None] = _call_python if jit_disabled() else _call_intrinsic  # type: ignore[assignment]

EV_END = 0
EV_SUBTASK = 1
EV_REPLAN = 2
EV_RESTART_TRIAL = 3
EV_ERROR = 4
EV_CONTROL_TRIAL = 5
ERR_TWIST = 1
ERR_SEEN = 2
ERR_WORLD = 6


@kernel
def world_step(loop: np.ndarray, W: WorldArrays, twist: np.ndarray, command: float) -> int:
    """One step of the kinematic world (``sim.kernels.kinematic_step``); its status code.

    Keeps the end effector before the step in ``loop["last_ee"]``.
    """
    last = loop[0]["last_ee"]
    ee = W.world[0]["ee"]
    for j in range(7):
        last[j] = ee[j]
    return kinematic_step(
        W.world, W.world_params, W.gripper, W.gripper_params, W.task, W.task_params, twist,
        command,
    )  # fmt: skip


@kernel
def advance(
    loop: np.ndarray, c: np.ndarray, W: WorldArrays, U: UserArrays, rng: np.random.Generator,
    joystick: np.ndarray, step: np.ndarray, B: Bundles, X: StepArrays, LF: np.ndarray,
    LI: np.ndarray,
) -> int:  # fmt: skip
    """Run the loop of ``run_episode`` until the trial ends or Python has to act.

    ``W``: the world's, gripper's and task's records and constants; ``U``: the user's
    arrays and ``rng`` its generator; ``joystick``: a ``JOYSTICK_STATE`` record; ``step``
    the step body's ``STEP`` record; ``B``, ``X``, ``LF``, ``LI``: see
    ``loop._step.step_body``.

    Returns
    -------
    int
        ``EV_END`` (the trial is over), ``EV_SUBTASK`` (a subtask starts: plan it, give
        the user its plan and reset the controller), ``EV_REPLAN`` (the user has been
        done for ``replan_after``: plan again), ``EV_RESTART_TRIAL`` (a pause ended the
        controller's movements: restart them from the pose now), ``EV_CONTROL_TRIAL``
        (run the Python controller's step) or ``EV_ERROR`` (``loop["error"]`` says
        what). Call again to go on.
    """
    s, k = loop[0], c[0]
    world, gripper, task, task_params = W.world, W.gripper, W.task, W.task_params
    us = U.state
    dt = k["dt"]
    st = step[0]
    while True:
        stage = s["stage"]
        w, t = world[0], task[0]
        if stage == 0:
            done = t["done"]
            success = done[0] != 0 and done[1] != 0 and done[2] != 0
            if success or not w["t"] < k["max_time"] or lost(task, task_params):
                return EV_END
            if t["subtask"] != s["subtask"]:
                s["subtask"] = t["subtask"]
                s["idle"] = False
                s["stage"] = 1
                return EV_SUBTASK
            stage = 1
        if stage == 1:
            closure = finger_closure(t["grasped"], gripper[0]["opening"], k["open"])
            ee = w["ee"]
            for j in range(7):
                X.pose[j] = ee[j]
            action = user_act(
                us, U.params, U.plan_f, U.plan_i, U.path, U.segments, U.blocks, U.seen_t,
                U.seen_p, rng, w["t"], X.pose, closure, joystick[0]["mode"], dt,
            )  # fmt: skip
            if us[0]["error"] == ERROR_SEEN:
                s["error"] = ERR_SEEN
                return EV_ERROR
            st["t"] = w["t"]
            for j in range(7):
                st["ee"][j] = ee[j]
            st["closure"] = closure
            st["in_bowl"] = t["liquid"][2]
            st["spilled"] = t["liquid"][4]
            st["subtask"] = t["subtask"]
            st["action"] = action
            condition = task_params[0]["conditions"][t["subtask"]]
            if replan_due(loop, w["t"], action == USER_DONE, condition, k["replan_after"]):
                s["stage"] = 2
                return EV_REPLAN
            stage = 2
        if stage == 2:
            if s["body"] == 0:
                # The user's reading (after a replan, the same user's arrays anew).
                reading = U.state[0]
                for j in range(3):
                    st["axes"][j] = reading["axes"][j]
                st["button"] = reading["button"]
            event = step_body(loop, c, step, joystick, B, X, LF, LI)
            if event == EV_RESTART:
                s["stage"] = 2
                return EV_RESTART_TRIAL
            if event == EV_CONTROL:
                s["stage"] = 2
                return EV_CONTROL_TRIAL
            if event != EV_STEP or s["error"]:
                return EV_ERROR
        # stage 3: the world's step
        command = joystick[0]["gripper"]
        twist = X.twist
        if k["external"]:
            # MujocoWorld.advance takes a checked twist; kinematic_step checks its own.
            square = 0.0
            for j in range(6):
                square += twist[j] * twist[j]
            if not math.isfinite(square):
                s["error"] = ERR_TWIST
                return EV_ERROR
            s["command"] = command
            _call(k["world_step"])
            if s["error"]:
                return EV_ERROR
            s["stage"] = 0
            continue
        if world_step(loop, W, twist, command) != STEP_OK:
            s["error"] = ERR_TWIST
            return EV_ERROR
        s["stage"] = 0
