"""Scripted arm motions for demos and tests, from the numpy DH model.

Not part of the paper's method (which never uses a kinematic model, section I): these
only put the hand somewhere known, e.g. to press a given key in a test or in
``drake-mmimit scene``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import least_squares

from drake_mmimit import icub_constants as K
from drake_mmimit.kinematics import palm_pose
from drake_mmimit.model_writer import finger_segments

PLAYING_FINGER = "middle"


def pad_point_in_hand() -> np.ndarray:
    """The lowest point of the playing (middle) finger's tip, in the hand frame."""
    return finger_segments(PLAYING_FINGER)[-1][1] + np.array([0.0, 0.0, -K.FINGER_RADIUS])


def pad_position(q: Sequence[float]) -> np.ndarray:
    """Root-frame position of the middle fingertip's pad at joint angles q (rad)."""
    return (palm_pose(q) @ np.r_[pad_point_in_hand(), 1.0])[:3]


def pose_with_pad_at(target: Sequence[float], q0: Sequence[float]) -> np.ndarray:
    """Joint angles (rad) near q0 with the pad at ``target`` and the palm facing down."""
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    margin = np.deg2rad(3.0)
    q0 = np.clip(np.asarray(q0, float), lim[:, 0] + margin, lim[:, 1] - margin)
    target = np.asarray(target, float)

    def residual(q):
        X = palm_pose(q)
        return np.r_[(pad_position(q) - target) * 300.0, X[:3, 2] - [0, 0, 1], (q - q0) * 0.05]

    sol = least_squares(residual, q0, bounds=(lim[:, 0] + margin, lim[:, 1] - margin))
    err = np.linalg.norm(pad_position(sol.x) - target)
    if err > 2e-3:
        raise ValueError(f"target: the pad cannot reach {target.tolist()} palm-down (misses by {err * 1000:.1f} mm)")
    return sol.x


def pad_velocity_to_joint_velocity(q: Sequence[float], pad_velocity: Sequence[float]) -> np.ndarray:
    """Joint velocity (rad/s) moving the pad at ``pad_velocity`` (m/s), hand orientation kept."""
    q = np.asarray(q, float)
    eps = 1e-6
    J = np.zeros((6, 7))
    X0 = palm_pose(q)
    p0 = pad_position(q)
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = eps
        J[:3, j] = (pad_position(q + dq) - p0) / eps
        dR = palm_pose(q + dq)[:3, :3] @ X0[:3, :3].T
        J[3:, j] = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / (2 * eps)
    return np.linalg.pinv(J) @ np.r_[np.asarray(pad_velocity, float), 0.0, 0.0, 0.0]
