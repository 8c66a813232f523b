"""The scene's geometry as a scenario fixes it: the left eye's pose and intrinsics, and the
keyboard's pose, all in the root (world) frame, and where the arm starts a trial. Pure
numpy and Drake's RigidTransform.

Each function reads only a scenario's ``eye`` and ``keyboard`` parts (any object that has
them, :class:`SceneParts`), so this module sits below :mod:`drake_mmimit.scenario`, whose
validation uses it (the camera must see the keyboard).
"""

from typing import Any, Protocol

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from drake_mmimit import icub_constants as K
from drake_mmimit.kinematics import eye_optical_frame
from drake_mmimit.seeding import rng_for


class SceneParts(Protocol):
    """What the geometry reads of a Scenario: its ``eye`` (EyeConfig) and ``keyboard``
    (KeyboardConfig) parts."""

    eye: Any
    keyboard: Any


def intrinsics(scenario: SceneParts) -> tuple[float, float, float, float]:
    """(fx, fy, cx, cy) in pixels of the eye camera."""
    c = scenario.eye.camera
    return c.focal_x(), c.focal_y(), c.principal_point()[0], c.principal_point()[1]


def X_WEye(scenario: SceneParts) -> np.ndarray:
    """Root-frame pose (4x4) of the left-eye optical frame from the scenario's head angles."""
    return eye_optical_frame(scenario.eye.head_deg())


def X_WKeyboard(scenario: SceneParts) -> RigidTransform:
    """Pose of the keyboard frame (front edge of C4, on the white key tops) in the world."""
    kb = scenario.keyboard
    return RigidTransform(RollPitchYaw(0.0, 0.0, np.deg2rad(kb.yaw_deg)), [kb.x, kb.y, kb.z])


def keyboard_centre(scenario: SceneParts) -> np.ndarray:
    """World position of the middle of the octave's white key tops."""
    octave = 8 * K.WHITE_KEY_PITCH
    return X_WKeyboard(scenario).multiply(np.array([-K.WHITE_KEY_LENGTH / 2, octave / 2, 0.0]))


def arm_start_deg(scenario: Any) -> np.ndarray:
    """Where the arm starts a trial (deg, one per joint): ``arm.home_deg`` plus a uniform
    draw in +-``noise.start_jitter_deg`` on each joint, clipped to the joint's limits, from
    the scenario's ``random_seed`` (the same seed, the same start; 0 jitter: the home pose)."""
    home = np.asarray(scenario.arm.home_deg, float)
    bound = float(scenario.noise.start_jitter_deg)
    if bound == 0:
        return home
    jitter = rng_for(scenario.random_seed, "arm.start_jitter").uniform(-bound, bound, home.shape)
    lim = K.ARM_LIMITS_DEG
    return np.clip(home + jitter, lim[: len(home), 0], lim[: len(home), 1])
