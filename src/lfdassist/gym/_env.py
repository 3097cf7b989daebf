"""A gymnasium environment around either world, for reinforcement-learning users.

Action: ``Box(-1, 1, (7,))``: the six command-space axes ``(vx, vy, vz, wx, wy, wz)``
(scaled by :class:`~lfdassist.command.CommandScale`, default 0.2 m/s and 0.4 rad/s at
full deflection) and the finger command (positive closes). One step is one 10 ms control
period.

Observation (a ``Dict``):

- ``ee_pose``: ``(7,)`` position (m) and quaternion ``(qx, qy, qz, qw)``, base frame;
- ``gripper``: ``(1,)`` opening, m; ``grasped``: 0 or 1;
- ``objects``: ``(3, 7)`` poses of bottle, cup and bowl;
- ``subtask``: 0 (reach), 1 (pour), 2 (return);
- ``candidates``: ``(3, 7)`` candidate goal poses of the subtask, zero-padded, with
  ``candidate_mask`` ``(3,)`` and ``intended`` (index among the candidates);
- ``liquid``: ``(4,)`` ml in the bottle, in the bowl, in the cup, spilled.

Reward: 1 for each subtask completed in the step, minus 0.01 per ml spilled in it.
``info`` holds ``t``, ``subtask`` and ``done``; :attr:`MicoPourEnv.last_observation` is
the world's full :class:`~lfdassist.sim.Observation`. The episode terminates when all
three subtasks are done and is truncated after ``max_steps``. ``render()`` returns an RGB
frame (``render_mode="rgb_array"``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from lfdassist.command import CommandScale
from lfdassist.render import SceneRenderer
from lfdassist.sim import Observation, TaskWorld, make_world
from lfdassist.tasks import SceneLayout

__all__ = ["MicoPourEnv"]

_MAX_CANDIDATES = 3


def _pose7(pose: Any) -> np.ndarray:
    return np.asarray(pose.as_array(), dtype=np.float32)


class MicoPourEnv(gym.Env[dict[str, np.ndarray], np.ndarray]):
    """The three-subtask pouring task as a gymnasium environment.

    Parameters
    ----------
    backend : str, optional
        ``"kinematic"`` (default, fast) or ``"mujoco"``.
    layout : SceneLayout, optional
        Fixed layout; default: the paper's, or a random one per reset when
        ``randomize=True``.
    randomize : bool, optional
        Draw :func:`~lfdassist.tasks.random_layout` at every reset (from the reset seed).
    max_steps : int, optional
        Truncation length (default 6000 = 60 s).
    scale : CommandScale, optional
    render_mode : str, optional
        None or ``"rgb_array"``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        backend: str = "kinematic",
        layout: SceneLayout | None = None,
        randomize: bool = False,
        max_steps: int = 6000,
        scale: CommandScale | None = None,
        render_mode: str | None = None,
    ) -> None:
        self.world: TaskWorld = make_world(backend, layout)
        self.randomize = randomize
        self.max_steps = int(max_steps)
        self.scale = scale or CommandScale()
        self.render_mode = render_mode
        pose = spaces.Box(-2.0, 2.0, (7,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (7,), np.float32)
        self.observation_space = spaces.Dict(  # type: ignore[assignment]
            {
                "ee_pose": pose,
                "gripper": spaces.Box(0.0, 1.0, (1,), np.float32),
                "grasped": spaces.Discrete(2),
                "objects": spaces.Box(-2.0, 2.0, (3, 7), np.float32),
                "subtask": spaces.Discrete(3),
                "candidates": spaces.Box(-2.0, 2.0, (_MAX_CANDIDATES, 7), np.float32),
                "candidate_mask": spaces.MultiBinary(_MAX_CANDIDATES),
                "intended": spaces.Discrete(_MAX_CANDIDATES),
                "liquid": spaces.Box(0.0, 1e4, (4,), np.float32),
            }
        )
        self._steps = 0
        self._last: Observation | None = None
        self._renderer: SceneRenderer | None = None

    @property
    def last_observation(self) -> Observation | None:
        """The world's full observation of the last step."""
        return self._last

    @staticmethod
    def _info(obs: Observation) -> dict[str, Any]:
        return {"t": obs.t, "subtask": obs.subtask.name, "done": obs.done}

    def _encode(self, obs: Observation) -> dict[str, Any]:
        candidates = np.zeros((_MAX_CANDIDATES, 7), np.float32)
        mask = np.zeros(_MAX_CANDIDATES, np.int8)
        names = [g.name for g in obs.candidates[:_MAX_CANDIDATES]]
        for k, goal in enumerate(obs.candidates[:_MAX_CANDIDATES]):
            candidates[k] = _pose7(goal.pose)
            mask[k] = 1
        liquid = obs.liquid
        return {
            "ee_pose": _pose7(obs.ee_pose),
            "gripper": np.array([obs.gripper], np.float32),
            "grasped": int(obs.grasped),
            "objects": np.stack([_pose7(obs.objects[n]) for n in ("bottle", "cup", "bowl")]),
            "subtask": obs.subtask.index,
            "candidates": candidates,
            "candidate_mask": mask,
            "intended": names.index(obs.intended),
            "liquid": np.array(
                [liquid.in_bottle, liquid.in_bowl, liquid.in_cup, liquid.spilled], np.float32
            ),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode (a random layout from ``seed`` when ``randomize``)."""
        super().reset(seed=seed)
        layout = (options or {}).get("layout")
        if layout is None and self.randomize:
            obs = self.world.reset(seed=int(self.np_random.integers(2**31)))
        else:
            obs = self.world.reset(layout=layout)
        if self._renderer is not None and self._renderer.layout is not self.world.layout:
            self._renderer.close()
            self._renderer = None
        self._steps = 0
        self._last = obs
        return self._encode(obs), self._info(obs)

    def step(self, action: np.ndarray) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """One control period under ``action`` (command space, clipped to [-1, 1])."""
        a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        before = self._last
        obs = self.world.step(self.scale.to_twist(a[:6]), float(a[6]))
        self._steps += 1
        self._last = obs
        assert before is not None
        completed = sum(int(n and not b) for n, b in zip(obs.done, before.done, strict=True))
        reward = float(completed) - 0.01 * (obs.liquid.spilled - before.liquid.spilled)
        terminated = obs.success
        truncated = self._steps >= self.max_steps and not terminated
        return self._encode(obs), reward, terminated, truncated, self._info(obs)

    def render(self) -> np.ndarray | None:
        """An RGB frame of the current state (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array" or self._last is None:
            return None
        if self._renderer is None:
            self._renderer = SceneRenderer(self.world.layout, 320, 240)
        return self._renderer.render(self._last)

    def close(self) -> None:
        """Free the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
