"""Where things are on the iCub hand and the piano keyboard: the facts the runtime reads.

Pure numpy, no pydrake, derived from :mod:`drake_mmimit.icub_constants`: the fingers'
centre lines in the piano posture, the taxel layout, the hand's centre, and the
keyboard's key layout and note names. :mod:`drake_mmimit.model_writer` writes the model
files from these; the station, the scripted motions and the tests read them here.
"""

from __future__ import annotations

import numpy as np

from drake_mmimit import icub_constants as K

#: The finger that plays (our posture: the others are held higher, see finger_segments), and the
#: name model_writer gives its fingertip's collision geometry.
PLAYING_FINGER = "middle"
PLAYING_TIP_GEOMETRY = f"{PLAYING_FINGER}_tip_collision"


def finger_segments(finger: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """Centre-line segments (hand frame) of one rigid finger in the piano posture.

    Our choice of posture: the middle finger plays (phalanges 0, 20 and 40 degrees below
    the palm plane, its pad near (0.071, -0.006, -0.034), about the fingertip point the
    scene layout was derived with, icub-facts.md); the index, ring and little fingers and
    the thumb are held nearly straight, at least 2 cm higher at the home pose (a test
    checks it), so that a press with the middle finger sounds one key only.
    """
    lengths = np.array(K.FINGER_PHALANGES_MM[finger]) / 1000.0
    if finger == "thumb":
        root = np.array([-0.030, -0.030, 0.004])
        dirs = [np.array([0.60, -0.50, -0.12]), np.array([0.90, -0.10, -0.12]), np.array([0.95, 0.10, -0.10])]
    else:
        y = {"index": -0.01725, "middle": -0.00575, "ring": 0.00575, "little": 0.01725}[finger]
        root = np.array([0.0, y, 0.007])
        bend = (0.0, 20.0, 40.0) if finger == "middle" else (0.0, 5.0, 10.0)
        dirs = [np.array([np.cos(a), 0.0, -np.sin(a)]) for a in np.deg2rad(bend)]
    segments = []
    p = root
    for length, d in zip(lengths, dirs, strict=True):
        d = d / np.linalg.norm(d)
        q = p + length * d
        segments.append((p, q))
        p = q
    return segments


#: The visual marker on the playing fingertip (issue "Play the piece"): a saturated blue bead on
#: the fingertip's back, half out of the finger, which the eye can find by colour on both the
#: robot's and the teacher's hand (the skin, the keys, the arm and the background are not
#: blue). Our choice: 6 mm radius, 2 mm short of the tip's end, on the fingertip's back and the
#: index finger's side: the side the eye sees past the other fingers (on the tip's back alone
#: the eye saw 4 of its pixels at the home pose, here about 20).
MARKER_RADIUS = 0.006
MARKER_RGBA = (0.05, 0.25, 1.0, 1.0)


def fingertip_marker_point() -> np.ndarray:
    """The marker's centre on the playing fingertip (hand frame, m): on the tip phalanx's
    surface, 2 mm short of its end, between its back (away from the pad) and the index
    finger's side (-y)."""
    p0, p1 = finger_segments(PLAYING_FINGER)[-1]
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    back = np.array([-d[2], 0.0, d[0]])  # d turned 90 deg up in the finger's (x, z) plane
    side = np.array([0.0, -1.0, 0.0])
    return p1 - 0.002 * d + K.FINGER_RADIUS * (np.sqrt(0.5) * back + np.sqrt(0.5) * side)


def hand_centre() -> np.ndarray:
    """The centre of the hand (palm and fingers) in the hand frame: the area-weighted
    centroid of the palm's skin patch and the five fingers' centre lines."""
    sx, sy, _ = K.PALM_SIZE
    xs = np.linspace(-sx + 0.002, 0.002, 9)
    ys = np.linspace(-sy / 2, sy / 2, 9)
    palm = np.array([[x, y, K.PALM_SIZE[2] / 2] for x in xs for y in ys])
    palm_w = np.full(len(palm), sx * sy / len(palm))
    pts, w = [palm], [palm_w]
    for finger in K.FINGER_NAMES:
        for p0, p1 in finger_segments(finger):
            n = max(2, int(np.linalg.norm(p1 - p0) / 0.002))
            s = (np.arange(n) + 0.5) / n
            pts.append(p0 + s[:, None] * (p1 - p0))
            w.append(np.full(n, 2 * K.FINGER_RADIUS * np.linalg.norm(p1 - p0) / n))
    pts, w = np.concatenate(pts), np.concatenate(w)
    return (pts * w[:, None]).sum(axis=0) / w.sum()


def fingertip_taxels(finger: str) -> tuple[np.ndarray, np.ndarray]:
    """12 taxel centres and normals (hand frame) on one fingertip's pad.

    Layout, our choice after iCubSkinGui's fingertip: a 4 (along the finger) x 3 (around it)
    grid at a 3.5 mm pitch on the distal capsule's surface, centred on the pad, the point
    of the fingertip that is lowest when the palm faces down (where a key is pressed).
    """
    p0, p1 = finger_segments(finger)[-1]
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    down = np.array([0.0, 0.0, -1.0])
    n = down - down.dot(u) * u  # palmar normal, perpendicular to the finger's axis
    n /= np.linalg.norm(n)
    lateral = np.cross(u, n)
    r = K.FINGER_RADIUS
    # Elevation of the pad from the palmar normal towards the tip (on the end cap if > 0).
    elevation = np.arctan2(down.dot(u), down.dot(n))
    pitch = TAXEL_PITCH
    pts, nrm = [], []
    for along in (np.arange(4) - 1.5) * pitch:
        s = r * max(elevation, 0.0) + along  # arc length from the cap's rim, + towards the tip
        for around in (np.arange(3) - 1.0) * pitch:
            phi = around / r
            radial = np.cos(phi) * n + np.sin(phi) * lateral
            if s >= 0:  # on the hemispherical end cap
                e = min(s / r, np.pi / 2 - 0.05)
                normal = np.sin(e) * u + np.cos(e) * radial
                pts.append(p1 + r * normal)
            else:  # on the cylinder, behind the cap
                normal = radial
                pts.append(p1 + s * u + r * normal)
            nrm.append(normal)
    return np.array(pts), np.array(nrm)


def palm_taxels() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """48 palm taxels on a 6 x 8 grid over the palm's skin patch; 4 are thermal pads."""
    xs = np.linspace(*K.PALM_TAXEL_X, 6)
    ys = np.linspace(*K.PALM_TAXEL_Y, 8)
    pts = np.array([[x, y, 0.0] for x in xs for y in ys])
    nrm = np.tile([0.0, 0.0, -1.0], (len(pts), 1))
    thermal = np.zeros(len(pts), dtype=bool)
    thermal[[9, 14, 33, 38]] = True  # our choice of where the 4 thermal pads sit
    return pts, nrm, thermal


TAXEL_PITCH = 0.0035  # m, our choice: 12 taxels over a fingertip pad of about 1 cm x 1.4 cm
TAXEL_RADIUS_FINGERTIP = 0.0055  # m, our choice: the pad's soft cover spreads a press over neighbours
TAXEL_RADIUS_PALM = 0.004


WHITE_NOTES = ("C4", "D4", "E4", "F4", "G4", "A4", "B4", "C5")
# Black keys sit between white keys (index of the white key on their left).
BLACK_NOTES = (("C#4", 0), ("D#4", 1), ("F#4", 3), ("G#4", 4), ("A#4", 5))
NOTE_NAMES = ("C4", "C#4", "D4", "D#4", "E4", "F4", "F#4", "G4", "G#4", "A4", "A#4", "B4", "C5")


def key_layout() -> list[dict]:
    """Every key in pitch order, in the keyboard frame.

    Keyboard frame (our choice): origin at the front edge of the C4 key's left side, on the
    white key tops; x towards the player (the keys' fronts at x = 0, backs at x = -0.152),
    y along increasing pitch, z up. Returns dicts with name, colour, centre of the key top
    (x, y), width, length and the y-extent of the cut-outs for neighbouring black keys.
    """
    keys = []
    for name in NOTE_NAMES:
        if "#" not in name:
            i = WHITE_NOTES.index(name)
            keys.append(
                dict(
                    name=name,
                    black=False,
                    y=(i + 0.5) * K.WHITE_KEY_PITCH,
                    x=-K.WHITE_KEY_LENGTH / 2,
                    width=K.WHITE_KEY_WIDTH,
                    length=K.WHITE_KEY_LENGTH,
                )
            )
        else:
            left = dict(BLACK_NOTES)[name]
            keys.append(
                dict(
                    name=name,
                    black=True,
                    y=(left + 1) * K.WHITE_KEY_PITCH,
                    x=-K.WHITE_KEY_LENGTH + K.BLACK_KEY_LENGTH / 2,
                    width=K.BLACK_KEY_WIDTH,
                    length=K.BLACK_KEY_LENGTH,
                )
            )
    return keys


def key_top_point(note: str, X_WKeyboard: np.ndarray) -> np.ndarray:
    """Where a finger presses ``note``: 3 cm behind a white key's front edge (the part a
    black key does not cover) or a black key's centre, on the key's top (world frame)."""
    keys = {k["name"]: k for k in key_layout()}
    key = keys[note]
    x = key["x"] if key["black"] else -0.03
    top = K.BLACK_KEY_RISE if key["black"] else 0.0
    return (np.asarray(X_WKeyboard) @ np.array([x, key["y"], top, 1.0]))[:3]
