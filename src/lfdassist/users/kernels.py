"""The simulated user's compiled kernels, for the compiled loops of other packages.

:class:`lfdassist.users.SimulatedUser` calls the same kernels; importing this module
loads numba.

Interface
---------
A pose is an array (7,): position (m), then the unit quaternion ``(x, y, z, w)``. State
and constants are one-row structured arrays (records):

- ``state = new_user_state(params, rng)``: a ``np.zeros(1, USER_STATE)`` with the timers
  unset and the initial colour of the noise drawn from ``rng`` (direction, then
  magnitude). The kernels update it in place; after :func:`user_act`, its ``axes``
  (3,), ``button`` and ``action`` fields are the step's joystick reading.
- ``constants = user_params(params, dt)``: a ``np.zeros(1, USER_PARAMS)`` of the
  user's parameters; the noise's decay and spread are those of a control period of
  ``dt`` s (build it again for another period).

Arrays owned by the caller, written by the kernels:

- ``plan_f`` (n, ``PLAN_COLUMNS``), float: per plan step, the target position (3, m),
  quaternion (4), position tolerance (m), angle tolerance (rad), the upright axis of a
  carried bottle in the hand frame (3) (:func:`fill_plan` writes them from a plan of
  :class:`~lfdassist.users.UserTask`);
- ``plan_i`` (n, 3), int64: has orientation (0 or 1), gripper action (``NO_ACTION``,
  ``CLOSE`` or ``OPEN``), has an upright axis (0 or 1);
- ``path`` (3, ``PATH_POINTS``), ``segments`` (``PATH_POINTS - 1``,) and ``blocks``
  (``PATH_BLOCKS``, 4): the current step's path (points as columns, m), the lengths of
  its segments (m) and the bounding spheres of its runs of 16 points (centre, radius;
  m), rewritten when a step begins;
- ``seen_t`` (cap,) and ``seen_p`` (cap, 7): the ring buffer of the poses the user has
  seen (time, s; position, quaternion), ``cap`` at least the number of control periods
  in the reaction delay plus 2.

Kernels:

- ``user_start(state, params, plan_f, n_steps, path, segments, blocks, seen_t, seen_p,
  t, pose)``: take up the plan of the first ``n_steps`` rows from the end effector's
  ``pose`` at time ``t`` (s);
- ``user_act(state, params, plan_f, plan_i, path, segments, blocks, seen_t, seen_p,
  rng, t, pose, gripper, mode, dt) -> int``: the joystick reading at time ``t`` (s)
  for the end effector's ``pose`` now (the user acts on the one ``reaction_delay``
  old), the finger closure ``gripper`` in ``[0, 1]``, the joystick's mode ``mode``
  (``TRANSLATION``, ``ROTATION`` or ``GRIPPER``: the values of
  :class:`~lfdassist.joystick.JoystickMode`) and the control period ``dt`` (s). It
  returns the action code (``MOVING`` ... ``DONE``, named by ``ACTION_NAMES``), also in
  ``state["action"]``; ``DONE`` with ``ERROR_SEEN`` in ``state["error"]`` when the ring
  buffer is full. ``rng`` is the user's ``numpy.random.Generator``: per step, three
  normal draws of the direction noise, one of the magnitude noise, then, when the
  joystick is in the translation or rotation mode the user wants, one uniform draw for
  a pause and, for a pause, one log-normal draw of its length.
"""

from lfdassist.users._arrays import UserArrays
from lfdassist.users._kernels import (
    ACTION_NAMES,
    CHECKING,
    CLOSE,
    DONE,
    ERROR_SEEN,
    GRIPPER,
    GRIPPING,
    LOOKING,
    MOVING,
    NO_ACTION,
    NO_MODE,
    OPEN,
    PATH_BLOCKS,
    PATH_POINTS,
    PAUSING,
    PLAN_COLUMNS,
    PLANNING,
    ROTATION,
    SWITCHING,
    TRANSLATION,
    USER_PARAMS,
    USER_STATE,
    fill_plan,
    new_user_state,
    user_act,
    user_params,
    user_start,
)

__all__ = [
    "ACTION_NAMES",
    "CHECKING",
    "CLOSE",
    "DONE",
    "ERROR_SEEN",
    "GRIPPER",
    "GRIPPING",
    "LOOKING",
    "MOVING",
    "NO_ACTION",
    "NO_MODE",
    "OPEN",
    "PATH_BLOCKS",
    "PATH_POINTS",
    "PAUSING",
    "PLANNING",
    "PLAN_COLUMNS",
    "ROTATION",
    "SWITCHING",
    "TRANSLATION",
    "USER_PARAMS",
    "USER_STATE",
    "UserArrays",
    "fill_plan",
    "new_user_state",
    "user_act",
    "user_params",
    "user_start",
]
