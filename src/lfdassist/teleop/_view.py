"""Live views of a teleoperation run: offscreen frames, a status line, the MuJoCo viewer.

Headless (no ``DISPLAY``) the interactive :mod:`mujoco.viewer` cannot open, so the
fallback is :class:`FrameWriter` (a PNG every N steps, drawn by
:class:`~lfdassist.sim.SceneRenderer` with the belief per candidate, plus the mode, alpha
and subtask) and :class:`StatusLine` (one line, rewritten in place, on the terminal).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from PIL import Image, ImageDraw

from lfdassist.sim import SceneRenderer
from lfdassist.teleop._loop import TeleopStep

__all__ = ["FrameWriter", "MujocoViewer", "StatusLine", "belief_of", "has_display", "status_text"]


def has_display() -> bool:
    """Whether an X11 or Wayland display is set."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def belief_of(step: TeleopStep) -> dict[str, float]:
    """Belief per candidate goal (by name) of a step; empty when the arm was stopped."""
    if step.output is None:
        return {}
    return {g.name: float(p) for g, p in zip(step.obs.candidates, step.output.belief, strict=True)}


def status_text(step: TeleopStep) -> str:
    """One line: time, subtask, mode, alpha, top goal and the belief."""
    obs = step.obs
    head = (
        f"t {obs.t:6.2f} s | {obs.subtask.index + 1}:{obs.subtask.name:<6} | "
        f"mode {step.reading.mode.name.lower():<11}"
    )
    if step.output is None:
        return head + (" | RESET" if step.reset else " | STOPPED (no input)")
    belief = " ".join(f"{k} {v:.2f}" for k, v in belief_of(step).items())
    return head + f" | alpha {step.output.alpha:.2f} | -> {step.output.goal_name} | {belief}"


class StatusLine:
    """Print :func:`status_text` every ``every`` steps, rewriting one terminal line.

    Parameters
    ----------
    stream : text stream, optional
        Default standard error (standard output may be a terminal in raw mode).
    every : int, optional
        Steps between updates (default 10: 10 Hz).
    """

    def __init__(self, stream: TextIO | None = None, every: int = 10) -> None:
        self.stream = stream or sys.stderr
        self.every = max(1, int(every))
        self.last = ""

    def update(self, step: TeleopStep, count: int) -> None:
        """Print the line for step ``count`` if it is due."""
        if count % self.every:
            return
        self.last = status_text(step)
        self.stream.write("\r\x1b[2K" + self.last)
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        self.stream.write("\r\n")
        self.stream.flush()


class FrameWriter:
    """Write an offscreen frame (PNG) every ``every`` steps to ``folder``.

    Parameters
    ----------
    folder : path-like
    layout : SceneLayout
        The world's scene.
    every : int, optional
        Steps between frames (default 10: 10 frames per simulated second).
    width, height : int, optional
        Pixels.

    Raises
    ------
    RenderingUnavailableError
        If no offscreen OpenGL backend starts.
    """

    def __init__(
        self,
        folder: str | os.PathLike[str],
        layout: Any,
        every: int = 10,
        width: int = 480,
        height: int = 360,
    ) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.every = max(1, int(every))
        self._renderer = SceneRenderer(layout, width, height)
        self.written: list[Path] = []

    def render(self, step: TeleopStep) -> np.ndarray:
        """The frame of a step, shape (height, width, 3), uint8."""
        image = self._renderer.render(step.obs, belief_of(step) or None, text=True)
        picture = Image.fromarray(image)
        draw = ImageDraw.Draw(picture)
        line = max(int(16 * self._renderer.height / 480.0), 10)
        mode = step.reading.mode.name.lower()
        extra = (
            f"mode {mode}   alpha {step.output.alpha:.2f}   goal {step.output.goal_name}"
            if step.output is not None
            else f"mode {mode}   STOPPED"
        )
        draw.text((6, 4 + 2 * line), extra, fill=(255, 255, 0))
        return np.asarray(picture)

    def update(self, step: TeleopStep, count: int) -> None:
        """Write ``frame_<count>.png`` if it is due."""
        if count % self.every:
            return
        path = self.folder / f"frame_{count:06d}.png"
        Image.fromarray(self.render(step)).save(path)
        self.written.append(path)

    def close(self) -> None:
        """Free the renderer."""
        self._renderer.close()


class MujocoViewer:
    """The interactive MuJoCo viewer on a MuJoCo world (needs a display).

    Parameters
    ----------
    world : MujocoWorld
        Its model and data are shown.
    every : int, optional
        Steps between syncs.

    Raises
    ------
    RuntimeError
        If the viewer cannot open (no display, no GLFW).
    """

    def __init__(self, world: Any, every: int = 2) -> None:
        import mujoco.viewer

        self.every = max(1, int(every))
        self._handle = mujoco.viewer.launch_passive(world.model, world.data)

    def update(self, step: TeleopStep, count: int) -> None:
        """Sync the viewer if it is due."""
        if count % self.every == 0 and self._handle.is_running():
            self._handle.sync()

    def close(self) -> None:
        """Close the window."""
        self._handle.close()
