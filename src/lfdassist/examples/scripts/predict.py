"""Goal prediction over the recorded log, by each method (README: "Use it from the shell").

Run in a folder holding the example data set (``lfdassist examples copy .``). The log is a
simulated user reaching for the bottle; each method's belief is replayed over it and the
script prints, per method, how often the top goal was the bottle and the final belief.
"""

from __future__ import annotations

import numpy as np

from lfdassist import CommandScale, Skill, make_controller, read_goals, read_trajectory, replay


def main() -> None:
    """Replay the DMP, hindsight and nearest-distance predictors over ``log.csv``."""
    scale = CommandScale()
    skill = Skill.load("skill.json")
    goals = read_goals("goals.json")
    log = read_trajectory("log.csv")
    for method in ("dmp", "hindsight", "distance"):
        controller = make_controller(method, skill, scale=scale)
        table = replay(log, goals, controller, scale)
        share = float(np.mean(table["goal"] == "bottle"))
        final = ", ".join(f"{g.name} {table[f'p_{g.name}'].iloc[-1]:.2f}" for g in goals)
        print(
            f"{method}: bottle on top {100 * share:.0f} % of {len(table)} samples; "
            f"final belief {final}"
        )


if __name__ == "__main__":
    main()
