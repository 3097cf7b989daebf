"""Predictors to evaluate, named by a label, a controller method and its parameters.

A predictor spec is the text ``[LABEL=]METHOD[:NAME=VALUE[,NAME=VALUE...]]``:

- ``METHOD`` is a method of :func:`lfdassist.assist.make_controller` (``dmp``,
  ``hindsight``, ``distance``, ...);
- ``NAME=VALUE`` are its parameters, each value parsed as the study's ``--param`` values:
  a number, ``true``/``false``, ``none``, or else a word;
- ``LABEL`` names the predictor in the tables and figures (default: the method, or the
  whole text when parameters are given). A label that is the name of another predictor
  (another method, or a goal predictor of the DMP controller that the spec does not
  select) is refused: ``cosine=dmp`` would label the DMP controller's default
  (trajectory) predictor "cosine"; ``cosine=dmp:predictor=cosine`` is what it means.

For example ``cosine=dmp:predictor=cosine``, ``traj=dmp:predictor=trajectory``,
``hindsight=hindsight:preset=additive`` or ``distance``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, get_args

from lfdassist.assist import parse_value
from lfdassist.errors import InvalidInputError

__all__ = ["DEFAULT_PREDICTORS", "PredictorSpec", "parse_predictor"]

_LABEL = re.compile(r"^[A-Za-z0-9_.+-]+$")
_SYNTAX = "expected [LABEL=]METHOD[:NAME=VALUE[,NAME=VALUE...]]"


@dataclass(frozen=True)
class PredictorSpec:
    """One predictor of an evaluation.

    Parameters
    ----------
    label : str
        Name in tables, files and figures (letters, digits, ``_ . + -``).
    method : str
        Method of :func:`lfdassist.assist.make_controller`.
    params : mapping of str to value, optional
        The method's parameters.
    """

    label: str
    method: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not _LABEL.match(self.label):
            raise InvalidInputError(
                f"predictor label {self.label!r}: expected letters, digits, '_', '.', '+' or '-'"
            )
        if not self.method:
            raise InvalidInputError(f"predictor {self.label!r}: expected a method")
        object.__setattr__(self, "params", dict(self.params))
        other = _names_another(self.label, self.method, self.params)
        if other is not None:
            raise InvalidInputError(f"predictor label {self.label!r} names {other}")

    @property
    def text(self) -> str:
        """The spec as :func:`parse_predictor` reads it back."""
        params = ",".join(f"{k}={v}" for k, v in self.params.items())
        return f"{self.label}={self.method}" + (f":{params}" if params else "")


def _names_another(label: str, method: str, params: Mapping[str, Any]) -> str | None:
    """Why ``label`` names another predictor than the spec's (in words), or None.

    A label names another predictor when it is, case aside, a method of
    :func:`lfdassist.assist.make_controller` other than ``method``, or a goal predictor of
    the DMP controller (``cosine``, ``trajectory``, ...) that the spec does not run (its
    method is not ``dmp``, or its parameters, preset included, select another one).
    """
    from lfdassist.assist import CONTROLLERS, PredictorName, dmp_config_from_params
    from lfdassist.command import CommandScale

    name = label.lower()
    if name in CONTROLLERS and name != method:
        return f"the method {name!r}, but the predictor runs {method!r}; choose another label"
    if name in get_args(PredictorName):
        if method != "dmp":
            return (
                f"the DMP controller's predictor {name!r}, but the predictor runs {method!r}; "
                "choose another label"
            )
        chosen = dmp_config_from_params(params, CommandScale()).predictor
        if chosen != name:
            return (
                f"the DMP controller's predictor {name!r}, but the parameters select "
                f"{chosen!r}; give dmp:predictor={name} or another label"
            )
    return None


def parse_predictor(text: str) -> PredictorSpec:
    """Read a predictor spec ``[LABEL=]METHOD[:NAME=VALUE[,NAME=VALUE...]]``.

    Parameters
    ----------
    text : str

    Returns
    -------
    PredictorSpec

    Raises
    ------
    InvalidInputError
        If the text does not follow the syntax; the message quotes it.
    """
    head, colon, tail = text.strip().partition(":")
    label, eq, method = head.partition("=")
    if not eq:
        label, method = "", head
    label, method = label.strip(), method.strip()
    if not method or (eq and not label):
        raise InvalidInputError(f"--predictor {text!r}: {_SYNTAX}")
    params: dict[str, Any] = {}
    if colon:
        for item in tail.split(","):
            name, sep, value = item.partition("=")
            if not sep or not name.strip() or not value.strip():
                raise InvalidInputError(
                    f"--predictor {text!r}: parameter {item.strip()!r}: expected NAME=VALUE"
                )
            if name.strip() in params:
                raise InvalidInputError(
                    f"--predictor {text!r}: parameter {name.strip()!r} given twice"
                )
            params[name.strip()] = parse_value(value)
    if not label:
        label = (
            method if not params else method + "-" + "-".join(f"{k}{v}" for k, v in params.items())
        )
        label = re.sub(r"[^A-Za-z0-9_.+-]", "_", label)
    try:
        return PredictorSpec(label, method, params)
    except InvalidInputError as exc:
        raise InvalidInputError(f"--predictor {text!r}: {exc}") from exc


DEFAULT_PREDICTORS: tuple[PredictorSpec, ...] = (
    PredictorSpec("dmp", "dmp"),
    PredictorSpec("hindsight", "hindsight"),
    PredictorSpec("distance", "distance"),
)
"""The predictors evaluated when none are given: the paper's DMP-cosine and its baselines."""
