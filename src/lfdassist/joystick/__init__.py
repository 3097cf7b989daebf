"""The user's input device: the Kinova 3-axis joystick and its control modes."""

from lfdassist.joystick._kinova import JoystickMode, JoystickOutput, KinovaJoystick

__all__ = ["JoystickMode", "JoystickOutput", "KinovaJoystick"]
