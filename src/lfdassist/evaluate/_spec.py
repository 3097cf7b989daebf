"""Predictors to evaluate, named by a label, a controller method and its parameters.

A predictor spec is the text ``[LABEL=]METHOD[:NAME=VALUE[,NAME=VALUE...]]``:

- ``METHOD`` is a method of :func:`lfdassist.assist.make_controller` (``dmp``,
  ``hindsight``, ``distance``, ...);
- ``NAME=VALUE`` are its parameters, each value parsed as the study's ``--param`` values:
  a number, ``true``/``false``, ``none``, or else a word;
- ``LABEL`` names the predictor in the tables and figures (default: the method, or the
  whole text when parameters are given).

For example ``cosine=dmp``, ``traj=dmp:predictor=trajectory``,
``hindsight=hindsight:preset=additive`` or ``distance``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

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

    @property
    def text(self) -> str:
        """The spec as :func:`parse_predictor` reads it back."""
        params = ",".join(f"{k}={v}" for k, v in self.params.items())
        return f"{self.label}={self.method}" + (f":{params}" if params else "")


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
