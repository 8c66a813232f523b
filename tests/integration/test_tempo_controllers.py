"""The controllers at a tempo (issue #30's first steps): the baseline takes the teacher's heights
and press time, the learned press the teacher's pace; without a tempo, the slow task's."""

import numpy as np
import pytest

from drake_mmimit.scenario import Scenario


def test_the_baseline_at_a_tempo_takes_the_teachers_heights_and_press_time_and_the_slow_tasks_without_one():
    # Issue #30: a model-based user picks the heights the task needs, as the teacher's path does.
    import dataclasses

    from drake_mmimit.imitation.demonstration import Demonstration
    from drake_mmimit.pipelines.imitate import baseline_heights

    scenario = Scenario()
    demo = Demonstration(times=[0.0, 0.2], vision=np.zeros((2, 2)), touch=[0.0, 0.0], notes=[], rate_hz=5.0)
    assert baseline_heights(scenario, demo) == {}  # the slow task: 25 mm above the keys, 3 cm/s down
    at60 = baseline_heights(scenario, dataclasses.replace(demo, tempo_bpm=60.0))
    assert at60["clearance_m"] == pytest.approx(0.01)
    assert at60["max_descent_m_s"] == pytest.approx((0.01 + 0.0085) / 0.15)  # the teacher's 18.5 mm in 0.15 s
    at120 = baseline_heights(scenario, dataclasses.replace(demo, tempo_bpm=120.0))
    assert at120["max_descent_m_s"] == pytest.approx(2 * at60["max_descent_m_s"])


def test_the_learned_press_at_a_tempo_goes_at_the_teachers_pace_and_at_its_own_without_one():
    import dataclasses

    from drake_mmimit.imitation.demonstration import Demonstration
    from drake_mmimit.pipelines.imitate import press_at_tempo

    scenario = Scenario()
    demo = Demonstration(times=[0.0, 0.2], vision=np.zeros((2, 2)), touch=[0.0, 0.0], notes=[], rate_hz=5.0)
    at60 = press_at_tempo(scenario.imitation, scenario, dataclasses.replace(demo, tempo_bpm=60.0)).search.press
    pace = 1000 * (0.01 + 0.0085) / 0.15
    assert at60.approach_mm_s == at60.descent_mm_s == at60.lift_mm_s == pytest.approx(pace)
    assert scenario.imitation.search.press.descent_mm_s == 15.0  # a copy: the scenario's own unchanged
    fast = press_at_tempo(scenario.imitation, scenario, dataclasses.replace(demo, tempo_bpm=300.0)).search.press
    assert fast.descent_mm_s == 200.0  # within the press's bound
