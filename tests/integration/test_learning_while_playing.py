"""Learning while playing (#17, paper III-B): stuck, the range search babbles small probes
and searches their columns; never while a key should be held; off, nothing changes."""

import numpy as np
import pytest
from golden import short_scenario

from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.wiring import AddImitation  # noqa: F401  (the wiring under test)
from drake_mmimit.pipelines.demonstrate import run_demonstration
from drake_mmimit.pipelines.explore import run_exploration
from drake_mmimit.pipelines.imitate import imitate

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def small():
    """Six primitives (too few to imitate well: the search gets stuck) and a 4 s demonstration."""
    from drake_mmimit.scenario import Scenario
    from drake_mmimit.settings import Variant

    scenario = short_scenario(Scenario())
    # Learning while playing searches by the wanted change: the default of #14-#17.
    Variant("knn20_fingertip").apply(scenario.imitation)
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
    dut = _run(small, True, stall_s=0.4, probes=2, half_stroke_s=0.4)
    summary = dut.summary()
    learning = summary["learning_while_playing"]
    assert learning["mode"] == "on" and dut.learned_columns >= 2
    assert dut.learning_seconds >= 2 * 2 * 0.2  # at least one probe: two strokes of 2 ticks
    assert dut.learned_columns <= small[0].imitation.learning.max_columns


def test_it_never_probes_while_a_key_should_be_held_and_respects_babblings_ranges(small):
    scenario = small[0]
    dut = _run(small, True, stall_s=0.4, probes=3, half_stroke_s=0.4, scale=1.0)
    assert dut.learned_columns > 0
    touch_reference = dut.reference["touch"][:, 0]
    # The log samples each tick before the controller's update at that instant: a probe tick
    # logged at k was commanded at tick k - 1, against the reference logged there.
    probing = dut.probing[1:]
    assert probing.any() and not np.any(probing & (touch_reference[:-1] > 0.5))
    del scenario


def test_a_probes_velocity_lies_within_babblings_ranges_times_its_scale_with_the_held_joints_still():
    from drake_mmimit.imitation.controller import RangeSearchImitationController
    from drake_mmimit.settings import LearningSettings, NeighbourSettings, SearchSettings

    rng = np.random.default_rng(0)
    J, n = 7, 30
    blocks = {"proprioception": rng.normal(0, 0.03, (J, n)), "touch": rng.choice([-1.0, 0.0, 1.0], (1, n))}
    dataset = SensorimotorDataset(
        blocks=blocks,
        A=rng.uniform(-0.1, 0.1, (J, n)),
        joint_names=[f"j{k}" for k in range(J)],
        joint_lower=-np.ones(J),
        joint_upper=np.ones(J),
        duration=2.0,
    )
    vmin, vmax = -np.linspace(0.05, 0.1, J), np.linspace(0.1, 0.2, J)
    dut = RangeSearchImitationController(
        dataset,
        {"proprioception": [2], "touch": None},
        SearchSettings(NeighbourSettings(k_nearest=5)),
        learning=LearningSettings(enabled=True, scale=0.5),
        velocity_range=(vmin, vmax),
        held=[2],
        seed=3,
    )
    learner = dut._learning
    x = np.zeros(learner.size)
    draws = []
    for _ in range(200):
        learner._new_velocity(x)
        draws.append(x[learner.v].copy())
    draws = np.array(draws)
    assert np.all(draws >= 0.5 * vmin - 1e-12) and np.all(draws <= 0.5 * vmax + 1e-12)
    assert np.all(draws[:, 2] == 0.0) and np.ptp(draws[:, 0]) > 0
    again = np.zeros(learner.size)
    learner._new_velocity(again)
    assert np.array_equal(again[learner.v], draws[0])  # probe k's velocity is the seed's and k's


def test_off_it_adds_nothing_and_says_so(small):
    dut = _run(small, False)
    assert dut.summary()["learning_while_playing"] == {"mode": "off", "columns_added": 0, "seconds_probing": 0.0}


@pytest.mark.parametrize("period", [0.2, 0.1, 0.05])
def test_the_stall_and_the_probes_stroke_are_seconds_whatever_the_control_rate(period):
    # Issue #30: a change of rate is not a change of behaviour (2 s of no progress, 0.6 s strokes).
    from drake_mmimit.imitation.controller import RangeSearchImitationController
    from drake_mmimit.settings import LearningSettings, NeighbourSettings, SearchSettings

    rng = np.random.default_rng(0)
    J, n = 7, 30
    dataset = SensorimotorDataset(
        blocks={"proprioception": rng.normal(0, 0.03, (J, n)), "touch": rng.choice([-1.0, 0.0, 1.0], (1, n))},
        A=rng.uniform(-0.1, 0.1, (J, n)),
        joint_names=[f"j{k}" for k in range(J)],
        joint_lower=-np.ones(J),
        joint_upper=np.ones(J),
        duration=2.0,
    )
    dut = RangeSearchImitationController(
        dataset,
        {"proprioception": [2], "touch": None},
        SearchSettings(NeighbourSettings(k_nearest=5)),
        period=period,
        learning=LearningSettings(enabled=True),
        velocity_range=(-np.ones(J), np.ones(J)),
        held=[2],
        seed=3,
    )._learning
    assert dut.stall_ticks * period == pytest.approx(2.0)
    assert dut.half_stroke_ticks * period == pytest.approx(0.6)
    assert dut.to_primitive == pytest.approx(0.6)  # a 0.6 s stroke is 0.6 of babbling's 1 s half-stroke
