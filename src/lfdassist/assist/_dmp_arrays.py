"""The named bundles of arrays that the DMP controller's step kernels work on.

Each is a :class:`typing.NamedTuple` (numba takes them as arguments, by field name or by
position); :meth:`lfdassist.assist.DMPController.kernel_bundle` returns the controller's
live ones. Shapes: ``n`` goals, ``d`` position dimensions, ``K`` rollout samples,
``B_p`` and ``B_q`` basis functions of the position and orientation DMPs, ``D`` the
ProMP's weights.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "DMPBundle",
    "DMPGoals",
    "DMPMovement",
    "DMPPose",
    "DMPPredictor",
    "DMPScratch",
    "DMPSkill",
]


class DMPSkill(NamedTuple):
    """The skill's bases, weights and gains (position, then orientation)."""

    centers_p: np.ndarray
    """(B_p,) basis centres of the position DMP (phase)."""
    widths_p: np.ndarray
    """(B_p,) their widths."""
    weights_p: np.ndarray
    """(B_p, d) forcing weights."""
    gains_p: np.ndarray
    """(3,) ``tau`` (s), ``alpha_z``, ``beta_z``."""
    centers_q: np.ndarray
    """(B_q,) of the orientation DMP."""
    widths_q: np.ndarray
    """(B_q,)"""
    weights_q: np.ndarray
    """(B_q, 3)"""
    gains_q: np.ndarray
    """(3,)"""


class DMPMovement(NamedTuple):
    """Each goal's movement from its (re)start pose."""

    start_distance: np.ndarray
    """(n,) pose distance from the start to each goal pose, m."""
    goal_p: np.ndarray
    """(n, d) each goal pose's position, m."""
    goal_q: np.ndarray
    """(n, 4) its quaternion (xyzw), (n, 0) for a position-only skill."""
    matrix_p: np.ndarray
    """(n, d, d) the forcing map of the position DMP (``PoseDMP.forcing_maps``)."""
    offset_p: np.ndarray
    """(n, d)"""
    matrix_q: np.ndarray
    """(n, 3, 3) the forcing map of the orientation DMP."""
    offset_q: np.ndarray
    """(n, 3)"""


class DMPPredictor(NamedTuple):
    """The goal predictors' and the pursuit's arrays (size-1 or 2 stand-ins when unused)."""

    prior: np.ndarray
    """(n,) the cost-to-go predictor's prior, nats."""
    reference_p: np.ndarray
    """(n, K, d) each goal's rollout from the movement's start, at even progress, m."""
    reference_q: np.ndarray
    """(n, K, 4) its quaternions, (n, K, 0) without orientation."""
    promp_mean: np.ndarray
    """(n, D) each goal's ProMP weight mean."""
    promp_cov: np.ndarray
    """(n, D, D) its covariance."""
    promp_transform: np.ndarray
    """(n, d, d)"""
    promp_centers: np.ndarray
    """The ProMP's basis centres."""
    promp_observation: np.ndarray
    """(d, D) scratch of ``dmp.kernels.promp_observe`` (``dmp.promp_scratch``), as the
    four below."""
    promp_gain: np.ndarray
    """(D, d)"""
    promp_features: np.ndarray
    """(B,)"""
    promp_small: np.ndarray
    """(5, 3)"""
    promp_matrices: np.ndarray
    """(2, 3, 3)"""
    path_length: np.ndarray
    """(n, K) each rollout's length from its start to each sample, m."""


class DMPGoals(NamedTuple):
    """Per-goal state of the step."""

    velocity: np.ndarray
    """(n, m) each goal's DMP's carried velocity (command space)."""
    assistive: np.ndarray
    """(n, m) each goal's assistive command ``u_a(g)`` (command space)."""
    phases: np.ndarray
    """(n,) each goal's phase."""
    distances: np.ndarray
    """(n,) the pose distance to each goal, m."""
    log_belief: np.ndarray
    """(n,) the predictor's log-belief, nats."""
    belief: np.ndarray
    """(n,) the belief."""
    costs: np.ndarray
    """(n,) this step's cost of each goal."""
    predictor: DMPPredictor


class DMPPose(NamedTuple):
    """The robot's pose now and at the last step (filled by the caller / the kernel)."""

    position: np.ndarray
    """(d,) m"""
    orientation: np.ndarray
    """(4,) xyzw, (0,) without orientation."""
    previous_position: np.ndarray
    previous_orientation: np.ndarray
    active_position: np.ndarray
    """(d,) the pose at the last step with input (where the goals' pursuits were due)."""
    active_orientation: np.ndarray


class DMPScratch(NamedTuple):
    """Scratch of the step kernels."""

    phi: np.ndarray
    """(B_p,)"""
    phi_q: np.ndarray
    """(B_q,)"""
    raw: np.ndarray
    """(max(d, 3),)"""
    f: np.ndarray
    """(max(d, 3),)"""
    within: np.ndarray
    """(m,)"""


class DMPBundle(NamedTuple):
    """Everything the DMP controller's step kernels take, live."""

    state: np.ndarray
    """(1,) ``DMP_STATE`` record."""
    constants: np.ndarray
    """(1,) ``DMP_CONSTANTS`` record."""
    skill: DMPSkill
    movement: DMPMovement
    goals: DMPGoals
    scale: np.ndarray
    """(m,) command scale per axis (m/s, rad/s at full deflection)."""
    all_axes: np.ndarray
    """(m,) bool, all True."""
    pose: DMPPose
    scratch: DMPScratch
