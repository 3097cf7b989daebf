"""The questionnaire after each method: items, scales, the default item list, checking.

The default is the paper's four statements on a 7-point Likert scale (1 = strongly
disagree, 7 = strongly agree), optionally the raw NASA-TLX (six subscales, 0-100 in
steps of 5) and the SUS (ten statements, 1-5), and a free-text comment. A study's item
list can come from a JSON file::

    {"items": [{"id": "control", "text": "I felt in control.", "scale": "likert7"}, ...],
     "nasa_tlx": false, "sus": false, "comments": true}
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

from lfdassist.errors import InvalidInputError

__all__ = [
    "PAPER_ITEMS",
    "SCALES",
    "Item",
    "check_answers",
    "default_items",
    "items_from_dicts",
    "load_items",
]

SCALES: dict[str, tuple[int, int, int] | None] = {
    "likert7": (1, 7, 1),
    "sus5": (1, 5, 1),
    "tlx": (0, 100, 5),
    "text": None,
}
"""Scale name -> (lowest, highest, step) of an answer; None for free text."""


@dataclass(frozen=True)
class Item:
    """One questionnaire item.

    Attributes
    ----------
    id : str
        Column name in the analysis (letters, digits, ``_``).
    text : str
        What the participant reads.
    scale : str
        One of :data:`SCALES`.
    required : bool
        Whether an answer is needed (free text is optional by default).
    """

    id: str
    text: str
    scale: str = "likert7"
    required: bool = True


PAPER_ITEMS = (
    Item("control", "I felt in control."),
    Item("did_what_wanted", "The robot did what I wanted."),
    Item("quick", "I was able to complete the tasks quickly"),
    Item("prefer", "I prefer to use this control method."),
)
"""The paper's four statements (its Table II), 7-point Likert scale."""

_TLX = (
    ("tlx_mental", "Mental demand: how mentally demanding was the task?"),
    ("tlx_physical", "Physical demand: how physically demanding was the task?"),
    ("tlx_temporal", "Temporal demand: how hurried or rushed was the pace of the task?"),
    ("tlx_performance", "Performance: how successful were you in doing the task? (0 = perfect)"),
    ("tlx_effort", "Effort: how hard did you have to work to reach your level of performance?"),
    ("tlx_frustration", "Frustration: how insecure, irritated, stressed or annoyed were you?"),
)
_SUS = (
    "I think that I would like to use this system frequently.",
    "I found the system unnecessarily complex.",
    "I thought the system was easy to use.",
    "I think that I would need the support of a technical person to be able to use this system.",
    "I found the various functions in this system were well integrated.",
    "I thought there was too much inconsistency in this system.",
    "I would imagine that most people would learn to use this system very quickly.",
    "I found the system very cumbersome to use.",
    "I felt very confident using the system.",
    "I needed to learn a lot of things before I could get going with this system.",
)
_ID = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def default_items(nasa_tlx: bool = False, sus: bool = False, comments: bool = True) -> list[Item]:
    """The paper's statements, then the optional raw NASA-TLX and SUS, then a comment."""
    items = list(PAPER_ITEMS)
    if nasa_tlx:
        items += [Item(i, t, "tlx") for i, t in _TLX]
    if sus:
        items += [Item(f"sus_{k + 1}", t, "sus5") for k, t in enumerate(_SUS)]
    if comments:
        items.append(Item("comments", "Comments (optional)", "text", required=False))
    return items


def items_from_dicts(raw: object, where: str) -> list[Item]:
    """Items from their JSON form (a list of objects), checked; ``where`` names the source."""
    if not isinstance(raw, list) or not raw:
        raise InvalidInputError(f"{where}: 'items' must be a non-empty list")
    items: list[Item] = []
    for k, entry in enumerate(raw):
        if not isinstance(entry, Mapping):
            raise InvalidInputError(f"{where}: item {k + 1} is not an object")
        unknown = set(entry) - {"id", "text", "scale", "required"}
        if unknown:
            raise InvalidInputError(f"{where}: item {k + 1} has unknown keys {sorted(unknown)}")
        ident, text = entry.get("id"), entry.get("text")
        scale = entry.get("scale", "likert7")
        if not isinstance(ident, str) or not _ID.match(ident):
            raise InvalidInputError(f"{where}: item {k + 1}: 'id' must be a name, got {ident!r}")
        if not isinstance(text, str) or not text.strip():
            raise InvalidInputError(f"{where}: item {ident!r}: 'text' must be non-empty text")
        if scale not in SCALES:
            raise InvalidInputError(
                f"{where}: item {ident!r}: scale {scale!r} is not one of {', '.join(SCALES)}"
            )
        required = entry.get("required", scale != "text")
        if not isinstance(required, bool):
            raise InvalidInputError(f"{where}: item {ident!r}: 'required' must be true or false")
        items.append(Item(ident, text, scale, required))
    ids = [i.id for i in items]
    if len(set(ids)) != len(ids):
        raise InvalidInputError(f"{where}: item ids repeat: {ids}")
    return items


def load_items(path: str | os.PathLike[str]) -> list[Item]:
    """The item list of a questionnaire file (format in the module docstring)."""
    p = Path(path)
    try:
        raw = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidInputError(f"{p}: cannot read the questionnaire: {exc}") from exc
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{p}: not JSON: {exc}") from exc
    if not isinstance(raw, Mapping):
        raise InvalidInputError(f"{p}: expected an object with 'items'")
    unknown = set(raw) - {"items", "nasa_tlx", "sus", "comments"}
    if unknown:
        raise InvalidInputError(f"{p}: unknown keys {sorted(unknown)}")
    items = items_from_dicts(raw.get("items", [asdict(i) for i in PAPER_ITEMS]), str(p))
    extra = default_items(
        bool(raw.get("nasa_tlx", False)), bool(raw.get("sus", False)), bool(raw.get("comments"))
    )
    items += [i for i in extra if i.id not in {j.id for j in PAPER_ITEMS}]
    ids = [i.id for i in items]
    if len(set(ids)) != len(ids):
        raise InvalidInputError(f"{p}: item ids repeat: {ids}")
    return items


def check_answers(items: list[Item], form: Mapping[str, str]) -> tuple[dict[str, str], list[str]]:
    """The answers of a submitted form, and what is wrong with it (empty when nothing).

    Parameters
    ----------
    items : list of Item
    form : mapping of str to str
        Item id -> the submitted text.

    Returns
    -------
    (dict of str to str, list of str)
        The answers to store (as text; an empty optional item is left out) and one
        message per item that is unanswered or out of range.
    """
    answers: dict[str, str] = {}
    problems: list[str] = []
    for item in items:
        value = str(form.get(item.id, "")).strip()
        bounds = SCALES[item.scale]
        if not value:
            if item.required:
                problems.append(f'"{item.text}" is not answered')
            continue
        if bounds is None:
            answers[item.id] = value[:5000]
            continue
        low, high, step = bounds
        try:
            number = int(value)
        except ValueError:
            problems.append(f'"{item.text}": {value!r} is not a whole number')
            continue
        if not (low <= number <= high) or (number - low) % step:
            problems.append(
                f'"{item.text}": {number} is out of range (expected {low} to {high}'
                + (f" in steps of {step})" if step != 1 else ")")
            )
            continue
        answers[item.id] = str(number)
    return answers, problems
