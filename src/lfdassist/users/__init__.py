"""Simulated joystick users, their populations, and the demonstrator."""

from lfdassist.users._demonstrator import Demonstrator, DemonstratorParams
from lfdassist.users._lift import LIFT_FULL, LIFT_START, transit_lift
from lfdassist.users._params import (
    FINISH_MARGIN,
    PEOPLE,
    PEOPLE_SOURCES,
    POPULATIONS,
    STUCK_TIME,
    PathStyle,
    Population,
    UserParams,
    check_user_overrides,
    population,
    with_overrides,
)
from lfdassist.users._plans import LIFT_HEIGHT, subtask_plan
from lfdassist.users._task import GripperAction, UserTask
from lfdassist.users._user import SimulatedUser, UserAction

__all__ = [
    "FINISH_MARGIN",
    "LIFT_FULL",
    "LIFT_HEIGHT",
    "LIFT_START",
    "PEOPLE",
    "PEOPLE_SOURCES",
    "POPULATIONS",
    "STUCK_TIME",
    "Demonstrator",
    "DemonstratorParams",
    "GripperAction",
    "PathStyle",
    "Population",
    "SimulatedUser",
    "UserAction",
    "UserParams",
    "UserTask",
    "check_user_overrides",
    "population",
    "subtask_plan",
    "transit_lift",
    "with_overrides",
]
