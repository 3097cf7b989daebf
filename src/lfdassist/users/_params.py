"""Parameters of simulated joystick users and the populations they are drawn from."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Literal, get_args

import numpy as np

from lfdassist.errors import InvalidInputError

__all__ = ["POPULATIONS", "PathStyle", "Population", "UserParams", "population"]

PathStyle = Literal["straight", "lift", "axis"]
Population = Literal["demo-like", "direct", "axis", "novice", "expert", "mixed"]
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


def population(name: str, n: int, seed: int = 0) -> list[UserParams]:
    """Draw ``n`` users of a population, reproducibly.

    Parameters
    ----------
    name : {"demo-like", "direct", "axis", "novice", "expert", "mixed"}
        ``demo-like``: paths that lift like the demonstrations, half experts; ``direct``:
        straight at the goal, half experts; ``axis``: one joystick axis at a time, half
        experts; ``novice`` / ``expert``: one skill level, half lift and half straight;
        ``mixed``: as the paper's pilot, half with robotics experience, half lift and half
        straight.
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
        users.append(_draw(rng, skill, style))
    return users
