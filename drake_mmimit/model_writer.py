"""Procedural writers of this project's model files (iCub left arm, piano keyboard).

Pure numpy, no pydrake: it writes the SDFormat text and the taxel table from the
numbers of :mod:`drake_mmimit.icub_constants`. The written files are committed in
``models/``; ``python -m drake_mmimit.model_writer`` writes them again and a test checks
that the committed files are what this module writes.

The arm is built from iKin's DH table: each body's frame is the DH frame after its joint,
and each revolute joint turns about the z axis of the previous DH frame, so that Drake's
joint angle equals iKin's q (paper section II-A records these q as proprioception).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from drake_mmimit import icub_constants as K
from drake_mmimit.io import write_bytes_atomic, write_text_atomic
from drake_mmimit.kinematics import arm_base_frame, arm_frames
from drake_mmimit.layout import (
    BLACK_NOTES,
    MARKER_RADIUS,
    MARKER_RGBA,
    TAXEL_RADIUS_FINGERTIP,
    TAXEL_RADIUS_PALM,
    WHITE_NOTES,
    finger_segments,
    fingertip_marker_point,
    fingertip_taxels,
    key_layout,
    palm_taxels,
)

MODEL_DIR = Path(__file__).resolve().parent.parent / "models"

ARM_COLOR = "0.55 0.57 0.60 1"
HAND_COLOR = "0.93 0.78 0.62 1"  # a skin-coloured hand, distinct from the sleeve
BODY_COLOR = "0.30 0.32 0.36 1"
WHITE_KEY_COLOR = "0.96 0.96 0.93 1"
BLACK_KEY_COLOR = "0.08 0.08 0.08 1"
KEYBED_COLOR = "0.10 0.10 0.11 1"  # black lacquer: nothing in the scene but the hand is skin-coloured

# Effort limits (N m) and PD-free joint damping (N m s/rad), our choices.
ARM_EFFORT = (12.0, 12.0, 8.0, 6.0, 2.0, 2.0, 2.0)
ARM_JOINT_DAMPING = (0.05, 0.05, 0.05, 0.03, 0.01, 0.01, 0.01)


# ---------------------------------------------------------------------------- geometry helpers
def rpy_from_R(R: np.ndarray) -> np.ndarray:
    """Roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation matrix."""
    pitch = np.arcsin(-np.clip(R[2, 0], -1.0, 1.0))
    if abs(np.cos(pitch)) > 1e-9:
        roll = np.arctan2(R[2, 1], R[2, 2])
        yaw = np.arctan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = np.arctan2(-R[0, 1], R[1, 1])
    return np.array([roll, pitch, yaw])


def pose_text(X: np.ndarray) -> str:
    rpy = rpy_from_R(X[:3, :3])
    vals = [*X[:3, 3], *rpy]
    return " ".join(f"{0.0 if abs(v) < 5e-13 else v:.9g}" for v in vals)


def segment_pose(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, float]:
    """Pose whose z axis runs from p0 to p1 (centred), and the segment length."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    z = axis / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    X = np.eye(4)
    X[:3, :3] = np.column_stack([x, y, z])
    X[:3, 3] = 0.5 * (p0 + p1)
    return X, length


def inverse(X: np.ndarray) -> np.ndarray:
    Xi = np.eye(4)
    Xi[:3, :3] = X[:3, :3].T
    Xi[:3, 3] = -X[:3, :3].T @ X[:3, 3]
    return Xi


def cylinder_inertia(mass: float, radius: float, length: float) -> np.ndarray:
    """Solid cylinder about its centre, axis z."""
    ixx = mass * (3 * radius**2 + length**2) / 12.0
    return np.diag([ixx, ixx, 0.5 * mass * radius**2])


class _Link:
    """Collects the visual and collision elements of one SDF link."""

    def __init__(self, name: str, X_MB: np.ndarray):
        self.name = name
        self.X_MB = X_MB  # body pose in the model frame at q = 0
        self.parts: list[str] = []
        self.inertial = ""

    def set_inertial(self, mass: float, X_BCom: np.ndarray, I_com: np.ndarray) -> None:
        # Express the inertia in the link frame axes at the COM (SDF inertial pose rotation).
        self.inertial = (
            f"<inertial><pose>{pose_text(X_BCom)}</pose><mass>{mass:.6g}</mass><inertia>"
            f"<ixx>{I_com[0, 0]:.6g}</ixx><ixy>{I_com[0, 1]:.6g}</ixy><ixz>{I_com[0, 2]:.6g}</ixz>"
            f"<iyy>{I_com[1, 1]:.6g}</iyy><iyz>{I_com[1, 2]:.6g}</iyz><izz>{I_com[2, 2]:.6g}</izz>"
            "</inertia></inertial>"
        )

    def add(
        self, name: str, X_BG: np.ndarray, geometry: str, color: str, collide: bool = True, texture: str = ""
    ) -> None:
        pose = f"<pose>{pose_text(X_BG)}</pose>"
        tex = f"<drake:diffuse_map>{texture}</drake:diffuse_map>" if texture else ""
        self.parts.append(
            f'<visual name="{name}_visual">{pose}<geometry>{geometry}</geometry>'
            f"<material><diffuse>{color}</diffuse>{tex}</material></visual>"
        )
        if collide:
            self.parts.append(f'<collision name="{name}_collision">{pose}<geometry>{geometry}</geometry></collision>')

    def add_world_capsule(self, name: str, p0_M, p1_M, radius: float, color: str, collide: bool = True) -> None:
        X_MG, length = segment_pose(p0_M, p1_M)
        self.add(name, inverse(self.X_MB) @ X_MG, capsule(radius, length), color, collide)

    def text(self) -> str:
        body = "".join(self.parts)
        return f'<link name="{self.name}"><pose>{pose_text(self.X_MB)}</pose>{self.inertial}{body}</link>'


def capsule(radius: float, length: float) -> str:
    return f"<capsule><radius>{radius:.6g}</radius><length>{length:.6g}</length></capsule>"


def box(size) -> str:
    return "<box><size>" + " ".join(f"{s:.6g}" for s in size) + "</size></box>"


def sphere(radius: float) -> str:
    return f"<sphere><radius>{radius:.6g}</radius></sphere>"


def translation(p) -> np.ndarray:
    X = np.eye(4)
    X[:3, 3] = p
    return X


HAND_TEXTURE = "hand_skin.png"


def hand_skin_texture(size: int = 128, seed: int = 7) -> np.ndarray:
    """A skin texture (RGB uint8) for the hand's perception geometry: soft darker blotches
    on white (multiplied by the skin colour when rendered), so that optical flow finds
    corners inside the hand, as it does on a real hand's creases and seams (paper II-A
    tracks feature points on the hand)."""
    import cv2

    rng = np.random.default_rng(seed)
    cells = rng.random((12, 12))
    noise = cv2.resize(cells, (size, size), interpolation=cv2.INTER_CUBIC)
    noise = (noise - noise.min()) / (noise.max() - noise.min())
    shade = 0.62 + 0.38 * noise  # 0.62 .. 1.0 of the skin colour
    # A grey map: the renderer multiplies it by the visual's diffuse (skin) colour.
    grey = np.clip(shade * 255.0, 0, 255).astype(np.uint8)
    return np.repeat(grey[..., None], 3, axis=2)


def taxel_table_csv() -> str:
    """The taxel table: index, part, position and normal in the hand frame, radius, kind."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["index", "part", "x", "y", "z", "nx", "ny", "nz", "radius", "kind"])
    i = 0
    for finger in K.FINGER_NAMES:
        pts, nrm = fingertip_taxels(finger)
        for p, n in zip(pts, nrm, strict=True):
            w.writerow([i, finger, *(f"{v:.6f}" for v in (*p, *n)), TAXEL_RADIUS_FINGERTIP, "pressure"])
            i += 1
    pts, nrm, thermal = palm_taxels()
    for p, n, th in zip(pts, nrm, thermal, strict=True):
        w.writerow([i, "palm", *(f"{v:.6f}" for v in (*p, *n)), TAXEL_RADIUS_PALM, "thermal" if th else "pressure"])
        i += 1
    return out.getvalue()


# ---------------------------------------------------------------------------- the arm
def add_hand_geometry(hand: _Link, color: str, texture: str) -> None:
    """The hand's palm, wrist link and five rigid fingers (piano posture) on ``hand``.

    Hand frame: x along the fingers, palm facing -z; the palm's skin is the plane z = 0.
    Every part but the wrist link collides; the fingertips' collision geometries are named
    ``<finger>_tip_collision`` (the skin finds its taxels' parts by these names).
    """
    sx, sy, sz = K.PALM_SIZE
    hand.add("palm", translation([-sx / 2 + 0.002, 0.0, sz / 2]), box(K.PALM_SIZE), color, texture=texture)
    # The wrist centre is at (-0.0625, 0, 0.026) of the hand frame: a short link to it.
    hand.add("wrist_link", translation([-0.052, 0.0, 0.020]), box([0.024, 0.036, 0.014]), color, False, texture=texture)
    for finger in K.FINGER_NAMES:
        for k, (p0, p1) in enumerate(finger_segments(finger)):
            part = ("proximal", "middle", "tip")[k]
            X_HG, length = segment_pose(p0, p1)
            hand.add(f"{finger}_{part}", X_HG, capsule(K.FINGER_RADIUS, length), color, texture=texture)
    # The playing fingertip's marker: seen, never touched (no collision).
    rgba = " ".join(f"{c:g}" for c in MARKER_RGBA)
    hand.add("fingertip_marker", translation(fingertip_marker_point()), sphere(MARKER_RADIUS), rgba, collide=False)


TEACHER_SLIDE_NAMES = ("teacher_x", "teacher_y", "teacher_z")
TEACHER_EFFORT = 60.0  # N per slide, our choice: ample for a 0.8 N key


def teacher_hand_sdf(color: str = HAND_COLOR, texture: str = HAND_TEXTURE) -> str:
    """The teacher's hand (paper section III): the robot hand's shape and skin as a body of
    its own, moved by three prismatic slides along the axes of its base frame (which the
    station welds where the robot's hand rests, so the teacher's hand keeps that
    orientation). ``color`` is an SDF RGBA string; ``texture`` the skin map's path."""
    base = _Link("teacher_base", np.eye(4))
    base.set_inertial(0.05, np.eye(4), np.diag([1e-5, 1e-5, 1e-5]))
    slide_x = _Link("teacher_slide_x", np.eye(4))
    slide_x.set_inertial(0.05, np.eye(4), np.diag([1e-5, 1e-5, 1e-5]))
    slide_y = _Link("teacher_slide_y", np.eye(4))
    slide_y.set_inertial(0.05, np.eye(4), np.diag([1e-5, 1e-5, 1e-5]))
    hand = _Link("teacher_hand", np.eye(4))
    add_hand_geometry(hand, color, texture)
    hand.set_inertial(K.ARM_BODY_MASSES[-1], translation([-0.02, 0.0, 0.012]), np.diag([1.62e-4, 4.31e-4, 3.05e-4]))
    chain = (
        ("teacher_base", "teacher_slide_x"),
        ("teacher_slide_x", "teacher_slide_y"),
        ("teacher_slide_y", "teacher_hand"),
    )
    joints = []
    for name, (parent, child), axis in zip(TEACHER_SLIDE_NAMES, chain, ("1 0 0", "0 1 0", "0 0 1"), strict=True):
        joints.append(
            f'<joint name="{name}" type="prismatic"><parent>{parent}</parent><child>{child}</child>'
            f'<pose relative_to="{parent}">0 0 0 0 0 0</pose><axis><xyz>{axis}</xyz>'
            f"<limit><lower>-0.5</lower><upper>0.5</upper><effort>{TEACHER_EFFORT:g}</effort><velocity>1</velocity>"
            "</limit><dynamics><damping>0.5</damping></dynamics></axis></joint>"
        )
    body = "\n".join(link.text() for link in (base, slide_x, slide_y, hand)) + "\n" + "\n".join(joints)
    return _sdf("teacher_hand", body)


def icub_left_arm_sdf() -> str:
    """SDFormat of the iCub's fixed chest and head and its 7-joint left arm (iKin v2)."""
    q0 = np.zeros(7)
    frames = arm_frames(q0)  # DH frames after each arm joint, model = root frame
    base = arm_base_frame()
    shoulder = frames[0][:3, 3]
    elbow_axis = frames[2][:3, 3]
    elbow = frames[3][:3, 3]
    wrist = frames[4][:3, 3]
    links: list[_Link] = []

    chest = _Link("chest", np.eye(4))
    chest.set_inertial(5.0, translation([0.0, 0.0, 0.12]), np.diag([0.05, 0.05, 0.03]))
    chest.add("torso", translation([0.01, 0.0, 0.10]), box([0.10, 0.14, 0.22]), BODY_COLOR)
    chest.add("shoulders", translation([0.0, 0.0, 0.20]), box([0.09, 0.24, 0.05]), BODY_COLOR)
    chest.add("neck", translation([0.0, 0.0, 0.26]), capsule(0.022, 0.06), BODY_COLOR, collide=False)
    # The head sits behind the eyes' plane so the eye camera sees out of it.
    chest.add("head", translation([0.015, 0.0, 0.335]), sphere(0.062), HAND_COLOR, collide=False)
    for side, y in (("left", -0.034), ("right", 0.034)):
        chest.add(f"{side}_eyeball", translation([-0.043, y, 0.3468]), sphere(0.010), "1 1 1 1", collide=False)
    links.append(chest)

    X_M = [frames[i] for i in range(7)]
    bodies = [_Link(name, X) for name, X in zip(K.ARM_BODY_NAMES, X_M, strict=True)]

    def set_segment_inertia(link: _Link, mass: float, p0, p1, radius: float) -> None:
        X_MC, length = segment_pose(p0, p1)
        X_BC = inverse(link.X_MB) @ X_MC
        link.set_inertial(mass, X_BC, cylinder_inertia(mass, radius, max(length, radius)))

    m = K.ARM_BODY_MASSES
    b = bodies
    b[0].add_world_capsule("shoulder_cap", shoulder + [0, 0.02, 0], shoulder + [0, -0.02, 0], 0.028, ARM_COLOR, False)
    set_segment_inertia(b[0], m[0], shoulder + [0, 0.02, 0], shoulder + [0, -0.02, 0], 0.028)
    b[1].add_world_capsule(
        "shoulder_ball", shoulder + [0.0, 0, 0.01], shoulder - [0.0, 0, 0.01], 0.034, ARM_COLOR, False
    )
    set_segment_inertia(b[1], m[1], shoulder + [0, 0, 0.01], shoulder - [0, 0, 0.01], 0.034)
    upper_end = 0.5 * (elbow_axis + elbow)
    b[2].add_world_capsule("upper_arm", shoulder - [0, 0, 0.03], upper_end, 0.030, ARM_COLOR)
    set_segment_inertia(b[2], m[2], shoulder, upper_end, 0.030)
    b[3].add_world_capsule("elbow", elbow + [0, 0.02, 0], elbow - [0, 0.02, 0], 0.024, ARM_COLOR, False)
    set_segment_inertia(b[3], m[3], elbow + [0, 0.02, 0], elbow - [0, 0.02, 0], 0.024)
    b[4].add_world_capsule("forearm", elbow - [0, 0, 0.02], wrist + [0, 0, 0.01], 0.024, ARM_COLOR)
    set_segment_inertia(b[4], m[4], elbow, wrist, 0.024)
    b[5].add_world_capsule("wrist", wrist + [0, 0.012, 0], wrist - [0, 0.012, 0], 0.016, ARM_COLOR, False)
    set_segment_inertia(b[5], m[5], wrist + [0, 0.012, 0], wrist - [0, 0.012, 0], 0.016)

    hand = b[6]
    add_hand_geometry(hand, HAND_COLOR, HAND_TEXTURE)
    hand.set_inertial(m[6], translation([-0.02, 0.0, 0.012]), np.diag([1.62e-4, 4.31e-4, 3.05e-4]))
    links.extend(bodies)

    parents = ["chest", *K.ARM_BODY_NAMES[:-1]]
    X_M_parent = [np.eye(4), *X_M[:-1]]  # parent link frames (the chest is the root frame)
    X_M_joint = [base, *X_M[:-1]]  # each joint frame is the previous DH frame at q = 0
    joints = []
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    vmax = np.deg2rad(K.VELOCITY_LIMIT_DEG_S)
    for j, name in enumerate(K.ARM_JOINT_NAMES):
        X_PJ = inverse(X_M_parent[j]) @ X_M_joint[j]
        joints.append(
            f'<joint name="{name}" type="revolute"><parent>{parents[j]}</parent>'
            f"<child>{K.ARM_BODY_NAMES[j]}</child>"
            f'<pose relative_to="{parents[j]}">{pose_text(X_PJ)}</pose>'
            f"<axis><xyz>0 0 1</xyz><limit><lower>{lim[j, 0]:.9g}</lower><upper>{lim[j, 1]:.9g}</upper>"
            f"<effort>{ARM_EFFORT[j]:.6g}</effort><velocity>{vmax:.9g}</velocity></limit>"
            f"<dynamics><damping>{ARM_JOINT_DAMPING[j]:.6g}</damping></dynamics></axis></joint>"
        )
    arm_group = "".join(f"<drake:member>{name}</drake:member>" for name in ("chest", *K.ARM_BODY_NAMES))
    filter_group = (
        f'<drake:collision_filter_group name="arm_self">{arm_group}'
        "<drake:ignored_collision_filter_group>arm_self</drake:ignored_collision_filter_group>"
        "</drake:collision_filter_group>"
    )
    body = "\n".join(link.text() for link in links) + "\n" + "\n".join(joints)
    return _sdf("icub_left_arm", body + "\n" + filter_group)


def _sdf(model: str, body: str) -> str:
    return (
        '<?xml version="1.0"?>\n'
        "<!-- Written by drake_mmimit.model_writer: do not edit by hand. -->\n"
        '<sdf version="1.9" xmlns:drake="http://drake.mit.edu">\n'
        f'<model name="{escape(model)}">\n{body}\n</model>\n</sdf>\n'
    )


# ---------------------------------------------------------------------------- the keyboard
def _white_key_boxes(key: dict) -> list[tuple[np.ndarray, tuple]]:
    """The front block at full width and the tail narrowed where black keys sit."""
    clear = 0.0008
    y_lo = key["y"] - key["width"] / 2
    y_hi = key["y"] + key["width"] / 2
    blacks_y = [(left + 1) * K.WHITE_KEY_PITCH for _, left in BLACK_NOTES]
    tail_lo, tail_hi = y_lo, y_hi
    for yb in blacks_y:
        if abs(yb - y_lo) < K.WHITE_KEY_PITCH / 2:
            tail_lo = yb + K.BLACK_KEY_WIDTH / 2 + clear
        if abs(yb - y_hi) < K.WHITE_KEY_PITCH / 2:
            tail_hi = yb - K.BLACK_KEY_WIDTH / 2 - clear
    h = K.WHITE_KEY_HEIGHT
    front_len = K.WHITE_KEY_LENGTH - K.BLACK_KEY_LENGTH
    front = (np.array([-front_len / 2, key["y"], -h / 2]), (front_len, key["width"], h))
    tail_len = K.BLACK_KEY_LENGTH
    tail = (
        np.array([-front_len - tail_len / 2, 0.5 * (tail_lo + tail_hi), -h / 2]),
        (tail_len, tail_hi - tail_lo, h),
    )
    return [front, tail]


def piano_keyboard_sdf() -> str:
    """SDFormat of one octave, C4 to C5: 8 white and 5 black keys on a fixed keybed.

    Each key is a prismatic joint along -z of the keybed with its hard stop at the full
    dip (lower limit -KEY_DIP, upper 0) and a spring preloaded against the upper stop to
    the down-weight plus the key's own weight; light damping.
    """
    g = 9.81
    octave = len(WHITE_NOTES) * K.WHITE_KEY_PITCH
    parts = []
    bed = _Link("keybed", np.eye(4))
    bed.set_inertial(3.0, translation([-0.09, octave / 2, -0.05]), np.diag([0.01, 0.01, 0.01]))
    bed.add(
        "bed",
        translation([-0.09, octave / 2, -K.WHITE_KEY_HEIGHT - 0.016]),
        box([0.20, octave + 0.04, 0.02]),
        KEYBED_COLOR,
    )
    bed.add(
        "back_rail",
        translation([-K.WHITE_KEY_LENGTH - 0.015, octave / 2, -0.004]),
        box([0.03, octave + 0.04, 0.05]),
        KEYBED_COLOR,
    )
    for side, y in (("low_cheek", -0.01), ("high_cheek", octave + 0.01)):
        bed.add(side, translation([-0.09, y, -0.01]), box([0.20, 0.02, 0.034]), KEYBED_COLOR)
    parts.append(bed.text())
    joints = []
    members = ["keybed"]
    for key in key_layout():
        link = _Link(key["name"], np.eye(4))
        if key["black"]:
            h = K.WHITE_KEY_HEIGHT
            centre = np.array([key["x"], key["y"], K.BLACK_KEY_RISE - h / 2])
            link.add("key", translation(centre), box([key["length"], key["width"], h]), BLACK_KEY_COLOR)
            mass = K.BLACK_KEY_MASS
            link.set_inertial(mass, translation(centre), np.diag([1e-5, 1e-5, 1e-5]))
        else:
            for k, (c, size) in enumerate(_white_key_boxes(key)):
                link.add(("front", "tail")[k], translation(c), box(size), WHITE_KEY_COLOR)
            mass = K.WHITE_KEY_MASS
            link.set_inertial(
                mass, translation([key["x"], key["y"], -K.WHITE_KEY_HEIGHT / 2]), np.diag([2e-5, 2e-5, 2e-5])
            )
        parts.append(link.text())
        preload = K.KEY_DOWN_WEIGHT + mass * g
        reference = preload / K.KEY_SPRING_STIFFNESS  # spring rest position above the stop
        joints.append(
            f'<joint name="{key["name"]}_joint" type="prismatic"><parent>keybed</parent><child>{key["name"]}</child>'
            f"<axis><xyz>0 0 1</xyz><limit><lower>{-K.KEY_DIP:.6g}</lower><upper>0</upper><effort>0</effort></limit>"
            f"<dynamics><damping>{K.KEY_DAMPING:.6g}</damping><spring_reference>{reference:.9g}</spring_reference>"
            f"<spring_stiffness>{K.KEY_SPRING_STIFFNESS:.6g}</spring_stiffness></dynamics></axis></joint>"
        )
        members.append(key["name"])
    group = "".join(f"<drake:member>{m}</drake:member>" for m in members)
    filter_group = (
        f'<drake:collision_filter_group name="keyboard_self">{group}'
        "<drake:ignored_collision_filter_group>keyboard_self</drake:ignored_collision_filter_group>"
        "</drake:collision_filter_group>"
    )
    return _sdf("piano_keyboard", "\n".join(parts) + "\n" + "\n".join(joints) + "\n" + filter_group)


PACKAGE_XML = """<?xml version="1.0"?>
<package format="2">
  <name>drake_mmimit</name>
  <version>0.1.0</version>
  <description>Models of drake_mmimit: the iCub left arm and a piano keyboard.</description>
  <maintainer email="drake-mmimit@example.org">drake_mmimit developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
"""


def generated_files() -> dict[str, str]:
    return {
        "icub_left_arm.sdf": icub_left_arm_sdf(),
        "icub_left_hand_taxels.csv": taxel_table_csv(),
        "piano_keyboard.sdf": piano_keyboard_sdf(),
        "package.xml": PACKAGE_XML,
    }


def main(out_dir: Path = MODEL_DIR) -> None:
    import cv2

    for name, text in generated_files().items():
        write_text_atomic(Path(out_dir) / name, text)
        print(f"wrote {Path(out_dir) / name}")
    ok, png = cv2.imencode(".png", hand_skin_texture()[:, :, ::-1])
    write_bytes_atomic(Path(out_dir) / HAND_TEXTURE, png.tobytes())
    print(f"wrote {Path(out_dir) / HAND_TEXTURE}")


if __name__ == "__main__":
    main()
