"""The fingertip marker's pure core (issue #14, item 4): found by colour, carried with the
hand while hidden, not valid before it was ever seen."""

import numpy as np
import pytest

from drake_mmimit.errors import ConfigError
from drake_mmimit.perception.marker import (
    MarkerConfig,
    MarkerState,
    carried_point,
    find_marker,
    step_marker,
    window_depth,
)

SKY = (200, 228, 250)  # the scene's light-blue background: blue, but far less saturated
BLUE = (13, 64, 255)  # the marker's RGBA (0.05, 0.25, 1.0) in 8 bits


def _frame(marker_at=None, radius=3):
    frame = np.zeros((120, 160, 4), np.uint8)
    frame[:, :, :3] = SKY
    frame[60:90, 40:80, :3] = (222, 184, 150)  # a skin-coloured hand
    if marker_at is not None:
        yy, xx = np.mgrid[:120, :160]
        frame[(xx - marker_at[0]) ** 2 + (yy - marker_at[1]) ** 2 <= radius**2, :3] = BLUE
    return frame


def test_dut_finds_the_markers_centroid_and_nothing_in_a_frame_without_it():
    dut = MarkerConfig()
    point, count = find_marker(_frame((70.0, 65.0)), dut)
    assert point == pytest.approx([70.0, 65.0], abs=0.01) and count >= 25
    assert find_marker(_frame(None), dut)[0] is None  # the sky and the skin are not the marker


def test_a_hidden_marker_is_carried_with_the_hand_of_its_own_frame_at_the_offset_of_one_frame():
    """The tracker beside the hand's reads the hand centre of the frame before: the offset
    pairs the point kept from frame k with the hand centre of frame k (read at k + 1), and a
    hidden marker is placed with the hand centre of its own frame (#21)."""
    config = MarkerConfig()
    state = MarkerState(point=np.array([80.0, 60.0]))
    state = step_marker(state, _frame(None), np.array([60.0, 75.0]), True, config)
    assert not state.valid  # never seen: not valid, whatever the hand does
    assert carried_point(state, np.array([1.0, 2.0])) == pytest.approx([80.0, 60.0])  # held, no offset yet
    # Frame 1 sees the marker at (70, 65); the hand centre of frame 0 was (60, 75).
    state = step_marker(state, _frame((70.0, 65.0)), np.array([60.0, 75.0]), True, config)
    assert state.valid and state.seen and state.offset is None
    # Frame 2 hides it; the hand centre of frame 1, read now, is (62, 76): offset (8, -11).
    state = step_marker(state, _frame(None), np.array([62.0, 76.0]), True, config)
    assert state.valid and not state.seen and state.offset == pytest.approx([8.0, -11.0], abs=0.01)
    # Asked after frame 2, with the hand centre of frame 2 (64, 77): carried there.
    assert carried_point(state, np.array([64.0, 77.0])) == pytest.approx([72.0, 66.0], abs=0.01)
    held = step_marker(state, _frame(None), np.array([0.0, 0.0]), False, config)  # hand lost: offset kept
    assert held.offset == pytest.approx(state.offset) and held.frames_seen == 1


def test_the_markers_depth_is_the_median_at_its_pixels_and_carried_with_the_depth_around_it():
    config = MarkerConfig()
    depth = np.full((120, 160), 0.45, np.float32)  # the keyboard behind
    yy, xx = np.mgrid[:120, :160]
    depth[(xx - 70) ** 2 + (yy - 65) ** 2 <= 9] = 0.40  # the bead, 5 cm nearer
    depth[62, 70] = np.inf  # one pixel without a depth
    state = MarkerState(point=np.array([80.0, 60.0]))
    state = step_marker(state, _frame((70.0, 65.0)), np.array([60.0, 75.0]), True, config, depth[:, :, None])
    assert state.depth == pytest.approx(0.40)
    seen_around = window_depth(depth, np.array([70.0, 65.0]))
    assert state.depth_offset == pytest.approx(0.40 - seen_around)
    # Hidden: the hand (and what hides the bead) 1 cm further away; carried with it.
    state = step_marker(state, _frame(None), np.array([60.0, 75.0]), True, config, depth[:, :, None] + 0.01)
    assert not state.seen and state.depth == pytest.approx(0.41, abs=1e-6)
    assert np.isnan(step_marker(MarkerState(point=np.zeros(2)), _frame((70.0, 65.0)), np.zeros(2), True, config).depth)


@pytest.mark.parametrize(
    "change, field",
    [
        ({"hsv_low": [100, 150]}, "hsv_low"),
        ({"hsv_high": [300, 255, 255]}, "hsv_high"),
        ({"min_pixels": 0}, "min_pixels"),
    ],
)
def test_a_bad_marker_config_is_refused_naming_the_field(change, field):
    with pytest.raises(ConfigError, match=field):
        MarkerConfig(**change).validate()
