"""Offscreen rendering of the scene with MuJoCo (EGL or OSMesa, no display needed).

A :class:`SceneRenderer` draws an :class:`~lfdassist.sim.Observation` of either backend:
the arm (joint angles from the observation; for the kinematic backend, which has none,
they are found by inverse kinematics from the end-effector pose), the fingers, the bottle
(semi-transparent, with its liquid level), the stream and the liquid in the bowl and the
cup, and optionally the goal belief: a sphere over each candidate whose size and colour
grow with its probability. Text (time, subtask, liquid, belief bars) is drawn on top with
Pillow.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np
from PIL import Image, ImageDraw

from lfdassist.errors import InvalidInputError
from lfdassist.render._errors import RenderingUnavailableError
from lfdassist.sim import (
    HOME_JOINTS,
    JOINT_NAMES,
    DifferentialIK,
    Observation,
    finger_angle,
    scene_xml,
)
from lfdassist.spatial import Pose, quat_conjugate, quat_log, quat_multiply, quat_rotate
from lfdassist.tasks import SceneLayout

__all__ = ["MAX_IMAGE_SIZE", "SceneRenderer", "gl_backend"]

MAX_IMAGE_SIZE = 8192
"""Largest image width or height, pixels (a common OpenGL framebuffer limit)."""

WATER = np.array([0.45, 0.72, 1.0, 0.6], dtype=np.float32)
POOL = np.array([0.25, 0.55, 0.95, 0.9], dtype=np.float32)


_APT = {"egl": "libegl1 libgl1-mesa-dri", "osmesa": "libosmesa6"}
"""The Debian/Ubuntu package of each offscreen backend's library."""


def _quiet(context_class: type) -> type:
    """``context_class`` whose deletion frees only a context that exists.

    MuJoCo's contexts free themselves in ``__del__`` whatever their state: one whose start
    failed (its library missing) or one already freed, deleted at exit after the library
    is unloaded, then prints a traceback (``GLContext.__del__``). :class:`SceneRenderer`
    frees its context explicitly (:meth:`SceneRenderer.close`), in order.
    """

    def free_if_started(self: Any) -> None:
        if getattr(self, "_context", None):
            # At interpreter exit the library may be gone: nothing is left to free then.
            with contextlib.suppress(Exception):
                self.free()

    return type(
        context_class.__name__, (context_class,), {"_context": None, "__del__": free_if_started}
    )


def _gl_context(width: int, height: int) -> tuple[Any, str]:
    """Start an offscreen OpenGL context: ``MUJOCO_GL`` if set, else EGL, then OSMesa."""
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    order = [chosen] if chosen in ("egl", "osmesa") else ["egl", "osmesa"]
    problems = []
    for name in order:
        try:
            if name == "egl":
                from mujoco.egl import GLContext
            else:
                from mujoco.osmesa import GLContext
            context = _quiet(GLContext)(width, height)
            context.make_current()
            return context, name
        except Exception as exc:  # any failure to load or start a backend means "try the next"
            problems.append(f"{name}: {type(exc).__name__}: {exc}")
    forced = f"MUJOCO_GL={chosen}: " if len(order) == 1 else ""
    packages = " ".join(_APT[name] for name in order)
    raise RenderingUnavailableError(
        f"{forced}no offscreen OpenGL backend could be started ({'; '.join(problems)}); "
        f"offscreen rendering needs Mesa's libraries: apt-get install {packages}"
        + ("" if len(order) == 2 else ", or unset MUJOCO_GL to try both")
    )


def gl_backend() -> str:
    """Name of the offscreen backend that starts here (``"egl"`` or ``"osmesa"``).

    Raises
    ------
    RenderingUnavailableError
        If none does.
    """
    context, name = _gl_context(16, 16)
    context.free()
    return name


def _add_geom(
    scene: mujoco.MjvScene, kind: int, size: np.ndarray, pos: np.ndarray, rgba: np.ndarray
) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom], kind, size, pos, np.eye(3).ravel(), rgba.astype(np.float32)
    )
    scene.ngeom += 1


def _add_segment(
    scene: mujoco.MjvScene, a: np.ndarray, b: np.ndarray, radius: float, rgba: np.ndarray
) -> None:
    if scene.ngeom >= scene.maxgeom or np.linalg.norm(b - a) < 1e-6:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
        rgba.astype(np.float32),
    )  # fmt: skip
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, a, b)
    scene.ngeom += 1


class SceneRenderer:
    """Renders observations of a layout to RGB arrays.

    Parameters
    ----------
    layout : SceneLayout
    width, height : int, optional
        Image size, pixels (default 640 x 480), each 1 to :data:`MAX_IMAGE_SIZE`.
    camera : str, optional
        ``"overview"`` (default) or ``"side"``.

    Raises
    ------
    InvalidInputError
        If the width or height is out of range.
    RenderingUnavailableError
        If no offscreen OpenGL backend starts.
    """

    def __init__(
        self, layout: SceneLayout, width: int = 640, height: int = 480, camera: str = "overview"
    ) -> None:
        self.layout = layout
        self.width = int(width)
        self.height = int(height)
        if not (1 <= self.width <= MAX_IMAGE_SIZE and 1 <= self.height <= MAX_IMAGE_SIZE):
            raise InvalidInputError(
                f"image size: expected width and height of 1 to {MAX_IMAGE_SIZE} pixels, got "
                f"{width} x {height}"
            )
        self._context, self.backend = _gl_context(self.width, self.height)
        m = mujoco.MjModel.from_xml_string(scene_xml(layout))
        m.vis.global_.offwidth = max(self.width, 16)
        m.vis.global_.offheight = max(self.height, 16)
        m.geom_rgba[m.geom("bottle_body").id, 3] = 0.7
        self._model = m
        self._data = mujoco.MjData(m)
        self._scene = mujoco.MjvScene(m, maxgeom=1000)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = m.camera(camera).id
        self._option = mujoco.MjvOption()
        self._option.geomgroup[4] = 0
        self._mjr = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._mjr)
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._qadr = np.array([int(m.joint(n).qposadr[0]) for n in JOINT_NAMES])
        self._dadr = np.array([int(m.joint(n).dofadr[0]) for n in JOINT_NAMES])
        self._fingers = [int(m.joint(f"finger_{i}").qposadr[0]) for i in (1, 2)]
        self._bottle = int(m.joint("bottle").qposadr[0])
        self._site = m.site("end_effector").id
        self._ik = DifferentialIK()
        self._q = HOME_JOINTS.copy()

    def close(self) -> None:
        """Free the OpenGL context."""
        if self._context is not None:
            self._mjr.free()
            self._context.free()
            self._context = None

    def __enter__(self) -> SceneRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _track(self, target: Pose) -> np.ndarray:
        """Joint angles that put the end effector at ``target`` (from the last frame's)."""
        m, d = self._model, self._data
        jacp = np.zeros((3, m.nv))
        jacr = np.zeros((3, m.nv))
        q = self._q.copy()
        for _ in range(30):
            d.qpos[self._qadr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, d.site_xmat[self._site])
            now = np.array([quat[1], quat[2], quat[3], quat[0]])
            err = np.concatenate(
                [
                    target.position - d.site_xpos[self._site],
                    2.0 * quat_log(quat_multiply(target.quaternion, quat_conjugate(now))),
                ]
            )
            if np.linalg.norm(err) < 1e-5:
                break
            mujoco.mj_jacSite(m, d, jacp, jacr, self._site)
            jac = np.vstack([jacp[:, self._dadr], jacr[:, self._dadr]])
            q = q + self._ik.joint_velocities(jac, err / 0.05, q, 0.05) * 0.05
        return q

    def render(
        self, obs: Observation, belief: Mapping[str, float] | None = None, text: bool = True
    ) -> np.ndarray:
        """Draw one observation.

        Parameters
        ----------
        obs : Observation
            From either backend.
        belief : mapping of str to float, optional
            Probability of each candidate goal (by name), drawn as spheres and bars.
        text : bool, optional
            Whether to write time, subtask and liquid on the image.

        Returns
        -------
        numpy.ndarray, shape (height, width, 3), uint8
        """
        m, d = self._model, self._data
        self._q = obs.joints.copy() if obs.joints is not None else self._track(obs.ee_pose)
        d.qpos[self._qadr] = self._q
        d.qpos[self._fingers] = finger_angle(obs.gripper)
        bottle = obs.objects["bottle"]
        q = bottle.quaternion
        d.qpos[self._bottle : self._bottle + 7] = [*bottle.position, q[3], q[0], q[1], q[2]]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_camlight(m, d)
        scene = self._scene
        mujoco.mjv_updateScene(
            m, d, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL, scene
        )
        self._draw_liquid(obs)
        if belief:
            self._draw_belief(obs, belief)
        mujoco.mjr_render(self._rect, scene, self._mjr)
        rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(rgb, None, self._rect, self._mjr)
        image = np.flipud(rgb).copy()
        if text or belief:
            image = self._annotate(image, obs, belief if belief else None, text)
        return image

    def _draw_liquid(self, obs: Observation) -> None:
        scene = self._scene
        layout = self.layout
        bottle = obs.objects["bottle"]
        fill = obs.liquid.in_bottle / layout.bottle.liquid
        if fill > 1e-3:
            axis = bottle.quaternion
            level = 0.8 * layout.bottle.height * fill
            up = quat_rotate(axis, np.array([0.0, 0.0, 1.0]))
            base = bottle.position + 0.004 * up
            _add_segment(scene, base, base + level * up, 0.7 * layout.bottle.radius, WATER)
        for box, amount in ((layout.bowl, obs.liquid.in_bowl), (layout.cup, obs.liquid.in_cup)):
            if amount <= 0.0:
                continue
            depth = min(amount * 1e-6 / (np.pi * box.radius**2), 0.9 * box.height)
            size = np.array([0.98 * box.radius, max(depth / 2, 0.001), 0.0])
            pos = np.array([box.xy[0], box.xy[1], 0.004 + size[1]])
            _add_geom(scene, mujoco.mjtGeom.mjGEOM_CYLINDER, size, pos, POOL)
        if obs.stream is not None:
            mouth, point = obs.stream.mouth, obs.stream.point
            mid = 0.5 * (mouth + point)
            mid[2] = mouth[2] - 0.25 * (mouth[2] - point[2])
            _add_segment(scene, mouth, mid, 0.004, WATER)
            _add_segment(scene, mid, point, 0.004, WATER)

    def _draw_belief(self, obs: Observation, belief: Mapping[str, float]) -> None:
        top = max(belief, key=lambda k: belief[k])
        for goal in obs.candidates:
            p = float(belief.get(goal.name, 0.0))
            height = 0.26 if goal.name != "bowl" else 0.14
            pos = goal.pose.position + np.array([0.0, 0.0, height])
            rgba = np.array([1.0 - p, 0.35 + 0.65 * p, 0.2, 0.85])
            if goal.name == top:
                rgba = np.array([0.1, 0.85, 0.2, 0.95])
            _add_geom(
                self._scene, mujoco.mjtGeom.mjGEOM_SPHERE, np.array([0.008 + 0.03 * p, 0, 0]),
                pos, rgba,
            )  # fmt: skip

    def _annotate(
        self,
        image: np.ndarray,
        obs: Observation,
        belief: Mapping[str, float] | None,
        text: bool,
    ) -> np.ndarray:
        picture = Image.fromarray(image)
        draw = ImageDraw.Draw(picture)
        scale = max(self.height / 480.0, 0.5)
        line = int(16 * scale)
        if text:
            done = " ".join("x" if ok else "-" for ok in obs.done)
            lines = [
                f"t = {obs.t:5.1f} s   subtask {obs.subtask.index + 1}: "
                f"{obs.subtask.name} [{done}]",
                f"bowl {obs.liquid.in_bowl:5.0f} ml  cup {obs.liquid.in_cup:4.0f} ml  "
                f"spilled {obs.liquid.spilled:4.0f} ml",
            ]
            for k, row in enumerate(lines):
                draw.text((6, 4 + k * line), row, fill=(255, 255, 255))
        if belief:
            x0 = 6
            y0 = self.height - line * (len(belief) + 1)
            draw.text((x0, y0), "goal belief", fill=(255, 255, 255))
            for k, (name, p) in enumerate(belief.items()):
                y = y0 + (k + 1) * line
                width = int(90 * scale * float(p))
                left = x0 + int(80 * scale)
                draw.rectangle([left, y + 2, left + width, y + line - 3], fill=(40, 200, 60))
                draw.text((x0, y), f"{name[:11]}", fill=(255, 255, 255))
        return np.asarray(picture)
