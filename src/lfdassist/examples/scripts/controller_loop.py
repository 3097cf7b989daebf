"""A controller in closed loop with the simulated arm (README: "Use it from Python").

A scripted user pushes the joystick straight at the bottle's grasp pose (translation only,
full deflection) while the DMP controller blends its assistance in, 100 Hz, for at most
10 s in the kinematic world. Run in a folder holding the example data set
(``lfdassist examples copy .``); prints where the hand ended, the belief and the mean ``alpha`` (the
assistance's share).
"""

from __future__ import annotations

import numpy as np

from lfdassist import CommandScale, Skill, make_controller
from lfdassist.sim import DT, KinematicWorld


def main() -> None:
    """Run the loop until the hand is within 1 cm of the bottle's grasp pose, or 10 s."""
    scale = CommandScale()
    skill = Skill.load("skill.json")
    controller = make_controller("dmp", skill, scale=scale)
    world = KinematicWorld()  # the default scene: bottle, cup, bowl
    obs = world.reset()
    candidates = obs.candidates  # the reach's goals: bottle, cup, bowl
    controller.reset(candidates, obs.ee_pose)
    target = skill.goal_for(obs.objects["bottle"]).position
    out = None
    alphas: list[float] = []
    while obs.t < 10.0:
        error = target - obs.ee_pose.position
        if np.linalg.norm(error) < 0.01:
            break
        command = np.zeros(6)
        command[:3] = error / np.linalg.norm(error)  # full deflection towards the bottle
        out = controller.step(obs.ee_pose, command, DT)
        obs = world.step(scale.to_twist(out.executed))
        alphas.append(out.alpha)
    assert out is not None
    distance = float(np.linalg.norm(target - obs.ee_pose.position))
    belief = ", ".join(f"{g.name} {p:.2f}" for g, p in zip(candidates, out.belief, strict=True))
    print(f"after {len(alphas)} steps ({obs.t:.2f} s): {1e3 * distance:.1f} mm from the bottle")
    print(f"predicted {out.goal_name}; belief {belief}; mean alpha {np.mean(alphas):.2f}")


if __name__ == "__main__":
    main()
