"""Images of the task: a still of the scene, an animated trial with the goal belief.

These are the functions behind ``lfdassist render``: :func:`render_scene` writes a PNG of
a layout with the arm at home, :func:`render_trial` an animated GIF of a recorded trial
(by default :func:`lfdassist.sim.run_scripted_trial`'s) with the goal belief drawn on
every frame, by default the nearest-goal belief of :func:`distance_beliefs`, which is why
this package sits above both ``sim`` and ``predict``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
from PIL import Image

from lfdassist._atomic import atomic_write
from lfdassist.errors import InvalidInputError
from lfdassist.goals import Goal
from lfdassist.predict import DistancePredictor
from lfdassist.render._renderer import SceneRenderer
from lfdassist.sim import DT, MujocoWorld, Observation, run_scripted_trial
from lfdassist.spatial import Pose, quat_rotate
from lfdassist.tasks import SceneLayout, paper_layout

__all__ = ["distance_beliefs", "render_scene", "render_trial"]

_UP = np.array([0.0, 0.0, 1.0])
"""The z axis of a frame: the bottle's axis in its own frame."""


def distance_beliefs(
    trace: Sequence[Observation], layout: SceneLayout | None = None, temperature: float = 0.08
) -> list[dict[str, float]]:
    """Nearest-goal beliefs over each observation's candidates (for drawing).

    The belief of :class:`~lfdassist.predict.DistancePredictor` (temperature in m) from
    the point that the subtask moves to each candidate's position: the end effector while
    reaching, the bottle's mouth while pouring, the bottle's base while returning.
    """
    height = (layout or paper_layout()).bottle.height
    beliefs = []
    predictor = DistancePredictor(temperature=temperature, rho=0.0)
    for obs in trace:
        bottle = obs.objects["bottle"]
        if obs.subtask.name == "pour":
            point = bottle.position + height * quat_rotate(bottle.quaternion, _UP)
        elif obs.subtask.name == "return":
            point = bottle.position
        else:
            point = obs.ee_pose.position
        goals = [Goal(g.name, Pose(g.pose.position)) for g in obs.candidates]
        predictor.reset(goals, Pose(point))
        beliefs.append({g.name: float(p) for g, p in zip(goals, predictor.belief, strict=True)})
    return beliefs


def _write_png(path: Path, image: np.ndarray) -> None:
    with atomic_write(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG", optimize=True)


def render_scene(
    path: str | os.PathLike[str],
    layout: SceneLayout | None = None,
    width: int = 800,
    height: int = 600,
    camera: str = "overview",
) -> Path:
    """Write a PNG of the scene with the arm at home.

    Parameters
    ----------
    path : str or os.PathLike
        Output file (written atomically).
    layout : SceneLayout, optional
        Default :func:`~lfdassist.tasks.paper_layout`.
    width, height : int, optional
        Pixels.
    camera : str, optional
        ``"overview"`` or ``"side"``.
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame is drawn (the last call,
        ``done == total``, comes before the GIF is encoded).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InvalidInputError
        If the output is not a ``.png`` or the size is out of range.
    RenderingUnavailableError
        If no offscreen OpenGL backend starts.
    """
    target = Path(path)
    if target.suffix.lower() != ".png":
        raise InvalidInputError(f"scene image {target}: expected a .png file name")
    layout = layout or paper_layout()
    obs = MujocoWorld(layout).reset()
    with SceneRenderer(layout, width, height, camera) as renderer:
        image = renderer.render(obs, text=False)
    _write_png(target, image)
    return target


def render_trial(
    path: str | os.PathLike[str],
    trace: Sequence[Observation] | None = None,
    layout: SceneLayout | None = None,
    beliefs: Sequence[Mapping[str, float]] | None = None,
    width: int = 400,
    height: int = 300,
    every: float = 0.2,
    speed: float = 2.0,
    camera: str = "overview",
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Write an animated GIF of a trial, with the goal belief on every frame.

    Parameters
    ----------
    path : str or os.PathLike
        Output ``.gif`` (written atomically).
    trace : sequence of Observation, optional
        The trial, one observation per control step, from either backend. Default: the
        scripted operator in MuJoCo on ``layout``
        (:func:`lfdassist.sim.run_scripted_trial`).
    layout : SceneLayout, optional
        The trial's layout (default :func:`~lfdassist.tasks.paper_layout`).
    beliefs : sequence of mapping of str to float, optional
        One belief (candidate name -> probability) per observation, e.g. a controller's
        ``ControlOutput.belief``; default :func:`distance_beliefs`.
    width, height : int, optional
        Pixels.
    every : float, optional
        Simulated time between frames, s (default 0.2).
    speed : float, optional
        Playback speed relative to real time (default 2).
    camera : str, optional
        ``"overview"`` or ``"side"``.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InvalidInputError
        If ``beliefs`` and ``trace`` differ in length, or the output is not a ``.gif``.
    RenderingUnavailableError
        If no offscreen OpenGL backend starts.
    """
    target = Path(path)
    if target.suffix.lower() != ".gif":
        raise InvalidInputError(f"trial animation {target}: expected a .gif file name")
    layout = layout or paper_layout()
    if trace is None:
        trace = run_scripted_trial("mujoco", layout)
    if beliefs is None:
        beliefs = distance_beliefs(trace, layout)
    if len(beliefs) != len(trace):
        raise InvalidInputError(
            f"trial animation: {len(beliefs)} beliefs for {len(trace)} observations"
        )
    stride = max(1, round(every / DT))
    picks = list(range(0, len(trace), stride))
    if picks[-1] != len(trace) - 1:
        picks.append(len(trace) - 1)
    frames = []
    with SceneRenderer(layout, width, height, camera) as renderer:
        for i in picks:
            image = renderer.render(trace[i], dict(beliefs[i]))
            frames.append(
                Image.fromarray(image).quantize(colors=96, method=Image.Quantize.MEDIANCUT)
            )
            if progress is not None:
                progress(len(frames), len(picks))
    duration = round(1000.0 * stride * DT / speed)
    with atomic_write(target) as tmp:
        frames[0].save(
            tmp, format="GIF", save_all=True, append_images=frames[1:], duration=duration,
            loop=0, optimize=True,
        )  # fmt: skip
    return target
