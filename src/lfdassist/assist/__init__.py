"""Arbitration and the shared-control controllers, all behind one interface."""

from lfdassist.assist._base import ControlOutput, Controller, Goal, validate_step

__all__ = ["ControlOutput", "Controller", "Goal", "validate_step"]
