"""Pouring without particles: a scalar volume, a tilt-dependent flow and a ballistic stream.

- The bottle's tilt is the angle between its axis and the vertical.
- Liquid leaves once the tilt passes a threshold that grows as the bottle empties (a full
  bottle pours early, the last drops need it nearly upside down):
  ``threshold = threshold_full + (threshold_empty - threshold_full) * (1 - fill)``.
- The flow grows linearly with the tilt beyond the threshold and saturates
  ``saturation`` rad later at ``max_flow`` ml/s.
- The stream leaves the mouth along the bottle's axis at ``exit_speed`` m/s and falls
  freely. It lands in the first container whose rim plane it crosses inside the rim
  (higher rims first); a mouth already inside a container pours into it; otherwise the
  liquid is spilled on the table.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from lfdassist._validation import clip_float
from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose
from lfdassist.tasks._axes import frame_axis
from lfdassist.tasks._layout import Container

__all__ = ["PourModel", "StreamLanding", "bottle_tilt"]

GRAVITY = 9.81
"""m/s^2."""


def bottle_tilt(pose: Pose) -> float:
    """Angle between the bottle's axis (its frame's z) and the vertical, rad in [0, pi]."""
    x, y, _, _ = _xyzw(pose.quaternion)
    # The z component of frame_axis(q, 2), the same products in the same order.
    return math.acos(clip_float(1 - 2 * (x * x + y * y), -1.0, 1.0))


def _xyzw(q: np.ndarray) -> list[float]:
    """The components of a unit quaternion, shape (4,), as floats."""
    return q.tolist() if type(q) is np.ndarray and q.shape == (4,) else [float(v) for v in q]


@dataclass(frozen=True, eq=False)
class StreamLanding:
    """Where the stream of one step goes.

    Attributes
    ----------
    mouth : numpy.ndarray, shape (3,)
        The bottle's mouth, m, base frame.
    point : numpy.ndarray, shape (3,)
        Where the stream lands (on a rim plane or the table), m.
    target : str
        Name of the container it lands in, or ``"table"``.
    """

    mouth: np.ndarray
    point: np.ndarray
    target: str


@dataclass(frozen=True)
class PourModel:
    """Parameters of the pouring model (see the module docstring).

    Parameters
    ----------
    threshold_full : float
        Tilt at which a full bottle starts to pour, rad (default 40 degrees).
    threshold_empty : float
        Tilt needed for the last drops, rad (default 110 degrees).
    saturation : float
        Tilt beyond the threshold at which the flow saturates, rad (default 30 degrees).
    max_flow : float
        Saturated flow, ml/s (default 80).
    exit_speed : float
        Speed of the liquid leaving the mouth, m/s (default 0.3).
    """

    threshold_full: float = float(np.deg2rad(40.0))
    threshold_empty: float = float(np.deg2rad(110.0))
    saturation: float = float(np.deg2rad(30.0))
    max_flow: float = 80.0
    exit_speed: float = 0.3

    def __post_init__(self) -> None:
        if not (0 < self.threshold_full <= self.threshold_empty <= np.pi):
            raise InvalidInputError("pour model: expected 0 < threshold_full <= threshold_empty")
        if not (self.saturation > 0 and self.max_flow > 0 and self.exit_speed >= 0):
            raise InvalidInputError("pour model: saturation, max_flow must be > 0")

    def flow(self, tilt: float, fill: float) -> float:
        """Flow out of the mouth, ml/s.

        Parameters
        ----------
        tilt : float
            Bottle tilt, rad.
        fill : float
            Fraction of the initial volume still in the bottle, in [0, 1].
        """
        if fill <= 0.0:
            return 0.0
        threshold = self.threshold_full + (self.threshold_empty - self.threshold_full) * (
            1.0 - min(fill, 1.0)
        )
        return self.max_flow * clip_float((tilt - threshold) / self.saturation, 0.0, 1.0)

    def landing(
        self, bottle: Pose, height: float, containers: Mapping[str, Container]
    ) -> StreamLanding:
        """Where liquid leaving the bottle now would land.

        Parameters
        ----------
        bottle : Pose
            Pose of the bottle frame (base centre, z along the axis).
        height : float
            Height of the mouth above the bottle's base, m.
        containers : mapping of str to Container
            Containers by name.

        Returns
        -------
        StreamLanding
        """
        axis = frame_axis(bottle.quaternion, 2)
        mouth = bottle.position + height * axis
        velocity = self.exit_speed * axis
        for name, box in sorted(containers.items(), key=lambda kv: -kv[1].height):
            if mouth[2] <= box.height:
                if _norm(mouth[:2] - box.xy) < box.radius:
                    return StreamLanding(mouth, mouth.copy(), name)
                continue
            point = _ballistic(mouth, velocity, box.height)
            if _norm(point[:2] - box.xy) < box.radius:
                return StreamLanding(mouth, point, name)
        return StreamLanding(mouth, _ballistic(mouth, velocity, 0.0), "table")


def _norm(v: np.ndarray) -> float:
    """``numpy.linalg.norm`` of a float vector: the root of its dot product."""
    if v.ndim == 1 and v.dtype == np.float64 and v.flags.c_contiguous:
        return math.sqrt(v.dot(v))
    return float(np.linalg.norm(v))


def _ballistic(start: np.ndarray, velocity: np.ndarray, z: float) -> np.ndarray:
    """Point where a free fall from ``start`` with ``velocity`` crosses height ``z``."""
    drop = max(start[2] - z, 0.0)
    vz = velocity[2]
    t = (vz + np.sqrt(vz * vz + 2.0 * GRAVITY * drop)) / GRAVITY
    return np.array([start[0] + velocity[0] * t, start[1] + velocity[1] * t, z])
