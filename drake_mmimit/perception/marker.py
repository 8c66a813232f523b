"""The playing fingertip's place in the image, from its colour marker (issue "Play the
piece"): a sense beside the paper's hand centre (section II-A), because the fingertip, not
the hand's centre, decides which key sounds. Pure numpy and OpenCV, no pydrake.

Each frame, the marker's pixels (an HSV range) give its centroid. When the marker is hidden
(a turned wrist, the fingertip pressed into a key behind the other fingers) its place is
carried with the hand's tracked centre at the last offset it was seen at, and said to be
carried; before it has ever been seen it is not valid.
"""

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
    """The fingertip in pixels, whether it is known (``valid``), seen in the last frame
    (``seen``; else carried), how many frames have seen it, and its last seen offset from
    the hand's centre (px)."""

    point: np.ndarray
    valid: bool = False
    seen: bool = False
    frames_seen: int = 0
    offset: np.ndarray | None = None


def find_marker(rgb: np.ndarray, config: MarkerConfig) -> tuple[np.ndarray | None, int]:
    """The centroid (px, (x, y)) of the marker's pixels in an RGB(A) frame and their count;
    None when fewer than ``min_pixels`` are found."""
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2HSV)
    mask = cv2.inRange(hsv, np.array(config.hsv_low, np.uint8), np.array(config.hsv_high, np.uint8))
    moments = cv2.moments(mask, binaryImage=True)
    count = int(moments["m00"])
    if count < config.min_pixels:
        return None, count
    return np.array([moments["m10"] / moments["m00"], moments["m01"] / moments["m00"]]), count


def step_marker(
    state: MarkerState, frame: np.ndarray | None, hand_px: np.ndarray, hand_valid: bool, config: MarkerConfig
) -> MarkerState:
    """The next state from one frame and the hand's tracked centre (px) at it."""
    point = None if frame is None else find_marker(frame, config)[0]
    if point is not None:
        offset = point - hand_px if hand_valid else state.offset
        return MarkerState(point, True, True, state.frames_seen + 1, offset)
    if state.offset is not None and hand_valid:
        return MarkerState(np.asarray(hand_px, float) + state.offset, True, False, state.frames_seen, state.offset)
    return MarkerState(state.point, state.valid, False, state.frames_seen, state.offset)
