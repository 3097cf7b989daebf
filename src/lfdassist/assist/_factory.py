"""Controllers by name, with their parameters given as ``NAME=VALUE`` strings.

The study and the command-line tool build controllers through :func:`make_controller`, so
that every method is selected the same way.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import fields, replace
from typing import Any

from lfdassist.assist._arbitration import LinearArbitration, SigmoidArbitration
from lfdassist.assist._base import Controller
from lfdassist.assist._direct import DirectController
from lfdassist.assist._dmp import DMPAssistConfig, DMPController
from lfdassist.assist._dmp_options import DMP_PRESETS
from lfdassist.assist._hindsight import HindsightController
from lfdassist.assist._targets import (
    DEFAULT_GRASP_ORIENTATION,
    DEFAULT_TARGETS,
    N_TARGETS,
    hindsight_targets,
)
from lfdassist.command import CommandScale
from lfdassist.dmp import Skill
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.predict import DistancePredictor, HindsightParams, TargetsFn
from lfdassist.spatial import Pose

__all__ = [
    "CONTROLLERS",
    "DMP_PRESETS",
    "dmp_config_from_params",
    "make_controller",
    "parse_value",
]


def parse_value(text: str) -> Any:
    """Parse a parameter's value given as text (``NAME=VALUE`` on a command line).

    Parameters
    ----------
    text : str

    Returns
    -------
    float, bool, None or str
        A number; ``true``/``false``; ``none``/``null``; otherwise the stripped word.
    """
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    try:
        return float(text)
    except ValueError:
        return text.strip()


_DMP_ARBITRATION = ("p_min", "p_max", "sigmoid_center", "sigmoid_steepness", "arbitration")


def dmp_config_from_params(params: Mapping[str, Any], scale: CommandScale) -> DMPAssistConfig:
    """Build a :class:`DMPAssistConfig` from named overrides.

    Parameters
    ----------
    params : mapping of str to value
        Any field of :class:`DMPAssistConfig` except ``arbitration`` and ``scale``, plus
        ``arbitration`` (``linear`` or ``sigmoid``), ``p_min``, ``p_max`` (linear),
        ``sigmoid_center``, ``sigmoid_steepness`` (sigmoid) and ``preset`` (a name of
        :data:`DMP_PRESETS`, whose values the other parameters override).
    scale : CommandScale

    Returns
    -------
    DMPAssistConfig
    """
    names = {f.name for f in fields(DMPAssistConfig)} - {"arbitration", "scale"}
    if "preset" in params:
        preset = params["preset"]
        if preset not in DMP_PRESETS:
            raise InvalidInputError(
                f"dmp parameter 'preset': expected one of {', '.join(DMP_PRESETS)}, got {preset!r}"
            )
        params = {**DMP_PRESETS[preset], **{k: v for k, v in params.items() if k != "preset"}}
    unknown = set(params) - names - set(_DMP_ARBITRATION)
    if unknown:
        valid = ", ".join(sorted(names | set(_DMP_ARBITRATION) | {"preset"}))
        raise InvalidInputError(
            f"dmp parameter {sorted(unknown)[0]!r} is unknown; valid names: {valid}"
        )
    kind = params.get("arbitration", "linear")
    try:
        if kind == "linear":
            arbitration: Any = LinearArbitration(
                _number("dmp", params, "p_min", 0.2), _number("dmp", params, "p_max", 0.9)
            )
        elif kind == "sigmoid":
            arbitration = SigmoidArbitration(
                _number("dmp", params, "sigmoid_center", 0.55),
                _number("dmp", params, "sigmoid_steepness", 10.0),
            )
        else:
            raise InvalidInputError(f"arbitration: expected 'linear' or 'sigmoid', got {kind!r}")
        rest = {k: v for k, v in params.items() if k in names}
        return replace(DMPAssistConfig(arbitration=arbitration, scale=scale), **rest)
    except InvalidInputError:
        raise
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"dmp parameters: {exc}") from exc


def _number(method: str, params: Mapping[str, Any], name: str, default: float) -> float:
    """Parameter ``name`` as a float; a value that is not a number is refused by name."""
    value = params.get(name, default)
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"{method} parameter {name!r}: expected a number, got {value!r}"
        ) from None


def _make_dmp(skill: Skill | None, params: Mapping[str, Any], scale: CommandScale) -> Controller:
    if skill is None:
        raise InvalidInputError("method 'dmp' needs a skill")
    return DMPController(skill, dmp_config_from_params(params, scale))


def _skill_targets(skill: Skill | None) -> TargetsFn | None:
    """With a skill, a goal's target is the skill's end-effector goal at that object."""
    if skill is None:
        return None

    def targets(goal: Goal) -> list[Pose]:
        return [skill.goal_for(goal.pose)]

    return targets


def _make_hindsight(
    skill: Skill | None, params: Mapping[str, Any], scale: CommandScale
) -> Controller:
    rest = dict(params)
    preset = str(rest.pop("preset", "fixed-magnitude"))
    policy = str(rest.pop("policy", "hindsight"))
    form = str(rest.pop("targets", DEFAULT_TARGETS))
    n_targets = rest.pop("n_targets", N_TARGETS)
    grasp_orientation = rest.pop("grasp_orientation", DEFAULT_GRASP_ORIENTATION)
    targets = hindsight_targets(skill, form, n_targets, grasp_orientation)
    constants = HindsightParams.preset(preset).replace(**rest)  # type: ignore[arg-type]
    return HindsightController(constants, policy, scale, targets)  # type: ignore[arg-type]


def _make_distance(
    skill: Skill | None, params: Mapping[str, Any], scale: CommandScale
) -> Controller:
    del scale
    unknown = set(params) - {"temperature", "rho"}
    if unknown:
        raise InvalidInputError(
            f"distance parameter {sorted(unknown)[0]!r} is unknown; valid names: rho, temperature"
        )
    predictor = DistancePredictor(
        **{k: _number("distance", params, k, 0.0) for k in params}, targets=_skill_targets(skill)
    )
    return DirectController(predictor)


def _make_direct(skill: Skill | None, params: Mapping[str, Any], scale: CommandScale) -> Controller:
    del skill, scale
    if params:
        raise InvalidInputError(f"method 'direct' takes no parameters, got {sorted(params)}")
    return DirectController()


CONTROLLERS: dict[str, Callable[[Skill | None, Mapping[str, Any], CommandScale], Controller]] = {
    "direct": _make_direct,
    "distance": _make_distance,
    "dmp": _make_dmp,
    "hindsight": _make_hindsight,
}
"""Controller constructors by method name: ``(skill, params, scale) -> Controller``.

``dmp``: the paper's method (needs a skill). ``hindsight``: Javdani et al.'s hindsight
optimization (``preset`` = ``fixed-magnitude`` or ``additive``, ``policy`` = ``hindsight`` or
``blend``, ``targets`` = ``set``, ``pose`` or ``position``, ``n_targets`` and
``grasp_orientation``, see :func:`~lfdassist.assist.hindsight_targets`, and any
:class:`~lfdassist.predict.HindsightParams` field). ``distance``: direct control that
reports the nearest-goal belief. ``direct``: direct control. With a skill, the distance
method targets the skill's end-effector goal at each object; the hindsight method a target
set per goal (``targets=set``, the default: the grasps around each object when reaching,
positions on a circle around each container when pouring, the spots when returning) or
that same end-effector goal (``targets=pose``).
"""


def make_controller(
    method: str,
    skill: Skill | None = None,
    params: Mapping[str, Any] | None = None,
    scale: CommandScale | None = None,
) -> Controller:
    """Build the controller of ``method`` (see :data:`CONTROLLERS`).

    Parameters
    ----------
    method : str
        Method name.
    skill : Skill, optional
        The skill, for methods that use one.
    params : mapping, optional
        Named parameter overrides of the method.
    scale : CommandScale, optional
        Command-space scale.

    Returns
    -------
    Controller
    """
    if method not in CONTROLLERS:
        raise InvalidInputError(
            f"method: expected one of {', '.join(sorted(CONTROLLERS))}, got {method!r}"
        )
    return CONTROLLERS[method](skill, params or {}, scale or CommandScale())
