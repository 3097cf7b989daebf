"""The user's input device: the Kinova 3-axis joystick and its control modes."""

from lfdassist.joystick._kinova import JoystickMode, JoystickOutput, KinovaJoystick, check_axes

__all__ = ["JoystickMode", "JoystickOutput", "KinovaJoystick", "check_axes"]
