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
from lfdassist.assist._dmp import DMPAssistConfig, DMPController
from lfdassist.command import CommandScale
from lfdassist.dmp import Skill
from lfdassist.errors import InvalidInputError

__all__ = ["CONTROLLERS", "dmp_config_from_params", "make_controller", "parse_value"]


def parse_value(text: str) -> Any:
    """Parse a parameter value: a number, ``true``/``false``, ``none``, or a word."""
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
        ``arbitration`` (``linear`` or ``sigmoid``), ``p_min``, ``p_max`` (linear) and
        ``sigmoid_center``, ``sigmoid_steepness`` (sigmoid).
    scale : CommandScale

    Returns
    -------
    DMPAssistConfig
    """
    names = {f.name for f in fields(DMPAssistConfig)} - {"arbitration", "scale"}
    unknown = set(params) - names - set(_DMP_ARBITRATION)
    if unknown:
        valid = ", ".join(sorted(names | set(_DMP_ARBITRATION)))
        raise InvalidInputError(
            f"dmp parameter {sorted(unknown)[0]!r} is unknown; valid names: {valid}"
        )
    kind = params.get("arbitration", "linear")
    try:
        if kind == "linear":
            arbitration: Any = LinearArbitration(
                float(params.get("p_min", 0.2)), float(params.get("p_max", 0.9))
            )
        elif kind == "sigmoid":
            arbitration = SigmoidArbitration(
                float(params.get("sigmoid_center", 0.55)),
                float(params.get("sigmoid_steepness", 10.0)),
            )
        else:
            raise InvalidInputError(f"arbitration: expected 'linear' or 'sigmoid', got {kind!r}")
        rest = {k: v for k, v in params.items() if k in names}
        return replace(DMPAssistConfig(arbitration=arbitration, scale=scale), **rest)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"dmp parameters: {exc}") from exc


def _make_dmp(skill: Skill | None, params: Mapping[str, Any], scale: CommandScale) -> Controller:
    if skill is None:
        raise InvalidInputError("method 'dmp' needs a skill")
    return DMPController(skill, dmp_config_from_params(params, scale))


CONTROLLERS: dict[str, Callable[[Skill | None, Mapping[str, Any], CommandScale], Controller]] = {
    "dmp": _make_dmp,
}
"""Controller constructors by method name: ``(skill, params, scale) -> Controller``."""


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
