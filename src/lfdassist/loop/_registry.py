"""The controllers the step body runs as kernels, and the slot that holds the current one.

The step body (``loop._step``) names no controller: it calls :func:`before_control` and
:func:`control` with the current controller's registry code and the bundles of every
registered controller (the current one's live arrays, stand-ins of the same types for the
others, so that one compiled loop serves them all). Any other controller (a
:class:`~lfdassist.assist.Controller` in Python: a direct controller with a goal
predictor, a replay, your own) has the code :data:`PYTHON`: the step body returns to its
driver, which calls ``controller.step`` (:meth:`ControllerSlot.python_step`), and goes on.

Adding a compiled controller: its own module (its class, with a ``kernel_arrays()`` that
returns its bundle, and its kernels), plus one entry here: a :class:`Compiled` row in
:data:`REGISTRY` (its code, which controllers it takes, its bundle and a stand-in), a
field of :class:`Bundles`, and its branch of :func:`control` (and of
:func:`before_control` if it acts on the joystick's reading before its step).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

import numpy as np

from lfdassist._compile import kernel
from lfdassist.assist import (
    Controller,
    ControlOutput,
    DirectController,
    DMPController,
    HindsightController,
    notice_input,
)
from lfdassist.assist.kernels import (
    DMP_CONSTANTS,
    DMP_STATE,
    DMPBundle,
    DMPGoals,
    DMPMovement,
    DMPPose,
    DMPPredictor,
    DMPScratch,
    DMPSkill,
    dmp_advance_phase,
    dmp_notice,
    dmp_step,
    hindsight_act,
)
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.predict.kernels import HindsightArrays, hindsight_update_into
from lfdassist.spatial import Pose

__all__ = [
    "DIRECT",
    "DMP",
    "HINDSIGHT",
    "PYTHON",
    "REGISTRY",
    "Bundles",
    "Compiled",
    "ControllerSlot",
    "before_control",
    "compiled_kind",
    "control",
]

PYTHON = 0
"""Code of a controller that the step body does not run itself (``controller.step``)."""
DIRECT = 1
DMP = 2
HINDSIGHT = 3

ERR_BELIEF = 5
"""The hindsight update's log-belief was not finite (``loop["error"]``)."""


class DirectBundle(NamedTuple):
    """Direct control has no arrays of its own."""

    unused: np.ndarray
    """(1,)"""


class HindsightBundle(NamedTuple):
    """The hindsight controller's arrays: its predictor's (live) and the update's scratch."""

    model: HindsightArrays
    """The predictor's (``HindsightPredictor.kernel_arrays``), contiguous."""
    options: np.ndarray
    """(3,) the ``blend`` policy (1/0), ``fix_magnitude`` (1/0), ``blend_margin``."""
    value: np.ndarray
    qvalue: np.ndarray
    target: np.ndarray
    twist: np.ndarray
    x_next: np.ndarray
    updated: np.ndarray
    belief: np.ndarray
    """(n,) the belief after the update."""
    assistance: np.ndarray
    """(n, 6) each goal's assistive twist."""
    position: np.ndarray
    """(3,) the robot's position now (filled by :func:`control`)."""
    orientation: np.ndarray
    """(4,)"""


class Bundles(NamedTuple):
    """One bundle per registered controller (stand-ins but for the current one)."""

    direct: DirectBundle
    dmp: DMPBundle
    hindsight: HindsightBundle


# --- the kernels ------------------------------------------------------------------------------


@kernel
def before_control(kind: int, B: Bundles, operated: bool, u: np.ndarray, dt: float) -> bool:
    """The current controller's part of the step before its control: True to restart it.

    The DMP controller notes an operation of the device
    (``DMPController.notice_input``) and advances its phase clock; True when a pause
    has just ended its movements (the driver then calls :meth:`ControllerSlot.restart`).
    """
    if kind == DMP:
        if operated:
            dmp_notice(B.dmp.state)
        return dmp_advance_phase(B.dmp.state, B.dmp.constants, u, dt)
    return False


@kernel
def control(
    kind: int, B: Bundles, ee: np.ndarray, u: np.ndarray, dt: float, top_a: np.ndarray,
    executed: np.ndarray, shown: np.ndarray, loop: np.ndarray,
) -> float:  # fmt: skip
    """The current controller's step; returns alpha.

    ``ee`` (7,) the pose now (m, quaternion xyzw), ``u`` (6,) the user's command. Fills
    ``top_a`` (the predicted goal's assistive command), ``executed`` (6,), ``shown`` (n,)
    the belief, and ``loop["top"]`` (``loop["error"]`` when the step fails).
    """
    s = loop[0]
    n = shown.size
    if kind == DMP:
        D = B.dmp
        for j in range(3):
            D.pose.position[j] = ee[j]
        for j in range(4):
            D.pose.orientation[j] = ee[3 + j]
        alpha = dmp_step(
            D.state, D.constants, D.skill, D.movement, D.goals,  # type: ignore[arg-type]
            D.pose, D.scale, D.all_axes, u, dt, D.scratch, executed,
        )  # fmt: skip
        top = D.state[0]["top"]
        s["top"] = top
        for j in range(6):
            top_a[j] = D.goals.assistive[top, j]
        for g in range(n):
            shown[g] = D.goals.belief[g]
        return alpha
    if kind == HINDSIGHT:
        H = B.hindsight
        for j in range(3):
            H.position[j] = ee[j]
        for j in range(4):
            H.orientation[j] = ee[3 + j]
        for j in range(6):
            H.twist[j] = u[j] * H.model.scale[j]
        M = H.model
        if not hindsight_update_into(
            H.position, H.orientation, H.twist, M.target_p, M.target_q, M.valid, M.oriented,
            M.params, M.log_belief, H.value, H.qvalue, H.target, H.assistance, H.belief,
            H.x_next, H.updated,
        ):  # fmt: skip
            s["error"] = ERR_BELIEF
            return 0.0
        top = 0
        for g in range(1, n):  # numpy.argmax: the first of equal tops
            if H.belief[g] > H.belief[top]:
                top = g
        s["top"] = top
        for g in range(n):
            shown[g] = H.belief[g]
        return hindsight_act(
            H.belief, top, H.assistance, H.model.scale, u, H.options[0] != 0.0, H.options[2],
            H.options[1] != 0.0, top_a, executed,
        )  # fmt: skip
    # DIRECT
    for j in range(6):
        top_a[j] = 0.0
        executed[j] = u[j]
    for g in range(n):
        shown[g] = 1.0 / n
    s["top"] = 0
    return 0.0


# --- the Python side --------------------------------------------------------------------------


@dataclass(frozen=True)
class Compiled:
    """A controller the step body runs as kernels.

    Attributes
    ----------
    name : str
    code : int
        Its code in :func:`control`.
    accepts : callable
        ``Controller -> bool``: whether this entry runs it.
    bundle : callable
        ``Controller -> bundle``: its live arrays, after its reset (and its restart).
    stand_in : callable
        ``n goals -> bundle`` of the same types, for a loop whose controller is another.
    """

    name: str
    code: int
    accepts: Callable[[Any], bool]
    bundle: Callable[[Any], tuple[Any, ...]]
    stand_in: Callable[[int], tuple[Any, ...]]


def _plain(c: object, cls: type) -> bool:
    """``c`` is a ``cls`` itself whose ``step`` is the class's (not replaced on the instance)."""
    return type(c) is cls and "step" not in vars(c)


def _accepts_dmp(c: object) -> bool:
    """A DMP controller on 3-D poses with orientation and a linear or sigmoid arbitration."""
    if not _plain(c, DMPController):
        return False
    assert isinstance(c, DMPController)
    dmp = c.skill.dmp
    constants = c.kernel_arrays().constants
    return dmp.dim == 3 and dmp.orientation is not None and constants[0]["transfer"] >= 0


def _dmp_stand_in(n: int) -> DMPBundle:
    one, three = np.zeros(1), np.zeros(3)
    skill = DMPSkill(one, one, np.zeros((1, 3)), three, one, one, np.zeros((1, 3)), three)
    movement = DMPMovement(
        np.zeros(n), np.zeros((n, 3)), np.zeros((n, 4)), np.zeros((n, 3, 3)),
        np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3)),
    )  # fmt: skip
    predictor = DMPPredictor(
        np.zeros(n), np.zeros((n, 2, 3)), np.zeros((n, 2, 4)), np.zeros((n, 1)),
        np.zeros((n, 1, 1)), np.zeros((n, 3, 3)), np.zeros(2), np.zeros((3, 1)),
        np.zeros((1, 3)), np.zeros(2), np.zeros((5, 3)), np.zeros((2, 3, 3)), np.zeros((n, 2)),
    )  # fmt: skip
    phases, distances, log_belief, belief, costs = (np.zeros(n) for _ in range(5))
    goals = DMPGoals(
        np.zeros((n, 6)), np.zeros((n, 6)), phases, distances, log_belief, belief, costs,
        predictor,
    )  # fmt: skip
    pose = DMPPose(*(np.zeros(n) for _ in range(3) for n in (3, 4)))
    scratch = DMPScratch(np.zeros(1), np.zeros(1), three, np.zeros(3), np.zeros(6))
    return DMPBundle(
        np.zeros(1, DMP_STATE), np.zeros(1, DMP_CONSTANTS), skill, movement, goals,
        np.ones(6), np.ones(6, dtype=np.bool_), pose, scratch,
    )  # fmt: skip


def _hindsight_arrays(a: HindsightArrays, options: np.ndarray, n: int) -> HindsightBundle:
    # The targets contiguous; the log-belief, the constants and the scale the predictor's own.
    model = a._replace(
        target_p=np.ascontiguousarray(a.target_p), target_q=np.ascontiguousarray(a.target_q),
        valid=np.ascontiguousarray(a.valid), oriented=np.ascontiguousarray(a.oriented),
    )  # fmt: skip
    return HindsightBundle(
        model, options, np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(6),
        np.zeros(3), np.zeros(n), np.zeros(n), np.zeros((n, 6)), np.zeros(3), np.zeros(4),
    )  # fmt: skip


def _hindsight_bundle(c: HindsightController) -> HindsightBundle:
    model = c.predictor.model
    if model is None or model.dim != 3 or not model.rotation:
        raise InvalidInputError(
            "compiled step: the hindsight controller needs 3-D poses with orientation"
        )
    options = np.array(
        [float(c.policy == "blend"), float(c.params.fix_magnitude), c.params.blend_margin]
    )
    arrays = c.predictor.kernel_arrays()
    return _hindsight_arrays(arrays, options, arrays.target_p.shape[0])


def _hindsight_stand_in(n: int) -> HindsightBundle:
    arrays = HindsightArrays(
        np.zeros((n, 1, 3)), np.zeros((n, 1, 4)), np.ones((n, 1), dtype=np.bool_),
        np.ones((n, 1), dtype=np.bool_), np.zeros(13), np.zeros(n), np.ones(6),
    )  # fmt: skip
    return _hindsight_arrays(arrays, np.zeros(3), n)


REGISTRY: tuple[Compiled, ...] = (
    Compiled(
        "direct", DIRECT,
        lambda c: _plain(c, DirectController) and c.predictor is None,
        lambda c: DirectBundle(np.zeros(1)), lambda n: DirectBundle(np.zeros(1)),
    ),
    Compiled("dmp", DMP, _accepts_dmp, lambda c: c.kernel_arrays(), _dmp_stand_in),
    Compiled(
        "hindsight", HINDSIGHT, lambda c: _plain(c, HindsightController), _hindsight_bundle,
        _hindsight_stand_in,
    ),
)  # fmt: skip
"""The compiled controllers, in the order of the fields of :class:`Bundles`."""


def compiled_kind(controller: Controller) -> int | None:
    """The registry code of the entry that runs ``controller``; None: it runs in Python."""
    for entry in REGISTRY:
        if entry.accepts(controller):
            return entry.code
    return None


class ControllerSlot:
    """The controller of the current subtask, as the step body takes it.

    Attributes
    ----------
    controller : Controller or None
    kind : int
        Its registry code (:data:`PYTHON` if no entry runs it).
    bundles : Bundles
        Its live arrays, and stand-ins for the other entries.
    goals : list of Goal
    """

    def __init__(self) -> None:
        self.controller: Controller | None = None
        self.kind = PYTHON
        self.goals: list[Goal] = []
        self.bundles = self._stand_ins(1)
        self._entry: Compiled | None = None

    @staticmethod
    def _stand_ins(n: int) -> Bundles:
        return Bundles(*(entry.stand_in(n) for entry in REGISTRY))  # type: ignore[arg-type]

    def take(
        self,
        controller: Controller,
        goals: Sequence[Goal],
        pose: Pose,
        kernels: Literal["use", "never", "required"] = "use",
    ) -> None:
        """Reset ``controller`` for ``goals`` from ``pose`` and make it the current one.

        Parameters
        ----------
        controller : Controller
        goals : sequence of Goal
        pose : Pose
        kernels : {"use", "never", "required"}, optional
            Whether the step body runs it by its registry entry where it has one
            (``use``), always through its own ``step`` (``never``: the reference the
            registry's entries are held to), or only by its entry (``required``).

        Raises
        ------
        InvalidInputError
            With ``required``, if no registry entry runs it.
        """
        entry = None
        if kernels != "never":
            entry = next((e for e in REGISTRY if e.accepts(controller)), None)
        if entry is None and kernels == "required":
            raise InvalidInputError(
                f"compiled episode: controller {type(controller).__name__} is not supported "
                "(see lfdassist.loop.REGISTRY)"
            )
        controller.reset(goals, pose)
        self.controller, self.goals, self._entry = controller, list(goals), entry
        self.kind = PYTHON if entry is None else entry.code
        bundles = self._stand_ins(len(goals))
        if entry is not None:
            bundles = bundles._replace(**{entry.name: entry.bundle(controller)})  # type: ignore[arg-type]
        self.bundles = bundles

    def restart(self, pose: Pose) -> None:
        """The current controller's restart after a pause (``DMPController.restart``)."""
        c = self.controller
        if not isinstance(c, DMPController) or self._entry is None:
            raise InvalidInputError("restart: only the DMP controller's kernels restart it")
        c.restart(pose)
        self.bundles = self.bundles._replace(**{self._entry.name: self._entry.bundle(c)})  # type: ignore[arg-type]

    def python_step(
        self, pose: Pose, u: np.ndarray, operated: bool, dt: float, top_a: np.ndarray,
        executed: np.ndarray, shown: np.ndarray, loop: np.ndarray,
    ) -> None:  # fmt: skip
        """``controller.step`` of a controller the step body does not run, into its arrays.

        Notes an operation of the device first (:func:`lfdassist.assist.notice_input`);
        sets ``loop["top"]``, ``loop["alpha"]`` and ``loop["restarted"]`` (its
        ``restarts`` count moved).
        """
        c = self.controller
        assert c is not None
        if operated:
            notice_input(c)
        restarts = getattr(c, "restarts", 0)
        out = c.step(pose, u.copy(), dt)
        for name, values, size in (("executed", out.executed, 6), ("assistive", out.assistive, 6)):
            if np.shape(values) != (size,):
                raise InvalidInputError(
                    f"{type(c).__name__}.step: {name} of shape {np.shape(values)}, expected "
                    f"({size},)"
                )
        if np.shape(out.belief) != shown.shape:
            raise InvalidInputError(
                f"{type(c).__name__}.step: belief of shape {np.shape(out.belief)}, expected "
                f"{shown.shape}"
            )
        executed[:] = out.executed
        top_a[:] = out.assistive
        shown[:] = out.belief
        s = loop[0]
        s["top"] = out.goal
        s["alpha"] = out.alpha
        s["restarted"] = getattr(c, "restarts", 0) != restarts

    def output(
        self, top_a: np.ndarray, executed: np.ndarray, shown: np.ndarray, loop: np.ndarray
    ) -> ControlOutput:
        """The last step as a :class:`~lfdassist.assist.ControlOutput` (copies)."""
        top = int(loop[0]["top"])
        return ControlOutput(
            executed.copy(), top_a.copy(), shown.copy(), float(loop[0]["alpha"]), top,
            self.goals[top].name,
        )  # fmt: skip
