"""Exceptions of :mod:`lfdassist.render`."""

from __future__ import annotations

from lfdassist.errors import LfdassistError

__all__ = ["RenderingUnavailableError"]


class RenderingUnavailableError(LfdassistError, RuntimeError):
    """No offscreen OpenGL backend (EGL or OSMesa) could be started.

    The message lists what each backend said. On Debian, ``apt-get install libegl1
    libgl1-mesa-dri`` (EGL) or ``libosmesa6`` (OSMesa) provides one; ``MUJOCO_GL=egl`` or
    ``MUJOCO_GL=osmesa`` picks one.
    """
