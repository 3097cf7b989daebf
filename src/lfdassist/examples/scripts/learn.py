"""Learn a reach skill from the two example demonstrations (README: "Use it from Python").

Run in a folder holding the example data set (``lfdassist examples copy .``); writes
``reach.json`` and prints how far the learned goal is from where each demonstration ended.
"""

from __future__ import annotations

import numpy as np

from lfdassist import Skill, fit_skill, read_trajectory


def main() -> None:
    """Fit, save, load back, and compare the goal with the demonstrations' ends."""
    demos = [read_trajectory(p) for p in ("reach1.csv", "reach2.csv")]  # target_* columns
    skill = fit_skill(demos, n_basis=50)  # the goal is stored in the target's frame
    skill.save("reach.json")
    skill = Skill.load("reach.json")
    errors = []
    for demo in demos:
        assert demo.target is not None
        goal = skill.goal_for(demo.target)  # the goal at this demonstration's target
        errors.append(float(np.linalg.norm(goal.position - demo.position[-1])))
    print(
        f"learned reach.json: duration {skill.duration:.2f} s (demonstrations "
        f"{', '.join(f'{d.t[-1] - d.t[0]:.2f}' for d in demos)} s)"
    )
    print(f"goal to each demonstration's end: max {1e3 * max(errors):.2f} mm")


if __name__ == "__main__":
    main()
