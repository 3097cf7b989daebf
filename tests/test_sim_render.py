"""Offscreen rendering: a PNG of the scene, a GIF of a trial, the gymnasium wrapper."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from PIL import Image

from lfdassist.errors import InvalidInputError
from lfdassist.gym import MicoPourEnv
from lfdassist.render import (
    RenderingUnavailableError,
    SceneRenderer,
    gl_backend,
    render_scene,
    render_trial,
)
from lfdassist.sim import ScriptedOperator, run_scripted_trial
from lfdassist.tasks import paper_layout


@pytest.fixture(scope="module")
def gl() -> str:
    try:
        return gl_backend()
    except RenderingUnavailableError as exc:
        pytest.skip(f"no offscreen OpenGL backend: {exc}")


def test_render_scene_writes_a_png(gl, tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = render_scene(tmp_path / "scene.png", width=320, height=240)
    image = np.asarray(Image.open(path).convert("RGB"))
    assert image.shape == (240, 320, 3)
    assert image.std() > 20  # not a blank frame
    # the orange bottle is in the picture
    r, g, b = (image[..., k].astype(int) for k in range(3))
    assert np.count_nonzero((r > 150) & (g < 150) & (b < 100) & (r - b > 80)) > 10


@pytest.mark.slow
def test_render_trial_writes_an_animation_with_the_belief(gl, tmp_path) -> None:  # type: ignore[no-untyped-def]
    trace = run_scripted_trial("kinematic", max_time=3.0)
    beliefs = [{"bottle": 0.7, "cup": 0.2, "bowl": 0.1}] * len(trace)
    calls: list[tuple[int, int]] = []
    path = render_trial(
        tmp_path / "trial.gif", trace, beliefs=beliefs, width=160, height=120, every=0.5,
        progress=lambda done, total: calls.append((done, total)),
    )  # fmt: skip
    with Image.open(path) as gif:
        picks = set(range(0, len(trace), 50)) | {len(trace) - 1}
        assert gif.n_frames == len(picks)
    # One progress call per frame drawn, the last one before the GIF is encoded.
    assert calls == [(k, len(picks)) for k in range(1, len(picks) + 1)]
    with pytest.raises(InvalidInputError):
        render_trial(tmp_path / "trial.gif", trace, beliefs=beliefs[:3])
    with pytest.raises(InvalidInputError):
        render_trial(tmp_path / "trial.mp4", trace)


@pytest.mark.slow
def test_renderer_draws_the_belief_and_the_stream(gl) -> None:  # type: ignore[no-untyped-def]
    trace = run_scripted_trial("kinematic")
    pouring = next(o for o in trace if o.stream is not None)
    with SceneRenderer(paper_layout(), 160, 120) as renderer:
        plain = renderer.render(pouring, text=False)
        marked = renderer.render(pouring, {"cup": 0.1, "bowl": 0.9}, text=False)
    assert plain.shape == (120, 160, 3)
    assert np.abs(plain.astype(int) - marked.astype(int)).sum() > 0


def test_gym_environment_follows_the_api() -> None:
    env = MicoPourEnv()
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert info["subtask"] == "reach" and obs["intended"] == 0
    obs, reward, terminated, truncated, info = env.step(np.zeros(7, dtype=np.float32))
    assert reward == 0.0 and not terminated and not truncated
    env.close()


def test_gym_environment_rewards_completed_subtasks() -> None:
    env = MicoPourEnv(max_steps=5000)
    env.reset(seed=0)
    operator = ScriptedOperator(env.world.layout)
    total, terminated = 0.0, False
    obs = env.last_observation
    while not terminated:
        assert obs is not None
        twist, gripper = operator.act(obs)
        action = np.append(env.scale.to_command(twist), gripper).astype(np.float32)
        _, reward, terminated, truncated, _ = env.step(action)
        total += reward
        obs = env.last_observation
        assert not truncated
    assert total == pytest.approx(3.0, abs=0.05)
