"""The controllers at a tempo (issue #30's first steps): the baseline takes the teacher's heights
and press time, the learned press the teacher's pace; without a tempo, the slow task's."""

import numpy as np
import pytest

from drake_mmimit.errors import ConfigError
from drake_mmimit.scenario import Scenario

pytestmark = pytest.mark.slow


def test_the_baseline_at_a_tempo_takes_the_teachers_heights_and_press_time_and_the_slow_tasks_without_one():
    # Issue #30: a model-based user picks the heights the task needs, as the teacher's path does.
    import dataclasses

    from drake_mmimit.imitation.demonstration import Demonstration
    from drake_mmimit.imitation.wiring import baseline_heights

    scenario = Scenario()
    demo = Demonstration(times=[0.0, 0.2], vision=np.zeros((2, 2)), touch=[0.0, 0.0], notes=[], rate_hz=5.0)
    assert baseline_heights(demo, scenario.imitation.period) == {}  # the slow task: 25 mm above the keys, 3 cm/s down
    at60 = baseline_heights(dataclasses.replace(demo, tempo_bpm=60.0), scenario.imitation.period)
    assert at60["clearance_m"] == pytest.approx(0.01)
    assert at60["max_descent_m_s"] == pytest.approx((0.01 + 0.0095) / 0.15)  # the teacher's 19.5 mm in 0.15 s
    at120 = baseline_heights(dataclasses.replace(demo, tempo_bpm=120.0), scenario.imitation.period)
    assert at120["max_descent_m_s"] == pytest.approx(2 * at60["max_descent_m_s"])


def test_the_learned_press_at_a_tempo_goes_at_the_teachers_pace_and_at_its_own_without_one():
    import dataclasses

    from drake_mmimit.imitation.demonstration import Demonstration
    from drake_mmimit.imitation.wiring import press_at_tempo

    scenario = Scenario()
    demo = Demonstration(times=[0.0, 0.2], vision=np.zeros((2, 2)), touch=[0.0, 0.0], notes=[], rate_hz=5.0)
    at60 = press_at_tempo(scenario.imitation, dataclasses.replace(demo, tempo_bpm=60.0)).search.press
    pace = 1000 * (0.01 + 0.0095) / 0.15
    assert at60.approach_mm_s == at60.descent_mm_s == at60.lift_mm_s == pytest.approx(pace)
    assert scenario.imitation.search.press.descent_mm_s == 15.0  # a copy: the scenario's own unchanged
    fast = press_at_tempo(scenario.imitation, dataclasses.replace(demo, tempo_bpm=300.0)).search.press
    assert fast.descent_mm_s == 200.0  # within the press's bound


# ------------------------------------------------------------------ #30: the piece's rate
def _piece(keys: str, tempo: float) -> Scenario:
    scenario = Scenario()
    demo = scenario.demonstration
    demo.keys, demo.points, demo.tempo_bpm = keys.split(), 0, tempo
    return scenario


@pytest.mark.parametrize(
    "keys, tempo, rate",
    [
        ("F4 G4", 0.0, 5.0),  # the paper's slow task: its 5 Hz
        ("E4 D4 C4 D4 E4 E4 E4", 30.0, 10.0),  # a note every 2 s
        ("E4 D4 C4 D4 E4 E4 E4", 60.0, 20.0),  # a note a second: 20 ticks
        ("E4 D4 C4 D4 E4 E4 E4", 120.0, 25.0),  # half a second: as fast as the list goes
        ("E4 D4:0.5 C4:0.5 E4", 60.0, 25.0),  # the shortest note (a quaver) sets it
        ("E4 R:0.25 D4", 60.0, 20.0),  # a rest does not
    ],
)
def test_the_piece_sets_the_rate_of_the_eye_the_demonstration_and_the_control(keys, tempo, rate):
    from drake_mmimit.scenario import TRACKER_LEAD_S, at_piece_rate, piece_rate_hz

    scenario = _piece(keys, tempo)
    assert piece_rate_hz(scenario.demonstration) == rate
    dut = at_piece_rate(scenario)
    if tempo == 0:
        assert dut is scenario  # the slow task untouched
        return
    period = 1.0 / rate
    assert dut.demonstration.rate_hz == rate and dut.imitation.period == period
    assert dut.senses.tracker.period == period and dut.imitation.send_period <= period
    # each frame a plant step before each sample (and each control tick)
    lead = (dut.demonstration.record_start_s - dut.senses.tracker.offset) % period
    assert lead == pytest.approx(TRACKER_LEAD_S)
    assert scenario.imitation.period == 0.2  # a copy


def test_without_rate_from_piece_a_piece_plays_at_the_scenarios_rates():
    from drake_mmimit.scenario import at_piece_rate, piece_rate_hz

    scenario = _piece("E4 D4 C4", 120.0)
    scenario.demonstration.rate_from_piece = False
    assert piece_rate_hz(scenario.demonstration) == 5.0
    assert at_piece_rate(scenario) is scenario


def test_the_imitation_runs_at_the_rate_its_demonstration_was_recorded_at():
    import dataclasses

    from drake_mmimit.imitation.demonstration import Demonstration
    from drake_mmimit.pipelines.piano_imitation import imitation_scenario

    scenario = Scenario()
    demo = Demonstration(times=[0.0, 0.05], vision=np.zeros((2, 2)), touch=[0.0, 0.0], notes=[], rate_hz=20.0)
    assert imitation_scenario(scenario, demo) is scenario  # no tempo: the scenario's own rates
    at60 = imitation_scenario(scenario, dataclasses.replace(demo, tempo_bpm=60.0))
    assert at60.imitation.period == 0.05 and at60.senses.tracker.period == 0.05


def test_the_baselines_gain_is_per_second_and_its_leads_come_from_its_own_loop():
    from drake_mmimit.imitation.diffik import DiffIKPlanner

    scenario = Scenario()
    slow = DiffIKPlanner(scenario, 0.2, [2], aim="fingertip")
    assert slow.gain == 1.0 and slow.tracking_lag_s() == 0.2  # the slow task's, as before
    assert slow.press_lead_s() == slow.descent_seconds() == pytest.approx((0.025 + 0.0085) / 0.03)
    assert slow.lateral_lead_s() == 0.0  # its visual references read as before
    fast = DiffIKPlanner(
        scenario,
        0.05,
        [2],
        aim="fingertip",
        clearance_m=0.01,
        max_descent_m_s=0.123,
        max_speed_m_s=0.123,
        gain_per_s=10.0,
        press_depth_m=0.0095,
    )
    assert fast.gain == pytest.approx(0.5) and fast.tracking_lag_s() == pytest.approx(0.1)
    # 19.5 mm down: 6.2 mm a tick at its fastest, then half the rest a tick, until 7 mm deep
    assert fast.descent_seconds() == pytest.approx(0.2)
    assert fast.press_lead_s() == pytest.approx(0.1)
    assert fast.lateral_lead_s() == fast.press_lead_s()  # over the key when its led descent begins
    # ... but never more than half the teacher's move between keys (at 120 beats a minute,
    # 0.175 s: it would leave the key it holds while the teacher is still lifting from it)
    kwargs = dict(aim="fingertip", clearance_m=0.01, max_descent_m_s=0.123, gain_per_s=10.0, press_depth_m=0.0095)
    at60 = DiffIKPlanner(scenario, 0.05, [2], move_s=0.35, **kwargs)
    at120 = DiffIKPlanner(scenario, 0.04, [2], move_s=0.175, **kwargs)
    assert at60.lateral_lead_s() == pytest.approx(min(at60.press_lead_s(), 0.175))
    assert at120.lateral_lead_s() == pytest.approx(0.0875) and at120.lateral_lead_s() < at120.press_lead_s()
    with pytest.raises(ConfigError, match="move_s: expected the teacher's move between keys"):
        DiffIKPlanner(scenario, 0.05, [2], move_s=0.0, **kwargs)
    same_at_20hz = DiffIKPlanner(scenario, 0.025, [2], aim="fingertip", gain_per_s=10.0)
    assert same_at_20hz.gain == pytest.approx(0.25)  # a change of rate is not one of gain


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"gain_per_s": 30.0}, "gain_per_s"),  # more than one a period at 20 Hz
        ({"gain_per_s": float("nan")}, "gain_per_s"),
        ({"press_depth_m": 0.012}, "press_depth_m"),  # into the key's stop
        ({"max_speed_m_s": 0.0}, "max_speed_m_s"),
    ],
)
def test_a_baseline_setting_out_of_range_is_one_line_naming_it(kwargs, field):
    from drake_mmimit.errors import ConfigError
    from drake_mmimit.imitation.diffik import DiffIKPlanner

    with pytest.raises(ConfigError, match=field) as err:
        DiffIKPlanner(Scenario(), 0.05, [2], aim="fingertip", **kwargs)
    assert "\n" not in str(err.value)


def test_senses_built_at_another_rate_than_the_imitation_are_refused_in_one_line():
    import dataclasses
    from types import SimpleNamespace

    from drake_mmimit.errors import ConfigError
    from drake_mmimit.imitation.demonstration import Demonstration
    from drake_mmimit.pipelines.piano_imitation import _check_eye_rate, imitation_scenario

    demo = Demonstration(times=[0.0, 0.05], vision=np.zeros((2, 2)), touch=[0.0, 0.0], notes=[], rate_hz=20.0)
    at60 = imitation_scenario(Scenario(), dataclasses.replace(demo, tempo_bpm=60.0))
    _check_eye_rate(SimpleNamespace(hand_tracker=SimpleNamespace(period=0.05)), at60)  # built from it: fine
    with pytest.raises(ConfigError, match="imitation_scenario") as err:
        _check_eye_rate(SimpleNamespace(hand_tracker=SimpleNamespace(period=0.2)), at60)  # the 5 Hz senses
    assert "\n" not in str(err.value)
