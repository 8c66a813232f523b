"""The exploration systems and their outputs run unchanged on other robots (issue #4, item 6;
issue #7, item 7): planar 2- and 3-joint arms seen by a camera above them, with
proprioception and vision only (no touch), textured and plain-coloured hands."""

import numpy as np
import pytest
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

from drake_mmimit.arm import MakeJointVelocityInterface
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.exploration.primitives import ActuationPrimitives
from drake_mmimit.exploration.wiring import AddExploration
from drake_mmimit.imitation.controller import RangeSearchImitationController
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.imitation.inference import ModalityInference
from drake_mmimit.imitation.timing import Lookahead
from drake_mmimit.imitation.wiring import AddImitation
from drake_mmimit.perception.hand_tracking import HandTracker
from drake_mmimit.perception.optical_flow import FlowTrackerConfig
from drake_mmimit.perception.proprioception import Proprioception
from drake_mmimit.pipelines.explore import write_exploration
from drake_mmimit.plumbing import HAND_TEXTURE, models_dir
from drake_mmimit.scenario import ImitationConfig
from drake_mmimit.settings import NeighbourSettings, SearchSettings, SolveSettings

pytestmark = pytest.mark.slow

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


def planar_arm_sdf(num_joints: int, texture_uri: str) -> str:
    """A planar arm of ``num_joints`` revolute joints about z; its last link is the "hand"
    (skin-coloured, textured when ``texture_uri`` is given, plain otherwise)."""
    names = [f"l{k + 1}" for k in range(num_joints)]
    links = [_link("base", 0.02, "0.3 0.3 0.3 1")]
    for k, name in enumerate(names):
        last = k == num_joints - 1
        links.append(
            _link(
                name,
                0.07 if last else LINK,
                HAND if last else "0.4 0.4 0.45 1",
                texture_uri if last else "",
                width=0.05 if last else 0.03,
            )
        )
    body = "".join(links)
    joints = ""
    parents = ["base", *names[:-1]]
    for k, (parent, child) in enumerate(zip(parents, names, strict=True)):
        x = 0.0 if k == 0 else LINK
        body = body.replace(
            f'<link name="{child}">', f'<link name="{child}"><pose relative_to="{parent}">{x} 0 0 0 0 0</pose>'
        )
        joints += f"""
  <joint name="j{k}" type="revolute"><parent>{parent}</parent><child>{child}</child>
    <pose relative_to="{parent}">{x} 0 0 0 0 0</pose>
    <axis><xyz>0 0 1</xyz>
      <limit><lower>-2</lower><upper>2</upper><effort>5</effort><velocity>2</velocity></limit></axis>
  </joint>"""
    return f"""<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu"><model name="planar">{body}{joints}</model></sdf>"""


HAND = "0.93 0.78 0.62 1"
START = {2: [0.5, 0.9], 3: [0.3, 0.6, 0.4]}


def _planar_rig(tmp_path, num_joints: int, textured: bool):
    """A planar arm seen from above by a camera, with its velocity interface, the
    HandTracker and Proprioception: (builder, ports) before any method is added."""
    texture = str(models_dir() / HAND_TEXTURE) if textured else ""
    sdf = tmp_path / "planar.sdf"
    sdf.write_text(planar_arm_sdf(num_joints, texture))
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.002, discrete_contact_approximation="sap"), builder
    )
    arm = Parser(plant).AddModels(str(sdf))[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", arm))
    plant.set_gravity_enabled(arm, False)
    for k in range(num_joints):
        plant.GetJointActuatorByName(f"j{k}", arm).set_controller_gains(PdControllerGains(p=5.0, d=0.3))
    plant.Finalize()
    plant.SetDefaultPositions(arm, START[num_joints])

    interface = builder.AddSystem(MakeJointVelocityInterface(plant, arm))
    builder.Connect(plant.get_state_output_port(arm), interface.GetInputPort("state"))
    builder.Connect(interface.GetOutputPort("desired_state"), plant.get_desired_state_input_port(arm))
    # A camera 0.35 m above the arm, looking straight down.
    scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    core = RenderCameraCore("vtk", CameraInfo(WIDTH, HEIGHT, 1.2), ClippingRange(0.05, 3.0), RigidTransform())
    camera = builder.AddSystem(
        RgbdSensor(
            plant.GetBodyFrameIdOrThrow(plant.world_body().index()),
            RigidTransform(RollPitchYaw(np.pi, 0, 0), [0.12, 0.12, 0.35]),
            ColorRenderCamera(core, False),
            DepthRenderCamera(core, DepthRange(0.06, 2.9)),
        )
    )
    builder.Connect(scene_graph.get_query_output_port(), camera.query_object_input_port())
    # A plain, single-coloured hand needs the tracker's preset for untextured hands.
    flow = FlowTrackerConfig() if textured else FlowTrackerConfig.for_untextured([8, 55, 100], [24, 120, 255])
    tracker = builder.AddSystem(HandTracker(WIDTH, HEIGHT, period=1 / 15, config=flow))
    builder.Connect(camera.color_image_output_port(), tracker.GetInputPort("color_image"))
    demux = builder.AddSystem(Demultiplexer([num_joints, num_joints]))
    builder.Connect(plant.get_state_output_port(arm), demux.get_input_port())
    proprioception = builder.AddSystem(Proprioception([-2.0] * num_joints, [2.0] * num_joints))
    builder.Connect(demux.get_output_port(0), proprioception.get_input_port())
    ports = {
        "proprioception": proprioception.GetOutputPort("proprioception"),
        "vision": tracker.GetOutputPort("hand_position"),
        "vision_valid": tracker.GetOutputPort("valid"),
        "velocity": interface.GetInputPort("velocity"),
        "velocity_commanded": interface.GetOutputPort("velocity_commanded"),
    }
    return builder, ports


WIDTH, HEIGHT = 160, 120


def _explore_planar_arm(tmp_path, num_joints: int, textured: bool, n: int = 4):
    """Babbles a planar arm seen from above with proprioception and vision (no touch)."""
    builder, ports = _planar_rig(tmp_path, num_joints, textured)
    lower, upper = [-2.0] * num_joints, [2.0] * num_joints
    primitives = ActuationPrimitives.sample(
        n, [-0.4] * num_joints, [0.4] * num_joints, 1.0, np.random.default_rng(0), start=0.2
    )
    exploration = AddExploration(
        builder=builder,
        primitives=primitives,
        modality_ports={"proprioception": ports["proprioception"], "vision": ports["vision"]},
        velocity_input=ports["velocity"],
        validity_ports={"vision": ports["vision_valid"]},
        send_period=0.05,
        log_period=1 / 15,
        applied_command=ports["velocity_commanded"],
    )
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(primitives.end_time + exploration.send_period)
    run = exploration.run(
        simulator.get_context(),
        joint_names=[f"j{k}" for k in range(num_joints)],
        joint_lower=lower,
        joint_upper=upper,
        normalisation={"vision": {"kind": "image", "width": WIDTH, "height": HEIGHT}},
        provenance={"robot": f"planar{num_joints}"},
    )
    return primitives, run


@pytest.mark.parametrize("num_joints, textured", [(3, True), (2, False)])
def test_exploration_builds_S_and_A_and_writes_every_output_for_a_planar_arm_without_touch(
    tmp_path, num_joints, textured
):
    primitives, run = _explore_planar_arm(tmp_path, num_joints, textured)
    dataset = run.dataset
    assert dataset.modalities == ["proprioception", "vision"]
    assert dataset.blocks["proprioception"].shape == (num_joints, 4)
    assert dataset.blocks["vision"].shape == (2, 4)
    assert dataset.A.shape == (num_joints, 4)
    np.testing.assert_array_equal(dataset.A, primitives.A)
    assert dataset.valid.all()
    # Proprioception moved by about v d/2 / (upper - lower) (the servo lags a little).
    np.testing.assert_allclose(dataset.blocks["proprioception"], primitives.A * 0.5 / 4.0, atol=0.01)
    assert np.abs(dataset.blocks["vision"]).max() > 0.02  # the hand moved in the image
    assert run.valid("vision").mean() > 0.9  # tracked, textured or not

    summary = write_exploration(run, tmp_path / "out")
    for name in ("dataset.npz", "fig2_exploration.png", "fig4_visual_trajectories.png", "exploration.json"):
        assert (tmp_path / "out" / name).stat().st_size > 0, name
    assert summary["num_joints"] == num_joints and "primitives_changing_touch" not in summary
    assert summary["within_joint_limits"]
    assert SensorimotorDataset.load(tmp_path / "out" / "dataset.npz").equals(dataset)


def test_the_controller_references_and_inference_run_unchanged_on_the_planar_arm(tmp_path):
    """Issue #8, must-show 6, through AddImitation (issue #16): explore, then imitate a visual
    demonstration (below 5% of the image size), with the inference of vision from
    proprioception alongside."""
    _, run = _explore_planar_arm(tmp_path, 3, True, n=24)
    dataset = run.dataset
    builder, ports = _planar_rig(tmp_path, 3, True)
    start = 0.4
    # The demonstration: from where the hand starts, 12 px left and 8 px up over 3 s, then held
    # (towards the base: away from the straight arm, where its image Jacobian is singular).
    s0 = run.signals["vision"][int(np.argmax(run.valid("vision")))]
    times = np.arange(31) / 5.0
    ramp = np.clip(times / 3.0, 0.0, 1.0)
    path = s0[None, :] + np.outer(ramp, [-12.0 / WIDTH, -8.0 / HEIGHT])
    demonstration = Demonstration(times=times, vision=path, touch=np.zeros(len(times)), notes=[], rate_hz=5.0)
    inference = builder.AddSystem(
        ModalityInference(
            dataset,
            {"proprioception": None},
            "vision",
            SearchSettings(NeighbourSettings(k_nearest=10, include_return=True)),
            start=start,
            initial=run.signals["vision"][-1],  # where the hand was last seen
        )
    )
    builder.Connect(ports["proprioception"], inference.GetInputPort("proprioception"))
    dut = AddImitation(
        builder=builder,
        dataset=dataset,
        demonstration=demonstration,
        modality_ports={"vision": ports["vision"], "proprioception": ports["proprioception"]},
        validity_ports={"vision": ports["vision_valid"]},
        velocity_input=ports["velocity"],
        settings=_planar_settings(start),
        log_ports={"inferred": inference.GetOutputPort("vision_estimate")},
    )
    assert isinstance(dut.controller, RangeSearchImitationController) and dut.rows == {"vision": None}
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(dut.end_time)
    logged = dut.read(simulator.get_context())
    assert len(logged["time"]) == 30 and dut.counters(simulator.get_context())["void_searches"] == 0
    error = np.linalg.norm(logged["vision"] - logged["vision_reference"], axis=1)
    assert error.mean() < 0.05, error.mean()  # 5% of the image size, in its normalised units
    moved = logged["vision"][-1] - s0
    assert np.linalg.norm(moved * [WIDTH, HEIGHT]) > 8.0  # it did follow the target away
    # Inference ran on the same systems: its inferred change of vision follows the sensed one.
    inferred_change = logged["inferred"][-1] - logged["inferred"][0]
    sensed_change = logged["vision"][-1] - logged["vision"][0]
    assert np.all(np.isfinite(logged["inferred"])) and np.dot(inferred_change, sensed_change) > 0


def _planar_settings(start: float) -> ImitationConfig:
    """The planar arm's imitation: its hand in the image, the 20 nearest changes (returns too)
    fitting the local map, every 0.2 s from ``start``."""
    return ImitationConfig(
        modalities=["vision"],
        constrained_joints=[],
        search=SearchSettings(NeighbourSettings(k_nearest=20, include_return=True), SolveSettings(solver="jacobian")),
        period=0.2,
        start_s=start,
        lookahead="off",  # at their own time unless a test says otherwise (AddImitation reads the variant's)
    )


def _planar_imitation(tmp_path, dataset, s0, lookahead) -> dict[str, np.ndarray]:
    """The planar arm imitating a ramp of its hand in the image (as above), reading its
    references ``lookahead`` ahead (None: as every caller did before #23)."""
    builder, ports = _planar_rig(tmp_path, 3, True)
    times = np.arange(31) / 5.0
    path = s0[None, :] + np.outer(np.clip(times / 3.0, 0.0, 1.0), [-12.0 / WIDTH, -8.0 / HEIGHT])
    demonstration = Demonstration(times=times, vision=path, touch=np.zeros(len(times)), notes=[], rate_hz=5.0)
    extra = {} if lookahead is None else {"lookahead": lookahead}
    dut = AddImitation(
        builder=builder,
        dataset=dataset,
        demonstration=demonstration,
        modality_ports={"vision": ports["vision"]},
        validity_ports={"vision": ports["vision_valid"]},
        velocity_input=ports["velocity"],
        settings=_planar_settings(0.4),
        **extra,
    )
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(dut.end_time)
    return dut.read(simulator.get_context())


def test_with_lead_0_a_run_equals_the_run_without_lookahead_bit_for_bit_and_a_lead_reads_ahead(tmp_path):
    """#23 must-show 3: the lookahead changes nothing at lead 0; with a lead the controller
    reads the demonstration ahead (its run changes), while the log keeps the teacher's
    references at their own time (what the errors compare with)."""
    _, run = _explore_planar_arm(tmp_path, 3, True, n=24)
    s0 = run.signals["vision"][int(np.argmax(run.valid("vision")))]
    without = _planar_imitation(tmp_path, run.dataset, s0, None)
    zero = _planar_imitation(tmp_path, run.dataset, s0, Lookahead(references_s=0.0, press_s=0.0))
    assert sorted(without) == sorted(zero)
    assert all(np.array_equal(without[k], zero[k]) for k in without)
    ahead = _planar_imitation(tmp_path, run.dataset, s0, Lookahead(references_s=0.4))
    assert np.array_equal(ahead["vision_reference"], without["vision_reference"])  # the teacher's, as it was
    assert not np.allclose(ahead["vision"], without["vision"], rtol=0, atol=1e-6)
    # Ahead, the hand is nearer the teacher's reference on the ramp (it no longer lags it).
    ramp = (without["time"] > 0.8) & (without["time"] < 3.0)
    lag = lambda log: np.linalg.norm(log["vision"] - log["vision_reference"], axis=1)[ramp].mean()  # noqa: E731
    assert lag(ahead) < lag(without), (lag(ahead), lag(without))
