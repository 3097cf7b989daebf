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

The formulas are the task's kernels (:func:`lfdassist.tasks.kernels.tilt`,
:func:`~lfdassist.tasks.kernels.pour_flow`, :func:`~lfdassist.tasks.kernels.landing`);
:class:`PourModel` holds their parameters and calls them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from lfdassist.errors import InvalidInputError
from lfdassist.spatial import Pose
from lfdassist.tasks._layout import Container

__all__ = ["GRAVITY", "PourModel", "StreamLanding", "bottle_tilt", "container_rows", "pose_array"]

GRAVITY = 9.81
"""m/s^2."""


def pose_array(pose: Pose) -> np.ndarray:
    """Position and quaternion of ``pose`` (the identity for a position-only one), shape (7,)."""
    return np.concatenate((pose.position, pose.quaternion))


def container_rows(containers: Mapping[str, Container]) -> tuple[list[str], np.ndarray]:
    """The containers in the order a falling stream meets them (as the kernel ``landing`` wants).

    Returns
    -------
    names : list of str
        In row order: highest rim first (containers of equal height in their given order).
    rows : numpy.ndarray, shape (n, 4)
        Rim height, x, y and rim radius of each, m.
    """
    ordered = sorted(containers.items(), key=lambda item: -item[1].height)
    rows = np.array([[c.height, c.xy[0], c.xy[1], c.radius] for _, c in ordered], dtype=float)
    return [name for name, _ in ordered], rows.reshape(len(ordered), 4)


def bottle_tilt(pose: Pose) -> float:
    """Angle between the bottle's axis (its frame's z) and the vertical, rad in [0, pi]."""
    from lfdassist.tasks import _kernels

    x, y, z, w = pose.quaternion.tolist()
    return float(_kernels.tilt((x, y, z, w)))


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
        from lfdassist.tasks import _kernels

        return float(
            _kernels.pour_flow(
                float(tilt),
                float(fill),
                self.threshold_full,
                self.threshold_empty,
                self.saturation,
                self.max_flow,
            )
        )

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
        from lfdassist.tasks import _kernels

        names, rows = container_rows(containers)
        mouth, point = np.zeros(3), np.zeros(3)
        row = _kernels.landing(
            pose_array(bottle), float(height), self.exit_speed, GRAVITY, rows, mouth, point
        )
        return StreamLanding(mouth, point, "table" if row < 0 else names[row])
