"""The playing fingertip's place in the image, from its colour marker (issue "Play the
piece"): a sense beside the paper's hand centre (section II-A), because the fingertip, not
the hand's centre, decides which key sounds. Pure numpy and OpenCV, no pydrake.

Each frame, the marker's pixels (an HSV range) give its centroid, and the eye's depth image
at those pixels its depth (the median: a robust statistic over the bead's few pixels; issue
"The learned press"). When the marker is hidden (a turned wrist, the fingertip pressed into a
key behind the other fingers) its place is carried with the hand's tracked centre at the last
offset it was seen at, and its depth with the depth around the carried point at the last
difference seen; it is said to be carried. Before it has ever been seen it is not valid.

The offset pairs a marker and a hand centre of the same frame: a tracker ticking beside the
hand's tracker reads the hand centre of the frame before, so :func:`step_marker` takes the
offset at the next tick (from the point it kept and the hand centre then published, both of
one frame) and :func:`carried_point` places a hidden marker with the hand centre of its own
frame when it is asked (at 5 Hz a hand centre one frame old is 0.2 s old).
"""

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from drake_mmimit.errors import ConfigError


@dataclass
class MarkerConfig:
    """The marker's colour range in OpenCV's HSV (H 0-179, S and V 0-255) and the fewest
    pixels that count as seeing it. Defaults: the saturated blue bead of
    :data:`drake_mmimit.layout.MARKER_RGBA` (hue about 113), which nothing else in the scene
    has (the sky-blue background is far less saturated)."""

    hsv_low: list[int] = field(default_factory=lambda: [100, 150, 60])
    hsv_high: list[int] = field(default_factory=lambda: [130, 255, 255])
    min_pixels: int = 3

    def validate(self, prefix: str = "") -> None:
        for name in ("hsv_low", "hsv_high"):
            v = getattr(self, name)
            if len(v) != 3 or not all(0 <= c <= top for c, top in zip(v, (179, 255, 255), strict=True)):
                raise ConfigError(f"{prefix}{name}: expected 3 values (H 0-179, S 0-255, V 0-255), got {v!r}")
        if not all(lo <= hi for lo, hi in zip(self.hsv_low, self.hsv_high, strict=True)):
            raise ConfigError(f"{prefix}hsv_low: expected <= hsv_high element by element, got {self.hsv_low!r}")
        if int(self.min_pixels) != self.min_pixels or self.min_pixels < 1:
            raise ConfigError(f"{prefix}min_pixels: expected a whole number >= 1, got {self.min_pixels!r}")


@dataclass(frozen=True)
class MarkerState:
    """The fingertip: its last seen point (px), whether it is known (``valid``), seen in the
    last frame (``seen``; else carried), how many frames have seen it, its offset from the
    hand's centre (px) in the last frame where both were measured, and its depth (m, the
    eye's optical axis; nan without a depth image) with the difference between it and the
    depth around it when last seen (m)."""

    point: np.ndarray
    valid: bool = False
    seen: bool = False
    frames_seen: int = 0
    offset: np.ndarray | None = None
    depth: float = math.nan
    depth_offset: float = 0.0


def marker_mask(rgb: np.ndarray, config: MarkerConfig) -> np.ndarray:
    """The marker's pixels in an RGB(A) frame (a 0/255 mask)."""
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2HSV)
    return cv2.inRange(hsv, np.array(config.hsv_low, np.uint8), np.array(config.hsv_high, np.uint8))


def find_marker(rgb: np.ndarray, config: MarkerConfig) -> tuple[np.ndarray | None, int]:
    """The centroid (px, (x, y)) of the marker's pixels in an RGB(A) frame and their count;
    None when fewer than ``min_pixels`` are found."""
    point, count, _ = _find(rgb, config)
    return point, count


def _find(rgb: np.ndarray, config: MarkerConfig) -> tuple[np.ndarray | None, int, np.ndarray]:
    mask = marker_mask(rgb, config)
    moments = cv2.moments(mask, binaryImage=True)
    count = int(moments["m00"])
    if count < config.min_pixels:
        return None, count, mask
    return np.array([moments["m10"] / moments["m00"], moments["m01"] / moments["m00"]]), count, mask


#: half the side of the window around a point whose depths stand for it when the marker is
#: hidden (px): 9 x 9 pixels, about 14 mm at the keyboard (the fingertip and what covers it)
DEPTH_WINDOW_PX = 4


def _median_depth(depth: np.ndarray) -> float:
    finite = depth[np.isfinite(depth)]
    return float(np.median(finite)) if finite.size else math.nan


def window_depth(depth: np.ndarray, point: np.ndarray, half: int = DEPTH_WINDOW_PX) -> float:
    """The median of the finite depths in the (2 half + 1)^2 window around ``point`` (px;
    nan when there are none)."""
    h, w = depth.shape[:2]
    x, y = int(round(float(point[0]))), int(round(float(point[1])))
    window = depth[max(y - half, 0) : min(y + half + 1, h), max(x - half, 0) : min(x + half + 1, w)]
    return _median_depth(window)


def step_marker(
    state: MarkerState,
    frame: np.ndarray | None,
    hand_px: np.ndarray,
    hand_valid: bool,
    config: MarkerConfig,
    depth: np.ndarray | None = None,
) -> MarkerState:
    """The next state from one frame (and its depth image, (H, W) or (H, W, 1) m, optional),
    given the hand's tracked centre (px) of the frame before, as a tracker beside the hand's
    reads it: that is the frame the kept point was seen in, so the offset is taken from them."""
    offset = state.offset
    if state.seen and hand_valid:
        offset = state.point - np.asarray(hand_px, float)
    depth = None if depth is None else depth.reshape(depth.shape[0], depth.shape[1])
    point, _, mask = (None, 0, None) if frame is None else _find(frame, config)
    if point is not None:
        d, d_offset = math.nan, state.depth_offset
        if depth is not None and depth.shape == mask.shape:
            d = _median_depth(depth[mask > 0])
            around = window_depth(depth, point)
            d_offset = d - around if math.isfinite(d) and math.isfinite(around) else d_offset
        return MarkerState(point, True, True, state.frames_seen + 1, offset, d, d_offset)
    d = state.depth
    if offset is not None and depth is not None:
        # The depth around where the marker is carried to (the hand's centre of the frame
        # before, which is all this tick has), at the difference last seen.
        around = window_depth(depth, np.asarray(hand_px, float) + offset)
        d = around + state.depth_offset if math.isfinite(around) else d
    return MarkerState(state.point, state.valid, False, state.frames_seen, offset, d, state.depth_offset)


def carried_point(state: MarkerState, hand_px: np.ndarray) -> np.ndarray:
    """Where the marker is (px): its point when the last frame saw it, else carried with the
    hand's centre of that frame (``hand_px``) at the offset last measured (held before any)."""
    if state.seen or state.offset is None:
        return state.point
    return np.asarray(hand_px, float) + state.offset
