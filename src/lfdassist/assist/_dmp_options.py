"""The DMP controller's options, defined once.

:data:`OPTIONS` is the one table of the options of
:class:`~lfdassist.assist.DMPAssistConfig` (all but its ``arbitration`` and ``scale``):
each option's name, kind, choices (a ``Literal``, whose order gives the step kernel's
codes) or bounds, default, the ``DMP_CONSTANTS`` field it fills and how, and its value in
the ``paper`` preset. From it come the config's defaults and checks
(:func:`check_options`), the fill of the step kernel's constants by name
(:func:`fill_constants`), the kernel's codes (``assist/_dmp_step.py`` reads
:func:`codes`) and the presets (:data:`DMP_PRESETS`).

The kernel module reads the codes at its import, so this module's changes must start a
fresh compile cache (``_compile.source_digest`` hashes the modules marked below).
"""

# lfdassist: kernel constants

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from lfdassist.assist._blend import BlendMode
from lfdassist.errors import InvalidInputError
from lfdassist.predict import DEFAULT_ZERO_ASSIST_COST
from lfdassist.spatial import DEFAULT_RHO

__all__ = [
    "DEFAULTS",
    "DMP_PRESETS",
    "OPTIONS",
    "BlendAxes",
    "BlendMode",
    "CompareMode",
    "Evidence",
    "Motion",
    "Option",
    "PathAlignment",
    "PhaseMode",
    "PredictorName",
    "VelocityState",
    "check_options",
    "codes",
    "fill_constants",
]

# The choices of each option; a choice's kernel code is its position here.
BlendAxes = Literal["all", "active", "hybrid"]
Motion = Literal["rollout", "pursuit"]
CompareMode = Literal["active", "full"]
PhaseMode = Literal["progress", "clock", "leading"]
VelocityState = Literal["dmp", "robot"]
PredictorName = Literal["cosine", "trajectory", "cost-to-go", "promp"]
Evidence = Literal["step", "second", "deflection"]
PathAlignment = Literal["phase", "nearest"]

_UNSET = object()


@dataclass(frozen=True)
class Option:
    """One option of the DMP controller.

    Attributes
    ----------
    name : str
    kind : {"choice", "bool", "number", "optional number"}
    default : object
    choices : object
        The ``Literal`` of a ``choice`` (its order gives the kernel codes).
    low, high : float
        Bounds of a number; ``strict`` makes ``low`` exclusive; ``high`` is inclusive.
    unit : str
        For the messages (``" m"``, ``" s"`` ...).
    field : str or None
        The ``DMP_CONSTANTS`` field it fills (None: used in Python only).
    fill : {"value", "code", "equals", "share"}
        How: the value itself, the choice's code, whether it equals ``equals``, or the
        value times the skill's duration.
    equals : str
    paper : object
        Its value in the ``paper`` preset (unset: not part of the presets).
    """

    name: str
    kind: Literal["choice", "bool", "number", "optional number"]
    default: Any
    choices: Any = None
    low: float = -math.inf
    high: float = math.inf
    strict: bool = False
    unit: str = ""
    field: str | None = None
    fill: Literal["value", "code", "equals", "share"] = "value"
    equals: str = ""
    paper: Any = _UNSET

    @property
    def names(self) -> tuple[str, ...]:
        """The choices, in code order."""
        return tuple(get_args(self.choices))

    def check(self, value: object) -> None:
        """Refuse a value that this option cannot take, naming it."""
        if self.kind == "choice":
            if value not in self.names:
                valid = ", ".join(repr(c) for c in self.names)
                raise InvalidInputError(f"{self.name}: expected one of {valid}, got {value!r}")
            return
        if self.kind == "bool":
            if not isinstance(value, bool | np.bool_):
                raise InvalidInputError(f"{self.name}: expected true or false, got {value!r}")
            return
        if value is None and self.kind == "optional number":
            return
        ok = isinstance(value, int | float | np.floating | np.integer) and not isinstance(
            value, bool | np.bool_
        )
        number = float(value) if ok else math.nan  # type: ignore[arg-type]
        low_ok = number > self.low if self.strict else number >= self.low
        if not (ok and math.isfinite(number) and low_ok and number <= self.high):
            bound = f"{'>' if self.strict else '>='} {self.low:g}"
            if math.isfinite(self.high):
                bound += f" and <= {self.high:g}"
            raise InvalidInputError(
                f"{self.name}: expected a number {bound}{self.unit}, got {value!r}"
            )


_M, _S = " m", " s"
OPTIONS: dict[str, Option] = {
    o.name: o
    for o in (
        Option("alpha_max", "number", 1.0, low=0.0, high=1.0, strict=True, field="alpha_max",
               paper=1.0),
        Option("speed_weight", "bool", True, field="speed_weight", paper=False),
        Option("blend", "choice", "direction", BlendMode, field="direction", fill="equals",
               equals="direction"),
        Option("blend_axes", "choice", "hybrid", BlendAxes, field="blend_axes", fill="code",
               paper="all"),
        Option("motion", "choice", "pursuit", Motion, field="motion", fill="code",
               paper="rollout"),
        Option("lookahead", "number", 0.1, low=0.0, high=1.0, strict=True, field="lookahead"),
        Option("compare", "choice", "active", CompareMode, field="by_mode", fill="equals",
               equals="active"),
        Option("pause_limit", "number", 1.0, low=0.0, strict=True, unit=_S,
               field="pause_limit", paper=1.0),
        Option("phase", "choice", "leading", PhaseMode, field="phase_mode", fill="code",
               paper="progress"),
        Option("restart_on_pause", "bool", True, field="restart_on_pause"),
        Option("keep_belief_on_pause", "bool", True),
        Option("belief_floor", "optional number", 20.0, low=0.0),
        Option("zero_assist_cost", "number", DEFAULT_ZERO_ASSIST_COST, low=0.0, unit=" rad",
               field="zero_cost"),
        Option("goal_tolerance", "number", 0.02, low=0.0, strict=True, unit=_M,
               field="goal_tolerance"),
        Option("rho", "number", DEFAULT_RHO, low=0.0, unit=" m/rad", field="rho"),
        Option("handover_at_goal", "bool", True, field="handover_at_goal"),
        Option("velocity_state", "choice", "dmp", VelocityState, field="measure_velocity",
               fill="equals", equals="robot"),
        Option("predictor", "choice", "trajectory", PredictorName, field="predictor",
               fill="code"),
        Option("evidence", "choice", "second", Evidence, field="evidence", fill="code"),
        Option("rationality", "optional number", None, low=0.0),
        Option("path_scale", "number", 0.05, low=0.0, strict=True, unit=_M,
               field="path_scale"),
        Option("path_alignment", "choice", "nearest", PathAlignment, field="nearest",
               fill="equals", equals="nearest"),
        Option("path_resolution", "number", 0.001, low=0.0, unit=_M, field="path_resolution"),
        Option("path_lookahead", "number", 0.05, low=0.0, high=1.0,
               unit=" (a share of the skill's duration)", field="path_lookahead",
               fill="share"),
        Option("via_interval", "number", 0.1, low=0.0, strict=True, unit=_S,
               field="via_interval"),
    )
}  # fmt: skip
"""The DMP controller's options by name (``DMPAssistConfig``'s fields but ``arbitration``
and ``scale``; their meanings are in its docstring)."""


DEFAULTS: dict[str, Any] = {name: option.default for name, option in OPTIONS.items()}
"""Each option's default."""


def codes(name: str) -> dict[str, int]:
    """The step kernel's code of each choice of option ``name``."""
    return {choice: code for code, choice in enumerate(OPTIONS[name].names)}


def check_options(values: Mapping[str, object]) -> None:
    """Refuse any value of ``values`` (option name -> value) that its option cannot take."""
    for name, value in values.items():
        OPTIONS[name].check(value)


def fill_constants(constants: np.ndarray, values: Mapping[str, object], duration: float) -> None:
    """Fill the ``DMP_CONSTANTS`` record ``constants`` from the options, by field name.

    Parameters
    ----------
    constants : numpy.ndarray, shape (1,), dtype DMP_CONSTANTS
    values : mapping
        Every option's value, by name.
    duration : float
        The skill's duration, s (for the options given as a share of it).
    """
    record = constants[0]
    for option in OPTIONS.values():
        if option.field is None:
            continue
        value = values[option.name]
        if option.fill == "code":
            record[option.field] = codes(option.name)[value]  # type: ignore[index]
        elif option.fill == "equals":
            record[option.field] = value == option.equals
        elif option.fill == "share":
            record[option.field] = value * duration  # type: ignore[operator]
        else:
            record[option.field] = value


DMP_PRESETS: dict[str, dict[str, Any]] = {
    "paper": {o.name: o.paper for o in OPTIONS.values() if o.paper is not _UNSET},
    "sound": {o.name: o.default for o in OPTIONS.values() if o.paper is not _UNSET},
}
"""The DMP method's arbitration forms (``--param dmp.preset=NAME``); other parameters
given with a preset override its values. ``paper``: Algorithm 1's literal assistance (the
DMP's open-loop velocity at the estimated phase, the 6-DoF blend, no speed weight, no cap,
a 1 s pause limit, the phase of eqs. 3-4). ``sound``, the defaults of
:class:`DMPAssistConfig`: the closed-loop pursuit of each goal's rollout, the 6-DoF blend
while the user translates and the rotation blend while the user rotates, weighted by the
DMP's speed, and the leading phase (docs/study.md says why)."""
