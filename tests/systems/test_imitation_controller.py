"""RangeSearchImitationController in a closed loop with a known linear robot (issue #8)."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Integrator, MatrixGain

from drake_mmimit.exploration.babbling import BabblingSource
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.exploration.primitives import ActuationPrimitives
from drake_mmimit.imitation.controller import RangeSearchImitationController
from drake_mmimit.settings import NeighbourSettings, PressSettings, SearchSettings

M = np.array([[0.8, -0.3, 0.1], [0.2, 0.5, -0.4]])


def _dataset(n=300):
    rng = np.random.default_rng(1)
    A = rng.uniform(-0.1, 0.1, (3, n))
    # Each primitive's effect over d/2 = 1 s of its velocity.
    return SensorimotorDataset(
        blocks={"vision": M @ A}, A=A, joint_names=list("abc"), joint_lower=[-1] * 3, joint_upper=[1] * 3, duration=2.0
    )


def _loop(target, settings):
    builder = DiagramBuilder()
    robot = builder.AddSystem(Integrator(3))  # q' = v
    sense = builder.AddSystem(MatrixGain(M))
    builder.Connect(robot.get_output_port(), sense.get_input_port())
    dut = builder.AddSystem(RangeSearchImitationController(_dataset(), {"vision": None}, settings, period=0.2))
    reference = builder.AddSystem(ConstantVectorSource(np.asarray(target, float)))
    builder.Connect(sense.get_output_port(), dut.GetInputPort("vision"))
    builder.Connect(reference.get_output_port(), dut.GetInputPort("vision_reference"))
    builder.Connect(dut.GetOutputPort("velocity"), robot.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(2.0)
    context = dut.GetMyContextFromRoot(simulator.get_context())
    return dut, context, sense.get_output_port().Eval(sense.GetMyContextFromRoot(simulator.get_context()))


def test_dut_brings_the_sensed_state_to_its_reference_in_a_few_ticks():
    target = [0.04, -0.03]
    dut, context, sensed = _loop(target, SearchSettings(NeighbourSettings(radius=0.05)))
    np.testing.assert_allclose(sensed, target, atol=0.01 * np.linalg.norm(target))
    assert dut.GetOutputPort("void_searches").Eval(context)[0] == 0
    assert dut.GetOutputPort("num_neighbours").Eval(context)[0] > 0
    assert abs(dut.GetOutputPort("command_timestamp").Eval(context)[0] - 2.0) <= 0.05 + 1e-9  # re-stamped


def test_dut_counts_void_searches_and_commands_zero_when_nothing_is_near():
    dut, context, sensed = _loop([3.0, 3.0], SearchSettings(NeighbourSettings(radius=0.01)))
    np.testing.assert_allclose(sensed, 0.0)
    np.testing.assert_array_equal(dut.GetOutputPort("velocity").Eval(context), 0.0)
    assert dut.GetOutputPort("void_searches").Eval(context)[0] == 10  # every tick at 0, 0.2, ..., 1.8 s


def test_dut_has_the_babbling_sources_command_ports_so_either_plugs_into_the_station():
    dut = RangeSearchImitationController(_dataset(), {"vision": None})
    babbling = BabblingSource(ActuationPrimitives(np.ones((1, 3)), 2.0))
    for name in ("velocity", "command_timestamp"):
        assert dut.GetOutputPort(name).size() == babbling.GetOutputPort(name).size()


def test_dut_holds_still_while_touch_is_sensed_where_its_reference_wants_it():
    rng = np.random.default_rng(2)
    A = rng.uniform(-0.1, 0.1, (3, 200))
    dataset = SensorimotorDataset(
        blocks={"vision": M @ A, "touch": rng.integers(-1, 2, (1, 200)).astype(float)},
        A=A,
        joint_names=list("abc"),
        joint_lower=[-1] * 3,
        joint_upper=[1] * 3,
        duration=2.0,
    )
    for hold, moving in ((True, False), (False, True)):
        dut = RangeSearchImitationController(
            dataset,
            {"vision": None, "touch": None},
            SearchSettings(NeighbourSettings(k_nearest=20), press=PressSettings(hold_in_contact=hold)),
        )
        context = dut.CreateDefaultContext()
        dut.GetInputPort("vision").FixValue(context, [0.0, 0.0])
        dut.GetInputPort("vision_reference").FixValue(context, [0.03, -0.02])  # a wanted move
        dut.GetInputPort("touch").FixValue(context, [1.0])
        dut.GetInputPort("touch_reference").FixValue(context, [1.0])
        Simulator(dut, context).AdvanceTo(0.1)
        assert np.any(dut.GetOutputPort("velocity").Eval(context) != 0) == moving
