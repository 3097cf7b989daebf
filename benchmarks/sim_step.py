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
(500 random postures), the twist-tracking error over the test motions of
``tests/test_sim_control.py`` and the scripted trial of ``tests/test_sim_task.py`` in
each backend (its time and the liquid). ``--record FILE`` also writes them as docs/sim.md's
table (a record, ``docs/data/README.md``).

Run: ``.venv/bin/python benchmarks/sim_step.py [--record docs/data/sim/measured.json]``
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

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
    run_scripted_trial,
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


def ms(samples: np.ndarray, median: bool = False) -> str:
    """``mean 0.18 ms, p99 0.40 ms`` (with the median: ``mean .., median .., p99 ..``)."""
    parts = [f"mean {1e3 * samples.mean():.2f} ms"]
    if median:
        parts.append(f"median {1e3 * np.median(samples):.2f} ms")
    return ", ".join([*parts, f"p99 {1e3 * np.percentile(samples, 99):.2f} ms"])


def scripted(backend: str) -> tuple[str, dict[str, str]]:
    """The scripted trial's outcome, as docs/sim.md states it, and its figures (README's)."""
    trace = run_scripted_trial(backend)
    done = next((o for o in trace if o.success), None)
    if done is None:
        return "the task not done in 60 s", {}
    last = trace[-1].liquid
    figures = {
        "time": f"{done.t:.1f} s",
        "bowl": f"{last.in_bowl:.1f} ml",
        "bottle": f"{trace[0].liquid.in_bottle:.0f} ml",
        "spilled": f"{last.spilled:.0f} ml",
    }
    bowl = figures["bowl"] + (f" of {figures['bottle']}" if backend == "mujoco" else "")
    text = (
        f"all three subtasks in {figures['time']}; {bowl} in the bowl, {figures['spilled']} spilled"
    )
    return text, {f"{backend}_{k}": v for k, v in figures.items()}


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


def fk_error() -> tuple[float, float]:
    """The largest position (m) and orientation (rad) error of the model's FK vs the DH's."""
    world = MujocoWorld()
    m, d = world.model, world.data
    adr = [int(m.joint(n).qposadr[0]) for n in JOINT_NAMES]
    site = m.site("end_effector").id
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(JOINT_LOWER), JOINT_LOWER, -np.pi)
    hi = np.where(np.isfinite(JOINT_UPPER), JOINT_UPPER, np.pi)
    worst, worst_angle = 0.0, 0.0
    for q in rng.uniform(lo, hi, (500, 6)):
        d.qpos[adr] = q
        mujoco.mj_kinematics(m, d)
        dh = dh_forward(q)
        worst = max(worst, float(np.linalg.norm(d.site_xpos[site] - dh[:3, 3])))
        rotation = d.site_xmat[site].reshape(3, 3).T @ dh[:3, :3]
        cos = np.clip((np.trace(rotation) - 1.0) / 2.0, -1.0, 1.0)
        worst_angle = max(worst_angle, float(np.arccos(cos)))
    return worst, worst_angle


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


def main(record: Path | None = None) -> None:
    print(
        f"{platform.machine()}, {platform.python_implementation()} {platform.python_version()}, "
        f"MuJoCo {mujoco.__version__}, NumPy {np.__version__}; one thread"
    )
    core = time_trial(MujocoWorld(), core_only=True)
    report("MuJoCo physics + IK", core)
    step = time_trial(MujocoWorld(), core_only=False)
    report("MuJoCo world.step", step)
    kinematic = time_trial(KinematicWorld(), core_only=False)
    report("kinematic world.step", kinematic)
    fk, fk_angle = fk_error()
    print(
        f"FK, MuJoCo model vs Kinova DH, 500 postures: max {1e3 * fk:.3f} mm, "
        f"{np.degrees(fk_angle):.4f} deg"
    )
    lin, ang = tracking_errors()
    print(
        "twist tracking over the test motions (error / |twist|): "
        f"translation {100 * lin:.2f}%, rotation {100 * ang:.2f}%"
    )
    outcomes = {b: scripted(b) for b in ("mujoco", "kinematic")}
    trials = {b: text for b, (text, _) in outcomes.items()}
    for backend, outcome in trials.items():
        print(f"scripted trial, {backend}: {outcome}")
    if record is not None:  # docs/sim.md's table (docs/data/README.md)
        from lfdassist._records import write_record

        script = "`.venv/bin/python benchmarks/sim_step.py`"
        rows = [
            ("FK of the MuJoCo model vs Kinova's DH table, 500 random postures",
             f"max {1e3 * fk:.2f} mm (D3 is 0.1231 m in the URDF, 0.1233 m in the DH "
             f"table), orientation {np.degrees(fk_angle):.3f}°",
             "`.venv/bin/pytest -q tests/test_sim_kinematics.py`; `benchmarks/sim_step.py`"),
            ("twist tracking, MuJoCo, 5 test motions from home (1.2 s each, mean velocity "
             "after 0.2 s)",
             f"error / \\|twist\\|: translation {100 * lin:.2f} %, rotation {100 * ang:.2f} % "
             "(test bound 5 %, also per step at the 95th percentile)",
             "`.venv/bin/pytest -q tests/test_sim_control.py -k tracks`; `benchmarks/sim_step.py`"),
            ("one control step, MuJoCo physics + IK (Jacobian, IK, 5 substeps)",
             ms(core, median=True), script),
            ("one `MujocoWorld.step` (with task logic and observation)", ms(step), "same"),
            ("one `KinematicWorld.step`", ms(kinematic), "same"),
            ("scripted trial, MuJoCo", trials["mujoco"],
             "`.venv/bin/pytest -q tests/test_sim_task.py`; `benchmarks/sim_step.py`"),
            ("scripted trial, kinematic", trials["kinematic"], "same"),
        ]  # fmt: skip
        write_record(
            record,
            f"the simulated world's accuracy and step time (MuJoCo {mujoco.__version__})",
            ("what", "result", "command"),
            rows,
            figures={k: v for _, figures in outcomes.values() for k, v in figures.items()},
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--record", type=Path, help="also write docs/sim.md's table (JSON)")
    args = parser.parse_args()
    with threadpool_limits(limits=1):  # one BLAS thread: the cores are not oversubscribed
        main(args.record)
