"""The fingertip marker's pure core (issue #14, item 4): found by colour, carried with the
hand while hidden, not valid before it was ever seen."""

import numpy as np
import pytest

from drake_mmimit.errors import ConfigError
from drake_mmimit.perception.marker import MarkerConfig, MarkerState, find_marker, step_marker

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


def test_a_hidden_marker_is_carried_with_the_hand_at_its_last_seen_offset():
    config = MarkerConfig()
    state = MarkerState(point=np.array([80.0, 60.0]))
    state = step_marker(state, _frame(None), np.array([60.0, 75.0]), True, config)
    assert not state.valid  # never seen: not valid, whatever the hand does
    state = step_marker(state, _frame((70.0, 65.0)), np.array([60.0, 75.0]), True, config)
    assert state.valid and state.seen and state.offset == pytest.approx([10.0, -10.0], abs=0.01)
    state = step_marker(state, _frame(None), np.array([64.0, 77.0]), True, config)  # hidden; the hand moved
    assert state.valid and not state.seen and state.point == pytest.approx([74.0, 67.0], abs=0.01)
    held = step_marker(state, _frame(None), np.array([0.0, 0.0]), False, config)  # hand lost too: held
    assert held.point == pytest.approx(state.point) and held.frames_seen == 1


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
