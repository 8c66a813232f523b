"""Hand position in the image by OpenCV optical flow (paper section II-A, "Vision data").

Pure numpy/cv2 core, no pydrake. The paper takes the centre of the hand as the average of
the feature points found by OpenCV's optical flow. Here: Shi-Tomasi features
(``goodFeaturesToTrack``) inside the hand's region, tracked frame to frame by pyramidal
Lucas-Kanade (``calcOpticalFlowPyrLK``) with a forward-backward check; features that do not
move with the hand (flow far from the median flow, or off the hand's region) are dropped,
and the set is re-detected when fewer than ``min_features`` survive.

The hand's region is an HSV colour range (the simulated iCub hand is skin-coloured; a
teacher's hand has its own range), optionally intersected with the pixels that changed
since the last frame (``require_motion``).
"""

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from drake_mmimit.errors import ConfigError, InputFileError


@dataclass
class FlowTrackerConfig:
    """Parameters of :class:`FlowTracker` (pixels unless said otherwise)."""

    max_features: int = 80
    min_features: int = 6
    refill_fraction: float = 0.8  # top the set up with new features below this fraction of max
    quality_level: float = 0.005
    min_distance: float = 2.0
    block_size: int = 3
    lk_window: int = 15
    lk_levels: int = 3
    fb_max_error: float = 1.0  # forward-backward error above which a feature is dropped
    outlier_mad: float = 3.0  # drop features whose flow is this many MADs from the median
    outlier_floor: float = 1.5  # px: flows within this of the median are always kept
    # The centre moves with the mean flow of the features tracked from the last frame and is
    # pulled towards their average by this fraction per frame (1 = the plain average).
    anchor_gain: float = 0.15
    # HSV range of the hand (OpenCV units: H 0-179, S and V 0-255). Default: the skin of the
    # simulated iCub hand (drake_mmimit.model_writer.HAND_COLOR) under the renderer's light.
    hsv_low: list[int] = field(default_factory=lambda: [8, 55, 100])
    hsv_high: list[int] = field(default_factory=lambda: [24, 120, 255])
    use_colour: bool = True
    require_motion: bool = False
    motion_threshold: int = 12
    min_region_pixels: int = 20
    # What features are found and tracked on: "gray" (the image: needs texture on the hand)
    # or "mask" (the blurred colour mask, i.e. the silhouette: for an untextured hand or
    # tool, see FlowTrackerConfig.for_untextured).
    detect_on: str = "gray"

    def validate(self, prefix: str = "") -> None:
        """Raises ConfigError naming the field (``prefix`` + name) of a value out of range."""

        def bad(name: str, expected: str) -> None:
            raise ConfigError(f"{prefix}{name}: expected {expected}, got {getattr(self, name)!r}")

        if self.max_features < 1:
            bad("max_features", ">= 1")
        if not 1 <= self.min_features <= self.max_features:
            bad("min_features", f"in [1, max_features = {self.max_features}]")
        if not 0 < self.refill_fraction <= 1:
            bad("refill_fraction", "in (0, 1]")
        if not 0 < self.quality_level < 1:
            bad("quality_level", "in (0, 1)")
        if self.min_distance < 0:
            bad("min_distance", ">= 0 px")
        if self.block_size < 1:
            bad("block_size", ">= 1 px")
        if self.lk_window < 3:
            bad("lk_window", ">= 3 px")
        if self.lk_levels < 0:
            bad("lk_levels", ">= 0")
        if not self.fb_max_error > 0:
            bad("fb_max_error", "> 0 px")
        if not self.outlier_mad > 0:
            bad("outlier_mad", "> 0")
        if self.outlier_floor < 0:
            bad("outlier_floor", ">= 0 px")
        if not 0 < self.anchor_gain <= 1:
            bad("anchor_gain", "in (0, 1]")
        for name in ("hsv_low", "hsv_high"):
            v = getattr(self, name)
            if len(v) != 3 or not all(0 <= c <= top for c, top in zip(v, (179, 255, 255), strict=False)):
                bad(name, "3 values (H 0-179, S 0-255, V 0-255)")
        if not 0 <= self.motion_threshold <= 255:
            bad("motion_threshold", "in [0, 255]")
        if self.min_region_pixels < 1:
            bad("min_region_pixels", ">= 1")
        if self.detect_on not in ("gray", "mask"):
            bad("detect_on", "'gray' or 'mask'")
        if not self.use_colour and not self.require_motion:
            raise ConfigError(f"{prefix}use_colour/require_motion: expected at least one way to find the hand")

    @staticmethod
    def for_untextured(hsv_low: list[int], hsv_high: list[int]) -> "FlowTrackerConfig":
        """A preset for a plain, single-coloured hand or tool (no texture for corners).

        Features are found and tracked on the blurred colour mask (``detect_on="mask"``):
        the silhouette's corners and curved edges are what moves with the hand, so the
        features' average follows the silhouette. Larger blocks and windows, fewer
        required features.
        """
        return FlowTrackerConfig(
            hsv_low=list(hsv_low),
            hsv_high=list(hsv_high),
            detect_on="mask",
            max_features=40,
            min_features=4,
            quality_level=0.05,
            min_distance=3.0,
            block_size=5,
            lk_window=21,
            fb_max_error=2.0,
            outlier_floor=2.5,
        )


@dataclass
class FlowTrackerState:
    """What the tracker carries from one frame to the next (kept in a Context by HandTracker)."""

    gray: np.ndarray | None = None  # previous frame, uint8 (H, W)
    points: np.ndarray | None = None  # (N, 2) float32 feature positions in the previous frame
    centre: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))  # last valid centre, px
    valid: bool = False
    orientation: float = 0.0  # last valid principal-axis angle of the hand's region, rad


@dataclass
class FlowResult:
    centre_px: np.ndarray  # (2,) x, y in pixels (the last valid one when not valid)
    num_features: int
    valid: bool
    points: np.ndarray  # (N, 2) the features kept this frame
    orientation: float = 0.0  # principal-axis angle of the hand's region, rad in (-pi/2, pi/2]


class FlowTracker:
    """The optical-flow hand tracker over a sequence of frames of one size."""

    def __init__(self, width: int, height: int, config: FlowTrackerConfig | None = None):
        if int(width) <= 0 or int(height) <= 0:
            raise ConfigError(f"width/height: expected positive image size, got {width}x{height}")
        self.width, self.height = int(width), int(height)
        self.config = config or FlowTrackerConfig()
        self.config.validate()
        c = self.config
        self._lk = dict(
            winSize=(c.lk_window, c.lk_window),
            maxLevel=c.lk_levels,
            criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01),
        )
        self._low = np.array(c.hsv_low, dtype=np.uint8)
        self._high = np.array(c.hsv_high, dtype=np.uint8)

    # -- input checking -------------------------------------------------------------------
    def check_frame(self, frame: np.ndarray) -> str | None:
        """None if ``frame`` can be tracked, else why not (one line)."""
        if not isinstance(frame, np.ndarray) or frame.dtype != np.uint8:
            return f"frame: expected a uint8 array, got {getattr(frame, 'dtype', type(frame).__name__)}"
        if frame.ndim != 3 or frame.shape[2] not in (3, 4):
            return f"frame: expected (H, W, 3 or 4) RGB(A), got shape {frame.shape}"
        if frame.shape[:2] != (self.height, self.width):
            return f"frame: expected {self.width}x{self.height}, got {frame.shape[1]}x{frame.shape[0]}"
        return None

    # -- the hand's region ----------------------------------------------------------------
    def region(self, rgb: np.ndarray, gray: np.ndarray, prev_gray: np.ndarray | None) -> np.ndarray:
        """uint8 mask (255 = hand) from colour and/or motion."""
        c = self.config
        mask = None
        if c.use_colour:
            hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
            mask = cv2.inRange(hsv, self._low, self._high)
        if c.require_motion and prev_gray is not None:
            moving = cv2.threshold(cv2.absdiff(gray, prev_gray), c.motion_threshold, 255, cv2.THRESH_BINARY)[1]
            moving = cv2.dilate(moving, np.ones((5, 5), np.uint8))
            mask = moving if mask is None else cv2.bitwise_and(mask, moving)
        if mask is None:
            mask = np.zeros_like(gray)
        return mask

    def _detect(self, gray: np.ndarray, mask: np.ndarray, count: int) -> np.ndarray:
        c = self.config
        if count < 1 or cv2.countNonZero(mask) < c.min_region_pixels:
            return np.zeros((0, 2), np.float32)
        pts = cv2.goodFeaturesToTrack(gray, count, c.quality_level, c.min_distance, mask=mask, blockSize=c.block_size)
        return np.zeros((0, 2), np.float32) if pts is None else pts.reshape(-1, 2).astype(np.float32)

    # -- one frame ------------------------------------------------------------------------
    def step(self, state: FlowTrackerState, frame: np.ndarray) -> tuple[FlowTrackerState, FlowResult]:
        """Tracks ``frame`` given the previous ``state``; returns the new state and result.

        Never raises on a bad frame: the result is then not valid and the last centre held.
        """
        problem = self.check_frame(frame)
        if problem is not None:
            held = FlowResult(state.centre.copy(), 0, False, np.zeros((0, 2), np.float32), state.orientation)
            # Nothing was tracked on this frame: the next good frame starts a new set.
            return FlowTrackerState(None, None, state.centre.copy(), False, state.orientation), held
        rgb = np.ascontiguousarray(frame[:, :, :3])
        gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
        mask = self.region(rgb, gray, state.gray)
        c = self.config
        angle = region_orientation(mask, c.min_region_pixels)
        orientation = state.orientation if angle is None else angle
        if c.detect_on == "mask":
            # Track the silhouette: the blurred mask is the image, its edges the region.
            gray = cv2.GaussianBlur(mask, (7, 7), 0)
            mask = cv2.dilate(mask, np.ones((5, 5), np.uint8))
        points = np.zeros((0, 2), np.float32)
        flow = np.zeros((0, 2), np.float32)
        if state.gray is not None and state.points is not None and len(state.points):
            points, flow = self._track(state.gray, gray, state.points, mask)
        carried = state.valid and len(points) >= c.min_features
        if len(points) < c.min_features:
            # Too few survived: start a new set.
            points = self._detect(gray, mask, c.max_features)
        elif len(points) < c.refill_fraction * c.max_features:
            # Top up with new features on the hand, away from the ones being tracked.
            free = mask.copy()
            for x, y in points:
                cv2.circle(free, (int(round(x)), int(round(y))), int(np.ceil(c.min_distance)), 0, -1)
            fresh = self._detect(gray, free, c.max_features - len(points))
            if len(fresh):
                points = np.vstack([points, fresh])
        valid = len(points) >= c.min_features
        if not valid:
            centre = state.centre.copy()
        elif carried:
            # Moved by the tracked features' mean flow, anchored to the features' average.
            moved = state.centre + flow.mean(axis=0)
            centre = moved + c.anchor_gain * (points.mean(axis=0) - moved)
        else:
            centre = points.mean(axis=0).astype(float)
        if not valid:
            orientation = state.orientation
        new_state = FlowTrackerState(gray, points, centre, valid, orientation)
        return new_state, FlowResult(centre.copy(), int(len(points)), bool(valid), points, orientation)

    def _track(self, prev: np.ndarray, gray: np.ndarray, points: np.ndarray, mask: np.ndarray) -> np.ndarray:
        c = self.config
        p0 = points.reshape(-1, 1, 2).astype(np.float32)
        p1, st, _ = cv2.calcOpticalFlowPyrLK(prev, gray, p0, None, **self._lk)
        empty = (np.zeros((0, 2), np.float32), np.zeros((0, 2), np.float32))
        if p1 is None:
            return empty
        p0r, _, _ = cv2.calcOpticalFlowPyrLK(gray, prev, p1, None, **self._lk)
        fb = np.linalg.norm((p0r - p0).reshape(-1, 2), axis=1)
        good = (st.reshape(-1) == 1) & (fb < c.fb_max_error)
        p0, p1 = p0.reshape(-1, 2)[good], p1.reshape(-1, 2)[good]
        if len(p1) == 0:
            return empty
        # Features that do not move with the hand: far from the median flow.
        flow = p1 - p0
        med = np.median(flow, axis=0)
        dev = np.linalg.norm(flow - med, axis=1)
        mad = np.median(dev)
        keep = dev <= max(c.outlier_floor, c.outlier_mad * 1.4826 * mad)
        # ... or no longer on the hand's region.
        xi = np.clip(np.round(p1[:, 0]).astype(int), 0, self.width - 1)
        yi = np.clip(np.round(p1[:, 1]).astype(int), 0, self.height - 1)
        inside = (p1[:, 0] >= 0) & (p1[:, 0] < self.width) & (p1[:, 1] >= 0) & (p1[:, 1] < self.height)
        near_region = cv2.dilate(mask, np.ones((5, 5), np.uint8))[yi, xi] > 0
        kept = keep & inside & near_region
        return p1[kept].astype(np.float32), flow[kept].astype(np.float32)


def region_orientation(mask: np.ndarray, min_pixels: int = 20) -> float | None:
    """The principal-axis angle (rad, in (-pi/2, pi/2], image x right and y down) of the
    hand's region, from its second moments; None for a region of fewer than ``min_pixels``.
    It says how the hand is turned in the image, which its centre does not."""
    m = cv2.moments(mask, binaryImage=True)
    if m["m00"] < min_pixels:
        return None
    return float(0.5 * np.arctan2(2.0 * m["mu11"], m["mu20"] - m["mu02"]))


def normalise_orientation(angle: float) -> float:
    """A principal-axis angle in (-pi/2, pi/2] -> [0, 1] (the paper's normalised spaces)."""
    return float(angle) / np.pi + 0.5


def normalise(centre_px: np.ndarray, width: int, height: int) -> np.ndarray:
    """Pixel coordinates -> the paper's normalised image coordinates in [0, 1]^2."""
    return np.asarray(centre_px, float) / np.array([width, height], float)


def _frames_from(source: str | Path | np.ndarray | Iterable[np.ndarray]) -> Iterable[np.ndarray]:
    if isinstance(source, (str, Path)):
        path = Path(source)
        if not path.is_file():
            raise InputFileError(f"video: {path} does not exist")
        capture = cv2.VideoCapture(str(path))
        if not capture.isOpened():
            raise InputFileError(f"video: {path} could not be opened by OpenCV (expected a readable video file)")

        def read():
            try:
                while True:
                    ok, bgr = capture.read()
                    if not ok:
                        break
                    yield cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
            finally:
                capture.release()

        return read()
    return iter(source)


def track_video(
    source: str | Path | np.ndarray | Iterable[np.ndarray],
    config: FlowTrackerConfig | None = None,
) -> dict[str, np.ndarray]:
    """Runs the tracker over a video file (cv2.VideoCapture) or an array/iterable of RGB frames.

    Returns ``centre_px`` (T, 2), ``hand_position`` (T, 2, normalised), ``num_features`` (T,),
    ``valid`` (T,) and ``orientation`` (T,: the region's principal axis, normalised to
    [0, 1]). A file that does not open raises a one-line error.
    """
    frames = _frames_from(source)
    tracker = None
    state = FlowTrackerState()
    centres, counts, valids, angles = [], [], [], []
    size = (0, 0)
    for frame in frames:
        if tracker is None:
            if frame.ndim != 3:
                raise InputFileError(f"frames: expected (H, W, 3) RGB frames, got shape {frame.shape}")
            size = (frame.shape[1], frame.shape[0])
            tracker = FlowTracker(*size, config)
        state, result = tracker.step(state, frame)
        centres.append(result.centre_px)
        counts.append(result.num_features)
        valids.append(result.valid)
        angles.append(result.orientation)
    if tracker is None:
        raise InputFileError("video: no frames (expected a readable video file or a non-empty array of frames)")
    centre_px = np.array(centres)
    return {
        "centre_px": centre_px,
        "hand_position": centre_px / np.array(size, float),
        "num_features": np.array(counts),
        "valid": np.array(valids),
        "orientation": np.array([normalise_orientation(a) for a in angles]),
    }
