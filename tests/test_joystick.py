"""The Kinova joystick: mode cycling and axis mapping."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfdassist.assist._direct import DirectController
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.joystick._kinova import JoystickMode, KinovaJoystick
from lfdassist.spatial import Pose

AXES = np.array([0.3, -0.7, 0.5])  # left-right, front-back, twist


def test_modes_cycle_on_button_presses() -> None:
    joy = KinovaJoystick()
    assert joy.mode is JoystickMode.TRANSLATION
    modes = []
    for _ in range(4):
        out = joy.read(np.zeros(3), button=True)
        assert out.switched
        modes.append(out.mode)
        assert not joy.read(np.zeros(3), button=False).switched
    assert modes == [
        JoystickMode.ROTATION,
        JoystickMode.GRIPPER,
        JoystickMode.TRANSLATION,
        JoystickMode.ROTATION,
    ]
    assert joy.mode_switches == 4
    joy.reset()
    assert joy.mode_switches == 0 and joy.mode is JoystickMode.TRANSLATION


def test_holding_the_button_switches_once() -> None:
    joy = KinovaJoystick()
    outs = [joy.read(AXES, button=True) for _ in range(5)]
    assert [o.switched for o in outs] == [True, False, False, False, False]
    assert joy.mode_switches == 1
    np.testing.assert_array_equal(outs[0].command, 0.0)  # the press tick moves nothing
    np.testing.assert_array_equal(outs[1].command, [0, 0, 0, *AXES])  # held: rotation mode


def test_axis_mapping_per_mode() -> None:
    joy = KinovaJoystick()
    out = joy.read(AXES)
    np.testing.assert_array_equal(out.command, [0.3, -0.7, 0.5, 0.0, 0.0, 0.0])
    assert out.gripper == 0.0
    joy.read(np.zeros(3), button=True)
    out = joy.read(AXES)
    np.testing.assert_array_equal(out.command, [0.0, 0.0, 0.0, 0.3, -0.7, 0.5])
    joy.read(np.zeros(3), button=True)
    joy.read(np.zeros(3))
    out = joy.read(AXES)
    assert out.mode is JoystickMode.GRIPPER
    np.testing.assert_array_equal(out.command, 0.0)
    assert out.gripper == 0.5  # the twist axis; positive closes


def test_joystick_drives_direct_control() -> None:
    joy = KinovaJoystick(JoystickMode.ROTATION)
    ctrl = DirectController()
    pose = Pose([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])
    ctrl.reset([Goal("g", Pose([0.3, 0.0, 0.0]))], pose)
    out = ctrl.step(pose, joy.read(AXES).command, 0.01)
    np.testing.assert_array_equal(out.executed, [0, 0, 0, *AXES])


def test_joystick_refuses_bad_axes() -> None:
    joy = KinovaJoystick()
    with pytest.raises(InvalidInputError, match="shape"):
        joy.read([0.0, 0.0])
    with pytest.raises(InvalidInputError, match="NaN"):
        joy.read([np.nan, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match=r"\[-1, 1\]"):
        joy.read([1.5, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match="JoystickMode"):
        KinovaJoystick(mode=1)  # type: ignore[arg-type]


@settings(max_examples=100, deadline=None)
@given(
    readings=st.lists(
        st.tuples(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3), st.booleans()),
        max_size=30,
    )
)
def test_only_the_active_modes_axes_are_set(readings: list[tuple[list[float], bool]]) -> None:
    joy = KinovaJoystick()
    presses = 0
    previous = False
    for axes, button in readings:
        out = joy.read(axes, button)
        presses += button and not previous
        previous = button
        assert out.mode is list(JoystickMode)[presses % 3]
        if out.mode is not JoystickMode.TRANSLATION or out.switched:
            np.testing.assert_array_equal(out.command[:3], 0.0)
        if out.mode is not JoystickMode.ROTATION or out.switched:
            np.testing.assert_array_equal(out.command[3:], 0.0)
        if out.mode is not JoystickMode.GRIPPER or out.switched:
            assert out.gripper == 0.0
        assert np.all(np.isfinite(out.command))
    assert joy.mode_switches == presses


@pytest.mark.slow
def test_the_kernel_runs_as_python_with_the_jit_disabled() -> None:
    """``NUMBA_DISABLE_JIT=1`` runs the joystick's kernel as Python, with the same readings."""
    import os
    import subprocess
    import sys

    script = (
        "import numpy as np\n"
        "from lfdassist.joystick import KinovaJoystick\n"
        "j = KinovaJoystick()\n"
        "rng = np.random.default_rng(3)\n"
        "out = []\n"
        "for i in range(60):\n"
        "    r = j.read(rng.uniform(-1, 1, 3), button=bool(i % 7 == 0))\n"
        "    out.append([*r.command, r.gripper, r.mode.value, r.switched])\n"
        "print(repr(np.array(out, dtype=float).tolist()))\n"
    )
    runs = []
    for disabled in ("0", "1"):
        env = dict(os.environ, NUMBA_DISABLE_JIT=disabled)
        done = subprocess.run(
            [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
        )
        runs.append(np.array(eval(done.stdout)))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert runs[0][:, 7].max() == 2.0  # every mode was visited


def test_a_press_or_a_finger_command_is_operating_the_joystick() -> None:
    joystick = KinovaJoystick()
    assert not joystick.read([0.5, 0.0, 0.0]).operated  # a deflection is a command, not this
    assert joystick.read([0.0, 0.0, 0.0], True).operated  # press: rotation
    assert not joystick.read([0.0, 0.0, 0.0], False).operated
    assert joystick.read([0.0, 0.0, 0.0], True).operated  # press: gripper
    assert joystick.read([0.0, 0.0, 0.7], False).operated  # closing the fingers
    assert not joystick.read([0.0, 0.0, 0.0], False).operated
