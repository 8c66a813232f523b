"""BabblingSource and SensorimotorRecorder as systems (issue #4, item 1)."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Integrator

from drake_mmimit.exploration.babbling import BabblingSource
from drake_mmimit.exploration.primitives import ActuationPrimitives
from drake_mmimit.exploration.recorder import SensorimotorRecorder


def test_babbling_output_matches_eq_1_exactly_at_sampled_times():
    primitives = ActuationPrimitives.sample(
        6, [-0.2, -0.1, 0.0], [0.3, 0.1, 0.2], 1.0, np.random.default_rng(5), start=0.1
    )
    dut = BabblingSource(primitives, send_period=0.05)
    context = dut.CreateDefaultContext()
    simulator = Simulator(dut, context)
    rng = np.random.default_rng(0)
    for t in np.sort(rng.uniform(0.0, primitives.end_time + 0.5, 200)):
        if abs((t - 0.1) / 0.05 - round((t - 0.1) / 0.05)) < 1e-6:
            continue  # exactly on a tick the update has not happened yet
        simulator.AdvanceTo(t)
        v = dut.GetOutputPort("velocity").Eval(context)
        assert np.array_equal(v, primitives.command(t)), t
        i, _ = primitives.phase(t)
        assert dut.GetOutputPort("primitive_index").Eval(context)[0] == i


def test_babbling_stops_stamping_when_it_ends():
    primitives = ActuationPrimitives(np.ones((2, 1)), duration=1.0, start=0.0)
    dut = BabblingSource(primitives, send_period=0.05)
    context = dut.CreateDefaultContext()
    simulator = Simulator(dut, context)
    simulator.AdvanceTo(1.98)
    assert abs(dut.GetOutputPort("command_timestamp").Eval(context)[0] - 1.95) < 1e-9
    simulator.AdvanceTo(3.0)
    assert dut.GetOutputPort("command_timestamp").Eval(context)[0] < 2.0 + 1e-9
    assert np.all(dut.GetOutputPort("velocity").Eval(context) == 0)


def test_recorder_records_first_and_return_half_strokes_of_an_integrator():
    """With a sense that integrates the command, S = A d/2 and the return stroke is -S."""
    primitives = ActuationPrimitives.sample(4, [-1.0, -1.0], [1.0, 1.0], 0.4, np.random.default_rng(2), start=0.1)
    builder = DiagramBuilder()
    babbling = builder.AddSystem(BabblingSource(primitives, send_period=0.01))
    sense = builder.AddSystem(Integrator(2))
    builder.Connect(babbling.GetOutputPort("velocity"), sense.get_input_port())
    dut = builder.AddSystem(SensorimotorRecorder({"position": 2}, 2, primitives))
    builder.Connect(sense.get_output_port(), dut.GetInputPort("position"))
    builder.Connect(babbling.GetOutputPort("velocity"), dut.GetInputPort("velocity"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(primitives.end_time + 0.01)
    rec = dut.recorded(dut.GetMyContextFromRoot(simulator.get_context()))
    np.testing.assert_array_equal(rec["A"], primitives.A)
    np.testing.assert_array_equal(rec["A_return"], -primitives.A)
    np.testing.assert_allclose(rec["blocks"]["position"], primitives.A * 0.2, atol=1e-9)
    np.testing.assert_allclose(rec["return_blocks"]["position"], -primitives.A * 0.2, atol=1e-9)
    assert rec["valid"].all()
