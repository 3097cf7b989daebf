"""Parameters of simulated joystick users and the populations they are drawn from."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Literal, get_args

import numpy as np

from lfdassist.errors import InvalidInputError

__all__ = [
    "FINISH_MARGIN",
    "LOOKAHEAD",
    "PEOPLE",
    "PEOPLE_SOURCES",
    "POPULATIONS",
    "STUCK_TIME",
    "PathStyle",
    "Population",
    "UserParams",
    "check_user_overrides",
    "population",
    "with_overrides",
]

FINISH_MARGIN = 3.0
"""A user who is rotating goes back to translation only once the position is off by more
than this many times its tolerance (a person finishes the turn in hand first)."""

STUCK_TIME = 4.0
"""How long a user keeps working in one mode without getting closer before trying the
other part of the error (translation or rotation) for as long, s."""

LOOKAHEAD = 0.04
"""Distance along the path ahead of the nearest point that the user aims at, m."""

PathStyle = Literal["straight", "lift", "axis"]
Population = Literal["demo-like", "direct", "axis", "novice", "expert", "mixed", "people"]
POPULATIONS: tuple[str, ...] = get_args(Population)


@dataclass(frozen=True)
class UserParams:
    """One simulated user's style.

    Parameters
    ----------
    style : {"lift", "straight", "axis"}
        Path shape: ``lift`` rises by ``lift`` over the straight line on the way (lift,
        move over, lower, as the demonstrations do); ``straight`` goes straight at the
        target; ``axis`` deflects one joystick axis at a time in translation (the one with
        the largest remaining error, kept until another is twice as large or it is
        done), the way joystick users often break a 3-D motion into single-axis moves;
        its rotations are single gestures like the others'.
    lift : float
        Height of the mid-course lift over the straight line, m.
    speed : float
        Preferred joystick deflection in ``(0, 1]``.
    min_speed : float
        Smallest deflection while fine positioning, in ``(0, speed]``.
    fine_radius : float
        Distance under which the user slows down proportionally, m.
    fine_angle : float
        Angle under which the user slows down rotations proportionally, rad.
    direction_noise : float
        Standard deviation of the direction error, rad (coloured: Ornstein-Uhlenbeck).
    magnitude_noise : float
        Relative standard deviation of the deflection (coloured).
    noise_time : float
        Correlation time of both noises, s.
    reaction_delay : float
        Age of the robot pose the user acts on, s.
    switch_dwell : float
        Time a mode switch costs (releasing the handle, pressing the button, re-gripping), s.
    press_gap : float
        Time between the two presses of a switch that needs two (the button cycles
        translation -> rotation -> gripper), s: a double press adds this to
        ``switch_dwell``, not a second dwell.
    pause_rate : float
        Spontaneous pauses per minute of operation.
    pause_mean : float
        Median pause duration, s (log-normal, so some pauses last over 1 s).
    position_tolerance : float
        Distance at which the user considers the position reached, m.
    angle_tolerance : float
        Angle at which the user considers the orientation reached, rad.
    patience : float
        Time the user keeps translating while the robot turns the wrist by itself before
        switching to rotation mode, s: the user's reaction to assistance that already
        does what they want.
    plan_pause : float
        Median planning pause before the first move towards each new subgoal (a plan
        step reached, the next begun; and the first), s (log-normal, spread 0.5 in log);
        0: none.
    rotation_speed : float
        Factor on the deflection in rotation (``speed`` and ``min_speed``), in ``(0, 1]``:
        people turn the wrist more slowly than they translate.
    rotation_noise : float
        Factor on the direction noise in rotation: a larger one makes rotations wander
        and need correcting; not while pouring (the fingers closed on a step without an
        upright axis: a person tilting a bottle of liquid watches it).
    check_every : float
        Intermittent (move-and-check) control: after this long moving without a break,
        the user releases the handle for ``check_time`` to look, s; 0: never.
    check_time : float
        Length of such a check, s.
    acceptance : float
        How far the robot may be off the user's own path (m) before the user steers back
        to it: within it, the user deflects along its path from where the robot is (an
        offset made by assistance or by the user's own drift stands); 0: the user always
        steers back onto its path. With ``patience`` (the wrist), the user's acceptance
        of assisted motion; both act on the pose the user sees, whatever the method.
    """

    style: PathStyle = "lift"
    lift: float = 0.08
    speed: float = 0.7
    min_speed: float = 0.15
    fine_radius: float = 0.06
    fine_angle: float = 0.4
    direction_noise: float = 0.15
    magnitude_noise: float = 0.1
    noise_time: float = 0.4
    reaction_delay: float = 0.2
    switch_dwell: float = 0.8
    press_gap: float = 0.2
    pause_rate: float = 1.5
    pause_mean: float = 0.8
    position_tolerance: float = 0.012
    angle_tolerance: float = 0.12
    patience: float = 1.0
    plan_pause: float = 0.0
    rotation_speed: float = 1.0
    rotation_noise: float = 1.0
    check_every: float = 0.0
    check_time: float = 0.3
    acceptance: float = 0.0

    def __post_init__(self) -> None:
        if self.style not in get_args(PathStyle):
            raise InvalidInputError(
                f"user style: expected 'lift', 'straight' or 'axis', got {self.style!r}"
            )
        for f in fields(self):
            if f.name == "style":
                continue
            value = getattr(self, f.name)
            if not (np.isfinite(value) and value >= 0):
                raise InvalidInputError(f"user parameter {f.name}: expected >= 0, got {value}")
        if not 0 < self.rotation_speed <= 1:
            raise InvalidInputError(
                f"user parameter rotation_speed: expected in (0, 1], got {self.rotation_speed}"
            )
        if not (0 < self.min_speed <= self.speed <= 1):
            raise InvalidInputError(
                f"user speeds: need 0 < min_speed <= speed <= 1, got {self.min_speed}, {self.speed}"
            )
        for name in (
            "fine_radius",
            "fine_angle",
            "noise_time",
            "position_tolerance",
            "angle_tolerance",
        ):
            if getattr(self, name) <= 0:
                raise InvalidInputError(f"user parameter {name}: expected > 0")


def _draw(rng: np.random.Generator, skill: str, style: PathStyle) -> UserParams:
    """One user of a skill level (``expert`` or ``novice``) and a path style."""
    expert = skill == "expert"
    return UserParams(
        style=style,
        lift=float(rng.uniform(0.05, 0.11)) if style == "lift" else 0.0,
        speed=float(rng.uniform(0.6, 0.9) if expert else rng.uniform(0.4, 0.7)),
        min_speed=float(rng.uniform(0.12, 0.2)),
        fine_radius=float(rng.uniform(0.04, 0.08)),
        direction_noise=float(rng.uniform(0.05, 0.15) if expert else rng.uniform(0.15, 0.3)),
        magnitude_noise=float(rng.uniform(0.05, 0.15)),
        noise_time=float(rng.uniform(0.3, 0.6)),
        reaction_delay=float(rng.uniform(0.15, 0.25) if expert else rng.uniform(0.25, 0.4)),
        switch_dwell=float(rng.uniform(0.5, 0.9) if expert else rng.uniform(0.9, 1.6)),
        pause_rate=float(rng.uniform(0.5, 1.5) if expert else rng.uniform(1.5, 3.0)),
        pause_mean=float(rng.uniform(0.5, 1.0) if expert else rng.uniform(0.8, 1.4)),
        patience=float(rng.uniform(0.8, 1.5) if expert else rng.uniform(0.3, 1.0)),
    )


PEOPLE: dict[str, tuple[float, float]] = {
    "speed": (0.45, 0.75),
    "min_speed": (0.12, 0.2),
    "fine_radius": (0.04, 0.08),
    "direction_noise": (0.25, 0.4),
    "magnitude_noise": (0.05, 0.15),
    "noise_time": (0.3, 0.6),
    "reaction_delay": (0.2, 0.35),
    "switch_dwell": (2.1, 2.8),
    "press_gap": (0.1, 0.3),
    "pause_rate": (0.5, 1.5),
    "pause_mean": (0.5, 1.0),
    "patience": (0.5, 1.5),
    "plan_pause": (3.6, 5.6),
    "rotation_speed": (0.5, 0.8),
    "rotation_noise": (4.0, 5.0),
    "check_every": (1.5, 3.0),
    "check_time": (0.2, 0.4),
}
"""The ``people`` population: each parameter uniform in its range (:data:`PEOPLE_SOURCES`
says where each comes from: a published value, or fitted to direct control)."""

PEOPLE_SOURCES: dict[str, str] = {
    "plan_pause": "FITTED to the completion time (103 s); behaviour: people look at the "
    "next goal before moving to it (Aronson et al., HRI 2018)",
    "switch_dwell": "FITTED to the switching share (17.4 %, Herlant et al., HRI 2016)",
    "rotation_noise": "set towards the inputs (2612; not reached, docs/users.md); "
    "behaviour: corrective rotation, the axis misjudged and corrected (mental rotation, "
    "Shepard and Metzler 1971); not while pouring",
    "direction_noise": "set towards the inputs (2612; not reached), with rotation_noise",
    "rotation_speed": "chosen 0.5-0.8, not fitted; behaviour: slower rotation (mental "
    "rotation time grows with the angle, Shepard and Metzler 1971)",
    "reaction_delay": "published: visual reaction and the perceptual-motor cycle, about "
    "0.2-0.3 s (Card, Moran and Newell 1983)",
    "press_gap": "published: a keystroke 0.1-0.3 s (keystroke-level model, Card, Moran "
    "and Newell 1980)",
    "check_every": "chosen 1.5-3 s, not fitted; behaviour: intermittent move-and-check "
    "control (Craik 1947; Miall, Weir and Stein 1993; Ferrell 1965 move-and-wait)",
    "check_time": "published: over the ~0.17 s refractory delay between corrections "
    "(Miall, Weir and Stein 1993); 0.2-0.4 s",
    "pause_rate": "no published rate for this task: the expert range, not fitted",
    "pause_mean": "no published value: the expert range, not fitted",
    "acceptance": "no published value: 0 (steers back at once, as the other "
    "populations); a sensitivity parameter (--user acceptance=0.03)",
    "patience": "no published value: 0.5-1.5 s; a sensitivity parameter",
    "style": "half lift (like the demonstrations), half straight, as `mixed`",
    "lift": "as the other populations (5-11 cm), not fitted",
    "speed": "as the other populations (0.45-0.75), not fitted",
    "min_speed": "as the other populations, not fitted",
    "fine_radius": "as the other populations, not fitted",
    "fine_angle": "the default (0.4 rad), not fitted",
    "magnitude_noise": "as the other populations, not fitted",
    "noise_time": "as the other populations, not fitted",
    "position_tolerance": "the default (12 mm; the task's steps set their own)",
    "angle_tolerance": "the default (0.12 rad; the task's steps set their own)",
}
"""Where each parameter of the ``people`` population comes from (docs/users.md)."""


def _draw_people(rng: np.random.Generator, style: PathStyle) -> UserParams:
    """One user of the people-calibrated population, of a path style."""
    values = {name: float(rng.uniform(lo, hi)) for name, (lo, hi) in PEOPLE.items()}
    lift = float(rng.uniform(0.05, 0.11)) if style == "lift" else 0.0
    return UserParams(style=style, lift=lift, **values)


def population(name: str, n: int, seed: int = 0) -> list[UserParams]:
    """Draw ``n`` users of a population, reproducibly.

    Parameters
    ----------
    name : {"demo-like", "direct", "axis", "novice", "expert", "mixed", "people"}
        ``demo-like``: paths that lift like the demonstrations, half experts; ``direct``:
        straight at the goal, half experts; ``axis``: one joystick axis at a time, half
        experts; ``novice`` / ``expert``: one skill level, half lift and half straight;
        ``mixed``: as the paper's pilot, half with robotics experience, half lift and half
        straight; ``people``: calibrated to people on direct control (:data:`PEOPLE`,
        :data:`PEOPLE_SOURCES`), half lift and half straight.
    n : int
        Number of users.
    seed : int, optional

    Returns
    -------
    list of UserParams
    """
    if name not in POPULATIONS:
        raise InvalidInputError(
            f"population: expected one of {', '.join(POPULATIONS)}, got {name!r}"
        )
    if n < 1:
        raise InvalidInputError(f"population: expected at least one user, got {n}")
    rng = np.random.default_rng(seed)
    users = []
    for i in range(n):
        skill = {"novice": "novice", "expert": "expert"}.get(
            name, "expert" if i % 2 == 0 else "novice"
        )
        if name == "demo-like":
            style: PathStyle = "lift"
        elif name == "direct":
            style = "straight"
        elif name == "axis":
            style = "axis"
        else:
            style = "lift" if (i // 2) % 2 == 0 else "straight"
        users.append(_draw_people(rng, style) if name == "people" else _draw(rng, skill, style))
    return users


def _override(params: UserParams, name: str, value: object) -> object:
    """The value ``name`` takes under the override ``value`` (a number, or ``xF``)."""
    names = [f.name for f in fields(UserParams)]
    if name not in names:
        raise InvalidInputError(
            f"user parameter {name!r}: unknown; expected one of {', '.join(names)}"
        )
    current = getattr(params, name)
    if name == "style":
        if value not in get_args(PathStyle):
            raise InvalidInputError(
                f"user parameter style: expected 'lift', 'straight' or 'axis', got {value!r}"
            )
        return value
    text = value.strip() if isinstance(value, str) else None
    try:
        if text is not None and text[:1] in ("x", "*"):
            factor = float(text[1:])
            if not np.isfinite(factor):
                raise ValueError(text)
            return float(current) * factor
        if isinstance(value, bool):
            raise ValueError(value)
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"user parameter {name}: expected a number or a factor xF (e.g. x0.8), got {value!r}"
        ) from None
    return number


def with_overrides(params: UserParams, overrides: Mapping[str, object]) -> UserParams:
    """``params`` with some parameters set or scaled, checked.

    Parameters
    ----------
    params : UserParams
    overrides : mapping of str to number or str
        Per parameter name: a number sets it; a text ``xF`` (or ``*F``) multiplies the
        user's own value by ``F`` (so a population keeps its spread); ``style`` takes a
        path style's name.

    Returns
    -------
    UserParams

    Raises
    ------
    InvalidInputError
        For an unknown name, a value that is not a number or ``xF``, or a result that
        is not a valid user (e.g. ``speed`` over 1), naming the parameter.
    """
    if not overrides:
        return params
    changes = {name: _override(params, name, value) for name, value in overrides.items()}
    try:
        return replace(params, **changes)  # type: ignore[arg-type]
    except InvalidInputError as exc:
        shown = ", ".join(f"{k}={v}" for k, v in overrides.items())
        raise InvalidInputError(f"user overrides {shown}: {exc}") from None


def check_user_overrides(overrides: Mapping[str, object]) -> None:
    """Refuse overrides with an unknown name or a value that is no number or ``xF``."""
    for name, value in overrides.items():
        _override(UserParams(), name, value)
