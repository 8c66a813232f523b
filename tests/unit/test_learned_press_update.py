"""The learned press's rewritten update (#30, item 3) makes the general update's numbers bit for
bit: every tick's command, phase, counters and press state, on a sequence of inputs that goes
through every phase (follow, descend, hold, lift, a neighbour lifted from, a lost fingertip)."""

import numpy as np
import pytest

from benchmarks.speed import synthetic_dataset
from drake_mmimit.imitation import press
from drake_mmimit.imitation.controller import RangeSearchImitationController
from drake_mmimit.settings import Variant

ROWS = {"proprioception": [2], "fingertip": None, "fingertip_depth": None, "touch": None}


def _inputs(ticks: int, seed: int):
    """Per tick, a value for each input port: the fingertip following a reference that moves
    across and comes down onto a key twice; touch, the touch reference and a note heard
    during the presses; one press on a neighbour; the marker lost for a few ticks."""
    rng = np.random.default_rng(seed)
    t = np.arange(ticks)
    out = []
    for k in t:
        pressing = (40 <= k < 80) or (120 <= k < 160)
        reference_depth = 0.5 + (0.03 if pressing else 0.0)
        values = {
            "proprioception": 0.5 + 0.05 * np.sin(0.05 * k + np.arange(7)) + rng.normal(0, 0.002, 7),
            "proprioception_reference": np.array([0.5]),
            "fingertip": np.array([0.45 + 0.001 * k, 0.6]) + rng.normal(0, 0.004, 2),
            "fingertip_reference": np.array([0.45 + 0.001 * k + 0.01 * (k % 7 == 0), 0.6]),
            "fingertip_depth": np.array([0.5 + 0.02 * (45 <= k < 85)]) + rng.normal(0, 0.003, 1),
            "fingertip_depth_reference": np.array([reference_depth]),
            "fingertip_valid": np.array([0.0 if 95 <= k < 99 else 1.0]),
            "touch": np.array([1.0 if (48 <= k < 84 or 128 <= k < 163 or 100 <= k < 104) else 0.0]),
            "touch_reference": np.array([1.0 if pressing else 0.0]),
            "hearing": np.zeros(13),
        }
        if 52 <= k < 82 or 131 <= k < 161:
            values["hearing"][5] = 1.0
        if 100 <= k < 104:  # a neighbour sounds, off the reference
            values["hearing"][6] = 1.0
            values["fingertip"] = values["fingertip"] + 0.05
        out.append(values)
    return out


@pytest.mark.parametrize("n, seed", [(50, 0), (1000, 1)])
def test_the_learned_press_update_makes_the_general_updates_numbers_bit_for_bit(n, seed):
    settings = Variant("learned_press").search
    dut = RangeSearchImitationController(
        synthetic_dataset(n, seed), ROWS, settings, period=0.05, validity=["fingertip"], hearing_size=13
    )
    assert dut.learned_press_update and dut.update == dut._solve_learned_press
    context = dut.CreateDefaultContext()
    general, rewritten = context.get_discrete_state().Clone(), context.get_discrete_state().Clone()
    phases = set()
    for values in _inputs(200, seed):
        for name, value in values.items():
            dut.GetInputPort(name).FixValue(context, value)
        dut._solve(context, general)
        dut._solve_learned_press(context, rewritten)
        for i in range(general.num_groups()):
            a, b = general.get_vector(i).value(), rewritten.get_vector(i).value()
            assert np.array_equal(a, b, equal_nan=True), (i, a - b)
        phases.add(int(general.get_vector(dut._state).value()[2 * 7 + 5]))
    assert {press.FOLLOW, press.DESCEND, press.HOLD, press.LIFT} <= phases


def test_the_other_variants_keep_the_general_update():
    dut = RangeSearchImitationController(
        synthetic_dataset(50), ROWS, Variant("press_by_change").search, validity=["fingertip"], hearing_size=13
    )
    assert not dut.learned_press_update and dut.update == dut._solve
