"""The scene of the paper as a Drake station: the iCub left arm, a piano keyboard and the
robot's left-eye camera (paper sections II-A and III).

``MakeStation(scenario)`` builds one Diagram holding the MultibodyPlant (arm and keyboard
with contact), SceneGraph with a headless VTK renderer, the left-eye RgbdSensor, the
arm's :class:`~drake_mmimit.arm.JointVelocityInterface` and the
:class:`~drake_mmimit.keyboard.KeyboardMonitor`, and exports every useful port as
``<instance>.<signal>``.
"""

import dataclasses
import importlib.resources
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed
from pydrake.geometry import (
    MakeRenderEngineVtk,
    Meshcat,
    RenderEngineVtkParams,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer
from pydrake.systems.sensors import CameraConfig, RgbdSensor

from drake_mmimit import icub_constants as K
from drake_mmimit.arm import JointVelocityInterface
from drake_mmimit.exploration.config import ExplorationConfig
from drake_mmimit.keyboard import KeyboardMonitor
from drake_mmimit.kinematics import eye_optical_frame, project
from drake_mmimit.model_writer import NOTE_NAMES
from drake_mmimit.senses import SensesConfig

ARM_INSTANCE = "icub"
KEYBOARD_INSTANCE = "keyboard"
RENDERER_NAME = "eye_renderer"
LOCKED_KP_FACTOR = 50.0  # our choice: a brake, not a servo
LOCKED_KD_FACTOR = 7.0


class ScenarioError(ValueError):
    """A scenario that cannot be built; the message names the field and what it expects."""


def models_dir() -> Path:
    """The folder of this project's models (``package://drake_mmimit/``)."""
    return Path(str(importlib.resources.files("drake_mmimit.models")))


def add_package(parser: Parser) -> None:
    parser.package_map().Add("drake_mmimit", str(models_dir()))


# ---------------------------------------------------------------------------- scenario
def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(time_step=0.002, discrete_contact_approximation="sap", contact_model="point")


def _default_camera_config() -> CameraConfig:
    c = CameraConfig()
    c.name = "camera"
    c.width, c.height = K.EYE_WIDTH, K.EYE_HEIGHT
    c.focal = CameraConfig.FocalLength(x=K.EYE_FX, y=K.EYE_FY)
    c.center_x, c.center_y = K.EYE_CX, K.EYE_CY
    c.fps = K.EYE_FPS
    c.clipping_near, c.clipping_far = 0.01, 5.0
    c.z_near, c.z_far = 0.05, 3.0
    c.renderer_name = RENDERER_NAME
    return c


@dataclass
class ArmConfig:
    """The iCub left arm: home pose, joint servo gains and the velocity interface.

    ``home_deg``: the 7 joint angles (shoulder pitch, roll, yaw, elbow, wrist prosup,
    pitch, yaw) the arm starts at, in degrees; our choice: palm down with the fingertips
    about 3 cm above the octave's middle. ``kp``/``kd`` are the joint servos' gains
    (N m/rad, N m s/rad). The arm's gravity is compensated, as the iCub's joint
    controllers do. ``locked_joints`` name joints held at their start angle (broken).
    """

    home_deg: list[float] = field(default_factory=lambda: [-14.0, 85.0, 59.0, 78.0, 1.0, -24.0, -19.0])
    kp: list[float] = field(default_factory=lambda: [30.0, 30.0, 20.0, 15.0, 3.0, 3.0, 3.0])
    kd: list[float] = field(default_factory=lambda: [3.0, 3.0, 2.0, 1.2, 0.1, 0.1, 0.1])
    velocity_limit_deg_s: float = K.VELOCITY_LIMIT_DEG_S
    command_timeout: float = K.COMMAND_TIMEOUT_S
    servo_period: float = 0.005
    max_following_error_deg: float = 10.0
    locked_joints: list[str] = field(default_factory=list)
    gravity_compensated: bool = True


@dataclass
class KeyboardConfig:
    """Where the keyboard is (root frame) and when a key sounds.

    (x, y, z) is the keyboard frame's origin: the front edge of the lowest key (C4), at its
    low-pitch side, on the white key tops; ``yaw_deg`` turns it about z. Our choice: key
    fronts at x = -0.22, keys along y from -0.29, tops at z = -0.02 (icub-facts.md).
    """

    x: float = -0.22
    y: float = -0.29
    z: float = -0.02
    yaw_deg: float = 0.0
    sound_fraction: float = K.KEY_SOUND_FRACTION
    release_fraction: float = 0.6
    monitor_period: float = 0.002


@dataclass
class EyeConfig:
    """The left-eye camera: head joint angles (deg) place it through iKin's eye chain;
    ``camera`` holds the image size, intrinsics and renderer (its X_PB must stay at
    identity: the pose comes from the head chain). Defaults: the iCub's calibrated
    320x240 left eye, looking at the keyboard (icub-facts.md)."""

    neck_pitch_deg: float = -15.5
    neck_roll_deg: float = 0.0
    neck_yaw_deg: float = 19.5
    eyes_tilt_deg: float = -35.0
    eye_pan_deg: float = 0.0
    camera: CameraConfig = field(default_factory=_default_camera_config)
    renderer_backend: str = ""  # "" lets VTK choose; "EGL" or "GLX" to force one

    def head_deg(self) -> list[float]:
        return [self.neck_pitch_deg, self.neck_roll_deg, self.neck_yaw_deg, self.eyes_tilt_deg, self.eye_pan_deg]


@dataclass
class Scenario:
    """Everything a run of the station needs; ``random_seed`` is the one seed from which
    every system's randomness is derived (the same seed gives the same numbers)."""

    random_seed: int = 0
    plant_config: MultibodyPlantConfig = field(default_factory=_default_plant_config)
    simulator_config: SimulatorConfig = field(default_factory=lambda: SimulatorConfig(target_realtime_rate=0.0))
    arm: ArmConfig = field(default_factory=ArmConfig)
    keyboard: KeyboardConfig = field(default_factory=KeyboardConfig)
    eye: EyeConfig = field(default_factory=EyeConfig)
    senses: SensesConfig = field(default_factory=SensesConfig)
    exploration: ExplorationConfig = field(default_factory=ExplorationConfig)


def LoadScenario(filename: str | Path | None = None, *, text: str | None = None) -> Scenario:
    """A Scenario from a YAML file (or text): defaults in code, overrides in YAML.

    Raises :class:`ScenarioError` with a one-line message for a missing or malformed file,
    an unknown key or a value the station cannot use.
    """
    if (filename is None) == (text is None):
        raise ScenarioError("LoadScenario: expected exactly one of filename or text")
    where = "scenario text"
    if filename is not None:
        path = Path(filename)
        where = str(path)
        if not path.is_file():
            raise ScenarioError(f"scenario file: {path} does not exist (expected a YAML file)")
        text = path.read_text()
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ScenarioError(f"{where}: malformed YAML: {' '.join(str(e).split())}") from None
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}: expected a mapping of Scenario fields, got {type(raw).__name__}")
    _check_keys(raw, Scenario, "")
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text, defaults=Scenario())
    except Exception as e:  # Drake's yaml errors are long and multi-line
        message = " ".join(str(e).split()) or type(e).__name__
        raise ScenarioError(f"{where}: {message}") from None
    ValidateScenario(scenario)
    return scenario


def _schema_fields(schema) -> dict | None:
    if dataclasses.is_dataclass(schema):
        return {f.name: f.type for f in dataclasses.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    if fields is not None:
        return {f.name: f.type for f in fields}
    return None


def _check_keys(raw: dict, schema, prefix: str) -> None:
    """Unknown keys, named by their dotted path (Drake's loader does not say where)."""
    fields = _schema_fields(schema)
    if fields is None:
        return
    for key, value in raw.items():
        if key not in fields:
            raise ScenarioError(f"{prefix}{key}: unknown key, expected one of {sorted(fields)}")
        if isinstance(value, dict) and _schema_fields(fields[key]) is not None:
            _check_keys(value, fields[key], f"{prefix}{key}.")


def ValidateScenario(scenario: Scenario) -> None:
    """Checks what YAML typing cannot; raises ScenarioError naming the field."""
    arm = scenario.arm
    lim = K.ARM_LIMITS_DEG
    for name, values in (("arm.home_deg", arm.home_deg), ("arm.kp", arm.kp), ("arm.kd", arm.kd)):
        if len(values) != 7:
            raise ScenarioError(f"{name}: expected 7 values (one per arm joint), got {len(values)}")
    home = np.asarray(arm.home_deg)
    for j, name in enumerate(K.ARM_JOINT_NAMES):
        if not lim[j, 0] <= home[j] <= lim[j, 1]:
            raise ScenarioError(
                f"arm.home_deg[{j}] ({name}): expected within [{lim[j, 0]}, {lim[j, 1]}] deg, got {home[j]}"
            )
    if np.any(np.asarray(arm.kp) <= 0) or np.any(np.asarray(arm.kd) < 0):
        raise ScenarioError("arm.kp/arm.kd: expected kp > 0 and kd >= 0")
    for name in arm.locked_joints:
        if name not in K.ARM_JOINT_NAMES:
            raise ScenarioError(f"arm.locked_joints: unknown joint {name!r}, expected one of {list(K.ARM_JOINT_NAMES)}")
    for fname in ("velocity_limit_deg_s", "command_timeout", "servo_period", "max_following_error_deg"):
        if getattr(arm, fname) <= 0:
            raise ScenarioError(f"arm.{fname}: expected > 0, got {getattr(arm, fname)}")
    kb = scenario.keyboard
    if not 0 < kb.release_fraction <= kb.sound_fraction < 1:
        raise ScenarioError(
            f"keyboard.sound_fraction/release_fraction: expected 0 < release <= sound < 1, "
            f"got {kb.sound_fraction} and {kb.release_fraction}"
        )
    cam = scenario.eye.camera
    if cam.width <= 0 or cam.height <= 0:
        raise ScenarioError(f"eye.camera.width/height: expected > 0, got {cam.width}x{cam.height}")
    if not np.allclose(cam.X_PB.GetDeterministicValue().GetAsMatrix4(), np.eye(4)):
        raise ScenarioError("eye.camera.X_PB: expected identity (the eye's pose comes from the head angles)")
    # The camera must look at the keyboard: the keyboard's centre in front and in the image.
    u, v = project(X_WEye(scenario), keyboard_centre(scenario), *intrinsics(scenario))
    if not (np.isfinite(u) and 0 <= u < cam.width and 0 <= v < cam.height):
        raise ScenarioError(
            "eye (neck_pitch_deg/neck_yaw_deg/eyes_tilt_deg/...): expected the keyboard in view, "
            f"its centre projects to ({u:.0f}, {v:.0f}) px outside the {cam.width}x{cam.height} image"
        )
    ex = scenario.exploration
    for name in ("vmin_deg_s", "vmax_deg_s"):
        if len(getattr(ex, name)) != 7:
            raise ScenarioError(
                f"exploration.{name}: expected 7 values (one per arm joint), got {len(getattr(ex, name))}"
            )
    for j, (lo, hi) in enumerate(zip(ex.vmin_deg_s, ex.vmax_deg_s, strict=True)):
        if lo > hi:
            raise ScenarioError(f"exploration.vmin_deg_s[{j}]: expected <= vmax_deg_s[{j}] = {hi}, got {lo}")
    for name in ("duration", "send_period"):
        if not getattr(ex, name) > 0:
            raise ScenarioError(f"exploration.{name}: expected > 0 s, got {getattr(ex, name)}")
    if ex.start < 0:
        raise ScenarioError(f"exploration.start: expected >= 0 s, got {ex.start}")
    if scenario.plant_config.time_step <= 0:
        raise ScenarioError("plant_config.time_step: expected > 0 (a discrete plant, for SAP and PD actuators)")
    if scenario.plant_config.discrete_contact_approximation not in ("sap", "lagged", "similar"):
        raise ScenarioError(
            "plant_config.discrete_contact_approximation: expected sap, lagged or similar (the arm's PD "
            f"actuators need a SAP-family solver), got {scenario.plant_config.discrete_contact_approximation!r}"
        )


def intrinsics(scenario: Scenario) -> tuple[float, float, float, float]:
    """(fx, fy, cx, cy) in pixels of the eye camera."""
    c = scenario.eye.camera
    return c.focal_x(), c.focal_y(), c.principal_point()[0], c.principal_point()[1]


def X_WEye(scenario: Scenario) -> np.ndarray:
    """Root-frame pose (4x4) of the left-eye optical frame from the scenario's head angles."""
    return eye_optical_frame(scenario.eye.head_deg())


def X_WKeyboard(scenario: Scenario) -> RigidTransform:
    kb = scenario.keyboard
    return RigidTransform(RollPitchYaw(0.0, 0.0, np.deg2rad(kb.yaw_deg)), [kb.x, kb.y, kb.z])


def keyboard_centre(scenario: Scenario) -> np.ndarray:
    octave = 8 * K.WHITE_KEY_PITCH
    return X_WKeyboard(scenario).multiply(np.array([-K.WHITE_KEY_LENGTH / 2, octave / 2, 0.0]))


# ---------------------------------------------------------------------------- the station
def MakeStation(scenario: Scenario, meshcat: Meshcat | None = None) -> Diagram:
    """The station Diagram of ``scenario``.

    .. pydrake_system::

        name: station
        input_ports:
        - icub.velocity_commanded
        - icub.command_timestamp
        output_ports:
        - icub.state_estimated
        - icub.position_measured
        - icub.desired_state
        - keyboard.state
        - keyboard.key_travel
        - keyboard.notes_sounding
        - keyboard.note_events
        - camera.rgb_image
        - camera.depth_image
        - contact_results
        - body_poses
        - query_object

    Subsystems are named ``plant``, ``scene_graph``, ``icub.velocity_interface``,
    ``keyboard.monitor`` and ``camera``. With ``meshcat``, Drake's MeshcatVisualizer and
    ContactVisualizer are added (see :mod:`drake_mmimit.viz`).
    """
    ValidateScenario(scenario)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = Parser(plant)
    add_package(parser)
    arm = parser.AddModels(url="package://drake_mmimit/icub_left_arm.sdf")[0]
    keyboard = parser.AddModels(url="package://drake_mmimit/piano_keyboard.sdf")[0]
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
    plant.Finalize()
    home = np.deg2rad(scenario.arm.home_deg)
    plant.SetDefaultPositions(arm, home)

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
    builder.ExportInput(interface.GetInputPort("velocity_commanded"), f"{ARM_INSTANCE}.velocity_commanded")
    builder.ExportInput(interface.GetInputPort("command_timestamp"), f"{ARM_INSTANCE}.command_timestamp")
    builder.ExportOutput(plant.get_state_output_port(arm), f"{ARM_INSTANCE}.state_estimated")
    builder.ExportOutput(interface.GetOutputPort("desired_state"), f"{ARM_INSTANCE}.desired_state")
    demux = builder.AddNamedSystem(f"{ARM_INSTANCE}.state_demux", Demultiplexer([7, 7]))
    builder.Connect(plant.get_state_output_port(arm), demux.get_input_port())
    builder.ExportOutput(demux.get_output_port(0), f"{ARM_INSTANCE}.position_measured")

    kb = scenario.keyboard
    monitor = builder.AddNamedSystem(
        f"{KEYBOARD_INSTANCE}.monitor",
        KeyboardMonitor(NOTE_NAMES, K.KEY_DIP, kb.sound_fraction, kb.release_fraction, kb.monitor_period),
    )
    builder.Connect(plant.get_state_output_port(keyboard), monitor.GetInputPort("keyboard_state"))
    builder.ExportOutput(plant.get_state_output_port(keyboard), f"{KEYBOARD_INSTANCE}.state")
    for port in ("key_travel", "notes_sounding", "note_events"):
        builder.ExportOutput(monitor.GetOutputPort(port), f"{KEYBOARD_INSTANCE}.{port}")

    _add_eye_camera(builder, plant, scene_graph, scenario)
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")

    if meshcat is not None:
        from drake_mmimit.viz import AddMeshcat

        AddMeshcat(builder, plant, scene_graph, meshcat)
    diagram = builder.Build()
    diagram.set_name("station")
    return diagram


def _add_eye_camera(builder, plant, scene_graph, scenario: Scenario) -> RgbdSensor:
    eye = scenario.eye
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


def scenario_dict(scenario: Scenario) -> dict:
    """A plain summary of the scenario (for results files)."""
    return {
        "random_seed": scenario.random_seed,
        "time_step": scenario.plant_config.time_step,
        "arm": dataclasses.asdict(scenario.arm),
        "keyboard": dataclasses.asdict(scenario.keyboard),
        "eye_head_deg": scenario.eye.head_deg(),
    }
