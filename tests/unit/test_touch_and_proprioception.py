"""Pure touch and proprioception cores (issue #3, items 3 and 5)."""

import numpy as np
import pytest

from drake_mmimit import icub_constants as K
from drake_mmimit.perception.proprioception import denormalise_joints, normalise_joints
from drake_mmimit.perception.touch import TaxelTable, WindowFilter, blink, taxel_activation
from drake_mmimit.plumbing import models_dir

TABLE = TaxelTable.load(models_dir() / "icub_left_hand_taxels.csv")


def test_a_contact_on_a_fingertip_lights_taxels_of_that_fingertip_only():
    middle = TABLE.select(False)
    tip = middle.positions[12:24].mean(axis=0)  # the middle fingertip's taxel patch centre
    active = taxel_activation(tip[None], ["middle"], middle)
    assert active[12:24].any()
    assert not active[:12].any() and not active[24:].any()


def test_a_contact_on_another_part_lights_nothing_there():
    table = TABLE.select(False)
    active = taxel_activation(table.positions[12][None], ["index"], table)  # a middle taxel's spot, on index
    assert not active.any()


def test_blinking_flips_about_the_given_fraction():
    rng = np.random.default_rng(0)
    flips = np.mean([blink(np.zeros(60, bool), 0.05, rng).mean() for _ in range(2000)])
    assert 0.045 < flips < 0.055


def test_window_filter_ignores_blinking_and_sees_a_press():
    rng = np.random.default_rng(1)
    noise = np.array([blink(np.zeros(60, bool), 0.05, rng).mean() for _ in range(500)])
    dut = WindowFilter(window=10, threshold=0.1)
    assert dut.binarise(noise).max() == 0.0
    pressed = noise.copy()
    pressed[200:] += 6 / 60
    touch = dut.binarise(pressed)
    assert touch[:200].max() == 0.0 and touch[210:].min() == 1.0


def test_proprioception_is_0_at_lower_and_1_at_upper_limits():
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    np.testing.assert_allclose(normalise_joints(lim[:, 0], lim[:, 0], lim[:, 1]), 0.0)
    np.testing.assert_allclose(normalise_joints(lim[:, 1], lim[:, 0], lim[:, 1]), 1.0)
    q = np.deg2rad([-14, 85, 59, 78, 1, -24, -19])
    np.testing.assert_allclose(denormalise_joints(normalise_joints(q, lim[:, 0], lim[:, 1]), lim[:, 0], lim[:, 1]), q)


def test_taxel_table_must_have_the_expected_columns(tmp_path):
    bad = tmp_path / "taxels.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="expected columns"):
        TaxelTable.load(bad)


def test_the_window_filter_is_one_rule_tick_by_tick_and_over_a_series():
    rng = np.random.default_rng(3)
    samples = rng.random(37)
    dut = WindowFilter(window=10, threshold=0.5)
    buffer = np.zeros(dut.buffer_size)
    step_by_step = np.array([dut.push(buffer, s) for s in samples])
    np.testing.assert_array_equal(step_by_step, dut.filter(samples))
    # Causal: the first samples average what there is, then a moving mean of 10.
    np.testing.assert_allclose(step_by_step[2], samples[:3].mean())
    np.testing.assert_allclose(step_by_step[20], samples[11:21].mean())
