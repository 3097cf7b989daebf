"""Poses: a position and, optionally, a unit-quaternion orientation."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfdassist._validation import FLOAT64, finite_array
from lfdassist.errors import InvalidInputError
from lfdassist.spatial._quaternion import (
    IDENTITY_QUATERNION,
    _conj,
    _exp,
    _log,
    _mul,
    _rotate,
    normalize_quaternion,
    quat_conjugate,
    quat_exp,
    quat_log,
    quat_multiply,
    quat_rotate,
)

__all__ = ["Pose", "integrate_twist", "pose_from_floats", "pose_velocity"]


def _as_vector(value: npt.ArrayLike) -> np.ndarray | None:
    """``value`` as a new float array, or None when it is not numbers."""
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        return None


@dataclass(frozen=True, eq=False, init=False)
class Pose:
    """A position in the base frame and an optional orientation.

    Position-only poses (``orientation is None``) serve position-only problems of any
    dimension (2-D handwriting, 3-D reaching). With an orientation the position must be
    3-D.

    Parameters
    ----------
    position : array-like, shape (n,)
        Position in m.
    orientation : array-like, shape (4,), optional
        Unit quaternion ``(qx, qy, qz, qw)``; normalised on construction.
    """

    position: np.ndarray
    orientation: np.ndarray | None

    def __init__(self, position: npt.ArrayLike, orientation: npt.ArrayLike | None = None) -> None:
        # Poses are made every control step: valid input takes a fast path, anything else
        # the checks that name what is wrong.
        pos = _as_vector(position)
        # A sum is finite when every term is (or, rarely, overflows: then the slow path).
        if pos is None or pos.ndim != 1 or pos.size == 0 or not math.isfinite(sum(pos.tolist())):
            pos = finite_array(position, "pose position", (None,))
            if pos.size == 0:
                raise InvalidInputError("pose position: expected at least one coordinate")
        pos.flags.writeable = False
        quat = None
        if orientation is not None:
            if pos.size != 3:
                raise InvalidInputError(
                    f"pose: an orientation needs a 3-D position, got {pos.size}-D"
                )
            if type(orientation) is np.ndarray and orientation.dtype is FLOAT64:
                raw: np.ndarray | None = orientation
            else:
                raw = _as_vector(orientation)
            if raw is not None and raw.shape == (4,):
                x, y, z, w = raw.tolist()
                # The order of numpy.linalg.norm(q, axis=-1), so the result is the same.
                norm = math.sqrt(((x * x + y * y) + z * z) + w * w)
                if 1e-9 <= norm < math.inf:
                    quat = np.array([x / norm, y / norm, z / norm, w / norm])
            if quat is None:
                quat = normalize_quaternion(
                    finite_array(orientation, "pose orientation", (4,)), "pose orientation"
                )
            quat.flags.writeable = False
        fields = self.__dict__
        fields["position"] = pos
        fields["orientation"] = quat

    @property
    def dim(self) -> int:
        """Number of position coordinates."""
        return int(self.position.size)

    @property
    def has_orientation(self) -> bool:
        """Whether the pose carries an orientation."""
        return self.orientation is not None

    @property
    def quaternion(self) -> np.ndarray:
        """The orientation, or the identity for position-only poses, shape (4,)."""
        return IDENTITY_QUATERNION if self.orientation is None else self.orientation

    def compose(self, other: Pose) -> Pose:
        """Return ``self * other``: ``other`` expressed in the frame of ``self``, mapped out.

        Parameters
        ----------
        other : Pose
            A pose relative to the frame ``self``.

        Returns
        -------
        Pose
            The same pose in the frame that ``self`` is expressed in. It has an orientation
            when ``other`` has one.
        """
        self._check_frame(other)
        if self.orientation is None:
            pos = self.position + other.position
            return Pose(pos, other.orientation)
        if other.orientation is not None:
            q = self.orientation.tolist()
            px, py, pz = self.position.tolist()
            rx, ry, rz = _rotate(q, other.position.tolist())
            return pose_from_floats(px + rx, py + ry, pz + rz, _mul(q, other.orientation.tolist()))
        pos = self.position + quat_rotate(self.quaternion, other.position)
        if other.orientation is None:
            return Pose(pos)
        return Pose(pos, quat_multiply(self.quaternion, other.orientation))

    def relative_to(self, frame: Pose) -> Pose:
        """Express this pose in ``frame`` (the inverse of :meth:`compose`).

        ``frame.compose(self.relative_to(frame))`` equals ``self``.
        """
        frame._check_frame(self)
        if frame.orientation is None:
            return Pose(self.position - frame.position, self.orientation)
        if self.orientation is not None:
            inv_q = _conj(frame.orientation.tolist())
            (px, py, pz), (fx, fy, fz) = self.position.tolist(), frame.position.tolist()
            x, y, z = _rotate(inv_q, [px - fx, py - fy, pz - fz])
            return pose_from_floats(x, y, z, _mul(inv_q, self.orientation.tolist()))
        inv = quat_conjugate(frame.quaternion)
        pos = quat_rotate(inv, self.position - frame.position)
        if self.orientation is None:
            return Pose(pos)
        return Pose(pos, quat_multiply(inv, self.orientation))

    def _check_frame(self, other: Pose) -> None:
        if other.dim != self.dim:
            raise InvalidInputError(f"pose: dimension mismatch, {self.dim}-D and {other.dim}-D")
        if self.dim != 3 and self.has_orientation:
            raise InvalidInputError("pose: frames with orientation must be 3-D")

    def as_array(self) -> np.ndarray:
        """Position followed by the quaternion (if any), shape (n,) or (7,)."""
        if self.orientation is None:
            return self.position.copy()
        return np.concatenate([self.position, self.orientation])

    @classmethod
    def from_array(cls, values: npt.ArrayLike, dim: int | None = None) -> Pose:
        """Build a pose from ``[x, y, z, qx, qy, qz, qw]`` or a bare position.

        Parameters
        ----------
        values : array-like, shape (7,) or (n,)
            Seven numbers are read as a 3-D position and a quaternion, unless ``dim`` says
            otherwise.
        dim : int, optional
            Position dimension; the rest (if 4 numbers) is the quaternion.
        """
        arr = finite_array(values, "pose", (None,))
        n = dim if dim is not None else (3 if arr.size == 7 else arr.size)
        if arr.size == n:
            return cls(arr)
        if arr.size == n + 4:
            return cls(arr[:n], arr[n:])
        raise InvalidInputError(
            f"pose: expected {n} position values, or {n} + 4 with a quaternion; got {arr.size}"
        )

    def __repr__(self) -> str:
        pos = np.array2string(self.position, precision=4, separator=", ")
        if self.orientation is None:
            return f"Pose({pos})"
        quat = np.array2string(self.orientation, precision=4, separator=", ")
        return f"Pose({pos}, {quat})"


def pose_from_record(values: np.ndarray) -> Pose:
    """The pose stored in a kernel's record field, shape (7,), exactly as stored.

    Position (m) then the unit quaternion ``(qx, qy, qz, qw)``. The kernels keep their
    quaternions normalised; normalising again (as :class:`Pose` does) could move the last
    bit, and a pose read back would differ from the state it was read from. Non-finite
    values or a quaternion far from unit length go through :class:`Pose`, which refuses
    them.
    """
    position = np.array(values[:3], dtype=float)
    quaternion = np.array(values[3:7], dtype=float)
    norm = math.sqrt(float(quaternion @ quaternion))
    if not (abs(norm - 1.0) < 1e-9 and math.isfinite(float(position.sum()))):
        return Pose(position, quaternion)
    position.flags.writeable = False
    quaternion.flags.writeable = False
    pose = object.__new__(Pose)
    pose.__dict__["position"] = position
    pose.__dict__["orientation"] = quaternion
    return pose


def pose_from_floats(x: float, y: float, z: float, q: list[float]) -> Pose:
    """``Pose([x, y, z], q)`` from floats, for callers that build a pose every step.

    The result is the same, orientation normalised the same way; finite input skips the
    conversions and checks (anything else goes through :class:`Pose`, which refuses it).

    Parameters
    ----------
    x, y, z : float
        Position, m.
    q : list of float, length 4
        Orientation quaternion, scalar-last; normalised here.

    Returns
    -------
    Pose
    """
    qx, qy, qz, qw = q
    norm = math.sqrt(((qx * qx + qy * qy) + qz * qz) + qw * qw)
    if not (1e-9 <= norm < math.inf and math.isfinite(x + y + z)):
        return Pose([x, y, z], q)
    pos = np.array([x, y, z])
    pos.flags.writeable = False
    quat = np.array([qx / norm, qy / norm, qz / norm, qw / norm])
    quat.flags.writeable = False
    pose = object.__new__(Pose)
    fields = pose.__dict__
    fields["position"] = pos
    fields["orientation"] = quat
    return pose


def integrate_twist(pose: Pose, twist: npt.ArrayLike, dt: float) -> Pose:
    """Move ``pose`` by a constant base-frame twist for ``dt`` (exact for the rotation).

    Parameters
    ----------
    pose : Pose
    twist : array-like, shape (6,) or (n,)
        ``(vx, vy, vz, wx, wy, wz)`` in m/s and rad/s for a pose with orientation (the
        rotation is applied on the left, about base-frame axes through the pose's
        origin), or the ``n`` linear velocities of a position-only pose.
    dt : float
        Time, s.

    Returns
    -------
    Pose
    """
    if (
        pose.orientation is not None
        and type(twist) is np.ndarray
        and twist.shape == (6,)
        and twist.dtype is FLOAT64
        and type(dt) is float
    ):
        vx, vy, vz, wx, wy, wz = twist.tolist()
        half = 0.5 * dt
        turn = _exp([half * wx, half * wy, half * wz])
        if turn is not None:
            px, py, pz = pose.position.tolist()
            quat = _mul(turn, pose.orientation.tolist())
            return pose_from_floats(px + dt * vx, py + dt * vy, pz + dt * vz, quat)
    v = np.asarray(twist, dtype=float)
    position = pose.position + dt * v[: pose.dim]
    if pose.orientation is None:
        return Pose(position)
    return Pose(position, quat_multiply(quat_exp(0.5 * dt * v[3:6]), pose.orientation))


def pose_velocity(before: Pose, after: Pose, dt: float) -> np.ndarray:
    """Average twist that moves ``before`` to ``after`` in ``dt`` s.

    The inverse of :func:`integrate_twist` for poses with orientation.

    Parameters
    ----------
    before, after : Pose
        Poses with orientation.
    dt : float
        Time between them, s.

    Returns
    -------
    numpy.ndarray, shape (6,)
        ``(vx, vy, vz, wx, wy, wz)`` in m/s and rad/s, base frame.
    """
    if (
        before.orientation is not None
        and after.orientation is not None
        and type(dt) is float
        and dt != 0.0
    ):
        # One pose pair: the formula below in floats, same operations in the same order.
        wx, wy, wz = _log(_mul(after.orientation.tolist(), _conj(before.orientation.tolist())))
        (ax, ay, az), (bx, by, bz) = after.position.tolist(), before.position.tolist()
        return np.array(
            [
                (ax - bx) / dt,
                (ay - by) / dt,
                (az - bz) / dt,
                2.0 * wx / dt,
                2.0 * wy / dt,
                2.0 * wz / dt,
            ]
        )
    delta = quat_multiply(after.quaternion, quat_conjugate(before.quaternion))
    return np.concatenate([(after.position - before.position) / dt, 2.0 * quat_log(delta) / dt])
