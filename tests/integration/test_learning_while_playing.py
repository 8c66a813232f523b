"""Learning while playing (#17, paper III-B): stuck, the range search babbles small probes
and searches their columns; never while a key should be held; off, nothing changes."""

import numpy as np
import pytest
from golden import short_scenario

from drake_mmimit.imitation.wiring import AddImitation  # noqa: F401  (the wiring under test)
from drake_mmimit.pipelines.demonstrate import run_demonstration
from drake_mmimit.pipelines.explore import run_exploration
from drake_mmimit.pipelines.imitate import imitate


@pytest.fixture(scope="module")
def small():
    """Six primitives (too few to imitate well: the search gets stuck) and a 4 s demonstration."""
    from drake_mmimit.scenario import Scenario

    scenario = short_scenario(Scenario())
    dataset = run_exploration(scenario, 6, progress=False).dataset
    demonstration = run_demonstration(scenario, progress=False).demonstration
    return scenario, dataset, demonstration


def _run(small, enabled: bool, **learning):
    scenario, dataset, demonstration = small
    scenario.imitation.learning.enabled = enabled
    for name, value in learning.items():
        setattr(scenario.imitation.learning, name, value)
    return imitate(dataset, demonstration, scenario, progress=False, record=False)


def test_stuck_the_robot_babbles_probes_and_adds_their_columns_counted_in_the_result(small):
    dut = _run(small, True, stall_ticks=3, probes=2, half_stroke_ticks=2)
    summary = dut.summary()
    learning = summary["learning_while_playing"]
    assert learning["mode"] == "on" and dut.learned_columns >= 2
    assert dut.learning_seconds >= 2 * 2 * 0.2  # at least one probe: two strokes of 2 ticks
    assert dut.learned_columns <= small[0].imitation.learning.max_columns


def test_it_never_probes_while_a_key_should_be_held_and_respects_babblings_ranges(small):
    scenario = small[0]
    dut = _run(small, True, stall_ticks=2, probes=3, half_stroke_ticks=2, scale=1.0)
    assert dut.learned_columns > 0
    touch_reference = dut.reference["touch"][:, 0]
    # The log samples each tick before the controller's update at that instant: a probe tick
    # logged at k was commanded at tick k - 1, against the reference logged there.
    probing = dut.probing[1:]
    assert probing.any() and not np.any(probing & (touch_reference[:-1] > 0.5))
    # Every probe's velocity lies within babbling's ranges.
    q = dut.joint_positions
    v = np.diff(q, axis=0) / np.diff(dut.times)[:, None]
    vmax = np.deg2rad(np.maximum(np.abs(scenario.exploration.vmin_deg_s), scenario.exploration.vmax_deg_s))
    assert np.all(np.abs(v[probing]) <= vmax * 1.25 + 1e-3)  # the servo's following error aside


def test_off_it_adds_nothing_and_says_so(small):
    dut = _run(small, False)
    assert dut.summary()["learning_while_playing"] == {"mode": "off", "columns_added": 0, "seconds_probing": 0.0}
