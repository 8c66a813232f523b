"""The exploration systems run unchanged on another robot (issue #4, item 6): a planar
3-joint arm seen by a camera above it, with proprioception and vision only."""

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from drake_mmimit.arm import velocity_interface_for
from drake_mmimit.experiments.explore import add_exploration, dataset_from_recorder
from drake_mmimit.exploration.babbling import ActuationPrimitives
from drake_mmimit.perception.hand_tracking import HandTracker
from drake_mmimit.perception.proprioception import Proprioception

LINK = 0.12


def _link(name, length, colour, texture="", width=0.03):
    tex = f"<drake:diffuse_map>{texture}</drake:diffuse_map>" if texture else ""
    return f"""
  <link name="{name}">
    <inertial><pose>{length / 2} 0 0 0 0 0</pose><mass>0.2</mass>
      <inertia><ixx>1e-4</ixx><iyy>3e-4</iyy><izz>3e-4</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
    <visual name="{name}_visual"><pose>{length / 2} 0 0 0 0 0</pose>
      <geometry><box><size>{length} {width} 0.02</size></box></geometry>
      <material><diffuse>{colour}</diffuse>{tex}</material></visual>
  </link>"""


def planar_arm_sdf(texture_uri: str) -> str:
    links = "".join(
        [
            _link("base", 0.02, "0.3 0.3 0.3 1"),
            _link("l1", LINK, "0.4 0.4 0.45 1"),
            _link("l2", LINK, "0.4 0.4 0.45 1"),
            _link("l3", 0.07, "0.93 0.78 0.62 1", texture_uri, width=0.05),
        ]
    )
    joints = ""
    for k, (parent, child) in enumerate((("base", "l1"), ("l1", "l2"), ("l2", "l3"))):
        x = 0.0 if k == 0 else LINK
        joints += f"""
  <joint name="j{k}" type="revolute"><parent>{parent}</parent><child>{child}</child>
    <pose relative_to="{parent}">{x} 0 0 0 0 0</pose>
    <axis><xyz>0 0 1</xyz>
      <limit><lower>-2</lower><upper>2</upper><effort>5</effort><velocity>2</velocity></limit></axis>
  </joint>"""
    body = links.replace('<link name="l1">', '<link name="l1"><pose relative_to="base">0 0 0 0 0 0</pose>')
    body = body.replace('<link name="l2">', f'<link name="l2"><pose relative_to="l1">{LINK} 0 0 0 0 0</pose>')
    body = body.replace('<link name="l3">', f'<link name="l3"><pose relative_to="l2">{LINK} 0 0 0 0 0</pose>')
    return f"""<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu"><model name="planar">{body}{joints}</model></sdf>"""


def test_exploration_builds_S_and_A_for_a_planar_3_joint_arm(tmp_path):
    from drake_mmimit.station import models_dir

    sdf = tmp_path / "planar.sdf"
    sdf.write_text(planar_arm_sdf(str(models_dir() / "hand_skin.png")))
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.002, discrete_contact_approximation="sap"), builder
    )
    arm = Parser(plant).AddModels(str(sdf))[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", arm))
    plant.set_gravity_enabled(arm, False)
    for k in range(3):
        plant.GetJointActuatorByName(f"j{k}", arm).set_controller_gains(PdControllerGains(p=5.0, d=0.3))
    plant.Finalize()
    plant.SetDefaultPositions(arm, [0.3, 0.6, 0.4])

    interface = builder.AddSystem(velocity_interface_for(plant, arm))
    builder.Connect(plant.get_state_output_port(arm), interface.GetInputPort("state"))
    builder.Connect(interface.GetOutputPort("desired_state"), plant.get_desired_state_input_port(arm))
    # A camera 0.35 m above the arm, looking straight down.
    scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    core = RenderCameraCore("vtk", CameraInfo(160, 120, 1.2), ClippingRange(0.05, 3.0), RigidTransform())
    camera = builder.AddSystem(
        RgbdSensor(
            plant.GetBodyFrameIdOrThrow(plant.world_body().index()),
            RigidTransform(RollPitchYaw(np.pi, 0, 0), [0.15, 0.15, 0.35]),
            ColorRenderCamera(core, False),
            DepthRenderCamera(core, DepthRange(0.06, 2.9)),
        )
    )
    builder.Connect(scene_graph.get_query_output_port(), camera.query_object_input_port())
    tracker = builder.AddSystem(HandTracker(160, 120, period=1 / 15))
    builder.Connect(camera.color_image_output_port(), tracker.GetInputPort("color_image"))
    demux = builder.AddSystem(Demultiplexer([3, 3]))
    builder.Connect(plant.get_state_output_port(arm), demux.get_input_port())
    proprioception = builder.AddSystem(Proprioception([-2, -2, -2], [2, 2, 2]))
    builder.Connect(demux.get_output_port(0), proprioception.get_input_port())

    primitives = ActuationPrimitives.sample(4, [-0.4] * 3, [0.4] * 3, 1.0, np.random.default_rng(0), start=0.2)
    _, recorder = add_exploration(
        builder,
        primitives,
        {"proprioception": proprioception.get_output_port(), "vision": tracker.GetOutputPort("hand_position")},
        interface.GetInputPort("velocity_commanded"),
        None,
        {"vision": tracker.GetOutputPort("valid")},
        send_period=0.05,
    )
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(primitives.end_time + 0.05)
    dataset = dataset_from_recorder(
        recorder, simulator.get_context(), ["j0", "j1", "j2"], [-2] * 3, [2] * 3, 1.0, {}, {"robot": "planar"}
    )
    assert dataset.blocks["proprioception"].shape == (3, 4)
    assert dataset.blocks["vision"].shape == (2, 4)
    assert dataset.A.shape == (3, 4)
    np.testing.assert_array_equal(dataset.A, primitives.A)
    assert dataset.valid.all()
    # Proprioception moved by about v d/2 / (upper - lower) (the servo lags a little).
    np.testing.assert_allclose(dataset.blocks["proprioception"], primitives.A * 0.5 / 4.0, atol=0.01)
    assert np.abs(dataset.blocks["vision"]).max() > 0.02  # the hand moved in the image
