"""The station: structure, kinematics against iKin, camera view, determinism."""

import numpy as np
import pytest
from pydrake.geometry import Capsule, Role
from pydrake.multibody.tree import ForceElementIndex, PrismaticSpring
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_mmimit import icub_constants as K
from drake_mmimit.errors import ScenarioError
from drake_mmimit.geometry import X_WEye, intrinsics
from drake_mmimit.kinematics import project
from drake_mmimit.plumbing import models_dir
from drake_mmimit.scenario import LoadScenario, Scenario
from drake_mmimit.station import MakeStation


def test_station_exports_instance_signal_ports(scenario):
    dut = MakeStation(scenario)
    inputs = {dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())}
    outputs = {dut.get_output_port(i).get_name() for i in range(dut.num_output_ports())}
    # Drake's driver convention: the command in, the command as applied echoed out.
    assert inputs == {"icub.velocity", "icub.command_timestamp"}
    assert {
        "icub.state_estimated",
        "icub.velocity_commanded",
        "camera.rgb_image",
        "keyboard.state",
        "contact_results",
    } <= outputs


def test_arm_has_seven_actuated_revolute_joints_with_ikin_names_and_limits(scenario):
    plant = MakeStation(scenario).GetSubsystemByName("plant")
    arm = plant.GetModelInstanceByName("icub")
    assert plant.num_positions(arm) == 7 and plant.num_actuated_dofs(arm) == 7
    for j, name in enumerate(K.ARM_JOINT_NAMES):
        joint = plant.GetJointByName(name, arm)
        assert joint.type_name() == "revolute"
        np.testing.assert_allclose(np.rad2deg(joint.position_lower_limits()[0]), K.ARM_LIMITS_DEG[j, 0])
        np.testing.assert_allclose(np.rad2deg(joint.position_upper_limits()[0]), K.ARM_LIMITS_DEG[j, 1])
        assert plant.GetJointActuatorByName(name, arm).joint().name() == name


def test_palm_frame_matches_ikin_at_reference_pose(scenario):
    plant = MakeStation(scenario).GetSubsystemByName("plant")
    context = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("icub")
    plant.SetPositions(context, arm, np.deg2rad([-30, 30, 0, 45, 0, 0, 0]))
    X_WH = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("hand", arm))
    assert np.linalg.norm(X_WH.translation() - [-0.304, -0.202, 0.026]) < 0.01


def test_keyboard_has_an_octave_of_spring_loaded_keys_with_a_10mm_stop(scenario):
    plant = MakeStation(scenario).GetSubsystemByName("plant")
    keyboard = plant.GetModelInstanceByName("keyboard")
    assert plant.num_positions(keyboard) == 13  # C4..C5: 8 white, 5 black
    joint = plant.GetJointByName("C4_joint", keyboard)
    assert joint.type_name() == "prismatic"
    np.testing.assert_allclose(joint.position_lower_limits(), [-0.010])
    elements = [plant.get_force_element(ForceElementIndex(i)) for i in range(plant.num_force_elements())]
    springs = [e for e in elements if isinstance(e, PrismaticSpring)]
    assert len(springs) == 13


def _render(dut, context):
    return dut.GetOutputPort("camera.rgb_image").Eval(context).data[:, :, :3].copy()


@pytest.mark.slow
def test_left_eye_sees_the_hand_at_home(scenario):
    dut = MakeStation(scenario)
    context = dut.CreateDefaultContext()
    plant = dut.GetSubsystemByName("plant")
    plant_context = plant.GetMyContextFromRoot(context)
    X_WH = plant.EvalBodyPoseInWorld(plant_context, plant.GetBodyByName("hand"))
    u, v = project(X_WEye(scenario), X_WH.translation(), *intrinsics(scenario))
    width, height = scenario.eye.camera.width, scenario.eye.camera.height
    assert 0 <= u < width and 0 <= v < height
    with_arm = _render(dut, context)
    assert with_arm.shape == (height, width, 3)

    # The same view without the arm's perception geometry.
    scene_graph = dut.GetSubsystemByName("scene_graph")
    sg_context = scene_graph.GetMyMutableContextFromRoot(context)
    arm = plant.GetModelInstanceByName("icub")
    for index in plant.GetBodyIndices(arm):
        for gid in plant.GetVisualGeometriesForBody(plant.get_body(index)):
            scene_graph.RemoveRole(sg_context, plant.get_source_id(), gid, Role.kPerception)
    without_arm = _render(dut, context)
    r, c = int(v), int(u)
    patch = np.s_[max(r - 5, 0) : r + 6, max(c - 5, 0) : c + 6]
    diff = np.abs(with_arm[patch].astype(int) - without_arm[patch].astype(int)).sum(axis=2)
    assert (diff > 30).mean() > 0.5


def _joint_trajectory(scenario, seconds=0.3):
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStation(scenario))
    v = np.deg2rad([10, -10, 5, 20, 10, 5, -5])
    source = builder.AddSystem(ConstantVectorSource(v))
    builder.Connect(source.get_output_port(), station.GetInputPort("icub.velocity"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    traj = []
    for t in np.arange(0.05, seconds + 1e-9, 0.05):
        simulator.AdvanceTo(t)
        traj.append(
            station.GetOutputPort("icub.state_estimated")
            .Eval(station.GetMyContextFromRoot(simulator.get_context()))
            .copy()
        )
    return np.array(traj)


@pytest.mark.slow
def test_same_scenario_and_seed_give_bit_identical_joint_trajectories(scenario):
    a = _joint_trajectory(scenario)
    b = _joint_trajectory(scenario)
    assert np.array_equal(a, b)
    assert np.ptp(a[:, 3]) > 0.01  # the arm did move


def test_shipped_scenario_loads():
    scenario = LoadScenario(filename=models_dir() / "scenarios" / "piano.yaml")
    assert scenario.arm.home_deg == Scenario().arm.home_deg


def test_missing_scenario_file_names_it(tmp_path):
    with pytest.raises(ScenarioError, match="does not exist"):
        LoadScenario(filename=tmp_path / "nope.yaml")


@pytest.mark.slow
def test_the_eye_draws_capsules_as_cylinders_and_its_image_barely_changes():
    """The speed-up of issue #10: no capsule left in the perception role, and the eye's
    home image within a grey level of the capsules' on average (under 2% of its pixels
    differ by more than 10 levels)."""
    images = {}
    for cylinders in (False, True):
        scenario = Scenario()
        scenario.eye.capsules_as_cylinders = cylinders
        dut = MakeStation(scenario)
        inspector = dut.GetSubsystemByName("scene_graph").model_inspector()
        capsules = [
            g for g in inspector.GetAllGeometryIds(Role.kPerception) if isinstance(inspector.GetShape(g), Capsule)
        ]
        assert bool(capsules) != cylinders
        context = dut.CreateDefaultContext()
        images[cylinders] = dut.GetOutputPort("camera.rgb_image").Eval(context).data[:, :, :3].astype(int)
    difference = np.abs(images[True] - images[False])
    assert difference.mean() < 1.0 and (difference.max(axis=2) > 10).mean() < 0.02
