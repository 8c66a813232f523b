"""The LeafSystems of issue #31: the missing sense's state inferred (paper II-C), and the eye
blind over stated stretches, its fingertip inferred from proprioception."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_mmimit.errors import ConfigError
from drake_mmimit.imitation.inference import BlindEye, StateInference
from drake_mmimit.imitation.state_inference import StateInferenceCore


def _core() -> StateInferenceCore:
    """Proprioception (2 joints) -> an image point and a depth, an affine function of it."""
    rng = np.random.default_rng(0)
    q = rng.uniform(0, 1, (2, 200))
    visual = np.vstack([0.2 + 0.5 * q[0], 0.3 + 0.2 * q[1] - 0.1 * q[0], 0.4 + 0.3 * q[1]])
    return StateInferenceCore(q, visual, method="local_linear", k=10)


def test_the_blind_eye_passes_the_eye_through_outside_its_stretches_and_infers_inside():
    dut = BlindEye(_core(), 2, {"fingertip": 2, "fingertip_depth": 1}, [(1.0, 2.0)])
    context = dut.CreateDefaultContext()
    q = np.array([0.4, 0.6])
    dut.GetInputPort("proprioception").FixValue(context, q)
    dut.GetInputPort("fingertip").FixValue(context, [0.9, 0.9])  # what the eye sees
    dut.GetInputPort("fingertip_valid").FixValue(context, [0.0])
    dut.GetInputPort("fingertip_depth").FixValue(context, [0.1])
    dut.GetInputPort("fingertip_depth_valid").FixValue(context, [0.0])
    truth = [0.2 + 0.5 * 0.4, 0.3 + 0.2 * 0.6 - 0.1 * 0.4]
    for t, blind in [(0.5, False), (1.0, True), (1.9, True), (2.0, False)]:
        context.SetTime(t)
        fingertip = dut.GetOutputPort("fingertip").Eval(context)
        assert dut.GetOutputPort("blind").Eval(context)[0] == float(blind)
        np.testing.assert_allclose(dut.GetOutputPort("fingertip_inferred").Eval(context), truth, atol=1e-9)
        if blind:
            np.testing.assert_allclose(fingertip, truth, atol=1e-9)
            assert dut.GetOutputPort("fingertip_valid").Eval(context)[0] == 1.0
            np.testing.assert_allclose(dut.GetOutputPort("fingertip_depth").Eval(context), [0.4 + 0.3 * 0.6])
        else:
            np.testing.assert_array_equal(fingertip, [0.9, 0.9])
            assert dut.GetOutputPort("fingertip_valid").Eval(context)[0] == 0.0


def test_the_state_inference_thresholds_touch_and_reads_its_sources_in_order():
    rng = np.random.default_rng(1)
    depth = rng.uniform(0, 1, (1, 300))
    posture = rng.uniform(0, 1, (1, 300))
    core = StateInferenceCore(np.vstack([depth, posture]), (depth > 0.5).astype(float), k=3)
    dut = StateInference(core, {"fingertip_depth": 1, "proprioception": 1}, "touch", binary=True)
    context = dut.CreateDefaultContext()
    for d, touch in [(0.9, 1.0), (0.1, 0.0)]:
        dut.GetInputPort("fingertip_depth").FixValue(context, [d])
        dut.GetInputPort("proprioception").FixValue(context, [0.5])
        assert dut.GetOutputPort("touch_inferred").Eval(context)[0] == touch
        assert dut.GetOutputPort("touch_estimate").Eval(context)[0] == pytest.approx(touch, abs=0.34)


def test_bad_stretches_and_sizes_name_the_field():
    with pytest.raises(ConfigError, match="^stretches: expected"):
        BlindEye(_core(), 2, {"fingertip": 2, "fingertip_depth": 1}, [(2.0, 1.0)])
    with pytest.raises(ConfigError, match="^core: expected"):
        BlindEye(_core(), 3, {"fingertip": 2, "fingertip_depth": 1}, [(1.0, 2.0)])
    with pytest.raises(ConfigError, match="^sizes: expected"):
        StateInference(_core(), {"proprioception": 3}, "fingertip", binary=False)


def test_blind_the_eye_moves_the_last_frame_seen_by_the_maps_change_since():
    dut = BlindEye(_core(), 2, {"fingertip": 2, "fingertip_depth": 1}, [(1.0, 2.0)], period=0.1)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    q = dut.GetInputPort("proprioception").FixValue(context, [0.4, 0.6])
    dut.GetInputPort("fingertip").FixValue(context, [0.5, 0.5])  # 0.5 px off the map: the eye is right
    dut.GetInputPort("fingertip_valid").FixValue(context, [1.0])
    dut.GetInputPort("fingertip_depth").FixValue(context, [0.6])
    dut.GetInputPort("fingertip_depth_valid").FixValue(context, [1.0])
    simulator.AdvanceTo(1.5)  # frames kept until 1.0 s, blind since
    np.testing.assert_allclose(dut.GetOutputPort("fingertip").Eval(context), [0.5, 0.5], atol=1e-9)
    q.GetMutableData().set_value([0.5, 0.6])  # the arm moved 0.1 on joint 0: the map's change
    np.testing.assert_allclose(dut.GetOutputPort("fingertip").Eval(context), [0.55, 0.49], atol=1e-9)
    np.testing.assert_allclose(dut.GetOutputPort("fingertip_depth").Eval(context), [0.6], atol=1e-9)


def test_an_inferred_touch_once_on_stays_on_until_it_is_well_below_half_against_blinking():
    depth = np.linspace(0, 1, 101)[None]
    core = StateInferenceCore(depth, depth, method="local_linear", k=5)  # the estimate is the depth
    dut = StateInference(core, {"fingertip_depth": 1}, "touch", binary=True, period=0.2, release=0.2)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    sensed = dut.GetInputPort("fingertip_depth").FixValue(context, [0.35])
    inferred = dut.GetOutputPort("touch_inferred")
    assert inferred.Eval(context)[0] == 0.0  # below half, never on
    sensed.GetMutableData().set_value([0.9])
    simulator.AdvanceTo(0.3)
    assert inferred.Eval(context)[0] == 1.0
    sensed.GetMutableData().set_value([0.35])
    simulator.AdvanceTo(0.5)
    assert inferred.Eval(context)[0] == 1.0  # a blink below half: still touching
    sensed.GetMutableData().set_value([0.1])
    assert inferred.Eval(context)[0] == 0.0
    with pytest.raises(ConfigError, match="^release: expected"):
        StateInference(core, {"fingertip_depth": 1}, "touch", binary=True, release=0.7)
