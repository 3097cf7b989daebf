"""Recording the example data set again (maintainers: ``make examples``).

``python -m lfdassist.examples._build [FOLDER]`` writes the files of
:data:`lfdassist.examples.EXAMPLES` (default: that folder, the shipped one) from the
shipped demonstrations and one simulated user's run on the default scene.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from lfdassist._atomic import write_text_atomic
from lfdassist.assist import make_controller
from lfdassist.command import AXES, CommandScale
from lfdassist.episode import run_episode
from lfdassist.examples._copy import EXAMPLES
from lfdassist.sim import make_world
from lfdassist.skills import DATA
from lfdassist.tasks import goal_frame, paper_layout
from lfdassist.users import SimulatedUser, population

__all__ = ["build_examples"]


def _csv(frame: pd.DataFrame, path: Path) -> None:
    write_text_atomic(path, frame.to_csv(index=False, float_format="%.6g"))


def build_examples(folder: Path = EXAMPLES, seed: int = 0) -> list[Path]:
    """Write ``goals.json``, ``reach1.csv``, ``reach2.csv`` and ``log.csv`` into ``folder``.

    The demonstrations are the shipped reach demonstrations 1 (the default scene) and 2;
    the log is the reach subtask of user 0 of the ``direct`` population (``seed``) under
    direct control on the default scene, with the user's twist as ``vx..wz``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    layout = paper_layout()
    goals = {
        "goals": [
            {
                "name": name,
                "position": [round(float(v), 6) for v in pose.position],
                "orientation": [round(float(v), 6) for v in pose.quaternion],
            }
            for name, pose in (
                ("bottle", goal_frame(layout.bottle.pose.position)),
                ("cup", goal_frame(layout.cup.pose.position)),
                ("bowl", goal_frame(layout.bowl.pose.position)),
            )
        ]
    }
    written = [folder / "goals.json"]
    write_text_atomic(written[0], json.dumps(goals, indent=2) + "\n")
    for k in (1, 2):
        demo = pd.read_parquet(DATA / "demos" / f"reach_{k:02d}.parquet")
        written.append(folder / f"reach{k}.csv")
        _csv(demo, written[-1])
    world = make_world("kinematic", layout)
    world.reset(layout)
    user = SimulatedUser(population("direct", 1, seed=seed)[0], seed=seed)
    log = run_episode(world, layout, user, lambda _: make_controller("direct"), 120.0).log
    reach = log[log["subtask"] == 0].reset_index(drop=True)
    out = reach[["t", "x", "y", "z", "qx", "qy", "qz", "qw"]].copy()
    out["t"] -= out["t"].iloc[0]
    twist = CommandScale().to_twist(reach[[f"cmd_{a}" for a in AXES]].to_numpy())
    for j, axis in enumerate(AXES):
        out[axis] = np.round(twist[:, j], 9)
    written.append(folder / "log.csv")
    _csv(out, written[-1])
    return written


if __name__ == "__main__":
    for path in build_examples(Path(sys.argv[1]) if len(sys.argv) > 1 else EXAMPLES):
        print(f"wrote {path}")
