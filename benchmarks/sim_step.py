"""Time of one 100 Hz control step of the simulated Mico, and the model's accuracy.

Timed (per control step, one core, after a warm-up, over a scripted trial so that every
step sees a fresh state: reaching, grasping, carrying, pouring, returning):

- MuJoCo ``physics + IK``: the Jacobian, the damped least-squares solve with limits, and
  the five 2 ms physics substeps (``MujocoWorld._move``), i.e. what the real robot's driver
  and the arm do in one period;
- MuJoCo ``world.step``: the above plus gripper, grasp, liquid, subtask logic and the
  ``Observation``;
- kinematic ``world.step``: the same task on the ideal twist integrator.

Also printed: the forward-kinematics error of the MuJoCo model against Kinova's DH table
(500 random postures) and the twist-tracking error over the test motions of
``tests/test_sim_control.py``.

Run: ``.venv/bin/python benchmarks/sim_step.py``
"""

from __future__ import annotations

import platform
import time

import mujoco
import numpy as np
from threadpoolctl import threadpool_limits

from lfdassist.sim import (
    DT,
    JOINT_LOWER,
    JOINT_NAMES,
    JOINT_UPPER,
    KinematicWorld,
    MujocoWorld,
    ScriptedOperator,
    TaskWorld,
    dh_forward,
    pose_velocity,
)

REPEATS = 3


def report(label: str, samples: np.ndarray) -> None:
    """Print statistics of per-step times ``samples`` (s)."""
    us = 1e6 * samples
    print(
        f"{label:<30} mean {us.mean():7.1f} us  median {np.median(us):7.1f}  "
        f"p99 {np.percentile(us, 99):7.1f}  max {us.max():8.1f}  "
        f"({100 * us.mean() / (1e6 * DT):.1f}% of the 10 ms period)"
    )


def time_trial(world: TaskWorld, core_only: bool) -> np.ndarray:
    """Per-step times (s) over ``REPEATS`` scripted trials."""
    samples = []
    for _ in range(REPEATS):
        obs = world.reset()
        operator = ScriptedOperator(world.layout)
        while not obs.success and obs.t < 60.0:
            twist, gripper = operator.act(obs)
            if core_only:
                start = time.perf_counter()
                world._move(twist)  # physics + IK alone
                samples.append(time.perf_counter() - start)
                # the rest of the step, untimed (the arm has already moved)
                world._move = lambda _twist: None  # type: ignore[method-assign]
                obs = world.step(twist, gripper)
                del world._move
            else:
                start = time.perf_counter()
                obs = world.step(twist, gripper)
                samples.append(time.perf_counter() - start)
    return np.array(samples[100:])


def fk_error() -> float:
    world = MujocoWorld()
    m, d = world.model, world.data
    adr = [int(m.joint(n).qposadr[0]) for n in JOINT_NAMES]
    site = m.site("end_effector").id
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(JOINT_LOWER), JOINT_LOWER, -np.pi)
    hi = np.where(np.isfinite(JOINT_UPPER), JOINT_UPPER, np.pi)
    worst = 0.0
    for q in rng.uniform(lo, hi, (500, 6)):
        d.qpos[adr] = q
        mujoco.mj_kinematics(m, d)
        worst = max(worst, float(np.linalg.norm(d.site_xpos[site] - dh_forward(q)[:3, 3])))
    return worst


def tracking_errors() -> tuple[float, float]:
    motions = [
        np.array([0.06, 0.0, 0.0, 0.0, 0.0, 0.0]),
        np.array([0.0, 0.05, -0.06, 0.0, 0.0, 0.0]),
        np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.25]),
        np.array([0.0, 0.0, 0.0, 0.25, 0.0, 0.0]),
        np.array([0.03, -0.03, -0.03, 0.0, -0.1, 0.1]),
    ]
    world = MujocoWorld()
    worst_lin, worst_ang = 0.0, 0.0
    for twist in motions:
        world.reset()
        trace = [world.step(twist) for _ in range(120)][20:]
        got = pose_velocity(trace[0].ee_pose, trace[-1].ee_pose, trace[-1].t - trace[0].t)
        scale = np.linalg.norm(twist)
        worst_lin = max(worst_lin, float(np.linalg.norm(got[:3] - twist[:3]) / scale))
        worst_ang = max(worst_ang, float(np.linalg.norm(got[3:] - twist[3:]) / scale))
    return worst_lin, worst_ang


def main() -> None:
    print(
        f"{platform.machine()}, {platform.python_implementation()} {platform.python_version()}, "
        f"MuJoCo {mujoco.__version__}, NumPy {np.__version__}; one thread"
    )
    report("MuJoCo physics + IK", time_trial(MujocoWorld(), core_only=True))
    report("MuJoCo world.step", time_trial(MujocoWorld(), core_only=False))
    report("kinematic world.step", time_trial(KinematicWorld(), core_only=False))
    print(f"FK, MuJoCo model vs Kinova DH, 500 postures: max {1e3 * fk_error():.3f} mm")
    lin, ang = tracking_errors()
    print(
        "twist tracking over the test motions (error / |twist|): "
        f"translation {100 * lin:.2f}%, rotation {100 * ang:.2f}%"
    )


if __name__ == "__main__":
    with threadpool_limits(limits=1):  # one BLAS thread: the cores are not oversubscribed
        main()
