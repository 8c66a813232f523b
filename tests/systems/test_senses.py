"""The senses in the station (issue #3, items 2, 3 and 5)."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink
from pydrake.systems.sensors import ImageRgba8U

from drake_mmimit import icub_constants as K
from drake_mmimit.exploration.babbling import BabblingSource
from drake_mmimit.geometry import X_WEye, intrinsics
from drake_mmimit.kinematics import palm_pose, project
from drake_mmimit.layout import fingertip_marker_point, hand_centre
from drake_mmimit.perception.hand_tracking import HandTracker
from drake_mmimit.perception.proprioception import Proprioception
from drake_mmimit.perception.touch import TaxelTable
from drake_mmimit.pipelines.explore import sample_primitives
from drake_mmimit.plumbing import models_dir
from drake_mmimit.scenario import Scenario
from drake_mmimit.scripted import press_plan
from drake_mmimit.senses import AddSenses
from drake_mmimit.station import MakeStation
from drake_mmimit.viz import TaxelVisualizer
from helpers import add_station, set_arm_start


def _log(builder, port, size, period):
    sink = builder.AddSystem(VectorLogSink(size, publish_period=period))
    builder.Connect(port, sink.get_input_port())
    return sink


@pytest.mark.slow
def test_tracked_hand_follows_the_projected_hand_while_babbling():
    scenario = Scenario()
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    senses = AddSenses(builder=builder, station=station, scenario=scenario)
    babbling = builder.AddSystem(BabblingSource(sample_primitives(scenario, 5)))  # 10 s of the default babbling
    builder.Connect(babbling.GetOutputPort("velocity"), station.GetInputPort("icub.velocity"))
    builder.Connect(babbling.GetOutputPort("command_timestamp"), station.GetInputPort("icub.command_timestamp"))
    period = scenario.senses.tracker.period
    hand = _log(builder, senses.hand_tracker.GetOutputPort("hand_position"), 2, period)
    valid = _log(builder, senses.hand_tracker.GetOutputPort("valid"), 1, period)
    joints = _log(builder, station.GetOutputPort("icub.position_measured"), 7, period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(10.2)
    context = simulator.get_context()
    tracked = hand.FindLog(context).data().T * [scenario.eye.camera.width, scenario.eye.camera.height]
    ok = valid.FindLog(context).data()[0] > 0.5
    q = joints.FindLog(context).data().T
    plant = station.GetSubsystemByName("plant")
    pc = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("icub")
    body = plant.GetBodyByName("hand", arm)
    centre = hand_centre()
    projected = []
    for qk in q:
        plant.SetPositions(pc, arm, qk)
        projected.append(
            project(X_WEye(scenario), plant.EvalBodyPoseInWorld(pc, body).multiply(centre), *intrinsics(scenario))
        )
    projected = np.array(projected)
    assert ok[1:].mean() > 0.95
    error = np.linalg.norm(tracked - projected, axis=1)[ok]
    assert error.mean() < 20.0, error.mean()
    lag = int(round(0.5 / period))
    both = ok[lag:] & ok[:-lag]
    d_tracked = (tracked[lag:] - tracked[:-lag])[both]
    d_projected = (projected[lag:] - projected[:-lag])[both]
    assert np.ptp(projected[:, 0]) > 20 and np.ptp(projected[:, 1]) > 20  # the hand did move
    for axis in (0, 1):
        r = np.corrcoef(d_tracked[:, axis], d_projected[:, axis])[0, 1]
        assert r >= 0.9, (axis, r)


@pytest.mark.slow
def test_a_fingertip_press_lights_that_fingertip_and_touch_follows_within_200ms():
    scenario = Scenario().noiseless()  # no blinking: which taxels the contact lights
    context, taxels, touch = _press_e4(scenario, with_touch=True)
    tx_log = taxels.FindLog(context)
    p = tx_log.data().T
    t = tx_log.sample_times()
    touched = np.flatnonzero(p.any(axis=1))
    assert touched.size, "no taxel came on"
    lit = np.flatnonzero(p.any(axis=0))
    assert set(lit) <= set(range(12, 24)), lit  # the middle fingertip's taxels only
    assert p.sum(axis=1).max() >= 4
    tc_log = touch.FindLog(context)
    touch_on = tc_log.sample_times()[np.flatnonzero(tc_log.data()[0] > 0.5)]
    assert touch_on.size and touch_on[0] - t[touched[0]] <= 0.2 + 1e-9
    assert tc_log.data()[0][-1] == 0.0  # released at the end


@pytest.mark.slow
def test_blinking_skin_without_contact_never_makes_a_touch():
    scenario = Scenario()
    scenario.noise.taxel_blink_probability = 0.05
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    senses = AddSenses(builder=builder, station=station, scenario=scenario)
    period = scenario.senses.skin.period
    pressure = _log(builder, senses.tactile_skin.GetOutputPort("pressure"), 1, period)
    touch = _log(builder, senses.tactile_binarizer.GetOutputPort("touch"), 1, period)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(10.0)
    context = simulator.get_context()
    p = pressure.FindLog(context).data()[0]
    assert 0.03 < p.mean() < 0.07  # it did blink
    assert touch.FindLog(context).data().max() == 0.0


def test_noisy_encoders_give_every_reader_at_one_instant_the_same_angles_and_proprioception_follows():
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    dut = Proprioception(lim[:, 0], lim[:, 1], noise_std=np.deg2rad(0.05), seed=5)
    context = dut.CreateDefaultContext()
    q = np.deg2rad(np.array([-14.0, 85.0, 59.0, 78.0, 1.0, -24.0, -19.0]))
    dut.get_input_port().FixValue(context, q)
    readings = []
    for k in range(300):
        context.SetTime(0.01 * k)
        readings.append(dut.GetOutputPort("position_sensed").Eval(context).copy())
        s = dut.GetOutputPort("proprioception").Eval(context)
        np.testing.assert_allclose(s, (readings[-1] - lim[:, 0]) / (lim[:, 1] - lim[:, 0]), rtol=0, atol=1e-15)
    error_deg = np.rad2deg(np.array(readings) - q)
    assert 0.04 < error_deg.std() < 0.06
    context.SetTime(0.01 * 7)
    assert np.array_equal(dut.GetOutputPort("position_sensed").Eval(context), readings[7])


def test_proprioception_system_maps_limits_to_0_and_1():
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    dut = Proprioception(lim[:, 0], lim[:, 1])
    context = dut.CreateDefaultContext()
    dut.get_input_port().FixValue(context, lim[:, 0])
    np.testing.assert_allclose(dut.GetOutputPort("proprioception").Eval(context), 0.0)
    dut.get_input_port().FixValue(context, lim[:, 1])
    np.testing.assert_allclose(dut.GetOutputPort("proprioception").Eval(context), 1.0)


def test_hand_tracker_given_a_wrong_sized_image_goes_invalid_and_keeps_running(scenario):
    dut = HandTracker(scenario.eye.camera.width, scenario.eye.camera.height)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("color_image").FixValue(context, ImageRgba8U(100, 80))
    simulator = Simulator(dut, context)
    simulator.AdvanceTo(0.5)
    assert dut.GetOutputPort("valid").Eval(context)[0] == 0.0
    np.testing.assert_allclose(dut.GetOutputPort("hand_position").Eval(context), [0.5, 0.5])


class RecordingMeshcat:
    """Keeps what was asked of Meshcat: the last value of every property and transform."""

    def __init__(self):
        self.objects, self.properties, self.transforms = set(), {}, {}

    def SetObject(self, path, shape, rgba):
        self.objects.add(path)

    def SetTransform(self, path, X, time_in_recording=0.0):
        self.transforms[path] = X

    def SetProperty(self, path, name, value, time_in_recording=0.0):
        self.properties[(path, name)] = value


def test_taxels_light_in_meshcat_when_on_and_follow_the_hand():
    scenario = Scenario()
    station = MakeStation(scenario)
    plant = station.GetSubsystemByName("plant")
    table = TaxelTable.load(models_dir() / "icub_left_hand_taxels.csv").select(False)
    meshcat = RecordingMeshcat()
    dut = TaxelVisualizer(meshcat, table, plant)
    assert {f"/taxels/{i:03d}/on" for i in range(60)} <= meshcat.objects
    context = dut.CreateDefaultContext()
    lit = np.zeros(60)
    lit[[12, 13, 20]] = 1.0
    dut.GetInputPort("taxels").FixValue(context, lit)
    plant_context = plant.CreateDefaultContext()
    dut.GetInputPort("body_poses").FixValue(context, plant.get_body_poses_output_port().Eval(plant_context))
    dut.ForcedPublish(context)
    visible = [meshcat.properties[(f"/taxels/{i:03d}/on", "visible")] for i in range(60)]
    assert [i for i, v in enumerate(visible) if v] == [12, 13, 20]
    X_WH = plant.EvalBodyPoseInWorld(plant_context, plant.GetBodyByName("hand"))
    np.testing.assert_allclose(meshcat.transforms["/taxels"].GetAsMatrix4(), X_WH.GetAsMatrix4())
    lit[:] = 0.0
    dut.GetInputPort("taxels").FixValue(context, lit)
    dut.ForcedPublish(context)
    assert not any(meshcat.properties[(f"/taxels/{i:03d}/on", "visible")] for i in range(60))


@pytest.mark.slow
def test_taxels_are_drawn_on_the_hand_in_meshcat():
    scenario = Scenario()
    meshcat = Meshcat()
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    AddSenses(builder=builder, station=station, scenario=scenario, meshcat=meshcat)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.1)
    assert meshcat.HasPath("/taxels/000/on") and meshcat.HasPath("/taxels/059/off")


def _press_e4(scenario, with_touch: bool = False):
    """1.2 s of the scripted E4 press through the senses: the context after it, the taxels'
    log and (``with_touch``) the binarised touch's."""
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    senses = AddSenses(builder=builder, station=station, scenario=scenario)
    q0, command = press_plan(scenario, "E4")
    builder.AddSystem(command)
    builder.Connect(command.get_output_port(), station.GetInputPort("icub.velocity"))
    period = scenario.senses.skin.period
    taxels = _log(builder, senses.tactile_skin.GetOutputPort("taxels"), 60, period)
    touch = _log(builder, senses.tactile_binarizer.GetOutputPort("touch"), 1, period) if with_touch else None
    simulator = Simulator(builder.Build())
    set_arm_start(simulator, station, q0)
    simulator.AdvanceTo(1.2)
    return simulator.get_context(), taxels, touch


def _taxels_during_a_press(scenario):
    context, taxels, _ = _press_e4(scenario)
    return taxels.FindLog(context).data().T


@pytest.mark.slow
def test_a_force_threshold_keeps_the_taxels_off_until_the_contact_presses_that_hard():
    light, firm, impossible = (Scenario().noiseless() for _ in range(3))  # no blinking
    firm.senses.skin.min_force_n = 1.2  # the key's spring gives about 1 N; its stop more
    impossible.senses.skin.min_force_n = 100.0
    any_contact = _taxels_during_a_press(light).any(axis=1)
    pressed = _taxels_during_a_press(firm).any(axis=1)
    assert any_contact.sum() > pressed.sum() > 0
    assert not _taxels_during_a_press(impossible).any()


@pytest.mark.slow
def test_the_tracked_fingertip_marker_sits_on_the_projected_marker_while_babbling():
    """Issue #14, item 4: the FingertipTracker's point against the marker's point projected
    through the eye's model, over 10 s of the default babbling; how often the marker is seen."""
    scenario = Scenario()
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    senses = AddSenses(builder=builder, station=station, scenario=scenario)
    babbling = builder.AddSystem(BabblingSource(sample_primitives(scenario, 5)))
    builder.Connect(babbling.GetOutputPort("velocity"), station.GetInputPort("icub.velocity"))
    builder.Connect(babbling.GetOutputPort("command_timestamp"), station.GetInputPort("icub.command_timestamp"))
    period = scenario.senses.tracker.period
    dut = senses.fingertip_tracker
    point = _log(builder, dut.GetOutputPort("fingertip_position"), 2, period)
    seen = _log(builder, dut.GetOutputPort("fingertip_seen"), 1, period)
    valid = _log(builder, dut.GetOutputPort("fingertip_valid"), 1, period)
    depth = _log(builder, dut.GetOutputPort("fingertip_depth"), 1, period)
    joints = _log(builder, station.GetOutputPort("icub.position_measured"), 7, period)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(10.2)
    context = simulator.get_context()
    size = np.array([scenario.eye.camera.width, scenario.eye.camera.height], float)
    tracked = point.FindLog(context).data().T * size
    seen_now = seen.FindLog(context).data()[0] > 0.5
    known = valid.FindLog(context).data()[0] > 0.5
    marker = np.r_[fingertip_marker_point(), 1.0]
    projected = np.array(
        [
            project(X_WEye(scenario), (palm_pose(q) @ marker)[:3], *intrinsics(scenario))
            for q in joints.FindLog(context).data().T
        ]
    )
    # The log samples a plant step after each of the tracker's ticks (TRACKER_LEAD_S before it):
    # the joints logged with it moved the marker by under 0.1 px since the frame.
    error = np.linalg.norm(tracked[1:] - projected[1:], axis=1)
    print(f"marker seen on {100 * seen_now.mean():.0f}% of ticks; error median {np.median(error[seen_now[1:]]):.2f} px")
    assert seen_now.mean() > 0.8 and known[2:].all()
    assert np.median(error[seen_now[1:]]) < 2.0
    assert np.median(error[known[1:]]) < 4.0  # carried with the hand when hidden
    # The fingertip's depth (#22) against the marker's depth along the eye's axis, in mm: the
    # trial's 1 mm of noise and the bead's surface (3 mm of radius) in front of its centre.
    near, far = scenario.senses.tracker.depth_range_m
    sensed_mm = 1000 * (near + (far - near) * depth.FindLog(context).data()[0])
    X = X_WEye(scenario)
    true_mm = np.array(
        [1000 * (X[:3, 2] @ ((palm_pose(q) @ marker)[:3] - X[:3, 3])) for q in joints.FindLog(context).data().T]
    )
    depth_error = sensed_mm[1:] - true_mm[1:]
    print(
        f"depth error seen: median {np.median(depth_error[seen_now[1:]]):.2f} mm, "
        f"|.| 90th {np.percentile(np.abs(depth_error[seen_now[1:]]), 90):.2f}; carried: "
        f"median {np.median(depth_error[~seen_now[1:] & known[1:]]) if (~seen_now[1:] & known[1:]).any() else 0:.2f} mm"
    )
    seen_error = depth_error[seen_now[1:]]
    assert -6.0 < np.median(seen_error) < 0.0  # the bead's near surface, its centre 3 mm behind
    assert np.percentile(np.abs(seen_error - np.median(seen_error)), 90) < 2.5  # the noise and the bead's pixels
