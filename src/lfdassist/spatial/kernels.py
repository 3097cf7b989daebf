"""The compiled scalar quaternion kernels, for the compiled kernels of other packages.

Not part of the user API: :mod:`lfdassist.spatial` has the array functions.
"""

from lfdassist.spatial._kernels import (
    qconj,
    qexp,
    qlog,
    qmul,
    qrotate,
    quat_angle,
    rotation_error,
)

__all__ = ["qconj", "qexp", "qlog", "qmul", "qrotate", "quat_angle", "rotation_error"]
