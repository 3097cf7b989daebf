"""The session's trial runners and store without a server: the stop, a failing stage, bags.

The experimenter's stop reaches the teleop loop through its own stop request
(``TeleopLoop.stop_requested``), whether it comes during the run or before the loop
exists; a device that cannot be opened names that stage; what a killed server left of
trials that were not stored (a hidden bag being recorded, a bag without its row) is
removed at start, the bag of a stored trial is kept; ``--bags`` is refused without
``--robot``, and a robot runner takes no one bag for every run.
"""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from pathlib import Path

import numpy as np
import pytest

from lfdassist.session import (
    DeviceRunner,
    SessionStore,
    StudySettings,
    TrialControl,
    TrialError,
    default_items,
)
from lfdassist.sim import DT
from lfdassist.teleop import InputState


class Pushed:
    """A device pushed forward; at its ``stop_at``-th poll the experimenter presses stop."""

    def __init__(self, control: TrialControl, stop_at: int | None) -> None:
        self.control = control
        self.stop_at = stop_at
        self.polls = 0
        self.closed = False

    def poll(self) -> InputState:
        self.polls += 1
        if self.polls == self.stop_at:
            self.control.request_stop()
        return InputState(np.array([0.0, 0.8, 0.0]), False, False, True)

    def close(self) -> None:
        self.closed = True


def test_the_experimenters_stop_ends_the_loop_at_its_next_step() -> None:
    control = TrialControl()
    devices: list[Pushed] = []

    def device() -> Pushed:
        devices.append(Pushed(control, stop_at=30))
        return devices[-1]

    runner = DeviceRunner("keyboard", device_factory=device, realtime=False)
    outcome = runner.run("direct", 0, 0, 20.0, "kinematic", practice=False, control=control)
    # The 30th poll is the 30th step's: that step runs, the loop stops before the 31st.
    assert len(outcome.log) == 30 and devices[0].polls == 30
    assert outcome.stopped == f"stopped by the experimenter at t = {30 * DT:.2f} s"
    assert not outcome.metrics["success"]
    assert devices[0].closed


def test_a_stop_before_the_loop_ends_it_before_its_first_step_and_says_so() -> None:
    control = TrialControl()
    control.request_stop("the server's shutdown")  # while the run was still starting
    device = Pushed(control, stop_at=None)
    runner = DeviceRunner("keyboard", device_factory=lambda: device, realtime=False)
    with pytest.raises(TrialError) as caught:
        runner.run("direct", 0, 0, 20.0, "kinematic", practice=False, control=control)
    assert str(caught.value) == (
        "running the trial failed: stopped by the server's shutdown before its first step"
    )
    assert device.polls == 0 and device.closed


def test_a_device_that_cannot_be_opened_names_its_stage() -> None:
    def broken() -> object:
        raise OSError("no such device: /dev/input/js0")

    runner = DeviceRunner("gamepad", device_factory=broken, realtime=False)
    with pytest.raises(TrialError) as caught:
        runner.run("dmp", 0, 0, 5.0, "kinematic", practice=True)
    assert caught.value.stage == "opening the input device"
    assert str(caught.value) == (
        "opening the input device failed: OSError: no such device: /dev/input/js0"
    )


def _bag(folder: Path) -> Path:
    folder.mkdir(parents=True)
    (folder / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    return folder


def test_what_a_killed_server_left_of_unstored_trials_is_removed(tmp_path: Path) -> None:
    store = SessionStore(tmp_path / "s.sqlite")
    store.create_study(
        StudySettings(
            name="bags",
            methods=("direct", "dmp"),
            trials=1,
            practice_time=1.0,
            max_time=2.0,
            participants=2,
            backend="kinematic",
            items=tuple(default_items()),
        )
    )
    store.enrol("P01")
    store.consent("P01")
    step = store.next_step("P01")
    log = store.logs_folder / "P01" / "m1_practice00_a0.parquet"
    log.parent.mkdir(parents=True)
    log.write_bytes(b"PAR1")
    kept = _bag(store.bag_of(log))
    assert kept == log.with_name("m1_practice00_a0.bag")
    relative = str(log.relative_to(tmp_path))
    assert store.add_trial("P01", step, relative, {"success": 1})
    recording = _bag(store.new_bag(log.with_name("m1_trial00_a0.parquet")))
    assert recording.name.startswith(".m1_trial00_a0.bag.") and recording.suffix == ".bag"
    orphan = _bag(store.bag_of(log.with_name("m1_trial00_a0.parquet")))
    elsewhere = _bag(tmp_path / "mine.bag")  # not in a participant's folder: not ours
    removed = store.remove_partial_writes()
    assert sorted(removed) == sorted([recording, orphan])
    assert not recording.exists() and not orphan.exists()
    assert (kept / "metadata.yaml").is_file() and log.is_file() and elsewhere.is_dir()
    assert store.remove_partial_writes() == []
    store.close()


def test_bags_are_a_robot_option_and_one_bag_per_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from typer.testing import CliRunner

    from lfdassist.errors import InvalidInputError
    from lfdassist.session import RobotRunner
    from lfdassist.session.command import session_app
    from lfdassist.teleop import RobotOptions

    pytest.importorskip("uvicorn", reason="the session extra is not installed")
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(session_app, ["serve", "--db", "x.sqlite", "--bags"])
    assert isinstance(result.exception, InvalidInputError)
    assert str(result.exception) == "--bags: only with --robot"
    assert list(tmp_path.iterdir()) == []  # refused before the database is created
    options = RobotOptions(
        robot="ros1:m1n6s200",
        input="joy",
        goals=None,
        tf_goals=False,
        bag=Path("one.bag"),
        dry_run=True,
        home=False,
        joy_axes="-0,1,2",
        joy_buttons="0,1",
        pose_topic=None,
    )
    with pytest.raises(InvalidInputError) as caught:
        RobotRunner(options)
    assert str(caught.value) == "--bag: one bag per run; session serve takes --bags"
