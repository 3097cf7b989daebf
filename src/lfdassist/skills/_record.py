"""Recording demonstrations of the three skills with the demonstrator, in simulation.

The demonstrator teleoperates the whole task with direct control (as the paper's
researcher did) on the default layout and on randomised ones, from varied start poses.
Each subtask becomes one demonstration table (the columns of :mod:`lfdassist.io`)
carrying the pose of the object it went to (``target_*`` columns), so that
``lfdassist learn`` stores its goal relative to that object.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from lfdassist.assist import make_controller
from lfdassist.episode import run_episode
from lfdassist.errors import LfdassistError
from lfdassist.io import Trajectory, read_trajectory, write_trajectory
from lfdassist.sim import DT, World, make_world
from lfdassist.spatial import Pose, quat_angle, quat_conjugate, quat_log, quat_multiply
from lfdassist.tasks import SceneLayout, goal_frame, paper_layout, random_layout
from lfdassist.users import Demonstrator

__all__ = [
    "SKILLS",
    "SKILL_TARGETS",
    "read_demonstrations",
    "record_demonstrations",
    "write_demonstrations",
]

SKILLS = ("reach", "pour", "return")
"""The skills, one per subtask, in task order."""

SKILL_TARGETS = {"reach": "bottle", "pour": "bowl", "return": "bottle_spot"}
"""The object each skill's demonstrations go to."""


def _target_pose(skill: str, layout: SceneLayout) -> Pose:
    """The goal frame (as the candidates' ones) of the object a skill's demonstration went to."""
    if skill == "reach":
        return goal_frame(layout.bottle.pose.position)
    if skill == "pour":
        return goal_frame(layout.bowl.pose.position)
    return goal_frame(layout.spot_poses()["bottle_spot"].position)


def _move_to(world: World, target: Pose, seconds: float = 3.0) -> None:
    """Bring the hand to ``target`` before recording (not part of any demonstration)."""
    obs = world.step(np.zeros(6), 0.0)
    for _ in range(round(seconds / DT)):
        dp = target.position - obs.ee_pose.position
        rot = 2.0 * quat_log(
            quat_multiply(target.quaternion, quat_conjugate(obs.ee_pose.quaternion))
        )
        twist = np.concatenate([np.clip(2.0 * dp, -0.15, 0.15), np.clip(2.0 * rot, -0.3, 0.3)])
        obs = world.step(twist, 0.0)


def moving_span(position: np.ndarray, quat: np.ndarray) -> slice:
    """Span of samples from the first to the last that moved.

    Drops the still ends of a recorded subtask (the first mode switch, closing the
    fingers), so that a demonstration starts and ends with the movement.

    Parameters
    ----------
    position : numpy.ndarray, shape (n, 3)
        End-effector positions, m.
    quat : numpy.ndarray, shape (n, 4)
        End-effector orientations, unit quaternions ``(qx, qy, qz, qw)``.

    Returns
    -------
    slice
        Of the samples from the first that moved by more than 0.01 mm or 1e-4 rad to
        the one after the last; all of them if none moved.
    """
    step = np.linalg.norm(np.diff(position, axis=0), axis=1)
    turn = quat_angle(quat[1:], quat[:-1])
    moving = np.flatnonzero((step > 1e-5) | (turn > 1e-4))
    if moving.size == 0:
        return slice(0, position.shape[0])
    return slice(int(moving[0]), int(moving[-1]) + 2)


def record_demonstrations(
    n: int = 6, backend: str = "kinematic", seed: int = 0, max_time: float = 240.0
) -> dict[str, list[Trajectory]]:
    """Record ``n`` demonstrations of every skill.

    The first uses the default layout from the home pose; the others random layouts
    (:func:`lfdassist.tasks.random_layout`) and start poses up to 5 cm from home.

    Parameters
    ----------
    n : int, optional
        Demonstrations per skill.
    backend : {"kinematic", "mujoco"}, optional
    seed : int, optional
    max_time : float, optional
        Limit of one run, s.

    Returns
    -------
    dict of str to list of Trajectory
        Per skill, its demonstrations (``t`` from 0, poses, the twist, the fingers, the
        target).
    """
    rng = np.random.default_rng(seed)
    demos: dict[str, list[Trajectory]] = {s: [] for s in SKILLS}
    attempt = 0
    while len(demos["reach"]) < n:
        if attempt > 3 * n:
            raise LfdassistError(
                f"demonstrations: only {len(demos['reach'])} of {n} runs succeeded"
            )
        layout = paper_layout() if attempt == 0 else random_layout(int(rng.integers(2**31)))
        world = make_world(backend, layout)
        obs = world.reset(layout)
        if attempt > 0:
            offset = rng.uniform(-0.05, 0.05, 3)
            _move_to(world, Pose(obs.ee_pose.position + offset, obs.ee_pose.quaternion))
        attempt += 1
        episode = run_episode(
            world, layout, Demonstrator(), lambda _: make_controller("direct"), max_time
        )
        if not episode.final.success:
            continue
        log = episode.log
        for skill in SKILLS:
            part = log[log["subtask"] == SKILLS.index(skill)]
            pos = part[["x", "y", "z"]].to_numpy()
            quat = part[["qx", "qy", "qz", "qw"]].to_numpy()
            keep = moving_span(pos, quat)
            t = part["t"].to_numpy()[keep]
            demos[skill].append(
                Trajectory(
                    t - t[0],
                    pos[keep],
                    quat[keep],
                    twist=part[["vx", "vy", "vz", "wx", "wy", "wz"]].to_numpy()[keep],
                    gripper=part["gripper"].to_numpy()[keep],
                    target=_target_pose(skill, layout),
                    source=f"{skill} demonstration {len(demos[skill]) + 1}",
                )
            )
    return demos


def write_demonstrations(
    demos: Mapping[str, Sequence[Trajectory]], folder: str | os.PathLike[str]
) -> list[Path]:
    """Write demonstrations as ``<skill>_<k>.parquet`` files in ``folder``."""
    paths = []
    for skill, items in demos.items():
        for k, demo in enumerate(items, start=1):
            path = Path(folder) / f"{skill}_{k:02d}.parquet"
            write_trajectory(demo, path)
            paths.append(path)
    return paths


def read_demonstrations(folder: str | os.PathLike[str]) -> dict[str, list[Trajectory]]:
    """Read the ``<skill>_<k>.parquet`` files of ``folder``, per skill."""
    out: dict[str, list[Trajectory]] = {}
    for skill in SKILLS:
        files = sorted(Path(folder).glob(f"{skill}_*.parquet"))
        out[skill] = [read_trajectory(p) for p in files]
    return out
