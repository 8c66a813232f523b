"""Timing like a pianist (issue #23), on synthetic data: the arm's response lag learned from
babbled strokes, the touch reference's rises read ahead, and the lead's bounds."""

import numpy as np
import pytest

from drake_mmimit.errors import ConfigError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.timing import (
    Lookahead,
    aim_where_pressed,
    lateral_lead_s,
    lead_touch_rises,
    press_spans,
    read_ahead,
    response_lag_s,
)


def _babbled(lag: float, n: int = 40, seed: int = 0) -> SensorimotorDataset:
    """Strokes of d/2 = 1 s whose joints answered ``lag`` late: each moved v (1 - lag)."""
    rng = np.random.default_rng(seed)
    A = rng.uniform(-0.17, 0.17, (3, n))
    span = np.array([2.0, 2.0, 2.0])
    touch = np.zeros((1, n))
    touch[0, :5] = 1.0  # these touched a key: held by it, they moved nothing
    moved = A * (1.0 - lag)
    moved[:, :5] = 0.0
    return SensorimotorDataset(
        blocks={"proprioception": moved / span[:, None], "touch": touch},
        A=A,
        joint_names=["a", "b", "c"],
        joint_lower=[-1.0] * 3,
        joint_upper=[1.0] * 3,
        duration=2.0,
    )


@pytest.mark.parametrize("lag", [0.0, 0.03, 0.12])
def test_the_arms_response_lag_is_learned_from_how_far_its_babbled_strokes_moved(lag):
    assert response_lag_s(_babbled(lag)) == pytest.approx(lag, abs=1e-9)


def test_a_dataset_without_proprioception_has_nothing_to_time():
    d = _babbled(0.05)
    d = SensorimotorDataset(
        blocks={"touch": d.blocks["touch"]},
        A=d.A,
        joint_names=d.joint_names,
        joint_lower=d.joint_lower,
        joint_upper=d.joint_upper,
        duration=2.0,
    )
    assert response_lag_s(d) == 0.0


def test_the_touch_references_rises_are_read_ahead_and_its_falls_stay():
    breaks = np.arange(0.0, 4.2, 0.2)  # 21 breaks, 21 values (the last held)
    values = np.zeros((1, 21))
    values[0, 5:8] = 1.0  # a press from 1.0 to 1.6 s
    values[0, 12:16] = 1.0  # another from 2.4 to 3.2 s
    same_breaks, led = lead_touch_rises(breaks, values, 0.45)
    assert same_breaks is breaks
    assert np.flatnonzero(led[0]).tolist() == [3, 4, 5, 6, 7, 10, 11, 12, 13, 14, 15]  # 0.4 s earlier each
    _, up = lead_touch_rises(breaks, values, 0.55)  # to the nearest sample: 0.6 s
    assert np.flatnonzero(up[0]).tolist() == [2, 3, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15]
    # Never merged with the press before: a 0 stays after each fall.
    _, far = lead_touch_rises(breaks, values, 2.0)
    assert far[0, 8] == 0.0 and far[0, 9] == 1.0 and far[0, 0] == 1.0
    # Led from when the keys went down (between samples), not from the samples that saw it.
    _, events = lead_touch_rises(breaks, values, 0.45, onsets=np.array([0.85, 2.25]))
    assert np.flatnonzero(events[0]).tolist() == [2, 3, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15]  # from 0.4 and 1.8 s
    _, unpaired = lead_touch_rises(breaks, values, 0.45, onsets=np.array([0.85]))
    assert np.array_equal(unpaired, led)  # events that do not pair with the presses: from the samples
    _, none = lead_touch_rises(breaks, values, 0.0)
    assert none is values  # no lead: the very same arrays


def test_a_press_and_its_early_start_aim_where_the_teacher_pressed_once_settled_elsewhere_their_own_time():
    breaks = np.arange(0.0, 4.2, 0.2)
    touch = np.zeros((1, 21))
    touch[0, 5:8] = 1.0
    touch[0, 12:16] = 1.0
    _, led = lead_touch_rises(breaks, touch, 0.45)
    point = np.vstack([np.arange(21.0), 100 + np.arange(21.0)])  # the teacher's fingertip, moving
    dut = aim_where_pressed(point, touch, led)
    for k in range(3, 8):  # led from sample 3, pressed 5-7: where it pressed, its middle sample (6)
        assert dut[:, k].tolist() == point[:, 6].tolist()
    for k in range(10, 16):  # led from 10, pressed 12-15: its middle (14)
        assert dut[:, k].tolist() == point[:, 14].tolist()
    untouched = [k for k in range(21) if not (3 <= k < 8 or 10 <= k < 16)]
    assert np.array_equal(dut[:, untouched], point[:, untouched])
    assert aim_where_pressed(point, touch, touch) is point  # no lead: the very same array


def test_a_press_still_running_at_the_end_aims_at_its_middle_as_do_the_samples_led_into_it():
    touch = np.zeros((1, 8))
    touch[0, 5:] = 1.0  # pressed to the end
    led = touch.copy()
    led[0, 3:5] = 1.0
    led[0, 0] = 1.0  # a sample led early aims at the press after it (at 5)
    point = np.arange(8.0)[None, :]
    dut = aim_where_pressed(point, touch, led)
    assert dut[0].tolist() == [6.0, 1.0, 2.0, 6.0, 6.0, 6.0, 6.0, 6.0]


@pytest.mark.parametrize(
    "kwargs", [{"references_s": -0.1}, {"press_s": float("nan")}, {"references_s": 11.0}, {"visual_s": -0.05}]
)
def test_a_lead_out_of_its_bounds_is_refused_naming_it(kwargs):
    with pytest.raises(ConfigError, match=f"lookahead.{next(iter(kwargs))}"):
        Lookahead(**kwargs)


def test_a_reference_read_ahead_gives_at_each_break_its_value_that_much_later_the_last_held():
    breaks = 2.0 + 0.05 * np.arange(11)  # 20 Hz samples, as at 60 beats a minute
    values = np.vstack([np.arange(11.0), -np.arange(11.0)])
    dut = read_ahead(breaks, values, 0.1)  # two samples ahead
    assert dut[0].tolist() == [2, 3, 4, 5, 6, 7, 8, 9, 10, 10, 10] and np.array_equal(dut[1], -dut[0])
    assert read_ahead(breaks, values, 0.07)[0, 0] == 1.0  # between samples: the one in force then
    assert read_ahead(breaks, values, 0.0) is values  # no lead: the very same array
    touch = np.zeros((1, 11))
    touch[0, 4:7] = 1.0  # a press: the teacher's point at its own time, not its lift read ahead
    assert read_ahead(breaks, values, 0.1, touch)[0].tolist() == [2, 3, 4, 5, 4, 5, 6, 9, 10, 10, 10]
    assert Lookahead(references_s=0.1).to_dict() == {"references_s": 0.1, "press_s": 0.0}  # said as before
    assert Lookahead(visual_s=0.1).to_dict()["visual_s"] == 0.1


def test_a_lateral_lead_is_bounded_by_half_the_teachers_move_and_unbounded_without_one():
    assert lateral_lead_s(0.1, None) == 0.1
    assert lateral_lead_s(0.1, 0.35) == 0.1  # 60 beats a minute: half the move is 0.175 s
    assert lateral_lead_s(0.1, 0.175) == pytest.approx(0.0875)  # 120: half the move


def test_the_presses_of_a_touch_reference_are_found_with_their_middle_samples_at_either_end_too():
    rises, falls, settled = press_spans(np.array([1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 1.0]))
    assert rises.tolist() == [0, 4, 8] and falls.tolist() == [2, 7, 9] and settled.tolist() == [1, 5, 8]
    assert [a.size for a in press_spans(np.zeros(4))] == [0, 0, 0]
