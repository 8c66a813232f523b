"""Independent trials (#15): every trial's noise comes from its seed; with none, the runs
are the deterministic ones of the code before trial noise (tests/golden.py), within the
fixture's stated tolerance on any machine (#21), and bit for bit within one."""

import numpy as np
import pytest
from golden import (
    GOLDEN,
    TOLERANCE,
    as_before_trial_noise,
    golden_runs,
    mismatches,
    short_demonstration,
    short_scenario,
)

from drake_mmimit.geometry import arm_start_deg
from drake_mmimit.pipelines.demonstrate import run_demonstration
from drake_mmimit.pipelines.explore import run_exploration
from drake_mmimit.pipelines.imitate import imitate
from drake_mmimit.scenario import Scenario

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def golden_rerun() -> dict[str, np.ndarray]:
    """The golden runs rerun on this machine, with every noise setting at zero."""
    return golden_runs(as_before_trial_noise(Scenario().noiseless()))


def test_with_every_noise_setting_at_zero_the_runs_equal_the_code_before_trial_noise_within_the_tolerance(
    golden_rerun,
):
    expected = dict(np.load(GOLDEN))
    assert sorted(golden_rerun) == sorted(expected)
    assert not mismatches(golden_rerun, expected), f"differ from the golden runs by more than {TOLERANCE}"


@pytest.mark.parametrize("change, passes", [(1e-13, True), (1e-6, False)])
def test_the_comparison_with_the_fixture_takes_last_bit_changes_and_refuses_real_ones(golden_rerun, change, passes):
    """Another machine's last bits (1e-13) pass; a change a run could mean (1e-6) fails."""
    changed = {
        name: values + change * np.where(np.arange(values.size) % 2, 1.0, -1.0).reshape(values.shape)
        for name, values in np.load(GOLDEN).items()
    }
    found = mismatches(golden_rerun, changed)
    assert (not found) == passes, found
    if not passes:  # every float array of the fixture is caught, not only the ones that already differed
        assert set(found) == set(changed)


@pytest.fixture(scope="module")
def shared():
    """One babbling (seed 3, 2 primitives) and one short demonstration, with noise on."""
    scenario = short_scenario(Scenario())
    dataset = run_exploration(scenario, 2, progress=False).dataset
    demonstration = short_demonstration(run_demonstration(scenario, progress=False).demonstration, 2.0)
    return dataset, demonstration


def _trial(shared, controller: str, seed: int) -> np.ndarray:
    dataset, demonstration = shared
    scenario = short_scenario(Scenario())
    scenario.random_seed = seed
    scenario.imitation.controller = controller
    result = imitate(dataset, demonstration, scenario, progress=False, record=False)
    return np.hstack([result.joint_positions, result.executed[result.visual]])


@pytest.mark.parametrize("controller", ["diffik", "range_search"])
def test_two_seeds_give_two_trials_and_one_seed_the_same_trial_bit_for_bit(shared, controller):
    first, again, other = (_trial(shared, controller, s) for s in (11, 11, 12))
    assert np.array_equal(first, again)
    assert not np.allclose(first, other, rtol=0, atol=1e-6)
    if controller == "diffik":  # the noise is small: the baseline's two trials stay close
        assert np.rad2deg(np.abs(first[:, :7] - other[:, :7])).max() < 5.0


def test_the_start_posture_jitter_is_within_its_bound_and_seeded():
    scenario = Scenario()
    starts = []
    for seed in range(20):
        scenario.random_seed = seed
        starts.append(arm_start_deg(scenario))
    offsets = np.array(starts) - scenario.arm.home_deg
    assert np.abs(offsets).max() <= scenario.noise.start_jitter_deg
    assert np.abs(offsets).max() > 0.5 * scenario.noise.start_jitter_deg
    scenario.random_seed = 7
    assert np.array_equal(arm_start_deg(scenario), starts[7])
    assert np.array_equal(arm_start_deg(scenario.noiseless()), scenario.arm.home_deg)
