"""Simulated users under direct control: how long the task takes and how they spend it.

For each population, ``N`` users (seeded) each do the whole three-subtask task once under
direct control in the default scene (kinematic backend). Reported per population: mean
completion time, share of the time spent switching modes, mode switches, total joystick
input (per-step deflection summed over 100 Hz steps) and the mean deflection on steps
with input. The paper's direct-control trials took 103 s with 2612 total inputs; able-
bodied Jaco users spend about 17 % of their time switching modes (Herlant et al. 2016).

Run: ``.venv/bin/python benchmarks/users_direct.py [--record docs/data/users/direct.json]``
(``--record FILE`` also writes the table as docs/users.md shows it, a record:
``docs/data/README.md``; ``--backend mujoco`` runs the MuJoCo world).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from lfdassist.assist import make_controller
from lfdassist.episode import run_episode
from lfdassist.sim import make_world
from lfdassist.tasks import paper_layout
from lfdassist.users import POPULATIONS, SimulatedUser, population

N = 12


def main(backend: str = "kinematic", record: Path | None = None) -> None:
    layout = paper_layout()
    rows = []
    begin = time.perf_counter()
    print(f"{N} users per population, direct control, {backend} backend, default scene")
    print(
        f"{'population':<10} {'success':>8} {'time s':>14} {'switching':>10} {'switches':>9} "
        f"{'inputs':>14} {'deflection':>11}"
    )
    for name in POPULATIONS:
        times, shares, switches, inputs, deflections, ok = [], [], [], [], [], 0
        for i, params in enumerate(population(name, N, seed=0)):
            world = make_world(backend, layout)  # type: ignore[arg-type]
            world.reset(layout)
            ep = run_episode(
                world,
                layout,
                SimulatedUser(params, seed=i),
                lambda _: make_controller("direct"),
                max_time=240.0,
            )
            log = ep.log
            ok += ep.final.success
            times.append(ep.final.t)
            shares.append(float(np.mean(log["state"] == "switching")))
            switches.append(int(log["switched"].sum()))
            inputs.append(float(log["deflection"].sum()))
            active = log["deflection"] > 0
            deflections.append(float(log.loc[active, "deflection"].mean()))
        print(
            f"{name:<10} {ok:>5}/{N:<2} {np.mean(times):7.1f} ± {np.std(times):4.1f} "
            f"{100 * np.mean(shares):9.1f}% {np.mean(switches):9.1f} "
            f"{np.mean(inputs):7.0f} ± {np.std(inputs):4.0f} {np.mean(deflections):11.2f}"
        )
        rows.append(
            (
                name,
                f"{ok}/{N}",
                f"{np.mean(times):.1f} ± {np.std(times):.1f}",
                f"{100 * np.mean(shares):.1f} %",
                f"{np.mean(switches):.1f}",
                f"{np.mean(inputs):.0f} ± {np.std(inputs):.0f}",
                f"{np.mean(deflections):.2f}",
            )
        )
    wall = time.perf_counter() - begin
    print(f"wall time {wall:.1f} s")
    if record is not None:  # docs/users.md's table (docs/data/README.md)
        from lfdassist._records import duration, write_record

        write_record(
            record,
            f"{N} users per population under direct control, {backend} backend, the Python "
            "loop: mean ± SD over the users",
            ("population", "success", "completion time (s)", "time switching modes")
            + ("mode switches", "total input", "mean deflection"),
            rows,
            figures={"wall": duration(wall)},
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backend", default="kinematic", help="kinematic or mujoco")
    parser.add_argument("--record", type=Path, help="also write the table as a record (JSON)")
    args = parser.parse_args()
    with threadpool_limits(limits=1):  # one BLAS thread: the cores are not oversubscribed
        main(args.backend, args.record)
