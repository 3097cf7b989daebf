"""Roll the example reach skill out towards the bottle (README: "Use it from the shell").

Run in a folder holding the example data set (``lfdassist examples copy .``); writes
``path.csv``, the open-loop trajectory from the recorded log's start pose to the skill's
goal at the bottle, and prints where it ends.
"""

from __future__ import annotations

import numpy as np

from lfdassist import Skill, Trajectory, read_goals, read_trajectory, write_trajectory


def main() -> None:
    """One rollout, 100 Hz, over the skill's own duration."""
    skill = Skill.load("skill.json")
    bottle = {g.name: g for g in read_goals("goals.json")}["bottle"]
    start = read_trajectory("log.csv").pose(0)  # where the recorded user started
    goal = skill.goal_for(bottle.pose)
    path = skill.dmp.rollout(start, goal, skill.duration, 0.01)
    write_trajectory(Trajectory(path.t, path.position, path.orientation), "path.csv")
    error = float(np.linalg.norm(path.position[-1] - goal.position))
    distance = float(np.linalg.norm(goal.position - start.position))
    print(f"rollout: {path.t.size} samples over {path.t[-1]:.2f} s -> path.csv")
    print(f"ends {1e3 * error:.2f} mm from the goal at the bottle, {1e3 * distance:.0f} mm away")


if __name__ == "__main__":
    main()
