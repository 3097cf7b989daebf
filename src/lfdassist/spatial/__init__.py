"""Poses, unit quaternions (scalar-last ``(qx, qy, qz, qw)``) and pose distances."""

from lfdassist.spatial._distance import DEFAULT_RHO, pose_distance, pose_distances
from lfdassist.spatial._pose import (
    Pose,
    integrate_twist,
    pose_from_floats,
    pose_from_record,
    pose_velocity,
)
from lfdassist.spatial._quaternion import (
    IDENTITY_QUATERNION,
    mean_quaternion,
    normalize_quaternion,
    quat_angle,
    quat_conjugate,
    quat_exp,
    quat_log,
    quat_multiply,
    quat_rotate,
    quat_to_matrix,
    slerp,
    smooth_sign_flips,
)

__all__ = [
    "DEFAULT_RHO",
    "IDENTITY_QUATERNION",
    "Pose",
    "integrate_twist",
    "mean_quaternion",
    "normalize_quaternion",
    "pose_distance",
    "pose_distances",
    "pose_from_floats",
    "pose_from_record",
    "pose_velocity",
    "quat_angle",
    "quat_conjugate",
    "quat_exp",
    "quat_log",
    "quat_multiply",
    "quat_rotate",
    "quat_to_matrix",
    "slerp",
    "smooth_sign_flips",
]
