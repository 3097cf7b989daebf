"""Live views of a teleoperation run: offscreen frames, a status line, the MuJoCo viewer.

With a display, :class:`MujocoViewer` shows the world in :mod:`mujoco.viewer` with the
same overlay as the frames: :func:`overlay_text` (time, subtask, mode, alpha, predicted
goal, belief bars) in the top-left corner and :func:`add_belief_markers` (a sphere over
each candidate, growing with its probability) in the scene. Headless (no ``DISPLAY``)
the viewer cannot open, so the fallback is :class:`FrameWriter` (a PNG every N steps,
drawn by :class:`~lfdassist.render.SceneRenderer` with the belief per candidate, plus the
mode, alpha and subtask) and :class:`StatusLine` (one line, rewritten in place, on the
terminal).
"""

from __future__ import annotations

import os
import sys
import threading
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from PIL import Image, ImageDraw

from lfdassist.render import SceneRenderer
from lfdassist.teleop._loop import TeleopStep

__all__ = [
    "FrameWriter",
    "MujocoViewer",
    "StatusLine",
    "add_belief_markers",
    "belief_of",
    "has_display",
    "overlay_text",
    "status_text",
]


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
        return head + (" | RESET" if step.reset else f" | STOPPED ({step.fault or 'no input'})")
    belief = " ".join(f"{k} {v:.2f}" for k, v in belief_of(step).items())
    return head + f" | alpha {step.output.alpha:.2f} | -> {step.output.goal_name} | {belief}"


def overlay_text(step: TeleopStep) -> tuple[str, str]:
    """The live view's overlay as two columns (labels, values), one row per line.

    Rows: time, subtask, joystick mode, alpha, predicted goal (or STOPPED / RESET), then
    the belief per candidate as a bar of ``#`` (20 = probability 1) and its value.

    Parameters
    ----------
    step : TeleopStep

    Returns
    -------
    tuple of str
        Labels and values, one line per row (as :meth:`mujoco.viewer.Handle.set_texts`
        takes them).
    """
    obs = step.obs
    done = " ".join("x" if ok else "-" for ok in obs.done)
    labels = ["t", "subtask", "mode"]
    values = [
        f"{obs.t:.2f} s",
        f"{obs.subtask.index + 1}: {obs.subtask.name} [{done}]",
        step.reading.mode.name.lower(),
    ]
    if step.output is None:
        labels.append("arm")
        values.append("RESET" if step.reset else f"STOPPED ({step.fault or 'no input'})")
    else:
        labels += ["alpha", "goal"]
        values += [f"{step.output.alpha:.2f}", step.output.goal_name]
        for name, p in belief_of(step).items():
            labels.append(f"belief {name}")
            values.append(f"{p:.2f} " + "#" * round(20 * min(max(p, 0.0), 1.0)))
    return "\n".join(labels), "\n".join(values)


def add_belief_markers(scene: Any, step: TeleopStep) -> int:
    """Replace the geoms of ``scene`` by one sphere over each candidate goal.

    As :class:`~lfdassist.render.SceneRenderer` draws them: radius and green grow with the
    probability, the most probable goal is bright green. Nothing is drawn when the arm
    was stopped.

    Parameters
    ----------
    scene : mujoco.MjvScene
        E.g. the viewer's ``user_scn``; its ``ngeom`` is reset.
    step : TeleopStep

    Returns
    -------
    int
        Spheres drawn.
    """
    import mujoco

    scene.ngeom = 0
    belief = belief_of(step)
    if not belief:
        return 0
    top = max(belief, key=lambda k: belief[k])
    for goal in step.obs.candidates:
        if scene.ngeom >= scene.maxgeom:
            break
        p = float(belief.get(goal.name, 0.0))
        pos = goal.pose.position + np.array([0.0, 0.0, 0.26 if goal.name != "bowl" else 0.14])
        rgba = [0.1, 0.85, 0.2, 0.95] if goal.name == top else [1.0 - p, 0.35 + 0.65 * p, 0.2, 0.85]
        mujoco.mjv_initGeom(
            scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE,
            np.array([0.008 + 0.03 * p, 0.0, 0.0]), pos, np.eye(3).ravel(),
            np.array(rgba, dtype=np.float32),
        )  # fmt: skip
        scene.ngeom += 1
    return int(scene.ngeom)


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

    Every sync it shows :func:`overlay_text` in the top-left corner and the belief
    spheres of :func:`add_belief_markers` in the scene. The text is handed to the viewer
    by a helper thread: :meth:`mujoco.viewer.Handle.set_texts` waits for the viewer to
    draw a frame, which would hold up the 100 Hz loop (by a whole frame with software
    OpenGL).

    Parameters
    ----------
    world : MujocoWorld
        Its model and data are shown.
    every : int, optional
        Steps between syncs.
    show_ui : bool, optional
        Open with the viewer's side panels shown (default False, so the overlay and the
        scene are not covered; Tab and Shift+Tab toggle them).

    Raises
    ------
    RuntimeError
        If the viewer cannot open (no display, no GLFW).
    """

    def __init__(self, world: Any, every: int = 2, show_ui: bool = False) -> None:
        import mujoco.viewer

        self.every = max(1, int(every))
        before = set(threading.enumerate())
        self._handle = mujoco.viewer.launch_passive(
            world.model, world.data, show_left_ui=show_ui, show_right_ui=show_ui
        )
        self._viewer_threads = [t for t in threading.enumerate() if t not in before]
        self._texts: tuple[str, str] | None = None
        self._wake = threading.Event()
        self._closing = False
        self._pusher = threading.Thread(target=self._push_texts, name="overlay", daemon=True)
        self._pusher.start()

    def _push_texts(self) -> None:
        import mujoco

        font, corner = mujoco.mjtFontScale.mjFONTSCALE_150, mujoco.mjtGridPos.mjGRID_TOPLEFT
        while True:
            self._wake.wait()
            self._wake.clear()
            texts = self._texts
            if self._closing:
                return
            if texts is not None and self._handle.is_running():
                self._handle.set_texts((font, corner, *texts))

    def update(self, step: TeleopStep, count: int) -> None:
        """Update the overlay and sync the viewer if it is due."""
        if count % self.every or not self._handle.is_running():
            return
        self._texts = overlay_text(step)
        self._wake.set()
        with self._handle.lock():
            add_belief_markers(self._handle.user_scn, step)
        self._handle.sync()

    def close(self) -> None:
        """Close the window and wait (up to 5 s) for the viewer's threads to end.

        Leaving them running would let the interpreter's exit tear GLFW down under a
        frame being drawn (an X error, a crash or a hang at exit).
        """
        self._closing = True
        self._wake.set()
        self._pusher.join(timeout=2.0)
        self._handle.close()
        for thread in self._viewer_threads:
            thread.join(timeout=5.0)
