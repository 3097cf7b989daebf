"""Hindsight-optimization goal prediction with a distance cost (Javdani et al., IJRR 2018).

The model follows the published implementation (personalrobotics/ada_assistance_policy);
see ``docs/baselines.md`` for the equations and where ours differs from it. For each target
pose of a goal, with ``d`` the distance to the target position (m) and ``theta`` the angle
to the target orientation (rad):

- value ``V = H(d; L, delta, c) + w_r * H(theta; L_r, delta_r, c_r)``, with the Huber-like
  ``H(d) = L/(2 delta) d^2 + c d`` for ``d <= delta`` and ``(L + c) d - L delta / 2`` beyond;
- cost ``C = dt_user * (H'(d) + w_r * H'(theta))``, ``H'(d) = L/delta d + c`` for
  ``d <= delta`` and ``L + c`` beyond;
- ``Q(x, u) = C(x) + V(x')``, ``x'`` = ``x`` moved by the user's twist for ``dt_user``;
- a goal with several targets uses the target of smallest ``V(x)``;
- belief ``log b(g) -= Q_g - V_g`` every tick, normalised, top belief clipped at 0.99;
- per-goal assistance: ``-grad V(x')`` divided by the robot cost multipliers and tapered
  linearly to zero within ``taper_distance`` / ``taper_angle`` of the target.

Position-only poses (and targets without orientation) use the translation terms only.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from dataclasses import replace as _dc_replace
from functools import cache
from typing import Any, Literal, NamedTuple

import numpy as np
import numpy.typing as npt

from lfdassist._validation import finite_array
from lfdassist.command import CommandScale, command_size
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal, check_pose_kind, validate_step
from lfdassist.predict._belief import LogBelief
from lfdassist.spatial import Pose

__all__ = [
    "HindsightEvaluation",
    "HindsightModel",
    "HindsightParams",
    "HindsightPredictor",
    "TargetsFn",
    "param_vector",
    "resolve_targets",
]

TargetsFn = Callable[[Goal], Sequence[Pose]]
"""Maps a goal to its target end-effector poses (one or several)."""

PresetName = Literal["additive", "fixed-magnitude"]


_NO_ORIENTATION = np.zeros(0)
_NO_ORIENTATION.flags.writeable = False


def resolve_targets(
    goals: Sequence[Goal], pose: Pose, targets: TargetsFn | None = None
) -> list[list[Pose]]:
    """Return the target poses of every goal, checked against the robot's pose.

    Parameters
    ----------
    goals : sequence of Goal
        At least one goal.
    pose : Pose
        A pose of the robot; every target must have its dimension.
    targets : callable, optional
        ``Goal -> sequence of Pose``; default ``[goal.pose]``.

    Returns
    -------
    list of list of Pose
        One non-empty list per goal, in the order of ``goals``.

    Raises
    ------
    InvalidInputError
        If there is no goal, a goal has no target, or a target is not a :class:`Pose` of
        the robot pose's dimension.
    """
    if len(goals) == 0:
        raise InvalidInputError("goal targets: expected at least one candidate goal")
    per_goal = []
    for goal in goals:
        poses = list(targets(goal)) if targets is not None else [goal.pose]
        if not poses:
            raise InvalidInputError(f"goal targets: goal {goal.name!r} has no target pose")
        for p in poses:
            if not isinstance(p, Pose):
                raise InvalidInputError(
                    f"goal targets: goal {goal.name!r} has a target that is not a Pose: {p!r}"
                )
            if p.dim != pose.dim:
                raise InvalidInputError(
                    f"goal targets: a target of goal {goal.name!r} is {p.dim}-D, "
                    f"the robot's pose {pose.dim}-D"
                )
        per_goal.append(poses)
    return per_goal


@dataclass(frozen=True)
class HindsightParams:
    """Constants of the hindsight-optimization model and of its assistance.

    The defaults are the published ``fixed-magnitude`` setup (the one the study uses);
    :meth:`preset` gives either published setup and :meth:`replace` overrides any field.

    Parameters
    ----------
    translation_linear : float
        ``L``, slope added beyond the switch distance (value units per m).
    translation_delta : float
        ``delta``, switch distance from quadratic to linear, m.
    translation_constant : float
        ``c``, constant slope (value units per m).
    rotation_linear : float
        ``L_r``, per rad.
    rotation_delta : float
        ``delta_r``, rad.
    rotation_constant : float
        ``c_r``, per rad.
    rotation_weight : float
        ``w_r``, weight of every rotation term against the translation terms.
    robot_translation_cost : float
        Divides the translation gradient to give the assistive linear velocity, so the
        assistance is ``H'(d) / robot_translation_cost`` m/s far from the target.
    robot_rotation_cost : float
        Divides the rotation gradient to give the assistive angular velocity, rad/s.
    dt_user : float
        Look-ahead: the user's twist is applied for this long to get ``x'``, s (0.1).
    max_belief : float
        No goal's belief may exceed this; the excess is spread evenly over the others
        (0.99). ``1`` disables the clip.
    taper_distance : float
        Within this distance of the target the translational assistance shrinks linearly
        to zero, m (0.02).
    taper_angle : float
        Within this angle of the target orientation the rotational assistance shrinks
        linearly to zero, rad (pi/12).
    fix_magnitude : bool
        Rescale the executed command ``u_h + u_a`` to the user's magnitude ``|u_h|``
        (``True`` in ``fixed-magnitude``, ``False`` in ``additive``).
    blend_margin : float
        For the ``blend`` policy: assist towards the top goal only when its belief leads
        the second one by more than this (0.4).
    """

    translation_linear: float = 1.55
    translation_delta: float = 0.11
    translation_constant: float = 0.2
    rotation_linear: float = 0.20
    rotation_delta: float = np.pi / 72.0
    rotation_constant: float = 0.3
    rotation_weight: float = 0.20
    robot_translation_cost: float = 14.0
    robot_rotation_cost: float = 0.05
    dt_user: float = 0.1
    max_belief: float = 0.99
    taper_distance: float = 0.02
    taper_angle: float = np.pi / 12.0
    fix_magnitude: bool = True
    blend_margin: float = 0.4

    def __post_init__(self) -> None:
        positive = (
            "translation_linear",
            "translation_delta",
            "rotation_linear",
            "rotation_delta",
            "robot_translation_cost",
            "robot_rotation_cost",
            "dt_user",
            "max_belief",
            "taper_distance",
            "taper_angle",
        )
        non_negative = ("translation_constant", "rotation_constant", "rotation_weight")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "fix_magnitude":
                if not isinstance(value, bool | np.bool_):
                    raise InvalidInputError(
                        f"hindsight fix_magnitude: expected a bool, got {value!r}"
                    )
                continue
            if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
                raise InvalidInputError(f"hindsight {f.name}: expected a number, got {value!r}")
            if not np.isfinite(float(value)):
                raise InvalidInputError(
                    f"hindsight {f.name}: expected a finite number, got {value}"
                )
            if f.name in positive and value <= 0:
                raise InvalidInputError(f"hindsight {f.name}: expected > 0, got {value}")
            if f.name in non_negative and value < 0:
                raise InvalidInputError(f"hindsight {f.name}: expected >= 0, got {value}")
        if self.max_belief > 1.0:
            raise InvalidInputError(f"hindsight max_belief: expected <= 1, got {self.max_belief}")
        if not 0.0 <= self.blend_margin < 1.0:
            raise InvalidInputError(
                f"hindsight blend_margin: expected a value in [0, 1), got {self.blend_margin}"
            )

    @classmethod
    def preset(cls, name: PresetName) -> HindsightParams:
        """One of the two published setups.

        Parameters
        ----------
        name : {"additive", "fixed-magnitude"}
            ``additive``: assistance always added to the user's twist (``L=2.25,
            delta=0.07, c=0.2, L_r=0.20, delta_r=pi/32, c_r=0.01, w_r=0.07``, robot cost
            multipliers 40 and 0.05, no rescale). ``fixed-magnitude``: the executed twist
            is rescaled to the user's magnitude (``L=1.55, delta=0.11, c=0.2, L_r=0.20,
            delta_r=pi/72, c_r=0.3, w_r=0.20``, multipliers 14 and 0.05).

        Returns
        -------
        HindsightParams
        """
        if name == "fixed-magnitude":
            return cls()
        if name == "additive":
            return cls(
                translation_linear=2.25,
                translation_delta=0.07,
                translation_constant=0.2,
                rotation_linear=0.20,
                rotation_delta=np.pi / 32.0,
                rotation_constant=0.01,
                rotation_weight=0.07,
                robot_translation_cost=40.0,
                robot_rotation_cost=0.05,
                fix_magnitude=False,
            )
        raise InvalidInputError(
            f"hindsight preset: expected 'additive' or 'fixed-magnitude', got {name!r}"
        )

    def replace(self, **overrides: Any) -> HindsightParams:
        """Return a copy with some fields changed.

        Raises
        ------
        InvalidInputError
            If a name is not a field (the message lists the valid names) or a value is
            out of range.
        """
        valid = [f.name for f in fields(self)]
        unknown = sorted(set(overrides) - set(valid))
        if unknown:
            raise InvalidInputError(
                f"hindsight parameters: unknown name(s) {', '.join(unknown)}; "
                f"valid names are {', '.join(valid)}"
            )
        return _dc_replace(self, **overrides)


def param_vector(params: HindsightParams) -> np.ndarray:
    """The constants as the compiled update takes them, shape (13,).

    ``L, delta, c, L_r, delta_r, c_r, w_r, K_t, K_r, dt_user, taper_distance, taper_angle,
    max_belief`` (see ``predict.kernels.hindsight_update_into``).
    """
    p = params
    return np.array(
        [
            p.translation_linear, p.translation_delta, p.translation_constant,
            p.rotation_linear, p.rotation_delta, p.rotation_constant, p.rotation_weight,
            p.robot_translation_cost, p.robot_rotation_cost, p.dt_user,
            p.taper_distance, p.taper_angle, p.max_belief,
        ],
        dtype=float,
    )  # fmt: skip


@cache
def _update_kernel() -> Callable[..., bool]:
    """The compiled evaluation and belief update (``predict._kernels``, on first use)."""
    from lfdassist.predict import _kernels

    kernel: Callable[..., bool] = _kernels.hindsight_update
    return kernel


@dataclass(frozen=True, eq=False)
class HindsightEvaluation:
    """The model's quantities for every goal at one step.

    Attributes
    ----------
    value : numpy.ndarray, shape (n_goals,)
        ``V_g(x)`` of the goal's selected target.
    qvalue : numpy.ndarray, shape (n_goals,)
        ``Q_g(x, u_h) = C(x) + V(x')`` of that target.
    target : numpy.ndarray of int, shape (n_goals,)
        Index of the selected target (smallest ``V(x)``) in the goal's target list.
    assistance : numpy.ndarray, shape (n_goals, m)
        Assistive twist ``a_g`` per goal, m/s and rad/s: ``(vx, vy, vz, wx, wy, wz)`` for
        poses with orientation, else the ``n`` linear axes.
    """

    value: np.ndarray
    qvalue: np.ndarray
    target: np.ndarray
    assistance: np.ndarray


class HindsightModel:
    """Values, Q-values and assistance of every goal, from its target poses.

    Parameters
    ----------
    goals : sequence of Goal
        The candidate goals, at least one.
    pose : Pose
        A pose of the robot: fixes the dimension and whether rotation terms are used.
    params : HindsightParams, optional
    targets : callable, optional
        ``Goal -> sequence of Pose``, the target end-effector poses of a goal (default:
        the goal's own pose). A target's orientation counts only when the robot's pose has
        one too.

    Raises
    ------
    InvalidInputError
        If there is no goal, a goal has no target or a target's dimension differs from
        the pose's.
    """

    def __init__(
        self,
        goals: Sequence[Goal],
        pose: Pose,
        params: HindsightParams | None = None,
        targets: TargetsFn | None = None,
    ) -> None:
        self.params = HindsightParams() if params is None else params
        self.dim = pose.dim
        self.rotation = pose.has_orientation
        per_goal = resolve_targets(goals, pose, targets)
        n_max = max(len(p) for p in per_goal)
        # Goals padded to the same number of targets; padded slots never win the argmin.
        self._valid = np.array([[j < len(p) for j in range(n_max)] for p in per_goal])
        padded = [p + [p[0]] * (n_max - len(p)) for p in per_goal]
        self._position = np.array([[t.position for t in p] for p in padded])
        self._quaternion = np.array([[t.quaternion for t in p] for p in padded])
        self._oriented = np.array(
            [[self.rotation and t.has_orientation for t in p] for p in padded]
        )
        self._arrays = (self._position, self._quaternion, self._valid, self._oriented)
        self._params = param_vector(self.params)

    @property
    def n_goals(self) -> int:
        """Number of candidate goals."""
        return int(self._valid.shape[0])

    @property
    def size(self) -> int:
        """Number of command / twist axes: 6 with orientation, else the dimension."""
        return command_size(self.dim, self.rotation)

    def evaluate(self, pose: Pose, twist: npt.ArrayLike) -> HindsightEvaluation:
        """Evaluate every goal at ``pose`` for the user's ``twist``.

        Parameters
        ----------
        pose : Pose
            The robot's pose, of the model's dimension and orientation presence.
        twist : array-like, shape (m,)
            The user's twist, m/s and rad/s (``m`` = :attr:`size`).

        Returns
        -------
        HindsightEvaluation
        """
        self.check_pose(pose)
        v = finite_array(twist, "user twist", (self.size,))
        n = self.n_goals
        ev = HindsightEvaluation(
            value=np.empty(n),
            qvalue=np.empty(n),
            target=np.empty(n, dtype=np.int64),
            assistance=np.empty((n, self.size)),
        )
        # The predictor's compiled update, on a scratch belief that is then dropped.
        _update_kernel()(
            pose.position,
            _NO_ORIENTATION if pose.orientation is None else pose.orientation,
            v,
            *self._arrays,
            self._params,
            np.full(n, -np.log(n)),
            ev.value,
            ev.qvalue,
            ev.target,
            ev.assistance,
            np.empty(n),
        )
        return ev

    def check_pose(self, pose: Pose) -> None:
        """Refuse a pose whose dimension or orientation presence differs from the model's."""
        check_pose_kind("hindsight", pose, self.dim, self.rotation)


class HindsightArrays(NamedTuple):
    """What the hindsight update's kernel works on (``HindsightPredictor.kernel_arrays``)."""

    target_p: np.ndarray
    """(n, T, d) each goal's target positions, m."""
    target_q: np.ndarray
    """(n, T, 4) their quaternions."""
    valid: np.ndarray
    """(n, T) bool: which targets exist."""
    oriented: np.ndarray
    """(n, T) bool: which have an orientation."""
    params: np.ndarray
    """The model's constants (``param_vector``)."""
    log_belief: np.ndarray
    """(n,) nats, updated in place."""
    scale: np.ndarray
    """(m,) command scale per axis."""


class HindsightPredictor:
    """Goal belief of the hindsight-optimization method.

    Each call of :meth:`update` (one control tick) adds ``-(Q_g - V_g)`` to the
    log-belief of every goal, normalises with log-sum-exp and clips the top belief at
    ``params.max_belief``, as the published implementation does. The update is per tick
    (the look-ahead is ``params.dt_user`` whatever the period), so the belief's rate per
    second depends on the control rate; the published system ran at 40 Hz.

    Parameters
    ----------
    params : HindsightParams, optional
        Defaults to the ``fixed-magnitude`` preset.
    scale : CommandScale, optional
        Maps the user's command to a twist.
    targets : callable, optional
        ``Goal -> sequence of Pose``; default: the goal's pose.
    """

    def __init__(
        self,
        params: HindsightParams | None = None,
        scale: CommandScale | None = None,
        targets: TargetsFn | None = None,
    ) -> None:
        self.params = HindsightParams() if params is None else params
        self.scale = CommandScale() if scale is None else scale
        self._targets = targets
        self._model: HindsightModel | None = None
        self._belief: LogBelief | None = None
        self._goals: tuple[Goal, ...] = ()
        self._last: HindsightEvaluation | None = None
        self._params = param_vector(self.params)

    def reset(self, goals: Sequence[Goal], pose: Pose) -> None:
        """Start over with a uniform belief over ``goals`` from ``pose``."""
        self._kernel = _update_kernel()
        self._model = HindsightModel(goals, pose, self.params, self._targets)
        self._scale_vector = self.scale.vector(self._model.size)
        self._belief = LogBelief(len(goals))
        self._goals = tuple(goals)
        self._last = None

    @property
    def goals(self) -> tuple[Goal, ...]:
        """The current candidate goals."""
        return self._goals

    @property
    def belief(self) -> np.ndarray:
        """Current belief over the goals, shape (n_goals,)."""
        return self._require()[1].probabilities

    @property
    def evaluation(self) -> HindsightEvaluation | None:
        """What the last :meth:`update` computed (``None`` before the first)."""
        return self._last

    def update(self, pose: Pose, command: np.ndarray, dt: float) -> np.ndarray:
        """Update the belief with one tick of user input.

        The compiled form (``predict._kernels.hindsight_update``) of
        :meth:`HindsightModel.evaluate`, the belief update and the clip of the top
        belief; tests hold it to the equations above to 1e-9.

        Parameters
        ----------
        pose : Pose
            The robot's pose.
        command : numpy.ndarray, shape (m,)
            The user's command, command space.
        dt : float
            Control period, s (validated; the update itself is per tick).

        Returns
        -------
        numpy.ndarray, shape (n_goals,)
            The belief after the update.
        """
        return self.update_checked(pose, command, dt)[1]

    def update_checked(
        self, pose: Pose, command: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`update`, also returning the command as checked (for a controller's action).

        Parameters
        ----------
        pose, command, dt
            As :meth:`update`.

        Returns
        -------
        command : numpy.ndarray, shape (m,)
            The user's command, checked and as floats, command space.
        belief : numpy.ndarray, shape (n_goals,)
            The belief after the update.
        """
        model, belief = self._require()
        model.check_pose(pose)
        u = validate_step(pose, command, dt, model.size)
        n = model.n_goals
        ev = HindsightEvaluation(
            value=np.empty(n),
            qvalue=np.empty(n),
            target=np.empty(n, dtype=np.int64),
            assistance=np.empty((n, model.size)),
        )
        probabilities = np.empty(n)
        if not self._kernel(
            pose.position,
            _NO_ORIENTATION if pose.orientation is None else pose.orientation,
            u * self._scale_vector,
            *model._arrays,
            self._params,
            belief._log,
            ev.value,
            ev.qvalue,
            ev.target,
            ev.assistance,
            probabilities,
        ):
            raise InvalidInputError("log-belief: contains NaN or Inf; expected finite numbers")
        self._last = ev
        return u, probabilities

    def kernel_arrays(self) -> HindsightArrays:
        """The arrays its compiled update works on, live (for a loop that runs it itself).

        A :class:`HindsightArrays`: the model's targets (``HindsightModel``), the
        constants, the log-belief (updated in place) and the command scale per axis.
        Replaced at :meth:`reset`.

        Raises
        ------
        InvalidInputError
            Before :meth:`reset`.
        """
        model, belief = self._require()
        return HindsightArrays(*model._arrays, self._params, belief.array, self._scale_vector)

    @property
    def scale_vector(self) -> np.ndarray:
        """Twist per unit of command on each axis, m/s and rad/s, shape (m,) (after :meth:`reset`).

        Raises
        ------
        InvalidInputError
            Before :meth:`reset`.
        """
        self._require()
        return self._scale_vector

    @property
    def model(self) -> HindsightModel | None:
        """The targets of the current goals (None before :meth:`reset`)."""
        return self._model

    def _require(self) -> tuple[HindsightModel, LogBelief]:
        if self._model is None or self._belief is None:
            raise InvalidInputError("hindsight predictor: call reset(goals, pose) first")
        return self._model, self._belief
