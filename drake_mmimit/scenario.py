"""The scenario: everything a run of the station needs, as typed dataclasses.

Defaults live in code; a YAML file overrides them (``LoadScenario``, Drake's typed loader).
Each part validates itself (``validate(prefix)``) and :func:`ValidateScenario` composes
the parts and adds the checks that span them (the camera must see the keyboard). Every
bad key, type or value is refused at load with a one-line :class:`ScenarioError` naming
the dotted field and what it expects.

The scene's geometry derived from a scenario (the eye's pose, its intrinsics, the
keyboard's pose) is :mod:`drake_mmimit.geometry`, below this module.
``DumpScenario`` is the inverse of ``LoadScenario`` (provenance that rebuilds the run).
"""

import copy
import dataclasses
import math
import types
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.sensors import CameraConfig

from drake_mmimit import icub_constants as K
from drake_mmimit.bounds import MAX_PIECE_S, MAX_PRIMITIVE_S, MAX_RATE_HZ
from drake_mmimit.errors import ConfigError, ScenarioError
from drake_mmimit.geometry import X_WEye, intrinsics, keyboard_centre
from drake_mmimit.kinematics import project
from drake_mmimit.melody import MelodyNote, check_tempo, check_tempo_changes, fastest_tempo, parse_melody
from drake_mmimit.perception.marker import MarkerConfig
from drake_mmimit.perception.optical_flow import FlowTrackerConfig
from drake_mmimit.plumbing import RENDERER_NAME
from drake_mmimit.score import DEFAULT_BEAT_TOLERANCE_S, DEFAULT_TOLERANCE_S
from drake_mmimit.settings import (
    DEFAULT_VARIANT,
    LOOKAHEADS,
    LearningSettings,
    NeighbourSettings,
    SearchSettings,
    Variant,
)
from drake_mmimit.teacher import TEACHER_MAX_SPEED_M_S, teacher_speeds, tempo_schedule

__all__ = [
    "ArmConfig",
    "DemonstrationConfig",
    "DumpScenario",
    "ExplorationConfig",
    "ImitationConfig",
    "EyeConfig",
    "KeyboardConfig",
    "LoadScenario",
    "Scenario",
    "SensesConfig",
    "SkinConfig",
    "TrackerConfig",
    "TrialNoiseConfig",
    "ValidateScenario",
]


def _fail(prefix: str, name: str, expected: str, got) -> None:
    raise ConfigError(f"{prefix}{name}: expected {expected}, got {got!r}")


def _check_vector(prefix: str, name: str, values, size: int, what: str = "one per arm joint") -> None:
    if len(values) != size:
        raise ConfigError(f"{prefix}{name}: expected {size} values ({what}), got {len(values)}")


# ---------------------------------------------------------------------------- the parts
def _default_plant_config() -> MultibodyPlantConfig:
    # 10 ms: half the physics' CPU of 5 ms, with every periodic event of a run (servo and
    # keyboard 10 ms, skin 20 ms, the eye at 5 Hz a step before each tick) on its grid, and the
    # learned press plays as it did at 5 ms (docs/decisions.md).
    return MultibodyPlantConfig(time_step=0.01, discrete_contact_approximation="sap", contact_model="point")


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
    pitch, yaw) the arm starts at, in degrees (plus the trial's ``noise.start_jitter_deg``);
    our choice: palm down with the fingertips about 3 cm above the octave's middle.
    ``kp``/``kd`` are the joint servos' gains (N m/rad, N m s/rad). The arm's gravity is
    compensated, as the iCub's joint controllers do. ``locked_joints`` name joints held at their start angle (broken).
    ``max_following_error_deg``: how far the servo's position reference may run ahead of the
    measured joint (the velocity interface clamps it): a bounded press (issue "The learned
    press"). It stands for the iCub's joint controllers, whose PID output is saturated in
    firmware: with the reference held within 1 deg of a finger the key's stop holds, a joint
    pushes with at most kp x 1 deg (0.52 N m at the shoulder, about 1.7 N at the fingertip)
    where 10 deg let the learned controller press at 10-45 N. Both controllers run on this arm;
    in free motion the reference follows within it (the servo tracks the commanded velocity).
    """

    home_deg: list[float] = field(default_factory=lambda: [-14.0, 85.0, 59.0, 78.0, 1.0, -24.0, -19.0])
    kp: list[float] = field(default_factory=lambda: [30.0, 30.0, 20.0, 15.0, 3.0, 3.0, 3.0])
    kd: list[float] = field(default_factory=lambda: [3.0, 3.0, 2.0, 1.2, 0.1, 0.1, 0.1])
    velocity_limit_deg_s: float = K.VELOCITY_LIMIT_DEG_S
    command_timeout: float = K.COMMAND_TIMEOUT_S
    servo_period: float = 0.01
    max_following_error_deg: float = 1.0
    locked_joints: list[str] = field(default_factory=list)
    gravity_compensated: bool = True

    def validate(self, prefix: str = "arm.") -> None:
        J = len(K.ARM_JOINT_NAMES)
        for name in ("home_deg", "kp", "kd"):
            _check_vector(prefix, name, getattr(self, name), J)
        lim = K.ARM_LIMITS_DEG
        for j, joint in enumerate(K.ARM_JOINT_NAMES):
            if not lim[j, 0] <= self.home_deg[j] <= lim[j, 1]:
                _fail(prefix, f"home_deg[{j}]", f"{joint} within [{lim[j, 0]}, {lim[j, 1]}] deg", self.home_deg[j])
            if not self.kp[j] > 0:
                _fail(prefix, f"kp[{j}]", "> 0 N m/rad", self.kp[j])
            if not self.kd[j] >= 0:
                _fail(prefix, f"kd[{j}]", ">= 0 N m s/rad", self.kd[j])
        for name in self.locked_joints:
            if name not in K.ARM_JOINT_NAMES:
                _fail(prefix, "locked_joints", f"names from {list(K.ARM_JOINT_NAMES)}", name)
        for name in ("velocity_limit_deg_s", "command_timeout", "servo_period", "max_following_error_deg"):
            if not getattr(self, name) > 0:
                _fail(prefix, name, "> 0", getattr(self, name))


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
    monitor_period: float = 0.01

    def validate(self, prefix: str = "keyboard.") -> None:
        if not 0 < self.sound_fraction < 1:
            _fail(prefix, "sound_fraction", "in (0, 1) of the key's dip", self.sound_fraction)
        if not 0 < self.release_fraction <= self.sound_fraction:
            _fail(prefix, "release_fraction", f"in (0, sound_fraction = {self.sound_fraction}]", self.release_fraction)
        if not self.monitor_period > 0:
            _fail(prefix, "monitor_period", "> 0 s", self.monitor_period)


@dataclass
class EyeConfig:
    """The left-eye camera: head joint angles (deg) place it through iKin's eye chain;
    ``camera`` holds the image size, intrinsics and renderer (its X_PB must stay at
    identity: the pose comes from the head chain). Defaults: the iCub's calibrated
    320x240 left eye, looking at the keyboard (icub-facts.md). ``capsules_as_cylinders``:
    what the eye renders (not what collides or what Meshcat shows), see below."""

    neck_pitch_deg: float = -15.5
    neck_roll_deg: float = 0.0
    neck_yaw_deg: float = 19.5
    eyes_tilt_deg: float = -35.0
    eye_pan_deg: float = 0.0
    camera: CameraConfig = field(default_factory=_default_camera_config)
    renderer_backend: str = ""  # "" lets VTK choose; "EGL" or "GLX" to force one
    # The eye draws each capsule as a cylinder of its length plus one radius (VTK
    # tessellates a capsule finely: 25 of them cost 36-43 ms a frame against 10 ms, measured
    # by benchmarks/bench_tracker.py); collision and Meshcat keep the capsules.
    capsules_as_cylinders: bool = True

    def head_deg(self) -> list[float]:
        return [self.neck_pitch_deg, self.neck_roll_deg, self.neck_yaw_deg, self.eyes_tilt_deg, self.eye_pan_deg]

    def validate(self, prefix: str = "eye.") -> None:
        cam = self.camera
        for name in ("width", "height"):
            if not getattr(cam, name) > 0:
                _fail(prefix, f"camera.{name}", "> 0 px", getattr(cam, name))
        if not cam.fps > 0:
            _fail(prefix, "camera.fps", "> 0 Hz", cam.fps)
        # The intrinsics against the image size (Drake's CameraInfo would refuse them deep in
        # MakeStation: "Center X (174.742) should lie in the range (0, 160)").
        for name, size in (("center_x", cam.width), ("center_y", cam.height)):
            centre = getattr(cam, name)
            if centre is not None and not 0 < centre < size:
                side = "width" if name == "center_x" else "height"
                raise ConfigError(
                    f"{prefix}camera.{name}: expected in (0, camera.{side} = {size}) px (set it with the image size), "
                    f"got {centre:g}"
                )
        focal = cam.focal_x(), cam.focal_y()
        if not all(np.isfinite(f) and f > 0 for f in focal):
            _fail(prefix, "camera.focal", "focal lengths > 0 px", focal)
        if not np.allclose(cam.X_PB.GetDeterministicValue().GetAsMatrix4(), np.eye(4)):
            raise ConfigError(f"{prefix}camera.X_PB: expected identity (the eye's pose comes from the head angles)")
        if self.renderer_backend not in ("", "EGL", "GLX"):
            _fail(prefix, "renderer_backend", "'', 'EGL' or 'GLX'", self.renderer_backend)


#: the rates a piece is played at (Hz), slowest first: the paper's 5 Hz and faster ones whose
#: periods are whole multiples of the plant's 10 ms step, up to the iCub eye's 30 frames a second
PIECE_RATES_HZ = (5.0, 10.0, 20.0, 25.0)
#: how many eye frames and control ticks the piece's rate gives its shortest note, at least
TICKS_PER_NOTE = 20

#: how long before each sample (babbling's, the demonstration's) or control tick the eye's
#: frame is taken when the eye ticks at their rate (s): one plant step
TRACKER_LEAD_S = 0.01


@dataclass
class TrackerConfig:
    """HandTracker: its rate (the camera renders only on these ticks, at ``offset`` + k
    ``period``) and the flow core. The default: the controller's 5 Hz, each frame a plant step
    (:data:`TRACKER_LEAD_S`) before its tick (``imitation.start_s`` + k ``imitation.period``)
    and before the demonstration's samples (the paper samples at about 5 Hz, section III-B):
    the controller acts on a frame 10 ms old where at 15 Hz it acted on one 67 ms old, and the
    eye renders a third of the frames (the hand tracker's displacements follow the projected
    hand at 5 Hz as well as at 15: ``benchmarks/bench_tracker.py``, docs/decisions.md).
    ``marker``: the FingertipTracker's colour range for the playing fingertip's marker;
    ``depth_range_m``: (near, far), the depths the fingertip's depth is normalised by,
    (z - near) / (far - near) (our choice: 0.2-0.6 m, the arm's reach seen from the eye, so
    that 1 cm of depth is 0.025, about as much as the 6-7 px it moves the marker in the image
    at the keyboard)."""

    period: float = 0.2
    offset: float = 0.2 - TRACKER_LEAD_S
    flow: FlowTrackerConfig = field(default_factory=FlowTrackerConfig)
    marker: MarkerConfig = field(default_factory=MarkerConfig)
    depth_range_m: list[float] = field(default_factory=lambda: [0.2, 0.6])

    def validate(self, prefix: str = "senses.tracker.") -> None:
        if not self.period > 0:
            _fail(prefix, "period", "> 0 s", self.period)
        if not 0 <= self.offset < self.period:
            _fail(prefix, "offset", f"in [0, period = {self.period:g}) s", self.offset)
        near_far = self.depth_range_m
        if len(near_far) != 2 or not all(np.isfinite(near_far)) or not 0 <= near_far[0] < near_far[1]:
            _fail(prefix, "depth_range_m", "[near, far] m with 0 <= near < far", near_far)
        self.flow.validate(f"{prefix}flow.")
        self.marker.validate(f"{prefix}marker.")


@dataclass
class SkinConfig:
    """TactileSkin and TactileBinarizer (the paper's p_l, p and p~): the skin's period,
    whether the palm is sensed, and the binarizer's window (samples) and threshold (the
    skin's blinking is trial noise: ``noise.taxel_blink_probability``). ``min_force_n``: the contact force a
    taxel needs to respond (0: any contact)."""

    period: float = 0.02
    include_palm: bool = False
    min_force_n: float = 0.0
    window: int = 10
    threshold: float = 0.1

    def validate(self, prefix: str = "senses.skin.") -> None:
        if not self.period > 0:
            _fail(prefix, "period", "> 0 s", self.period)
        if not self.window >= 1:
            _fail(prefix, "window", ">= 1 sample", self.window)
        if not self.min_force_n >= 0:
            _fail(prefix, "min_force_n", ">= 0 N", self.min_force_n)
        if not 0 < self.threshold < 1:
            _fail(prefix, "threshold", "in (0, 1)", self.threshold)


@dataclass
class TrialNoiseConfig:
    """What makes one trial differ from another besides its babbling: the sensors'
    noise and the arm's start, each drawn from the scenario's ``random_seed`` (the same seed
    gives the same run bit for bit; :meth:`Scenario.noiseless` sets them all to 0, and the
    runs are then those of the code before trial noise, a test proves it).

    ``pixel_std``: Gaussian noise on each colour channel of each pixel of the eye's image,
    in grey levels of 255, new at every frame (what both trackers see; the frames a run
    records stay clean). Our choice, 2.0: under 1% of the range, the order of the temporal
    noise of a machine-vision CCD at moderate gain.
    ``encoder_std_deg``: Gaussian noise on each joint angle the robot senses (its
    proprioception, and the baseline's joint reading), new at every reading; the servos
    and the logged trajectories use the true angles. Our choice, 0.05 deg: about half a
    count of a 12-bit absolute encoder (0.088 deg a count).
    ``taxel_blink_probability``: each taxel flips per skin tick with this probability
    (the capacitive skin's spurious readings); the binarizer's window absorbs it. Our
    choice, 0.01: 0.6 of the fingertips' 60 taxels a tick, a tenth of the touch threshold.
    ``start_jitter_deg``: the arm starts at ``arm.home_deg`` plus a uniform draw in
    +-this on each joint (within its limits), as when the arm is homed by position control
    before each trial. Our choice, 1.0 deg: about 5 mm at the fingertip.
    ``depth_std_mm``: Gaussian noise on each reading of the fingertip's depth, new at every
    tick. The iCub sees depth by stereo: at the keyboard (0.39 m) its eyes (68 mm apart,
    f = 257 px) give 45 px of disparity, and a disparity matched to 0.1 px is 0.9 mm of depth;
    our choice, 1.0 mm (the single RgbdSensor's depth is exact).
    """

    pixel_std: float = 2.0
    encoder_std_deg: float = 0.05
    taxel_blink_probability: float = 0.01
    start_jitter_deg: float = 1.0
    depth_std_mm: float = 1.0

    def validate(self, prefix: str = "noise.") -> None:
        for name, top in (
            ("pixel_std", 64.0),
            ("encoder_std_deg", 5.0),
            ("start_jitter_deg", 10.0),
            ("depth_std_mm", 20.0),
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and 0 <= value <= top):
                _fail(prefix, name, f"in [0, {top:g}] (0: none)", value)
        if not 0 <= self.taxel_blink_probability < 0.5:
            _fail(prefix, "taxel_blink_probability", "in [0, 0.5) (0: none)", self.taxel_blink_probability)


@dataclass
class SensesConfig:
    """The robot's senses (paper section II-A): vision's tracker and touch's skin."""

    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    skin: SkinConfig = field(default_factory=SkinConfig)

    def validate(self, prefix: str = "senses.") -> None:
        self.tracker.validate(f"{prefix}tracker.")
        self.skin.validate(f"{prefix}skin.")


def babbling_tracker_period(exploration: "ExplorationConfig") -> float:
    """The trackers' period while babbling: the largest that is at most ``tracker_period``
    and divides d/2 (so that a frame precedes each sample, :func:`babbling_tracker_offset`),
    on a 1 us grid; 0 when ``tracker_period`` is 0 (the senses' rate)."""
    if not exploration.tracker_period:
        return 0.0
    us = lambda t: int(round(t * 1e6))  # noqa: E731
    half = us(exploration.duration / 2)
    return half / math.ceil(half / us(exploration.tracker_period)) / 1e6


def babbling_tracker_offset(exploration: "ExplorationConfig") -> float:
    """The trackers' first tick while babbling: :data:`TRACKER_LEAD_S` before the first
    sample (``start``), less whole periods."""
    period = babbling_tracker_period(exploration)
    return round((exploration.start - TRACKER_LEAD_S) % period, 9)


@dataclass
class ExplorationConfig:
    """Babbling (paper sections II-A and III): primitive duration d, per-joint velocity
    ranges and timing.

    ``vmin_deg_s``/``vmax_deg_s``: the "biased uniform distributions, bounded by safe
    minimum and maximum velocities" of section III, per arm joint in deg/s. Our defaults:
    at most 10 deg/s (the public iCub babbling module caps at 20), biased so that the first
    half-stroke more often lowers the hand (shoulder pitch and yaw, wrist pitch positive)
    and some primitives reach the keys 3 cm below the home pose; every primitive returns.
    ``start``: the first t0, after the tracker has locked on to the hand. ``send_period``:
    how often the command is sent, at most; the wiring uses the largest divisor of d/2
    that is no longer (see :func:`drake_mmimit.exploration.wiring.send_period_for`).
    ``tracker_period``: the eye's and the trackers' period while babbling, at most (the
    largest that divides d/2, :func:`babbling_tracker_period`; 0: the senses'
    ``senses.tracker.period``), each frame :data:`TRACKER_LEAD_S` before a sample. Babbling
    records S only at the half-strokes' ends: our default, 1.0 s, renders one frame per
    sample, and the learned press plays the same on datasets babbled with it as with a 5 Hz
    eye (docs/decisions.md). A hidden fingertip marker is carried with the hand centre of its
    own frame (that of the frame before would be a whole period old at a slow eye).
    ``segment_primitives``: babbling runs in segments of this many primitives, each from
    the arm's start (0: one run), so that a long babbling can run on several processes
    (``drake-mmimit piano`` runs them side by side); primitive i is in segment i // this,
    whatever N is (see :func:`drake_mmimit.pipelines.explore.babbling_segments`).
    ``segment_offsets_deg``: where each segment starts, as joint offsets (deg, one per arm
    joint) from ``arm.home_deg``, segment k at offset k modulo their number (empty: every
    segment at home): the experimenter homes the arm at a few postures before babbling, so
    that N = 50 primitives cover the octave and not a patch of it around one posture (issue
    "The learned press": from home alone, 37 x 44 px of the ~130 px the octave spans). Our
    choice, derived with numpy forward kinematics like the home pose: home, then the playing
    pad 6 cm towards C4 and towards C5, then 3 cm each way, at home's height and hand
    orientation, the shoulder yaw (the joint the imitation holds) at home.
    """

    duration: float = 2.0
    tracker_period: float = 1.0
    segment_primitives: int = 10
    segment_offsets_deg: list[list[float]] = field(
        default_factory=lambda: [
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [3.6, 1.9, 0.0, -11.8, -3.4, -2.8, -3.0],
            [-4.5, -5.2, 0.0, 18.8, 11.9, 7.1, 23.5],
            [2.1, 1.4, 0.0, -6.2, -2.6, -1.7, -3.0],
            [-1.5, -1.1, 0.0, 10.8, 5.8, 2.2, 12.5],
        ]
    )
    vmin_deg_s: list[float] = field(default_factory=lambda: [-5.0, -6.0, -5.0, -6.0, -8.0, -6.0, -8.0])
    vmax_deg_s: list[float] = field(default_factory=lambda: [10.0, 6.0, 8.0, 6.0, 8.0, 10.0, 8.0])
    start: float = 0.2
    send_period: float = 0.05

    def validate(self, prefix: str = "exploration.", num_joints: int = len(K.ARM_JOINT_NAMES)) -> None:
        _check_vector(prefix, "vmin_deg_s", self.vmin_deg_s, num_joints)
        _check_vector(prefix, "vmax_deg_s", self.vmax_deg_s, num_joints)
        for j, (lo, hi) in enumerate(zip(self.vmin_deg_s, self.vmax_deg_s, strict=True)):
            if not np.isfinite(lo) or not np.isfinite(hi):
                _fail(prefix, f"vmin_deg_s[{j}]/vmax_deg_s[{j}]", "finite deg/s", (lo, hi))
            if lo > hi:
                _fail(prefix, f"vmin_deg_s[{j}]", f"<= vmax_deg_s[{j}] = {hi}", lo)
        if not 0 < self.duration <= MAX_PRIMITIVE_S:
            _fail(prefix, "duration", f"d in (0, {MAX_PRIMITIVE_S:g}] s", self.duration)
        if not 0 < self.send_period <= self.duration / 2:
            _fail(prefix, "send_period", f"in (0, d/2 = {self.duration / 2}] s", self.send_period)
        if not self.start >= 0:
            _fail(prefix, "start", ">= 0 s", self.start)
        if not (self.tracker_period == 0 or self.tracker_period >= 10 * TRACKER_LEAD_S):
            _fail(prefix, "tracker_period", f"0 (the senses') or >= {10 * TRACKER_LEAD_S:g} s", self.tracker_period)
        if not (isinstance(self.segment_primitives, int) and self.segment_primitives >= 0):
            _fail(prefix, "segment_primitives", "a whole number >= 0 (0: one run)", self.segment_primitives)
        for k, offsets in enumerate(self.segment_offsets_deg):
            _check_vector(prefix, f"segment_offsets_deg[{k}]", offsets, num_joints)
            if not all(np.isfinite(offsets)) or max(abs(o) for o in offsets) > 60.0:
                _fail(prefix, f"segment_offsets_deg[{k}]", "finite offsets within +-60 deg of home", offsets)


#: the rest recorded after the teacher's last lift when ``demonstration.points`` is 0 (s)
REST_AFTER_S = 4.2


@dataclass
class DemonstrationConfig:
    """The teacher's demonstration (paper section III): the piece (``keys``: the paper's
    two notes by default, or any melody in the octave, :mod:`drake_mmimit.melody`: notes
    with an optional hold, ``E4:1.5``, and rests, ``R``), the path of the teacher's hand
    over it, and how the robot records it.  The teacher's hand starts where the robot's
    hand rests (its playing pad at the home pose), waits ``lead_in_s``, moves in
    ``move_s`` to ``clearance_m`` above key A, presses in ``press_s`` down to
    ``press_depth_m`` below its top (the key sounds at 7 mm and stops at its 10 mm dip:
    8.5 mm presses it without winding up against the stop), holds ``hold_s`` (or the
    note's own hold), lifts in ``press_s``, moves across to the next key the same way (a
    repeated key: lifts and presses it again), presses, holds, lifts, and so on; a rest
    holds the hand lifted. With one key (section III-C's task: one note, held in
    constant contact) it stops after the first lift.

    **At a tempo** (``tempo_bpm`` > 0, e.g. 60; 0, the default, is the paper's slow
    task above): ``keys`` hold note values in beats (``E4`` one beat, ``E4:0.5`` half), and
    the teacher presses each note on its beat and holds it for its value, the press and the
    lift taking ``tempo_press_beats`` of a beat each and the move to the next key
    ``tempo_move_beats`` (of the shortest note, when shorter than a beat), the finger
    ``tempo_clearance_m`` above the keys between notes (a pianist's few millimetres), and
    pressing ``tempo_press_depth_m`` below the key's top (9.5 mm: through the key's sounding
    point at 7 mm while still coming down, so that every note sounds on its beat, 3-10 ms
    early, after a move or re-struck alike; at 8.5 mm, the slow task's depth, the finger's
    servoed slides, 2 mm behind at the bottom of the press, settle onto the sounding point, and
    a note after a move sounds 30-60 ms after its beat: docs/results.md); the approach to the
    first key takes ``move_s`` from rest. At 60 beats a minute a crotchet is
    pressed in 0.15 s, held 0.35 s and lifted in 0.15 s, and the finger moves across in
    0.35 s. The pad moves at most ``TEACHER_MAX_SPEED_M_S`` (2 m/s); a tempo that needs more is
    refused. At a tempo, with ``rate_from_piece`` (the default), the eye, the
    demonstration's samples and the imitation's control run at the piece's rate
    (:func:`piece_rate_hz`: 20 ticks to its shortest note, at most the iCub eye's 30 frames
    a second; 20 Hz at 60 beats a minute, 25 Hz at 120) in place of ``rate_hz``,
    ``senses.tracker.period`` and ``imitation.period`` (:func:`at_piece_rate`). The robot's eye records ``points``
    samples at ``rate_hz`` (the paper: 135 points at about 5 Hz; 0: as many as the path
    needs, N_target growing with the melody), from ``record_start_s`` (once the tracker
    sees the hand). Meanwhile the robot's arm is at ``arm_away_deg``, out of the
    camera's view. ``teacher_rgba``: the teacher hand's colour (default: the robot
    hand's skin); ``tracker_hsv_low``/``tracker_hsv_high``: the tracker's colour range
    for it (empty: the robot's, ``senses.tracker.flow``).
    """

    keys: list[str] = field(default_factory=lambda: ["F4", "G4"])
    lead_in_s: float = 1.0
    move_s: float = 5.0
    press_s: float = 1.5
    hold_s: float = 3.0
    clearance_m: float = 0.025
    press_depth_m: float = 0.0085
    points: int = 135
    rate_hz: float = 5.0
    record_start_s: float = 0.4
    arm_away_deg: list[float] = field(default_factory=lambda: [5.0, 10.0, 0.0, 6.0, 0.0, 0.0, 0.0])
    teacher_rgba: list[float] = field(default_factory=lambda: [0.93, 0.78, 0.62, 1.0])
    tracker_hsv_low: list[int] = field(default_factory=list)
    tracker_hsv_high: list[int] = field(default_factory=list)
    # A teacher who varies: with ``vary`` every leg of the path takes its duration times
    # U(1 - timing_jitter, 1 + timing_jitter) and every key is pressed U(-target_jitter_m,
    # +target_jitter_m) off its point along and across the keys, drawn from the scenario's
    # seed (a human's repeat of the same two notes; our bounds: +-10% and +-2 mm, a tenth of
    # a key's width). The experiments' --demonstration-per-repetition records one such
    # demonstration per repetition, tracked afresh; off, the teacher plays the path exactly.
    vary: bool = False
    timing_jitter: float = 0.1
    target_jitter_m: float = 0.002
    tempo_bpm: float = 0.0
    # The piece's tempo map after its first tempo (a MIDI file's): [beat, bpm] pairs, beats
    # counted from the first note's onset, from which on the piece goes at bpm. Each note lasts
    # its beats under the map; what one value must serve (the press and move times, the beat
    # tolerance, the controllers' pace) takes the fastest tempo. Empty: tempo_bpm throughout.
    tempo_changes: list[list[float]] = field(default_factory=list)
    tempo_press_beats: float = 0.15
    tempo_move_beats: float = 0.35
    tempo_clearance_m: float = 0.01
    tempo_press_depth_m: float = 0.0095
    rate_from_piece: bool = True

    @property
    def unit(self) -> str:
        """What a note's value counts: "seconds" (the paper's slow task) or "beats"."""
        return "beats" if self.tempo_bpm > 0 else "seconds"

    @property
    def fastest_tempo_bpm(self) -> float:
        """The piece's fastest tempo (``tempo_bpm`` without a tempo map; 0: the slow task)."""
        return fastest_tempo(self.tempo_bpm, self.tempo_changes)

    def melody(self) -> list[MelodyNote]:
        """``keys`` as notes and rests (:func:`~drake_mmimit.melody.parse_melody`)."""
        return parse_melody(self.keys, "demonstration.keys", self.unit)

    def path_seconds(self) -> float:
        """How long the teacher's path takes, lead-in to the last lift (or rest); with
        ``vary``, the longest it can take."""
        if self.tempo_bpm > 0:
            total = tempo_schedule(self).end_s
        else:
            total = self.lead_in_s
            for note in self.melody():
                hold = self.hold_s if note.value is None else note.value
                total += hold if note.is_rest else self.move_s + 2 * self.press_s + hold
        return total * (1 + self.timing_jitter) if self.vary else total

    def record_points(self) -> int:
        """N_target: ``points``, or with ``points`` = 0 as many as cover the path and
        :data:`REST_AFTER_S` of rest at ``rate_hz`` (135 for the paper's two notes)."""
        if self.points:
            return int(self.points)
        return int(math.ceil((self.path_seconds() + REST_AFTER_S - self.record_start_s) * self.rate_hz - 1e-9)) + 1

    def record_seconds(self) -> float:
        """The time of the last recorded sample."""
        return self.record_start_s + (self.record_points() - 1) / self.rate_hz

    def validate(self, prefix: str = "demonstration.") -> None:
        if self.tempo_bpm != 0:
            check_tempo(f"{prefix}tempo_bpm", self.tempo_bpm)
        if self.tempo_changes and self.tempo_bpm <= 0:
            _fail(prefix, "tempo_changes", "none for the paper's slow task (tempo_bpm 0)", self.tempo_changes)
        check_tempo_changes(f"{prefix}tempo_changes", self.tempo_changes)
        self.melody()  # one line naming a bad note (or an empty melody)
        for name in ("move_s", "press_s", "hold_s", "lead_in_s", "record_start_s"):
            if not 0 <= getattr(self, name) <= MAX_PIECE_S:
                _fail(prefix, name, f"seconds in [0, {MAX_PIECE_S:g}] (a run lasts at most that)", getattr(self, name))
        for name in ("move_s", "press_s", "hold_s", "clearance_m", "press_depth_m", "tempo_clearance_m"):
            if not getattr(self, name) > 0:
                _fail(prefix, name, "> 0", getattr(self, name))
        sounds, stop = K.KEY_SOUND_FRACTION * K.KEY_DIP, K.KEY_DIP
        if not sounds < self.tempo_press_depth_m < stop:
            _fail(
                prefix,
                "tempo_press_depth_m",
                f"in ({sounds:g}, {stop:g}) m: deeper than where a key sounds, short of its stop",
                self.tempo_press_depth_m,
            )
        if not 0 < self.rate_hz <= MAX_RATE_HZ:
            _fail(prefix, "rate_hz", f"in (0, {MAX_RATE_HZ:g}] Hz", self.rate_hz)
        if not (self.tempo_press_beats > 0 and self.tempo_move_beats > 0):
            _fail(prefix, "tempo_press_beats", "> 0 beats, and tempo_move_beats too", self.tempo_press_beats)
        if not 2 * self.tempo_press_beats + self.tempo_move_beats < 1:
            _fail(
                prefix,
                "tempo_press_beats",
                "a press, a lift and a move shorter than a beat together (2 press + move < 1)",
                (self.tempo_press_beats, self.tempo_move_beats),
            )
        if not self.path_seconds() <= MAX_PIECE_S:
            _fail(
                prefix,
                "keys",
                f"a piece the teacher plays in at most {MAX_PIECE_S:g} s (a run that long takes about as long "
                f"again here), at its {self.unit}",
                f"{len(self.keys)} notes lasting {self.path_seconds():g} s",
            )
        if self.tempo_bpm > 0:
            speeds = teacher_speeds(self)
            fastest = max(speeds, key=speeds.get)
            if speeds[fastest] > TEACHER_MAX_SPEED_M_S:
                _fail(
                    prefix,
                    "tempo_bpm",
                    f"a tempo at which the teacher's finger moves at most {TEACHER_MAX_SPEED_M_S:g} m/s "
                    f"(its {fastest} would take {speeds[fastest]:.1f} m/s: at most "
                    f"{self.fastest_tempo_bpm * TEACHER_MAX_SPEED_M_S / speeds[fastest]:.0f} beats a minute"
                    f"{' at its fastest' if self.tempo_changes else ''})",
                    self.tempo_bpm,
                )
        if not 0 <= self.timing_jitter < 0.5:
            _fail(prefix, "timing_jitter", "in [0, 0.5) (a fraction of each leg)", self.timing_jitter)
        if not 0 <= self.target_jitter_m <= 0.005:
            _fail(prefix, "target_jitter_m", "in [0, 0.005] m (within a key)", self.target_jitter_m)
        if not (self.points == 0 or self.points >= 2):
            _fail(prefix, "points", "a whole number >= 2 (or 0: as many as the path needs)", self.points)
        if self.points and (self.points - 1) / self.rate_hz > MAX_PIECE_S + REST_AFTER_S:
            _fail(
                prefix,
                "points",
                f"at most {MAX_PIECE_S + REST_AFTER_S:g} s of samples at {self.rate_hz:g} Hz "
                f"({int((MAX_PIECE_S + REST_AFTER_S) * self.rate_hz) + 1} points)",
                self.points,
            )
        if self.record_seconds() < self.path_seconds():
            _fail(
                prefix,
                "points",
                f"enough samples at {self.rate_hz} Hz to cover the teacher's {self.path_seconds():g} s path",
                self.points,
            )
        self._validate_look(prefix)

    def _validate_look(self, prefix: str) -> None:
        """Where the robot's arm waits and how the teacher's hand looks to the eye."""
        _check_vector(prefix, "arm_away_deg", self.arm_away_deg, len(K.ARM_JOINT_NAMES))
        lim = K.ARM_LIMITS_DEG
        for j, joint in enumerate(K.ARM_JOINT_NAMES):
            if not lim[j, 0] <= self.arm_away_deg[j] <= lim[j, 1]:
                _fail(
                    prefix, f"arm_away_deg[{j}]", f"{joint} within [{lim[j, 0]}, {lim[j, 1]}] deg", self.arm_away_deg[j]
                )
        if len(self.teacher_rgba) != 4 or not all(0 <= c <= 1 for c in self.teacher_rgba):
            _fail(prefix, "teacher_rgba", "4 values in [0, 1] (red, green, blue, alpha)", self.teacher_rgba)
        if bool(self.tracker_hsv_low) != bool(self.tracker_hsv_high):
            _fail(
                prefix,
                "tracker_hsv_low/tracker_hsv_high",
                "both or neither",
                [self.tracker_hsv_low, self.tracker_hsv_high],
            )
        for name in ("tracker_hsv_low", "tracker_hsv_high"):
            v = getattr(self, name)
            if v and (len(v) != 3 or not all(0 <= c <= top for c, top in zip(v, (179, 255, 255), strict=False))):
                _fail(prefix, name, "3 values (H 0-179, S 0-255, V 0-255)", v)


def piece_rate_hz(demonstration: "DemonstrationConfig") -> float:
    """The rate a piece is recorded and played at (Hz): without a tempo (the paper's slow
    task) ``rate_hz``, else the slowest of :data:`PIECE_RATES_HZ` that gives the piece's
    shortest note :data:`TICKS_PER_NOTE` ticks (the fastest when none does)."""
    if demonstration.tempo_bpm <= 0 or not demonstration.rate_from_piece:
        return float(demonstration.rate_hz)
    notes = [n for n in tempo_schedule(demonstration).notes if n.key is not None]
    shortest = min(n.value_s for n in notes)
    for rate in PIECE_RATES_HZ:
        if rate * shortest >= TICKS_PER_NOTE - 1e-9:
            return rate
    return PIECE_RATES_HZ[-1]


def at_rate(scenario: "Scenario", rate_hz: float) -> "Scenario":
    """A copy of ``scenario`` whose eye (``senses.tracker``: each frame
    :data:`TRACKER_LEAD_S` before a sample or tick), demonstration samples
    (``demonstration.rate_hz``) and imitation control (``imitation.period``, its command
    re-sent at least as often) run at ``rate_hz``; ``scenario`` itself when they already do."""
    period = 1.0 / float(rate_hz)
    tracker, im, demo = scenario.senses.tracker, scenario.imitation, scenario.demonstration
    if tracker.period == period and im.period == period and demo.rate_hz == rate_hz:
        return scenario
    changed = copy.deepcopy(scenario)
    changed.senses.tracker.period = period
    changed.senses.tracker.offset = round((demo.record_start_s - TRACKER_LEAD_S) % period, 9)
    changed.demonstration.rate_hz = float(rate_hz)
    changed.imitation.period = period
    changed.imitation.send_period = min(im.send_period, period)
    return changed


def at_piece_rate(scenario: "Scenario") -> "Scenario":
    """``scenario`` at its piece's rate (:func:`piece_rate_hz`): itself for the paper's
    slow task, or with ``demonstration.rate_from_piece`` off."""
    d = scenario.demonstration
    if d.tempo_bpm <= 0 or not d.rate_from_piece:
        return scenario
    return at_rate(scenario, piece_rate_hz(d))


@dataclass
class ImitationConfig:
    """The imitation phase (paper sections II-B, III): the controller and the task's faults.

    ``modalities``: the senses imitated (rows: all of vision, touch and orientation; for
    proprioception, only the ``constrained_joints``, each held at its start angle, the
    paper's n = 3 shoulder yaw). "orientation" (the hand's axis in the image) is ours, and
    so is "fingertip" (the playing fingertip's marker in the image), which stands in for
    vision (the hand's centre, the paper's) as the imitated visual quantity.
    ``controller``: "range_search" (the paper's method, over what babbling learned) or
    "diffik" (the model-based baseline: Drake's DifferentialInverseKinematics with the
    plant's Jacobian and the camera model, :mod:`drake_mmimit.imitation.diffik`).
    ``search``: the range search and solve; the default is the variant that measured best
    (:data:`~drake_mmimit.settings.DEFAULT_VARIANT`), the paper's is
    ``Variant("paper")``.
    ``period``: the controller's tick (the paper's 5 Hz);
    ``send_period``: how often the command is re-sent for the arm's 100 ms timeout;
    ``start_s``: when control starts (the tracker must see the hand first).
    Faults: ``lock_constrained_joints`` also brakes those joints physically (the station's
    brake); ``dead_skin`` gives the controller an all-zero touch (the true touch is still
    measured, hidden, for the errors), and ``infer_touch`` then feeds it the touch inferred
    instead (section II-C): ``inference_method`` "state" (the default) infers
    touch's state afresh each tick from the fingertip's image point, its depth and the posture
    over the states babbling visited; "change" (the paper's variant) integrates the change
    inferred from proprioception's, found by the range search ``inference``. ``deaf``: the
    robot hears nothing, its press made on touch alone. ``blind_s``: the eye is blind from
    ``blind_s`` before to ``blind_s`` after each teacher key-down (0: never), the fingertip's
    image point and depth inferred from proprioception there.
    ``score_tolerance_s``: the strict score widens each teacher press by this on each side
    (the robot may lag; :mod:`drake_mmimit.score`). ``learning``: learning while playing
    (paper III-B, off by default; :class:`~drake_mmimit.settings.LearningSettings`): stuck
    or void, the range search babbles small probes and adds their columns.
    ``lookahead``: "learned" reads the references a lead ahead, the range search's one
    control period plus the arm's response lag learned from its babbling, the baseline's one
    period, and its touch reference's rises further by the time its pad takes to descend
    (:mod:`drake_mmimit.imitation.timing`); "off"
    reads them at their own time (the paper's; ``Variant("paper")`` keeps it).
    ``beat_tolerance_s``: how far a note may start from the teacher's and be on the beat.
    """

    modalities: list[str] = field(default_factory=lambda: list(Variant(DEFAULT_VARIANT).modalities))
    constrained_joints: list[str] = field(default_factory=lambda: ["shoulder_yaw"])
    controller: str = "range_search"
    search: SearchSettings = field(default_factory=lambda: Variant(DEFAULT_VARIANT).search)
    period: float = 0.2
    send_period: float = 0.05
    start_s: float = 0.4
    lock_constrained_joints: bool = False
    dead_skin: bool = False
    infer_touch: bool = False
    inference_method: str = "state"
    deaf: bool = False
    blind_s: float = 0.0
    inference: SearchSettings = field(
        default_factory=lambda: SearchSettings(NeighbourSettings(k_nearest=10, include_return=True))
    )
    score_tolerance_s: float = DEFAULT_TOLERANCE_S
    learning: LearningSettings = field(default_factory=LearningSettings)
    lookahead: str = field(default_factory=lambda: Variant(DEFAULT_VARIANT).lookahead)
    beat_tolerance_s: float = DEFAULT_BEAT_TOLERANCE_S

    def validate(self, prefix: str = "imitation.", joint_names: Sequence[str] = K.ARM_JOINT_NAMES) -> None:
        """Raises a one-line ConfigError naming the field; ``joint_names``: the robot's joints
        (the iCub arm's by default; :func:`~drake_mmimit.imitation.wiring.AddImitation` passes
        its robot's)."""
        allowed = ("proprioception", "vision", "touch", "orientation", "fingertip", "fingertip_depth")
        if not self.modalities:
            _fail(prefix, "modalities", f"some of {list(allowed)}", self.modalities)
        unknown = [m for m in self.modalities if m not in allowed]
        if unknown:
            raise ConfigError(f"{prefix}modalities: {unknown} not known; the known ones are {list(allowed)}")
        if "vision" not in self.modalities and "fingertip" not in self.modalities:
            _fail(
                prefix,
                "modalities",
                "a visual modality among them, vision (the hand's centre) or fingertip (its marker), or both",
                self.modalities,
            )
        if "fingertip_depth" in self.modalities and "fingertip" not in self.modalities:
            _fail(prefix, "modalities", "fingertip beside fingertip_depth (the depth is the marker's)", self.modalities)
        for name in self.constrained_joints:
            if name not in joint_names:
                _fail(prefix, "constrained_joints", f"names from {list(joint_names)}", name)
        if "proprioception" in self.modalities and not self.constrained_joints:
            _fail(prefix, "constrained_joints", "at least one joint when proprioception is imitated", [])
        if self.controller not in ("range_search", "diffik"):
            _fail(prefix, "controller", "'range_search' or 'diffik'", self.controller)
        self.search.validate(f"{prefix}search.")
        self.inference.validate(f"{prefix}inference.")
        self.learning.validate(f"{prefix}learning.")
        if not self.period > 0:
            _fail(prefix, "period", "> 0 s", self.period)
        if not 0 < self.send_period <= self.period:
            _fail(prefix, "send_period", f"in (0, period = {self.period}] s", self.send_period)
        if not self.start_s >= 0:
            _fail(prefix, "start_s", ">= 0 s", self.start_s)
        if not (np.isfinite(self.score_tolerance_s) and self.score_tolerance_s >= 0):
            _fail(prefix, "score_tolerance_s", ">= 0 s", self.score_tolerance_s)
        if not (np.isfinite(self.beat_tolerance_s) and self.beat_tolerance_s >= 0):
            _fail(prefix, "beat_tolerance_s", ">= 0 s", self.beat_tolerance_s)
        if self.lookahead not in LOOKAHEADS:
            _fail(prefix, "lookahead", f"one of {list(LOOKAHEADS)}", self.lookahead)
        self._validate_together(prefix)
        if self.inference_method not in ("state", "change"):
            _fail(prefix, "inference_method", "'state' or 'change' (the paper's)", self.inference_method)
        if not (np.isfinite(self.blind_s) and 0.0 <= self.blind_s <= 10.0):
            _fail(prefix, "blind_s", "a number of seconds in [0, 10]", self.blind_s)
        if self.infer_touch and not self.dead_skin:
            _fail(prefix, "infer_touch", "only with dead_skin (inference stands in for a missing sense)", True)

    def _validate_together(self, prefix: str) -> None:
        """The settings that only work together: the search's neighbours, learning, the press
        and the modalities they need."""
        if self.learning.enabled and self.controller == "range_search" and self.search.neighbours.near == "posture":
            _fail(
                prefix,
                "learning.enabled",
                "false with search.neighbours.near 'posture' (learning while playing searches by the wanted change; "
                "use a variant such as knn20_fingertip)",
                True,
            )
        if (
            self.controller == "range_search"
            and self.search.neighbours.near == "posture"
            and "proprioception" not in self.modalities
        ):
            _fail(
                prefix,
                "modalities",
                "proprioception among them with search.neighbours.near 'posture' (the posture is what it senses)",
                self.modalities,
            )
        if self.inference.neighbours.near == "posture":
            _fail(
                prefix,
                "inference.neighbours.near",
                "'displacement' (touch is inferred from the change of proprioception)",
                "posture",
            )
        phased = self.controller == "range_search" and self.search.press.mode == "phase"
        if phased and not {"fingertip", "fingertip_depth", "touch"} <= set(self.modalities):
            _fail(
                prefix,
                "modalities",
                "fingertip, fingertip_depth and touch with search.press.mode 'phase'",
                self.modalities,
            )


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
    demonstration: DemonstrationConfig = field(default_factory=DemonstrationConfig)
    imitation: ImitationConfig = field(default_factory=ImitationConfig)
    noise: TrialNoiseConfig = field(default_factory=TrialNoiseConfig)

    def noiseless(self) -> "Scenario":
        """This scenario with every trial-noise setting at 0 (in place; returns it)."""
        self.noise = TrialNoiseConfig(
            pixel_std=0.0, encoder_std_deg=0.0, taxel_blink_probability=0.0, start_jitter_deg=0.0, depth_std_mm=0.0
        )
        return self


# ---------------------------------------------------------------------------- validation
def _validate_plant(plant: MultibodyPlantConfig, prefix: str = "plant_config.") -> None:
    if not plant.time_step > 0:
        _fail(prefix, "time_step", "> 0 s (a discrete plant, for SAP and PD actuators)", plant.time_step)
    if plant.discrete_contact_approximation not in ("sap", "lagged", "similar"):
        _fail(
            prefix,
            "discrete_contact_approximation",
            "sap, lagged or similar (the arm's PD actuators need a SAP-family solver)",
            plant.discrete_contact_approximation,
        )


def ValidateScenario(scenario: Scenario) -> None:
    """Checks what YAML typing cannot; raises a one-line ScenarioError naming the field."""
    try:
        if not (isinstance(scenario.random_seed, int) and scenario.random_seed >= 0):
            _fail("", "random_seed", "an integer >= 0", scenario.random_seed)
        _validate_plant(scenario.plant_config)
        if scenario.simulator_config.target_realtime_rate < 0:
            _fail("simulator_config.", "target_realtime_rate", ">= 0", scenario.simulator_config.target_realtime_rate)
        scenario.arm.validate("arm.")
        scenario.keyboard.validate("keyboard.")
        scenario.eye.validate("eye.")
        scenario.senses.validate("senses.")
        scenario.exploration.validate("exploration.")
        scenario.demonstration.validate("demonstration.")
        scenario.imitation.validate("imitation.")
        scenario.noise.validate("noise.")
    except ScenarioError:
        raise
    except ConfigError as e:
        raise ScenarioError(str(e)) from None
    # Across parts: every babbling segment starts within the joint limits.
    lim = K.ARM_LIMITS_DEG
    for k, offsets in enumerate(scenario.exploration.segment_offsets_deg):
        start = np.asarray(scenario.arm.home_deg) + np.asarray(offsets)
        outside = [j for j in range(len(start)) if not lim[j, 0] <= start[j] <= lim[j, 1]]
        if outside:
            j = outside[0]
            raise ScenarioError(
                f"exploration.segment_offsets_deg[{k}][{j}]: expected arm.home_deg + it within "
                f"{K.ARM_JOINT_NAMES[j]}'s limits [{lim[j, 0]}, {lim[j, 1]}] deg, got {start[j]:g}"
            )
    # Across parts: the camera must look at the keyboard (its centre in front and in the image).
    cam = scenario.eye.camera
    u, v = project(X_WEye(scenario), keyboard_centre(scenario), *intrinsics(scenario))
    if not (np.isfinite(u) and 0 <= u < cam.width and 0 <= v < cam.height):
        raise ScenarioError(
            "eye (neck_pitch_deg/neck_yaw_deg/eyes_tilt_deg/...): expected the keyboard in view, "
            f"its centre projects to ({u:.0f}, {v:.0f}) px outside the {cam.width}x{cam.height} image"
        )


# ---------------------------------------------------------------------------- loading
class _TagTolerantLoader(yaml.SafeLoader):
    """Reads Drake's variant tags (``!FovDegrees``) as plain values, for the key checks."""


def _construct_tagged(loader, _suffix, node):
    if isinstance(node, yaml.MappingNode):
        return loader.construct_mapping(node)
    if isinstance(node, yaml.SequenceNode):
        return loader.construct_sequence(node)
    return loader.construct_scalar(node)


_TagTolerantLoader.add_multi_constructor("!", _construct_tagged)


def _schema_fields(schema) -> dict | None:
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints.get(f.name, f.type) for f in dataclasses.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    if fields is not None:
        return {f.name: f.type for f in fields}
    return None


def _type_name(t) -> str:
    origin = typing.get_origin(t)
    args = typing.get_args(t)
    if t is float:
        return "a number"
    if t is int:
        return "a whole number"
    if t is bool:
        return "true or false"
    if t is str:
        return "a string"
    if origin is list:
        inner = _type_name(args[0]) if args else "values"
        return f"a list of {inner.removeprefix('a ').removeprefix('an ')}s" if args else "a list"
    if origin in (typing.Union, types.UnionType):
        names = [_type_name(a) for a in args if a is not type(None)]
        return " or ".join(names) + (" or null" if type(None) in args else "")
    if _schema_fields(t) is not None:
        return f"a mapping of {t.__name__} fields"
    return getattr(t, "__name__", str(t))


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


def _locate_type_error(raw: dict, schema, prefix: str) -> str | None:
    """The dotted field whose value Drake's loader refused, and what it expected: each key
    is loaded alone against its schema, descending into nested configs."""
    fields = _schema_fields(schema)
    if fields is None:
        return None
    for key, value in raw.items():
        try:
            yaml_load_typed(schema=schema, data=yaml.safe_dump({key: value}), defaults=schema())
            continue
        except Exception:
            pass
        ftype = fields[key]
        if isinstance(value, dict) and _schema_fields(ftype) is not None:
            inner = _locate_type_error(value, ftype, f"{prefix}{key}.")
            if inner is not None:
                return inner
        return f"{prefix}{key}: expected {_type_name(ftype)}, got {value!r}"
    return None


def LoadScenario(
    *,
    filename: str | Path | None = None,
    data: str | None = None,
    scenario_name: str | None = None,
    defaults: Scenario | None = None,
) -> Scenario:
    """A Scenario from a YAML file or YAML text: ``defaults`` (the code's, by default)
    overridden by what the YAML says. With ``scenario_name`` the YAML is a mapping of named
    scenarios and that one is read. ``LoadScenario(data=DumpScenario(s))`` rebuilds ``s``.

    Raises :class:`ScenarioError` with a one-line message for a missing or malformed file,
    an unknown key, a value of the wrong type or a value the station cannot use.
    """
    if (filename is None) == (data is None):
        raise ScenarioError("LoadScenario: expected exactly one of filename or data")
    where = "scenario text"
    if filename is not None:
        path = Path(filename)
        where = str(path)
        if not path.is_file():
            raise ScenarioError(f"scenario file: {path} does not exist (expected a YAML file)")
        data = path.read_text()
    try:
        raw = yaml.load(data, Loader=_TagTolerantLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as e:
        raise ScenarioError(f"{where}: malformed YAML: {' '.join(str(e).split())}") from None
    if scenario_name is not None:
        if not isinstance(raw, dict) or scenario_name not in raw:
            names = sorted(raw) if isinstance(raw, dict) else []
            raise ScenarioError(f"{where}: scenario_name {scenario_name!r} not found, expected one of {names}")
        raw = raw[scenario_name]
        data = yaml.safe_dump(raw) if raw is not None else ""
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}: expected a mapping of Scenario fields, got {type(raw).__name__}")
    _check_keys(raw, Scenario, "")
    base = defaults if defaults is not None else Scenario()
    try:
        scenario = yaml_load_typed(schema=Scenario, data=data or "{}", defaults=base)
    except Exception as e:  # Drake's yaml errors are long, multi-line and name no field
        located = _locate_type_error(raw, Scenario, "")
        message = located or " ".join(str(e).split()) or type(e).__name__
        raise ScenarioError(f"{where}: {message}") from None
    ValidateScenario(scenario)
    return scenario


def DumpScenario(scenario: Scenario) -> str:
    """The whole scenario as YAML (Drake's ``yaml_dump_typed``): every field, so that
    ``LoadScenario(data=...)`` rebuilds exactly this scenario (provenance of a run)."""
    return yaml_dump_typed(scenario)
