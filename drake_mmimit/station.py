"""The scene of the paper as a Drake station: the iCub left arm, a piano keyboard and the
robot's left-eye camera (paper sections II-A and III).

``MakeStation(scenario)`` builds one Diagram holding the MultibodyPlant (arm and keyboard
with contact), SceneGraph with a headless VTK renderer, the left-eye RgbdSensor, the
arm's :class:`~drake_mmimit.arm.JointVelocityInterface` and the
:class:`~drake_mmimit.keyboard.KeyboardMonitor`, and exports every useful port as
``<instance>.<signal>``. The schema it is built from is :mod:`drake_mmimit.scenario`.
"""

import copy
import weakref

import numpy as np
from pydrake.geometry import (
    Capsule,
    Cylinder,
    GeometryInstance,
    MakeRenderEngineVtk,
    Meshcat,
    PerceptionProperties,
    RenderEngineVtkParams,
    Role,
)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer
from pydrake.systems.sensors import RgbdSensor

from drake_mmimit import icub_constants as K
from drake_mmimit.arm import JointVelocityInterface
from drake_mmimit.geometry import X_WEye, X_WKeyboard, arm_start_deg
from drake_mmimit.keyboard import KeyboardMonitor, KeyPressForces
from drake_mmimit.kinematics import palm_pose
from drake_mmimit.layout import NOTE_NAMES, PLAYING_TIP_GEOMETRY
from drake_mmimit.model_writer import TEACHER_SLIDE_NAMES, teacher_hand_sdf
from drake_mmimit.plumbing import (
    ARM_INSTANCE,
    ARM_URL,
    HAND_TEXTURE,
    KEYBOARD_INSTANCE,
    KEYBOARD_URL,
    PACKAGE_NAME,
    TEACHER_INSTANCE,
    ConfigureParser,
)
from drake_mmimit.scenario import Scenario, ValidateScenario
from drake_mmimit.viz import AddMeshcat

LOCKED_KP_FACTOR = 50.0  # our choice: a brake, not a servo
LOCKED_KD_FACTOR = 7.0
TEACHER_KP = 2000.0  # N/m per slide, our choice: 0.4 mm of lag under a key's 0.8 N
TEACHER_KD = 80.0  # N s/m


# ---------------------------------------------------------------------------- the station
def X_WTeacherBase(scenario: Scenario) -> RigidTransform:
    """Where the teacher's hand starts: the robot hand's pose at the home angles (the
    teacher shows from nearly the robot's point of view, paper section III)."""
    return RigidTransform(palm_pose(np.deg2rad(scenario.arm.home_deg)))


def _add_arm_and_keyboard(plant, parser, scenario: Scenario):
    """The arm (welded at its chest, gravity compensated, its servos' gains; a locked joint
    braked) and the keyboard (welded where the scenario puts it)."""
    arm = parser.AddModels(url=ARM_URL)[0]
    keyboard = parser.AddModels(url=KEYBOARD_URL)[0]
    plant.RenameModelInstance(arm, ARM_INSTANCE)
    plant.RenameModelInstance(keyboard, KEYBOARD_INSTANCE)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("chest", arm))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("keybed", keyboard), X_WKeyboard(scenario))
    if scenario.arm.gravity_compensated:
        plant.set_gravity_enabled(arm, False)
    for j, name in enumerate(K.ARM_JOINT_NAMES):
        # A locked (broken) joint is held by a brake: its servo made much stiffer.
        brake = name in scenario.arm.locked_joints
        kp = scenario.arm.kp[j] * (LOCKED_KP_FACTOR if brake else 1.0)
        kd = scenario.arm.kd[j] * (LOCKED_KD_FACTOR if brake else 1.0)
        plant.GetJointActuatorByName(name, arm).set_controller_gains(PdControllerGains(p=kp, d=kd))
    return arm, keyboard


def _add_teacher_hand(plant, parser, scenario: Scenario):
    """The teacher's hand on its three servoed slides, from where the robot's hand rests."""
    rgba = " ".join(f"{c:.4g}" for c in scenario.demonstration.teacher_rgba)
    sdf = teacher_hand_sdf(rgba, f"package://{PACKAGE_NAME}/{HAND_TEXTURE}")
    teacher_hand = parser.AddModelsFromString(sdf, "sdf")[0]
    plant.RenameModelInstance(teacher_hand, TEACHER_INSTANCE)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("teacher_base", teacher_hand), X_WTeacherBase(scenario))
    plant.set_gravity_enabled(teacher_hand, False)
    for name in TEACHER_SLIDE_NAMES:
        gains = PdControllerGains(p=TEACHER_KP, d=TEACHER_KD)
        plant.GetJointActuatorByName(name, teacher_hand).set_controller_gains(gains)
    return teacher_hand


def _add_arm_interface(builder, plant, arm, scenario: Scenario) -> None:
    """The arm's velocity interface and the arm's exported ports (``icub.*``)."""
    locked = [name in scenario.arm.locked_joints for name in K.ARM_JOINT_NAMES]
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    interface = builder.AddNamedSystem(
        f"{ARM_INSTANCE}.velocity_interface",
        JointVelocityInterface(
            lim[:, 0],
            lim[:, 1],
            np.deg2rad(scenario.arm.velocity_limit_deg_s),
            period=scenario.arm.servo_period,
            timeout=scenario.arm.command_timeout,
            locked=locked,
            max_following_error=np.deg2rad(scenario.arm.max_following_error_deg),
        ),
    )
    builder.Connect(plant.get_state_output_port(arm), interface.GetInputPort("state"))
    builder.Connect(interface.GetOutputPort("desired_state"), plant.get_desired_state_input_port(arm))
    builder.ExportInput(interface.GetInputPort("velocity"), f"{ARM_INSTANCE}.velocity")
    builder.ExportInput(interface.GetInputPort("command_timestamp"), f"{ARM_INSTANCE}.command_timestamp")
    builder.ExportOutput(plant.get_state_output_port(arm), f"{ARM_INSTANCE}.state_estimated")
    builder.ExportOutput(interface.GetOutputPort("desired_state"), f"{ARM_INSTANCE}.desired_state")
    builder.ExportOutput(interface.GetOutputPort("velocity_commanded"), f"{ARM_INSTANCE}.velocity_commanded")
    demux = builder.AddNamedSystem(f"{ARM_INSTANCE}.state_demux", Demultiplexer([7, 7]))
    builder.Connect(plant.get_state_output_port(arm), demux.get_input_port())
    builder.ExportOutput(demux.get_output_port(0), f"{ARM_INSTANCE}.position_measured")


def _add_press_forces(builder, plant, scene_graph, keyboard, scenario: Scenario) -> None:
    """KeyPressForces over the keyboard's bodies (the keys in note order, then the keybed),
    every geometry that is not the keyboard's a possible presser, named
    ``<instance>::<geometry>``; the playing one is the robot's middle fingertip."""
    inspector = scene_graph.model_inspector()
    rows = {name: k for k, name in enumerate(NOTE_NAMES)}
    bodies = {}
    for index in plant.GetBodyIndices(keyboard):
        name = plant.get_body(index).name()
        bodies[int(index)] = rows.get(name, len(NOTE_NAMES))  # the keybed (and its rails): the last row
    names, pressers = [], {}
    for gid in inspector.GetAllGeometryIds(Role.kProximity):
        if plant.GetBodyFromFrameId(inspector.GetFrameId(gid)).model_instance() == keyboard:
            continue
        pressers[gid] = len(names)
        names.append(inspector.GetName(gid))
    playing = f"{ARM_INSTANCE}::{PLAYING_TIP_GEOMETRY}"
    forces = builder.AddNamedSystem(
        f"{KEYBOARD_INSTANCE}.press_forces",
        KeyPressForces(
            bodies,
            pressers,
            names,
            names.index(playing) if playing in names else None,
            scenario.keyboard.monitor_period,
        ),
    )
    builder.Connect(plant.get_contact_results_output_port(), forces.GetInputPort("contact_results"))
    builder.ExportOutput(forces.GetOutputPort("press_forces"), f"{KEYBOARD_INSTANCE}.press_forces")


def _add_keyboard_monitor(builder, plant, keyboard, scenario: Scenario) -> None:
    """The keyboard's monitor (key travel -> notes) and the keyboard's exported ports."""
    kb = scenario.keyboard
    monitor = builder.AddNamedSystem(
        f"{KEYBOARD_INSTANCE}.monitor",
        KeyboardMonitor(NOTE_NAMES, K.KEY_DIP, kb.sound_fraction, kb.release_fraction, kb.monitor_period),
    )
    builder.Connect(plant.get_state_output_port(keyboard), monitor.GetInputPort("keyboard_state"))
    builder.ExportOutput(plant.get_state_output_port(keyboard), f"{KEYBOARD_INSTANCE}.state")
    for port in ("key_travel", "notes_sounding", "note_events"):
        builder.ExportOutput(monitor.GetOutputPort(port), f"{KEYBOARD_INSTANCE}.{port}")


def MakeStation(scenario: Scenario, meshcat: Meshcat | None = None, *, teacher: bool = False) -> Diagram:
    """The station Diagram of ``scenario``; with ``teacher``, the teacher's hand too.

    .. pydrake_system::

        name: station
        input_ports:
        - icub.velocity
        - icub.command_timestamp
        output_ports:
        - icub.state_estimated
        - icub.desired_state
        - icub.velocity_commanded
        - icub.position_measured
        - keyboard.state
        - keyboard.key_travel
        - keyboard.notes_sounding
        - keyboard.note_events
        - camera.rgb_image
        - camera.depth_image
        - contact_results
        - keyboard.press_forces
        - body_poses
        - query_object

    With ``teacher`` (the demonstration, section III) the teacher's hand is a model
    instance ``teacher`` of its own: the robot hand's shape, in ``demonstration.teacher_rgba``,
    on three PD-servoed slides from where the robot's hand rests (X_WTeacherBase); the
    station then also has the input ``teacher.desired_state`` (slide positions and
    velocities, 6) and the output ``teacher.state``, and the robot's arm starts at
    ``demonstration.arm_away_deg``, out of the camera's view.

    Subsystems are named ``plant``, ``scene_graph``, ``icub.velocity_interface``,
    ``keyboard.monitor`` and ``camera``. With ``meshcat``, Drake's MeshcatVisualizer and
    ContactVisualizer are added (see :mod:`drake_mmimit.viz`).
    """
    ValidateScenario(scenario)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = ConfigureParser(Parser(plant))
    arm, keyboard = _add_arm_and_keyboard(plant, parser, scenario)
    teacher_hand = _add_teacher_hand(plant, parser, scenario) if teacher else None
    plant.Finalize()
    # During the demonstration the robot's arm is out of the camera's view.
    start_deg = scenario.demonstration.arm_away_deg if teacher else arm_start_deg(scenario)
    plant.SetDefaultPositions(arm, np.deg2rad(start_deg))
    _add_arm_interface(builder, plant, arm, scenario)
    _add_keyboard_monitor(builder, plant, keyboard, scenario)
    if teacher_hand is not None:
        builder.ExportInput(plant.get_desired_state_input_port(teacher_hand), f"{TEACHER_INSTANCE}.desired_state")
        builder.ExportOutput(plant.get_state_output_port(teacher_hand), f"{TEACHER_INSTANCE}.state")
    _add_eye_camera(builder, plant, scene_graph, scenario)
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    # Added after the eye: added before it, this system (even with no event) changed the
    # runs' trajectories at the last bits, which contact amplified (measured).
    _add_press_forces(builder, plant, scene_graph, keyboard, scenario)
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    if meshcat is not None:
        AddMeshcat(builder, plant, scene_graph, meshcat)
    diagram = builder.Build()
    diagram.set_name("station")
    _BUILT_FROM[diagram] = copy.deepcopy(scenario)
    return diagram


#: Each station MakeStation built -> a copy of the scenario it was built from.
_BUILT_FROM: weakref.WeakKeyDictionary[Diagram, Scenario] = weakref.WeakKeyDictionary()


def StationScenario(station: Diagram) -> Scenario | None:
    """The scenario ``station`` was built from (a copy), or None when MakeStation did not build it:
    what the wiring compares with its own scenario."""
    try:
        return _BUILT_FROM.get(station)
    except TypeError:  # not weak-referenceable: not one of ours
        return None


def CapsulesAsCylinders(plant, scene_graph) -> int:
    """Gives the perception role of each of ``plant``'s capsules to a cylinder of the same
    radius, pose and properties, of the capsule's length plus one radius (the caps' mean
    extent). VTK tessellates capsules finely: with our arm's 25 a 320x240 frame costs 36-43
    ms, with the cylinders 10 ms, and the tracker's error is no worse
    (``benchmarks/bench_tracker.py``; a test bounds the image's change). Returns how many."""
    inspector = scene_graph.model_inspector()
    source = plant.get_source_id()
    swapped = 0
    for geometry in list(inspector.GetAllGeometryIds(Role.kPerception)):
        shape = inspector.GetShape(geometry)
        if not isinstance(shape, Capsule):
            continue
        found = inspector.GetPerceptionProperties(geometry)  # a reference: copy before removing
        properties = PerceptionProperties()
        for group in found.GetGroupNames():
            for name, value in found.GetPropertiesInGroup(group).items():
                if not properties.HasProperty(group, name):
                    properties.AddProperty(group, name, value.get_value())
        pose, frame = inspector.GetPoseInFrame(geometry), inspector.GetFrameId(geometry)
        name = inspector.GetName(geometry)
        scene_graph.RemoveRole(source, geometry, Role.kPerception)
        cylinder = Cylinder(shape.radius(), shape.length() + shape.radius())
        added = scene_graph.RegisterGeometry(source, frame, GeometryInstance(pose, cylinder, f"{name}_eye"))
        scene_graph.AssignRole(source, added, properties)
        swapped += 1
    return swapped


def _add_eye_camera(builder, plant, scene_graph, scenario: Scenario) -> RgbdSensor:
    eye = scenario.eye
    if eye.capsules_as_cylinders:
        CapsulesAsCylinders(plant, scene_graph)
    params = RenderEngineVtkParams()
    params.backend = eye.renderer_backend
    if not scene_graph.HasRenderer(eye.camera.renderer_name):
        scene_graph.AddRenderer(eye.camera.renderer_name, MakeRenderEngineVtk(params))
    color, depth = eye.camera.MakeCameras()
    X_WC = RigidTransform(X_WEye(scenario))
    world_id = plant.GetBodyFrameIdOrThrow(plant.world_body().index())
    sensor = builder.AddNamedSystem("camera", RgbdSensor(world_id, X_WC, color, depth))
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    builder.ExportOutput(sensor.color_image_output_port(), "camera.rgb_image")
    builder.ExportOutput(sensor.depth_image_32F_output_port(), "camera.depth_image")
    return sensor
