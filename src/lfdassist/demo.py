"""A small built-in demonstration of the DMP controller, and its scripted user.

It records synthetic "lift, move over, lower" reaching demonstrations towards a bottle,
learns a skill from them with the goal stored in the bottle's frame, and lets a scripted
user drive a kinematic end effector towards one of three objects (bottle, cup, bowl) with
the DMP controller assisting. It reports the goal belief over time. The benchmarks time
the controllers against the same scripted user (:func:`scripted_command`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from lfdassist.assist import DMPController, Goal
from lfdassist.command import CommandScale
from lfdassist.dmp import Skill, fit_skill
from lfdassist.spatial import Pose, integrate_twist, pose_distance, quat_exp, slerp

__all__ = [
    "DemoRun",
    "demo_scene",
    "learn_demo_skill",
    "print_demo",
    "run_demo",
    "scripted_command",
    "synthetic_reach",
]


@dataclass(frozen=True, eq=False)
class _Recording:
    t: np.ndarray
    position: np.ndarray
    orientation: np.ndarray | None
    target: Pose | None


def _min_jerk(s: np.ndarray) -> np.ndarray:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


GRASP_IN_OBJECT = Pose(np.array([-0.06, 0.0, 0.06]), quat_exp(np.array([0.0, np.pi / 4, 0.0])))
"""Grasp pose of the synthetic demonstrations in the object's frame: 6 cm behind and above
its origin, the hand pitched 90 degrees (pointing forward)."""


def synthetic_reach(
    start: Pose, target: Pose, duration: float = 4.0, lift: float = 0.08, dt: float = 0.01
) -> _Recording:
    """A human-like reach: lift, move over, lower, with the wrist turning on the way.

    Parameters
    ----------
    start : Pose
        Start pose of the end effector (3-D with orientation).
    target : Pose
        Pose of the object; the goal is :data:`GRASP_IN_OBJECT` in its frame.
    duration : float, optional
        s.
    lift : float, optional
        Height of the mid-course lift above the straight line, m.
    dt : float, optional
        Sampling period, s.

    Returns
    -------
    A demonstration with ``t``, ``position`` (N, 3), ``orientation`` (N, 4), ``target``.
    """
    goal = target.compose(GRASP_IN_OBJECT)
    t = np.arange(round(duration / dt) + 1) * dt
    s = _min_jerk(t / duration)
    pos = start.position + s[:, None] * (goal.position - start.position)
    pos[:, 2] += lift * np.sin(np.pi * s)
    ori = slerp(start.quaternion, goal.quaternion, s)
    return _Recording(t, pos, ori, target)


def demo_scene() -> tuple[Pose, list[Goal]]:
    """Start pose and the three candidate objects of the built-in demonstration."""
    start = Pose([0.25, -0.25, 0.30], [0.0, 0.0, 0.0, 1.0])
    yaw = quat_exp(np.array([0.0, 0.0, 0.0]))
    goals = [
        Goal("bottle", Pose([0.55, 0.05, 0.05], yaw)),
        Goal("cup", Pose([0.50, -0.15, 0.05], yaw)),
        Goal("bowl", Pose([0.35, 0.25, 0.05], yaw)),
    ]
    return start, goals


def learn_demo_skill(n_demos: int = 4, seed: int = 0) -> Skill:
    """Learn the reach skill from ``n_demos`` synthetic demonstrations to varied bottles."""
    rng = np.random.default_rng(seed)
    start, goals = demo_scene()
    demos = []
    for _ in range(n_demos):
        offset = rng.uniform(-0.05, 0.05, 3) * [1, 1, 0]
        s = Pose(start.position + offset, start.quaternion)
        obj = Pose(goals[0].pose.position + rng.uniform(-0.05, 0.05, 3) * [1, 1, 0])
        demos.append(synthetic_reach(s, obj, duration=4.0 + rng.uniform(-0.5, 0.5)))
    return fit_skill(demos, n_basis=30, name="reach")


def scripted_command(
    rng: np.random.Generator, position: np.ndarray, target: np.ndarray, deflection: float = 0.6
) -> np.ndarray:
    """The scripted user's joystick command: translation at ``target``, noisy, slowing near it.

    The direction to ``target`` plus Gaussian noise (0.15 per axis, on the unit vector) is
    pushed at ``deflection``, scaled down linearly within 5 cm of the target.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of the direction noise (3 normal draws per call).
    position : numpy.ndarray, shape (3,)
        The end effector's position, m.
    target : numpy.ndarray, shape (3,)
        Where the user heads, m.
    deflection : float, optional
        Deflection far from the target, in ``[0, 1]``.

    Returns
    -------
    numpy.ndarray, shape (6,)
        Command in command space: translation axes, rotation axes zero.
    """
    delta = target - position
    dist = float(np.linalg.norm(delta))
    direction = delta / max(dist, 1e-9) + rng.normal(0.0, 0.15, 3)
    command = np.zeros(6)
    command[:3] = deflection * min(1.0, dist / 0.05) * direction / np.linalg.norm(direction)
    return command


@dataclass(frozen=True, eq=False)
class DemoRun:
    """Result of :func:`run_demo`: per-step times, beliefs, alphas and distances."""

    t: np.ndarray
    belief: np.ndarray
    alpha: np.ndarray
    distance: np.ndarray
    goal_names: list[str]
    intended: str
    reached: bool


def run_demo(
    intended: str = "bottle", dt: float = 0.01, max_time: float = 20.0, seed: int = 0
) -> DemoRun:
    """Drive towards ``intended`` with a scripted user and the DMP controller.

    The user (:func:`scripted_command`) pushes the joystick (translation mode only) at the
    intended goal's grasp position; the robot integrates the executed twist. Rotation comes
    from the assistance alone.
    """
    rng = np.random.default_rng(seed)
    skill = learn_demo_skill(seed=seed)
    start, goals = demo_scene()
    names = [g.name for g in goals]
    controller = DMPController(skill)
    controller.reset(goals, start)
    target = controller.goal_poses[names.index(intended)]
    scale = CommandScale()
    pose = start
    ts, beliefs, alphas, dists = [], [], [], []
    reached = False
    for k in range(int(max_time / dt)):
        command = scripted_command(rng, pose.position, target.position)
        out = controller.step(pose, command, dt)
        twist = scale.to_twist(out.executed)
        pose = integrate_twist(pose, twist, dt)
        ts.append((k + 1) * dt)
        beliefs.append(out.belief)
        alphas.append(out.alpha)
        dists.append(pose_distance(pose, target))
        if np.linalg.norm(target.position - pose.position) < 0.01:
            reached = True
            break
    return DemoRun(
        np.array(ts), np.array(beliefs), np.array(alphas), np.array(dists), names, intended, reached
    )


LOAD_NOTE = (
    "loading the DMP kernels with the first run (the first time on a machine: compiling "
    "them, about 15 s on a shared 2-core machine; cached on disk afterwards)"
)
"""What :func:`print_demo` says before its first run."""


def print_demo() -> None:
    """Run the demonstration towards each object in turn and print what happened."""
    from rich.console import Console
    from rich.table import Table

    console = Console()
    console.print(
        "[bold]lfdassist demo[/bold]: a reach skill learned from 4 synthetic demonstrations "
        "to a bottle (goal stored in the bottle's frame) assists a scripted user who drives "
        "a kinematic end effector in translation mode towards one of three objects."
    )
    # The first run compiles the DMP kernels the first time on a machine (16 s on the
    # loaded 2-core machine): said before it starts, not left as silence.
    console.print(LOAD_NOTE)
    started = time.perf_counter()
    for k, intended in enumerate(("bottle", "cup", "bowl")):
        run = run_demo(intended)
        if k == 0:
            console.print(f"  the first run is done ({time.perf_counter() - started:.1f} s)")
        table = Table(title=f"user heads for the {intended}")
        table.add_column("t (s)", justify="right")
        for name in run.goal_names:
            table.add_column(f"p({name})", justify="right")
        table.add_column("alpha", justify="right")
        table.add_column("distance (m)", justify="right")
        for i in np.unique(np.linspace(0, run.t.size - 1, 8).astype(int)):
            table.add_row(
                f"{run.t[i]:.2f}",
                *[f"{p:.3f}" for p in run.belief[i]],
                f"{run.alpha[i]:.2f}",
                f"{run.distance[i]:.3f}",
            )
        console.print(table)
        top = run.goal_names[int(np.argmax(run.belief[-1]))]
        correct = float(np.mean(np.argmax(run.belief, axis=1) == run.goal_names.index(intended)))
        console.print(
            f"  reached: {run.reached} after {run.t[-1]:.2f} s; final prediction {top!r}; "
            f"correct prediction on {100 * correct:.0f}% of steps"
        )
