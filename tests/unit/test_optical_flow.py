"""The pure optical-flow core on synthetic images (issue #3, items 1 and 4)."""

import cv2
import numpy as np
import pytest

from drake_mmimit.errors import InputFileError
from drake_mmimit.perception.optical_flow import FlowTracker, FlowTrackerConfig, FlowTrackerState, track_video

W, H = 320, 240
SKIN = np.array([237, 199, 158], float)  # the model's hand colour, 0-255
SKY = np.array([204, 229, 255], float)


def _texture(seed=0, size=61):
    rng = np.random.default_rng(seed)
    cells = cv2.resize(rng.random((8, 8)), (size, size), interpolation=cv2.INTER_CUBIC)
    cells = (cells - cells.min()) / np.ptp(cells)
    return 0.62 + 0.38 * cells


def blob_frame(cx, cy, seed=0, radius=30):
    """A skin-coloured textured disk centred at (cx, cy) px on a sky background (RGB uint8)."""
    tex = _texture(seed, 2 * radius + 1)
    # Place by an affine warp so that sub-pixel centres are honoured.
    rgb_tex = (tex[..., None] * SKIN).astype(np.float32)
    mask = np.zeros((2 * radius + 1, 2 * radius + 1), np.float32)
    cv2.circle(mask, (radius, radius), radius, 1.0, -1)
    M = np.float32([[1, 0, cx - radius], [0, 1, cy - radius]])
    warped = cv2.warpAffine(rgb_tex, M, (W, H), flags=cv2.INTER_LINEAR)
    alpha = cv2.warpAffine(mask, M, (W, H), flags=cv2.INTER_LINEAR)[..., None]
    frame = alpha * warped + (1 - alpha) * SKY
    return np.clip(frame, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("dx, dy", [(3.0, -2.0), (-5.5, 4.25), (0.4, 0.7)])
def test_core_reports_a_textured_blobs_displacement_within_half_a_pixel(dx, dy):
    dut = FlowTracker(W, H)
    state, first = dut.step(FlowTrackerState(), blob_frame(150.0, 110.0))
    assert first.valid and first.num_features >= 6
    state, second = dut.step(state, blob_frame(150.0 + dx, 110.0 + dy))
    assert second.valid
    np.testing.assert_allclose(second.centre_px - first.centre_px, [dx, dy], atol=0.5)


def test_core_rejects_features_that_do_not_move_with_the_hand():
    dut = FlowTracker(W, H, FlowTrackerConfig(max_features=40))
    f0 = blob_frame(150.0, 110.0)
    state, first = dut.step(FlowTrackerState(), f0)
    # Plant three bogus features on a static skin-coloured patch far from the blob.
    patch = f0.copy()
    patch[20:40, 20:40] = (_texture(3, 20)[..., None] * SKIN).astype(np.uint8)
    state = FlowTrackerState(
        cv2.cvtColor(patch, cv2.COLOR_RGB2GRAY),
        np.vstack([state.points, [[25, 25], [30, 32], [35, 27]]]).astype(np.float32),
        first.centre_px,
        True,
    )
    f1 = blob_frame(156.0, 110.0)
    f1[20:40, 20:40] = patch[20:40, 20:40]
    _, second = dut.step(state, f1)
    assert np.all(second.points[:, 0] > 100)  # the static ones were dropped
    np.testing.assert_allclose(second.centre_px - first.centre_px, [6.0, 0.0], atol=0.5)


def test_frame_without_features_is_not_valid_and_holds_the_last_centre():
    dut = FlowTracker(W, H)
    state, first = dut.step(FlowTrackerState(), blob_frame(150.0, 110.0))
    empty = np.full((H, W, 3), SKY, np.uint8)
    state, result = dut.step(state, empty)
    assert not result.valid and result.num_features == 0
    np.testing.assert_array_equal(result.centre_px, first.centre_px)


@pytest.mark.parametrize(
    "frame", [np.zeros((100, 100, 3), np.uint8), np.zeros((H, W, 3), np.float32), np.zeros((H, W), np.uint8)]
)
def test_wrong_image_is_not_valid_and_the_loop_keeps_running(frame):
    dut = FlowTracker(W, H)
    state, first = dut.step(FlowTrackerState(), blob_frame(150.0, 110.0))
    assert dut.check_frame(frame) is not None
    state, result = dut.step(state, frame)
    assert not result.valid
    np.testing.assert_array_equal(result.centre_px, first.centre_px)
    _, again = dut.step(state, blob_frame(151.0, 110.0))
    assert again.valid


def test_bad_tracker_configuration_names_the_field():
    with pytest.raises(ValueError, match="min_features"):
        FlowTracker(W, H, FlowTrackerConfig(max_features=5, min_features=6))
    with pytest.raises(ValueError, match="width/height"):
        FlowTracker(0, H)


def test_track_video_returns_a_moving_blobs_trajectory_within_a_pixel(tmp_path):
    path = tmp_path / "blob.avi"
    t = np.arange(40)
    truth = np.column_stack([120 + 2.0 * t, 100 + 15 * np.sin(t / 6.0)])
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 15, (W, H))
    assert writer.isOpened()
    for x, y in truth:
        writer.write(cv2.cvtColor(blob_frame(x, y), cv2.COLOR_RGB2BGR))
    writer.release()
    result = track_video(path)
    assert result["valid"].all()
    # The trajectory, relative to where the tracker first put the hand (the method lives on
    # displacements; where features fall on the blob fixes a constant offset).
    tracked = result["centre_px"] - result["centre_px"][0]
    np.testing.assert_allclose(tracked, truth - truth[0], atol=1.0)
    np.testing.assert_allclose(result["centre_px"][0], truth[0], atol=6.0)
    np.testing.assert_allclose(result["hand_position"], result["centre_px"] / [W, H])


def test_track_video_on_arrays_matches_the_file_free_path():
    frames = np.stack([blob_frame(150 + k, 110) for k in range(5)])
    result = track_video(frames)
    np.testing.assert_allclose(np.diff(result["centre_px"][:, 0]), 1.0, atol=0.3)


def test_track_video_on_a_file_that_does_not_open_says_so(tmp_path):
    bad = tmp_path / "not_a_video.avi"
    bad.write_bytes(b"this is not a video")
    with pytest.raises(ValueError, match="could not be opened"):
        track_video(bad)
    with pytest.raises(InputFileError, match="does not exist"):
        track_video(tmp_path / "missing.avi")


def plain_frame(cx, cy, half=(26, 18)):
    """A plain skin-coloured rectangle (no texture at all) centred at (cx, cy) on sky."""
    frame = np.tile(SKY.astype(np.uint8), (H, W, 1))
    x0, y0 = int(round(cx - half[0])), int(round(cy - half[1]))
    frame[y0 : y0 + 2 * half[1], x0 : x0 + 2 * half[0]] = SKIN.astype(np.uint8)
    return frame


def test_the_untextured_preset_tracks_a_plain_coloured_hand_the_defaults_cannot():
    frames = [plain_frame(120 + 3 * k, 100 + 2 * k) for k in range(10)]
    default = track_video(frames)
    assert default["num_features"].max() < FlowTrackerConfig().min_features  # nothing to track inside
    dut = track_video(frames, FlowTrackerConfig.for_untextured([8, 55, 100], [24, 120, 255]))
    assert dut["valid"].all()
    moved = dut["centre_px"][-1] - dut["centre_px"][0]
    np.testing.assert_allclose(moved, [27.0, 18.0], atol=1.0)
    np.testing.assert_allclose(dut["centre_px"][0], [120.0, 100.0], atol=3.0)
