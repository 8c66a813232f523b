"""Scripted arm motions for demos and tests, from the numpy DH model.

Not part of the paper's method (which never uses a kinematic model, section I): these
only put the hand somewhere known, e.g. to press a given key in a test or in
``drake-mmimit scene``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from scipy.optimize import least_squares

from drake_mmimit import icub_constants as K
from drake_mmimit.errors import ConfigError
from drake_mmimit.geometry import X_WKeyboard
from drake_mmimit.kinematics import palm_pose
from drake_mmimit.layout import PLAYING_FINGER, finger_segments, key_layout
from drake_mmimit.scenario import Scenario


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
        raise ConfigError(f"target: the pad cannot reach {target.tolist()} palm-down (misses by {err * 1000:.1f} mm)")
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


def press_plan(
    scenario: Scenario, note: str, down: float = 0.025, t_down: float = 0.4, t_hold: float = 0.2
) -> tuple[np.ndarray, TrajectorySource]:
    """A start pose (rad) with the pad 1 cm above ``note`` and a velocity command that
    presses it ``down`` m in ``t_down`` s, holds ``t_hold`` s and lifts back (then zero)."""
    keys = {k["name"]: k for k in key_layout()}
    if note not in keys:
        raise ConfigError(f"note: expected one of {list(keys)}, got {note!r}")
    key = keys[note]
    x = key["x"] if key["black"] else -0.03
    top = K.BLACK_KEY_RISE if key["black"] else 0.0
    above = X_WKeyboard(scenario).multiply([x, key["y"], top + 0.01])
    q0 = pose_with_pad_at(above, np.deg2rad(scenario.arm.home_deg))
    v = pad_velocity_to_joint_velocity(q0, [0, 0, -down / t_down])
    t1, t2, t3 = t_down, t_down + t_hold, 2 * t_down + t_hold
    command = TrajectorySource(
        PiecewisePolynomial.ZeroOrderHold([0, t1, t2, t3, t3 + 1.0], np.column_stack([v, 0 * v, -v, 0 * v, 0 * v]))
    )
    return q0, command
