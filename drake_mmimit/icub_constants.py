"""Numbers of the iCub left arm, left eye and piano keyboard, each with its source.

Pure data, no pydrake. Sources are those of ``shared/reference/icub-facts.md``:
iKin (robotology/icub-main ``iKinFwd.cpp``, ``iCubArm`` and ``iCubEye`` v2), icub-models
(masses), iCubSkinGui (taxel layout), ``icubEyes.ini`` (intrinsics) and piano
references (key sizes). Where a number is our own choice the comment says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEG = np.pi / 180.0


@dataclass(frozen=True)
class DhLink:
    """One standard-DH link: H = Rz(q + offset) Tz(d) Tx(a) Rx(alpha)."""

    name: str
    a: float
    d: float
    alpha: float
    offset: float


# Root frame of iCub: z up, x backwards, y to the robot's right (iCub forward kinematics).
# H0 maps the root frame to the first DH frame (iKinFwd.cpp).
H0 = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])

# Torso links, held at zero (iKin iCubArm v2).
TORSO_LINKS = (
    DhLink("torso_pitch", 0.032, 0.0, np.pi / 2, 0.0),
    DhLink("torso_roll", 0.0, -0.0055, np.pi / 2, -90 * DEG),
)
TORSO_YAW_ARM = DhLink("torso_yaw", 0.0233647, -0.1433, -np.pi / 2, 105 * DEG)

# The seven left-arm joints (iKin iCubArm "left", v2).
ARM_LINKS = (
    DhLink("shoulder_pitch", 0.0, 0.10774, -np.pi / 2, 90 * DEG),
    DhLink("shoulder_roll", 0.0, 0.0, np.pi / 2, -90 * DEG),
    DhLink("shoulder_yaw", 0.015, 0.15228, -np.pi / 2, 75 * DEG),
    DhLink("elbow", -0.015, 0.0, np.pi / 2, 0.0),
    DhLink("wrist_prosup", 0.0, 0.1413, np.pi / 2, -90 * DEG),
    DhLink("wrist_pitch", 0.0, 0.0, np.pi / 2, 90 * DEG),
    DhLink("wrist_yaw", 0.0625, -0.02598, 0.0, 0.0),
)
ARM_JOINT_NAMES = tuple(link.name for link in ARM_LINKS)

# Joint limits in degrees. iKin's limits; for the wrist we keep iKin's (narrower) range.
ARM_LIMITS_DEG = np.array(
    [
        [-95.5, 5.0],
        [0.0, 160.8],
        [-37.0, 100.0],
        [5.5, 106.0],
        [-50.0, 50.0],
        [-65.0, 10.0],
        [-25.0, 25.0],
    ]
)

# Bodies moved by each joint, with icub-models masses (kg). The upper arm is rigidly
# attached to shoulder_3 in icub-models, so the body after shoulder yaw carries both.
ARM_BODY_NAMES = ("shoulder_1", "shoulder_2", "upper_arm", "elbow_1", "forearm", "wrist_1", "hand")
ARM_BODY_MASSES = (0.1149, 0.2382, 0.3591 + 0.7468, 0.2679, 0.6362, 0.0362, 0.2478)

# Velocity limit of the Gazebo iCub model (deg/s) and the real robot's command timeout (s).
VELOCITY_LIMIT_DEG_S = 100.0
COMMAND_TIMEOUT_S = 0.1

# Head chain for the left eye (iKin iCubEye v2), after torso pitch and roll.
TORSO_YAW_EYE = DhLink("torso_yaw", 0.0, -0.2233, -np.pi / 2, -90 * DEG)
HEAD_LINKS = (
    DhLink("neck_pitch", 0.0095, 0.0, np.pi / 2, 90 * DEG),
    DhLink("neck_roll", 0.0, 0.0, -np.pi / 2, -90 * DEG),
    DhLink("neck_yaw", -0.0509, 0.08205, -np.pi / 2, 90 * DEG),
    DhLink("eyes_tilt", 0.0, -0.034, -np.pi / 2, 0.0),
    DhLink("eye_pan", 0.0, 0.0, np.pi / 2, -90 * DEG),
)

# Left-eye intrinsics at 320x240 (icub-main app/cameraCalibration/conf/icubEyes.ini).
EYE_WIDTH, EYE_HEIGHT = 320, 240
EYE_FX, EYE_FY, EYE_CX, EYE_CY = 219.057, 219.028, 174.742, 102.874
EYE_FPS = 30.0

# Hand (icub-models / iCub hand drawings). Palm spans x in [-0.04, 0] of the hand frame.
PALM_SIZE = (0.045, 0.056, 0.022)  # our simplification: a box, metres (x, y, z)
FINGER_NAMES = ("index", "middle", "ring", "little", "thumb")  # skin port order
# Phalanx lengths (mm) per finger, the fingertip's 16.8 mm added to the distal one.
FINGER_PHALANGES_MM = {
    "thumb": (21.1, 26.0, 22.0 + 16.8),
    "index": (14.8, 25.9, 22.0 + 16.8),
    "middle": (15.3, 25.8, 24.0 + 16.8),
    "ring": (14.8, 25.9, 22.0 + 16.8),
    "little": (14.8, 21.9, 19.0 + 16.8),
}
FINGER_RADIUS = 0.0055  # our choice, m
TAXELS_PER_FINGERTIP = 12  # iCubSkinGui: 5 x 12 = 60 fingertip taxels
PALM_TAXEL_X = (-0.0384, 0.0006)  # hand frame, m (iCubSkinGui palm layout)
PALM_TAXEL_Y = (-0.0243, 0.0259)
PALM_TAXELS = 48
PALM_THERMAL_PADS = 4

# Piano keyboard (see icub-facts.md, "Piano keyboard").
WHITE_KEY_PITCH = 0.0235  # m, octave / 7
WHITE_KEY_WIDTH = 0.0222
WHITE_KEY_LENGTH = 0.152
WHITE_KEY_HEIGHT = 0.022
BLACK_KEY_WIDTH = 0.012
BLACK_KEY_LENGTH = 0.095
BLACK_KEY_RISE = 0.0064  # above the white key tops
KEY_DIP = 0.010  # m of travel to the hard stop
KEY_DOWN_WEIGHT = 0.49  # N to start the key moving
KEY_SPRING_STIFFNESS = 30.0  # N/m, our choice within 10-50
KEY_DAMPING = 0.05  # N s/m, our choice ("light damping")
KEY_SOUND_FRACTION = 0.7  # a note sounds while the key is down more than 70% of its dip
WHITE_KEY_MASS = 0.030  # kg, our choice (the moving part of a light action)
BLACK_KEY_MASS = 0.015  # kg, our choice
