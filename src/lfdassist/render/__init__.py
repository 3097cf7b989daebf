"""Offscreen images of the simulated world: frames, a still of the scene, trial animations.

:class:`SceneRenderer` draws an observation of either backend of :mod:`lfdassist.sim`
(MuJoCo's offscreen OpenGL, EGL or OSMesa); :func:`render_scene` and :func:`render_trial`
write a PNG and an animated GIF with the goal belief on every frame (by default
:func:`distance_beliefs`, from :mod:`lfdassist.predict`). The package sits above ``sim``
and ``predict``: the world does not know how it is drawn. See ``docs/sim.md``.
"""

from lfdassist.render._animation import distance_beliefs, render_scene, render_trial
from lfdassist.render._errors import RenderingUnavailableError
from lfdassist.render._renderer import MAX_IMAGE_SIZE, SceneRenderer, gl_backend

__all__ = [
    "MAX_IMAGE_SIZE",
    "RenderingUnavailableError",
    "SceneRenderer",
    "distance_beliefs",
    "gl_backend",
    "render_scene",
    "render_trial",
]
