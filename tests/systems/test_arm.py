"""JointVelocityInterface: limits, the 100 ms command timeout, locked joints (issue #2, item 5)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_mmimit import icub_constants as K
from drake_mmimit.arm import JointVelocityInterface
from drake_mmimit.scenario import Scenario
from drake_mmimit.station import MakeStation

LIMITS = np.deg2rad(K.ARM_LIMITS_DEG)


def _run(scenario, command, stamp=None, seconds=1.0, dt=0.01):
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStation(scenario))
    builder.AddSystem(command)
    builder.Connect(command.get_output_port(), station.GetInputPort("icub.velocity"))
    if stamp is not None:
        builder.AddSystem(stamp)
        builder.Connect(stamp.get_output_port(), station.GetInputPort("icub.command_timestamp"))
    simulator = Simulator(builder.Build())
    times, states = [], []
    for t in np.arange(dt, seconds + 1e-9, dt):
        simulator.AdvanceTo(t)
        context = station.GetMyContextFromRoot(simulator.get_context())
        times.append(t)
        states.append(station.GetOutputPort("icub.state_estimated").Eval(context).copy())
    return np.array(times), np.array(states)


def test_dut_integrates_the_command_and_clamps_to_the_limits():
    dut = JointVelocityInterface([-1.0, -1.0], [1.0, 0.5], velocity_limit=2.0, period=0.01)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("state").FixValue(context, [0.0, 0.4, 0.0, 0.0])
    dut.GetInputPort("velocity").FixValue(context, [1.0, 5.0])
    simulator = Simulator(dut, context)
    simulator.AdvanceTo(0.1)
    q_d = dut.GetOutputPort("desired_state").Eval(context)[:2]
    np.testing.assert_allclose(q_d[0], 0.1, atol=1e-9)  # integrated at 1 rad/s (within the 10 deg following band)
    assert q_d[1] == pytest.approx(0.5)  # 5 rad/s clipped to 2 rad/s, then held at the 0.5 upper limit
    # The command as applied is echoed, after the velocity limit (as Drake's drivers do).
    np.testing.assert_allclose(dut.GetOutputPort("velocity_commanded").Eval(context), [1.0, 2.0])


def test_dut_echoes_a_timed_out_or_locked_command_as_zero():
    dut = JointVelocityInterface([-1.0, -1.0], [1.0, 1.0], velocity_limit=2.0, period=0.01, locked=[False, True])
    context = dut.CreateDefaultContext()
    dut.GetInputPort("state").FixValue(context, [0.0, 0.0, 0.0, 0.0])
    dut.GetInputPort("velocity").FixValue(context, [0.5, 0.5])
    dut.GetInputPort("command_timestamp").FixValue(context, [0.0])
    simulator = Simulator(dut, context)
    simulator.AdvanceTo(0.05)
    np.testing.assert_allclose(dut.GetOutputPort("velocity_commanded").Eval(context), [0.5, 0.0])
    simulator.AdvanceTo(0.3)  # the stamp is now 0.3 s old: past the 100 ms timeout
    np.testing.assert_allclose(dut.GetOutputPort("velocity_commanded").Eval(context), [0.0, 0.0])


@pytest.mark.slow
@pytest.mark.parametrize("sign", [+1.0, -1.0])
def test_constant_command_never_takes_a_joint_past_its_limit(sign):
    command = ConstantVectorSource(sign * np.deg2rad(np.full(7, 80.0)))
    _, x = _run(Scenario(), command, seconds=2.0)
    q = x[:, :7]
    tol = np.deg2rad(0.2)
    assert np.all(q >= LIMITS[:, 0] - tol) and np.all(q <= LIMITS[:, 1] + tol)
    at_limit = LIMITS[:, 1] if sign > 0 else LIMITS[:, 0]
    assert np.sum(np.abs(q[-1] - at_limit) < np.deg2rad(1.0)) >= 5  # most joints got there


@pytest.mark.slow
def test_arm_comes_to_rest_100ms_after_the_command_stops():
    command = ConstantVectorSource(np.deg2rad([0, 0, 0, 30.0, 0, 0, 0]))
    # The sender stamps its command until t = 0.3 s, then stops sending.
    stamp = TrajectorySource(PiecewisePolynomial.FirstOrderHold([0.0, 0.3, 10.0], [[0.0, 0.3, 0.3]]))
    t, x = _run(Scenario(), command, stamp, seconds=1.2)
    elbow_v = x[:, 7 + 3]
    assert np.all(np.abs(elbow_v[(t > 0.15) & (t < 0.38)]) > np.deg2rad(20))  # moving while fresh
    # At rest once stale: the 30 deg/s stopped within 1 deg/s 0.2 s after the timeout (0.57
    # with the 10 ms servo, 0.44 with the 5 ms one of #15) and within 0.1 deg/s 0.5 s after.
    assert np.all(np.abs(x[t > 0.6, 7:]) < np.deg2rad(1.0))
    assert np.all(np.abs(x[t > 0.9, 7:]) < np.deg2rad(0.1))
    q_elbow = x[:, 3]
    assert np.ptp(q_elbow[t > 0.6]) < np.deg2rad(0.05)


@pytest.mark.slow
def test_locked_joint_does_not_move_under_command():
    scenario = Scenario().noiseless()  # the arm starts at home_deg
    scenario.arm.locked_joints = ["shoulder_yaw"]
    command = ConstantVectorSource(np.deg2rad(np.full(7, 20.0)))
    _, x = _run(scenario, command, seconds=0.8)
    yaw = x[:, 2]
    assert np.max(np.abs(yaw - np.deg2rad(scenario.arm.home_deg[2]))) < np.deg2rad(0.2)
    assert np.ptp(x[:, 3]) > np.deg2rad(10)  # the other joints did move
