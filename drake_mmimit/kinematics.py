"""Standard-DH forward kinematics of the iCub arm and eye (iKin), in numpy.

Used to write the models and to place the left-eye camera; the learning method itself
never uses a kinematic model (paper, section I).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from drake_mmimit import icub_constants as K


def dh_transform(link: K.DhLink, q: float) -> np.ndarray:
    """H = Rz(q + offset) Tz(d) Tx(a) Rx(alpha) as a 4x4 homogeneous matrix."""
    theta = q + link.offset
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(link.alpha), np.sin(link.alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, link.a * ct],
            [st, ct * ca, -ct * sa, link.a * st],
            [0.0, sa, ca, link.d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def chain_frames(links: Sequence[K.DhLink], q: Sequence[float], X_root: np.ndarray) -> list[np.ndarray]:
    """The frames after each link, in the root frame: [X_root H_1, X_root H_1 H_2, ...]."""
    frames = []
    X = np.array(X_root, dtype=float)
    for link, qi in zip(links, q, strict=True):
        X = X @ dh_transform(link, qi)
        frames.append(X)
    return frames


def arm_base_frame() -> np.ndarray:
    """The frame after the torso yaw link (torso at zero): the arm chain's base."""
    return chain_frames((*K.TORSO_LINKS, K.TORSO_YAW_ARM), (0.0, 0.0, 0.0), K.H0)[-1]


def arm_frames(q: Sequence[float]) -> list[np.ndarray]:
    """Root-frame poses of the 7 arm DH frames (the last one is the palm frame), q in rad."""
    return chain_frames(K.ARM_LINKS, q, arm_base_frame())


def palm_pose(q: Sequence[float]) -> np.ndarray:
    """Root-frame pose of the palm (hand) frame: x along the fingers, palm facing -z."""
    return arm_frames(q)[-1]


def eye_optical_frame(head_q_deg: Sequence[float]) -> np.ndarray:
    """Root-frame pose of the left-eye optical frame (z optical axis, x right, y down).

    head_q_deg = (neck_pitch, neck_roll, neck_yaw, eyes_tilt, eye_pan) in degrees; torso
    at zero. The iKin eye's last DH frame already has its z along the optical axis.
    """
    q = np.deg2rad(np.asarray(head_q_deg, dtype=float))
    base = chain_frames((*K.TORSO_LINKS, K.TORSO_YAW_EYE), (0.0, 0.0, 0.0), K.H0)[-1]
    return chain_frames(K.HEAD_LINKS, q, base)[-1]


def project(X_WC: np.ndarray, p_W: np.ndarray, fx: float, fy: float, cx: float, cy: float) -> np.ndarray:
    """Pinhole projection of world points (..., 3) to pixels (..., 2); NaN behind the camera."""
    p = np.asarray(p_W, dtype=float)
    R, t = X_WC[:3, :3], X_WC[:3, 3]
    p_C = (p - t) @ R  # R^T (p - t), row-wise
    z = p_C[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(z > 0, fx * p_C[..., 0] / z + cx, np.nan)
        v = np.where(z > 0, fy * p_C[..., 1] / z + cy, np.nan)
    return np.stack([u, v], axis=-1)
