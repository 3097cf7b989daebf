"""Simulated users, the demonstrator and the shipped skills in the simulated world."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from lfdassist.assist import make_controller
from lfdassist.cli import main
from lfdassist.dmp import Skill
from lfdassist.episode import run_episode
from lfdassist.io import read_trajectory
from lfdassist.sim import make_world
from lfdassist.skills import DATA, SKILLS, moving_span, read_demonstrations, shipped_skills
from lfdassist.tasks import SUBTASKS, candidate_goals, paper_layout
from lfdassist.users import Demonstrator, SimulatedUser, population

BACKENDS = ["kinematic", pytest.param("mujoco", marks=pytest.mark.slow)]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("style", ["demo-like", "direct"])
def test_users_do_the_whole_task_under_direct_control(backend: str, style: str) -> None:
    layout = paper_layout()
    params = population(style, 2, seed=0)[0]
    world = make_world(backend, layout)  # type: ignore[arg-type]
    world.reset(layout)
    episode = run_episode(
        world,
        layout,
        SimulatedUser(params, seed=1),
        lambda _: make_controller("direct"),
        max_time=200.0,
    )
    final = episode.final
    assert final.done == (True, True, True)
    assert final.in_bowl > 0.8 * layout.bottle.liquid - 1e-6
    assert final.spilled >= 0.0
    log = episode.log
    assert len(episode.subtask_starts) == 3
    # Joystick input is confined to one mode per step, and mode switches cost time.
    cmd = log[[f"cmd_{a}" for a in ("vx", "vy", "vz", "wx", "wy", "wz")]].to_numpy()
    assert not np.any(np.any(cmd[:, :3] != 0, axis=1) & np.any(cmd[:, 3:] != 0, axis=1))
    assert log["switched"].sum() >= 4
    assert 0.05 < float(np.mean(log["state"] == "switching")) < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
def test_the_demonstrator_does_the_task_in_both_backends(backend: str) -> None:
    layout = paper_layout()
    world = make_world(backend, layout)  # type: ignore[arg-type]
    world.reset(layout)
    episode = run_episode(world, layout, Demonstrator(), lambda _: make_controller("direct"), 120.0)
    assert episode.final.success
    assert "pausing" not in set(episode.log["state"])


def _own_goal(skill: Skill, name: str) -> tuple[object, list]:  # type: ignore[type-arg]
    layout = paper_layout()
    objects = make_world("kinematic", layout).reset(layout).objects
    sub = SUBTASKS[SKILLS.index(name)]
    return sub, list(candidate_goals(sub, objects, layout))


@pytest.mark.parametrize("name", SKILLS)
def test_shipped_skills_reach_their_goals(name: str) -> None:
    skills = shipped_skills()
    skill = skills[name]
    demos = read_demonstrations(DATA / "demos")[name]
    assert len(demos) >= 5
    # Applied to its own demonstrations' objects, from their starts, it reaches their ends.
    for demo in demos:
        roll = skill.dmp.rollout(demo.pose(0), skill.goal_for(demo.target), dt=0.02)
        assert np.linalg.norm(roll.position[-1] - demo.position[-1]) < 0.02
    # Applied to every candidate of its subtask in the default scene: it gets there smoothly.
    _, goals = _own_goal(skill, name)
    for goal in goals:
        target = skill.goal_for(goal.pose)
        roll = skill.dmp.rollout(skill.demo_start, target, dt=0.02)
        assert np.linalg.norm(roll.position[-1] - target.position) < 0.02
        assert np.max(np.linalg.norm(roll.velocity[:, :3], axis=1)) < 0.5  # m/s
        assert np.min(roll.position[:, 2]) > 0.0  # never under the table


@pytest.mark.slow
def test_demonstrations_record_and_learn_from_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["demos", "record", "--out", str(tmp_path / "demos"), "--n", "1"]) == 0
    # The recording's stage and its duration, on stderr (it was 6 s of silence).
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "the demonstrator records 1 demonstration(s) of each skill (kinematic)"
    assert re.fullmatch(r"  done \(\d+\.\d s\)", err[1]) and len(err) == 2
    files = sorted((tmp_path / "demos").glob("*.parquet"))
    assert [f.stem for f in files] == ["pour_01", "reach_01", "return_01"]
    demo = read_trajectory(files[1])
    assert demo.target is not None and demo.has_orientation and demo.twist is not None
    out = tmp_path / "reach.json"
    assert main(["learn", str(files[1]), "--out", str(out), "--n-basis", "30"]) == 0
    skill = Skill.load(out)
    assert np.linalg.norm(skill.goal_for(demo.target).position - demo.position[-1]) < 1e-9
    table = pd.read_parquet(files[1])
    assert {"t", "x", "qw", "vx", "wz", "gripper", "target_x"} <= set(table.columns)


def test_pouring_into_the_wrong_container_ends_the_run_as_lost() -> None:
    """The demonstrator pours into the cup although the task wants the bowl."""
    layout = paper_layout()
    world = make_world("kinematic", layout)
    world.reset(layout)
    episode = run_episode(
        world,
        layout,
        Demonstrator(),
        lambda _: make_controller("direct"),
        120.0,
        goal_names={"pour": "cup"},
    )
    final = episode.final
    assert episode.outcome == "liquid lost" and not final.success
    assert final.liquid.in_cup > 0.2 * layout.bottle.liquid
    # It ends as soon as the bowl can no longer get 80 %, long before the time limit.
    assert final.liquid.in_bowl + final.liquid.in_bottle < 0.8 * layout.bottle.liquid
    assert final.t < 100.0


def test_moving_span_drops_the_still_ends_of_a_recording() -> None:
    position = np.zeros((10, 3))
    position[4:7, 0] = [0.001, 0.002, 0.003]
    position[7:, 0] = 0.003
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (10, 1))
    # Samples 3 (the last at rest) to 6 (the first at the end pose).
    assert moving_span(position, quat) == slice(3, 7)
    assert moving_span(np.zeros((10, 3)), quat) == slice(0, 10)
    turned = quat.copy()
    turned[8:] = [0.0, 0.0, np.sin(1e-3), np.cos(1e-3)]  # a 2 mrad turn between 7 and 8
    assert moving_span(np.zeros((10, 3)), turned) == slice(7, 9)
