"""The imitation on the iCub station (paper sections II-B, II-C and III), added to a diagram of
one's own: :func:`AddPianoImitation` (the iCub's ports, the checks, the held joints, the
model-based baseline, the press log, over :func:`~drake_mmimit.imitation.wiring.AddImitation`)
and the scenario it runs in (:func:`imitation_scenario`: the piece the demonstration recorded,
at its rate, the held joints braked when asked).
"""

import copy
import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import yaml
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, OutputPort

from drake_mmimit import icub_constants as K
from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.geometry import arm_start_deg
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.imitation.diffik import DiffIKImitationController
from drake_mmimit.imitation.wiring import AddImitation, Imitation, baseline_heights
from drake_mmimit.logs import PortLog
from drake_mmimit.naming import add_named, check_in_builder, check_prefix, prefixed
from drake_mmimit.perception.proprioception import normalise_joints
from drake_mmimit.plumbing import ARM_INSTANCE
from drake_mmimit.scenario import DumpScenario, ImitationConfig, Scenario, at_rate
from drake_mmimit.seeding import derive_seed
from drake_mmimit.senses import Senses
from drake_mmimit.station import StationScenario
from drake_mmimit.teacher import TeacherPiece
from drake_mmimit.viz import EyeFrameRecorder


def imitation_scenario(scenario: Scenario, demonstration: Demonstration | None = None) -> Scenario:
    """The scenario imitation runs in: the held joints also braked when asked
    (``imitation.lock_constrained_joints``), and with a ``demonstration`` its piece as the
    teacher played it (its ``teacher``, when recorded, in place of the scenario's
    ``demonstration`` section) and, recorded at a tempo, its eye and control at the rate it was
    recorded at (:func:`~drake_mmimit.scenario.at_rate`, unless ``demonstration.rate_from_piece`` is off). Build the
    station and the senses from it (``MakeStation(imitation_scenario(scenario, demonstration))``);
    :func:`AddPianoImitation` checks they were."""
    if demonstration is not None and demonstration.teacher not in (None, TeacherPiece.of(scenario.demonstration)):
        scenario = copy.deepcopy(scenario)
        demonstration.teacher.onto(scenario.demonstration)  # the piece the teacher played
        try:
            scenario.demonstration.validate()
        except ConfigError as e:
            raise DatasetError(f"demonstration.teacher (the piece recorded with it): {e}") from None
    if demonstration is not None and demonstration.tempo_bpm > 0 and scenario.demonstration.rate_from_piece:
        scenario = at_rate(scenario, demonstration.rate_hz)
    im = scenario.imitation
    if not im.lock_constrained_joints:
        return scenario
    changed = copy.deepcopy(scenario)
    changed.arm.locked_joints = sorted(set(changed.arm.locked_joints) | set(im.constrained_joints))
    return changed


def check_imitation_inputs(dataset: SensorimotorDataset | None, demonstration: Demonstration, scenario: Scenario):
    """Refuses (one line) a dataset or a demonstration the iCub scenario cannot imitate with."""
    im = scenario.imitation
    if im.controller != "diffik":
        if dataset is None:
            raise DatasetError("dataset: the range-search controller needs one (babble first)")
        modalities = {m: dataset.blocks[m].shape[0] for m in dataset.modalities}
        missing = [m for m in im.modalities if m not in modalities]
        if missing:
            raise DatasetError(f"modalities: the dataset has no {missing} (it has {dataset.modalities})")
        if dataset.joint_names != list(K.ARM_JOINT_NAMES):
            raise DatasetError(
                f"joint_names: expected the iCub arm's {list(K.ARM_JOINT_NAMES)}, got {dataset.joint_names}"
            )
        demonstration.check_against(modalities, dataset.normalisation)
    cam = scenario.eye.camera
    if demonstration.image_size not in (None, (cam.width, cam.height)):
        raise DatasetError(
            f"normalisation['vision']: the demonstration's image is {demonstration.image_size}, "
            f"the scenario's camera {cam.width}x{cam.height}"
        )
    for name in ("orientation", "fingertip", "fingertip_depth"):
        if name in im.modalities and getattr(demonstration, name) is None:
            raise DatasetError(f"{name}: the demonstration has none recorded (imitate without it)")


def _baseline(
    scenario: Scenario, senses, demonstration: Demonstration
) -> tuple[ImitationConfig, DiffIKImitationController, dict]:
    """The model-based baseline in the range search's slots: its settings (it reads the
    touch reference, press or not, never the skin), the controller (its heights
    :func:`~drake_mmimit.imitation.wiring.baseline_heights`, the teacher's at a tempo) and its
    extra input (the joint angles as the encoders sense them)."""
    im = copy.deepcopy(scenario.imitation)
    im.modalities = list(dict.fromkeys([*im.modalities, "touch"]))
    im.dead_skin = im.infer_touch = False
    held = [K.ARM_JOINT_NAMES.index(n) for n in im.constrained_joints]
    visual = "fingertip" if "fingertip" in im.modalities else "vision"
    controller = DiffIKImitationController(
        scenario,
        period=im.period,
        send_period=im.send_period,
        start=im.start_s,
        constrained=held,
        visual=visual,
        **baseline_heights(demonstration, im.period),
    )
    return im, controller, {"joint_positions": senses.proprioception.GetOutputPort("position_sensed")}


@dataclass
class PianoImitation:
    """What :func:`AddPianoImitation` added to a diagram, and what reading the run needs
    (:func:`~drake_mmimit.pipelines.imitation_logs.ReadImitationResult`): the imitation's systems,
    the press log, the eye's frame recorder (when asked), the station and the scenario the run is
    made in (its held joints braked when asked), the dataset and the demonstration."""

    imitation: Imitation
    press_log: PortLog
    station: Diagram
    scenario: Scenario
    dataset: SensorimotorDataset | None
    demonstration: Demonstration
    settings: ImitationConfig
    frames: tuple | None = None

    @property
    def end_time(self) -> float:
        """When to stop simulating: one control tick past the demonstration's end."""
        return self.imitation.end_time


def start_proprioception(scenario: Scenario) -> np.ndarray:
    """Where the arm starts this trial (:func:`~drake_mmimit.geometry.arm_start_deg`: home and the
    trial's jitter, as the station starts it), normalised as proprioception is (paper II-A): the
    posture :func:`~drake_mmimit.imitation.wiring.AddImitation` holds the constrained joints at
    (paper III)."""
    lim = np.deg2rad(K.ARM_LIMITS_DEG)
    return normalise_joints(np.deg2rad(arm_start_deg(scenario)), lim[:, 0], lim[:, 1])


def _check_locks(station, scenario: Scenario) -> None:
    """The station brakes the held joints exactly when the scenario asks it to."""
    interface = station.GetSubsystemByName(f"{ARM_INSTANCE}.velocity_interface")
    wanted = [n in imitation_scenario(scenario).arm.locked_joints for n in K.ARM_JOINT_NAMES]
    if list(interface.locked) != wanted:
        braked = [n for n, b in zip(K.ARM_JOINT_NAMES, interface.locked, strict=True) if b]
        expected = [n for n, b in zip(K.ARM_JOINT_NAMES, wanted, strict=True) if b]
        raise ConfigError(
            f"station: brakes {braked}, the scenario's imitation expects {expected} "
            "(build it with MakeStation(imitation_scenario(scenario)))"
        )


#: What the station's scenario and the imitation's must agree on: the trial (its seed and noise:
#: the arm's start posture), the plant, the arm, the keyboard and the eye.
STATION_SECTIONS = ("random_seed", "plant_config", "arm", "keyboard", "eye", "noise")


def _first_difference(a, b, path: str = ""):
    """The first dotted field at which the plain data ``a`` and ``b`` differ, with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in [*a, *(k for k in b if k not in a)]:
            found = _first_difference(a.get(key), b.get(key), f"{path}.{key}" if path else str(key))
            if found is not None:
                return found
        return None
    return None if a == b else (path, a, b)


def _check_station_scenario(station, scenario: Scenario) -> None:
    """The station was built from the imitation's scenario, where they must agree
    (:data:`STATION_SECTIONS`); a station MakeStation did not build is not compared."""
    built_from = StationScenario(station)
    if built_from is None:
        return
    theirs, ours = (yaml.safe_load(DumpScenario(s)) for s in (built_from, scenario))
    found = _first_difference({k: theirs[k] for k in STATION_SECTIONS}, {k: ours[k] for k in STATION_SECTIONS})
    if found is not None:
        field, built, wanted = found
        raise ConfigError(
            f"station: built from a scenario with {field} = {built!r}, the imitation's is {wanted!r} "
            "(build it with MakeStation(imitation_scenario(scenario)))"
        )


def _check_eye_rate(senses: Senses, scenario: Scenario) -> None:
    """The senses' eye ticks at the rate the imitation runs at (a demonstration recorded
    at a tempo is played at its own rate)."""
    period = getattr(senses.hand_tracker, "period", None)
    if period is not None and abs(period - scenario.senses.tracker.period) > 1e-12:
        raise ConfigError(
            f"senses: the eye ticks every {period:g} s, the imitation runs every "
            f"{scenario.senses.tracker.period:g} s (build the senses from imitation_scenario(scenario, demonstration))"
        )


def AddPianoImitation(
    *,
    builder: DiagramBuilder,
    station: Diagram,
    senses: Senses,
    scenario: Scenario,
    dataset: SensorimotorDataset | None,
    demonstration: Demonstration,
    controller: LeafSystem | None = None,
    references: Mapping[str, OutputPort] | None = None,
    record_frames: bool = False,
    prefix: str = "",
) -> PianoImitation:
    """The imitation ``imitate`` runs (paper II-B, III), added to a diagram of one's own: on the
    iCub ``station`` (a MakeStation diagram in ``builder``, built from
    :func:`imitation_scenario`) with its ``senses`` (:func:`~drake_mmimit.senses.AddSenses`),
    as ``scenario.imitation`` says. It checks the inputs (:func:`check_imitation_inputs`),
    holds the constrained joints at the trial's start posture, hears the keyboard (the press
    ends on the note heard), plays the model-based baseline when ``imitation.controller`` is
    "diffik", reads the references ahead by the variant's lookahead, and logs who presses each
    key how hard. ``controller``: one's own controller in the range search's slots (it is fed
    the iCub inputs it declares); ``references``: one's own reference sources (modality ->
    OutputPort, see :func:`~drake_mmimit.imitation.wiring.AddImitation`); ``record_frames``:
    keep the eye's frames for eye.mp4; ``prefix`` names every system added."""
    check_prefix(prefix)
    _check_locks(station, scenario)
    scenario = imitation_scenario(scenario, demonstration)
    if demonstration.teacher is None:  # one that records no piece (a video's, an older file's): the scenario's
        teacher = TeacherPiece.of(scenario.demonstration, tempo_bpm=demonstration.tempo_bpm)
        demonstration = dataclasses.replace(demonstration, teacher=teacher)
    check_imitation_inputs(dataset, demonstration, scenario)
    _check_station_scenario(station, scenario)
    _check_eye_rate(senses, scenario)
    check_in_builder(builder, {"station": station, **senses.systems()})
    sensed = senses.modality_ports()
    joints = station.GetOutputPort(f"{ARM_INSTANCE}.position_measured")
    # The range search hears the notes sounding (its press ends on the key heard).
    settings, extra = scenario.imitation, {}
    if scenario.imitation.search.press.mode == "phase":
        extra["hearing"] = station.GetOutputPort("keyboard.notes_sounding")
    if controller is None and scenario.imitation.controller == "diffik":
        settings, controller, extra = _baseline(scenario, senses, demonstration)
    elif controller is not None:  # one's own: fed the iCub inputs it declares
        inputs = {controller.get_input_port(k).get_name() for k in range(controller.num_input_ports())}
        heard = {"hearing": station.GetOutputPort("keyboard.notes_sounding"), "joint_positions": joints}
        extra = {n: p for n, p in heard.items() if n in inputs}
    imitation = AddImitation(
        builder=builder,
        dataset=dataset,
        demonstration=demonstration,
        modality_ports=sensed,
        validity_ports=senses.validity_ports(),
        velocity_input=station.GetInputPort(f"{ARM_INSTANCE}.velocity"),
        timestamp_input=station.GetInputPort(f"{ARM_INSTANCE}.command_timestamp"),
        settings=settings,
        joint_names=K.ARM_JOINT_NAMES,
        start_proprioception=start_proprioception(scenario),
        controller=controller,
        extra_inputs=extra,
        velocity_range=(np.deg2rad(scenario.exploration.vmin_deg_s), np.deg2rad(scenario.exploration.vmax_deg_s)),
        seed=derive_seed(scenario.random_seed, "imitation.learning"),
        log_ports={
            "joint_positions": joints,
            "fingertip_seen": senses.fingertip_tracker.GetOutputPort("fingertip_seen"),
            "commands": station.GetOutputPort(f"{ARM_INSTANCE}.velocity_commanded"),
        },
        references=references,
        prefix=prefix,
    )
    press_log = PortLog(
        builder,
        prefixed(prefix, "press_log"),
        {"forces": station.GetOutputPort("keyboard.press_forces")},
        scenario.keyboard.monitor_period,
    )
    visual = "fingertip" if "fingertip" in settings.modalities else "vision"
    frames = _add_frame_recorder(builder, station, senses, scenario, visual, prefix) if record_frames else None
    ran = imitation.settings if imitation.settings is not None else settings  # as the controller was built
    return PianoImitation(imitation, press_log, station, scenario, dataset, demonstration, ran, frames)


def _add_frame_recorder(
    builder, station, senses: Senses, scenario: Scenario, visual: str, prefix: str = ""
) -> tuple[EyeFrameRecorder, PortLog]:
    """The eye's frames and the tracked visual point (the hand's centre, or the fingertip's
    marker) at the tracker's rate, for eye.mp4."""
    cam, period = scenario.eye.camera, scenario.senses.tracker.period
    recorder = add_named(builder, prefixed(prefix, "eye_frames"), EyeFrameRecorder(cam.width, cam.height, period))
    builder.Connect(station.GetOutputPort("camera.rgb_image"), recorder.GetInputPort("color_image"))
    ports = {"centre": senses.modality_ports()[visual], "valid": senses.validity_ports()[visual]}
    return recorder, PortLog(builder, prefixed(prefix, "tracker_log"), ports, period)
