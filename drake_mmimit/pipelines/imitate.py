"""The imitation experiment (paper sections II-B, II-C and III-A): the robot plays back the
teacher's demonstration by range search over what it learned, with one joint held, and
(optionally) with its skin dead and touch inferred.

``imitate(dataset, demonstration, scenario)`` builds the station, the senses, the
references (Drake's TrajectorySource over the demonstration's zero-order holds, and a
constant for each held joint), the :class:`RangeSearchImitationController` and the
keyboard's note log; runs the demonstration's length; returns an :class:`ImitationResult`.
``write_imitation`` writes result.json, fig5_imitation.png, eye.mp4 and piano.html.

``imitate`` is built from public pieces a Drake user composes in a diagram of their own:
:func:`AddPianoImitation` (the iCub's ports, the checks, the held joints, the baseline, the press
log, over :func:`~drake_mmimit.imitation.wiring.AddImitation`) and :func:`ReadImitationResult`
(the run read back from a context: the same :class:`ImitationResult` the CLI writes).
"""

import copy
import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from pydrake.geometry import Rgba
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, LeafSystem, OutputPort

from drake_mmimit import icub_constants as K
from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.geometry import X_WEye, X_WKeyboard, arm_start_deg, intrinsics
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.imitation.diffik import (
    MAX_PAD_SPEED_M_S,
    TEMPO_GAIN_PER_S,
    TEMPO_PRESS_DEPTH_M,
    DiffIKImitationController,
)
from drake_mmimit.imitation.timing import Lookahead
from drake_mmimit.imitation.wiring import AddImitation, Imitation
from drake_mmimit.io import ensure_output_dir, write_bytes_atomic, write_json_atomic, write_video_atomic
from drake_mmimit.keyboard import notes_played, press_attribution
from drake_mmimit.kinematics import palm_pose
from drake_mmimit.layout import NOTE_NAMES, PLAYING_TIP_GEOMETRY, hand_centre
from drake_mmimit.logs import PortLog
from drake_mmimit.music import midi_bytes, wav_bytes
from drake_mmimit.naming import add_named, check_in_builder, check_prefix, prefixed
from drake_mmimit.perception.proprioception import normalise_joints
from drake_mmimit.pipelines.demonstrate import annotate
from drake_mmimit.pipelines.figures import figure_5, figure_piano_roll
from drake_mmimit.pipelines.harness import BuildRun, LookAtKeyboard, Run, StartRig
from drake_mmimit.plumbing import ARM_INSTANCE, KEYBOARD_INSTANCE, package_version
from drake_mmimit.scenario import DumpScenario, ImitationConfig, Scenario, at_rate
from drake_mmimit.score import (
    DEFAULT_BEAT_TOLERANCE_S,
    DEFAULT_TOLERANCE_S,
    NoteSpan,
    StrictScore,
    beat_tolerance_at,
    clean_success,
    lenient_success,
    lenient_success_match,
    spans_from_events,
    strict_score,
)
from drake_mmimit.seeding import derive_seed
from drake_mmimit.senses import Senses
from drake_mmimit.settings import variant_name
from drake_mmimit.station import StationScenario
from drake_mmimit.teacher import teacher_speeds
from drake_mmimit.viz import EyeFrameRecorder, OfflineMeshcat


@dataclass
class ImitationResult:
    """One imitation: executed and reference trajectories per modality (T x rows, in the
    normalised spaces, sampled at the controller's ticks), the notes, and the measures."""

    times: np.ndarray
    executed: dict[str, np.ndarray]
    reference: dict[str, np.ndarray]
    notes_demonstrated: list[str]
    notes_played: list[str]
    note_on_times: list[float]
    neighbours: np.ndarray
    void_searches: int
    skipped_ticks: int
    constrained_joints: list[str]
    constrained_deviation_deg: list[float]
    joint_positions: np.ndarray
    image_size: tuple[int, int]
    variant: dict
    inferred_touch: np.ndarray | None = None
    true_touch: np.ndarray | None = None
    blind_eye: dict | None = None  # the blind stretches and the inferred image point's error
    wall_seconds: float = 0.0
    frames: list[np.ndarray] = field(default_factory=list, repr=False)
    frame_times: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    frame_centres_px: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    frame_valid: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)
    provenance: dict = field(default_factory=dict)
    # The visual reference as the TrajectorySource holds it (for drawing it on the frames).
    reference_breaks: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    reference_values: np.ndarray = field(default_factory=lambda: np.zeros((2, 0)), repr=False)
    replay: Run | None = field(default=None, repr=False)  # the run, to write its Meshcat replay
    # The strict score's inputs (issue "Play the piece"): the teacher's presses and the robot's
    # notes on the imitation's clock, the window tolerance, and who pressed each note how hard.
    presses: list[NoteSpan] = field(default_factory=list)
    played: list[NoteSpan] = field(default_factory=list)
    tolerance_s: float = DEFAULT_TOLERANCE_S
    beat_tolerance_s: float = DEFAULT_BEAT_TOLERANCE_S
    tempo_bpm: float = 0.0  # the piece's (0: the paper's slow task), for the MIDI files
    # The piece's later tempi (s on the imitation's clock, bpm) when it follows a tempo map.
    tempo_changes: list[tuple[float, float]] = field(default_factory=list)
    press_forces: dict = field(default_factory=dict)
    # (T,) whether the robot's fingertip marker was seen at each control tick (else carried).
    fingertip_seen: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)
    # Learning while playing: whether it ran, the columns it added, the time probing.
    learning: bool = False
    learned_columns: int = 0
    learning_seconds: float = 0.0
    probing: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)  # (T,) a probe's tick
    # (T,) the press's phase at each control tick (drake_mmimit.imitation.press: 0 follow, 1
    # descend, 2 hold, 3 lift), when the press is a phase of its own; the depth's scale for figures.
    press_phase: np.ndarray | None = field(default=None, repr=False)
    depth_near_mm: float = 200.0
    depth_mm_per_unit: float = 400.0
    # How the run was made: the package version, the seeds, the controller and variant,
    # the trial noise and the whole scenario (LoadScenario(data=run["scenario_yaml"]) rebuilds it).
    run: dict = field(default_factory=dict)
    # (T, J) rad/s: the velocity command as the arm applied it at each control tick.
    commands: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)

    @property
    def score(self) -> StrictScore:
        """The strict score: each teacher press's window sounds its key once, nothing else."""
        t_end = float(self.times[-1]) if len(self.times) else None
        return strict_score(
            self.presses, self.played, tolerance_s=self.tolerance_s, t_end=t_end, beat_tolerance_s=self.beat_tolerance_s
        )

    @property
    def note_accurate(self) -> bool:
        return self.score.note_accurate

    @property
    def success(self) -> bool:
        """The demonstrated notes occur in order in the notes played (the paper's III-A)."""
        return lenient_success(self.notes_played, self.notes_demonstrated)

    @property
    def clean_success(self) -> bool:
        """The notes played, immediate repeats merged, are exactly the demonstrated ones
        (merged too: a melody's repeated note, E4 E4 E4, is one run of E4 on both sides; the
        strict score counts its presses)."""
        return clean_success(self.notes_played, self.notes_demonstrated)

    @property
    def wrong_notes(self) -> list[str]:
        """The notes played that are not the in-order match of the demonstrated ones."""
        _, matched = lenient_success_match(self.notes_played, self.notes_demonstrated)
        return [n for i, n in enumerate(self.notes_played) if i not in matched]

    def errors(self) -> dict[str, float]:
        """Mean absolute error between executed and reference, per modality, normalised."""
        return {m: float(np.mean(np.abs(self.executed[m] - self.reference[m]))) for m in self.reference}

    @property
    def visual(self) -> str:
        """The imitated visual modality: "vision" (the hand's centre) or "fingertip"."""
        return "fingertip" if "fingertip" in self.reference else "vision"

    def vision_error_px(self) -> np.ndarray:
        """(T,) distance between the tracked visual quantity (the hand's centre, or the
        fingertip's marker when that is imitated) and its reference, in pixels."""
        d = (self.executed[self.visual] - self.reference[self.visual]) * np.asarray(self.image_size, float)
        return np.linalg.norm(d, axis=1)

    def touch_error_percent(self) -> dict[str, float]:
        """Percentage of control ticks where eps_T != 0 (paper III-C): for the executed (true,
        measured) touch and, when inferred, for the inferred touch."""
        ref = self.reference.get("touch")
        if ref is None:
            return {}
        true = self.true_touch if self.true_touch is not None else self.executed["touch"][:, 0]
        out = {"executed": 100.0 * float(np.mean(np.abs(true - ref[:, 0]) > 0.5))}
        if self.inferred_touch is not None:
            out["inferred"] = 100.0 * float(np.mean(np.abs(self.inferred_touch - ref[:, 0]) > 0.5))
            out["inferred_agrees_with_reference"] = 100.0 - out["inferred"]
        return out

    def other_contact(self) -> dict:
        """What touched the keyboard besides the playing fingertip, and how hard: the
        largest such force over the run (N), its geometry and when (on the imitation's clock),
        and the clause the verdict ends with."""
        forces = self.press_forces
        force = float(forces.get("largest_other_force_n", 0.0))
        who = forces.get("largest_other_presser")
        if not who or force <= 0.0:
            said = "nothing but the playing fingertip touched the keys"
        else:
            said = (
                f"besides the playing fingertip, {who.split('::')[-1]} touched the keys "
                f"({force:.1f} N at {forces.get('largest_other_time_s', float('nan')):.1f} s)"
            )
        return {"largest_force_n": force, "geometry": who if force > 0.0 else None, "said": said}

    def series(self) -> dict:
        """Every tick's time, executed and reference per modality and neighbours, the teacher's
        presses and the robot's notes (and the press phase and the inferred touch when logged):
        result.json's ``series``."""
        series = {
            "times": self.times.tolist(),
            "executed": {m: v.tolist() for m, v in self.executed.items()},
            "reference": {m: v.tolist() for m, v in self.reference.items()},
            "neighbours": self.neighbours.tolist(),
            "teacher_presses": [list(p) for p in self.presses],
            "robot_notes": [[n.key, n.on, n.off if np.isfinite(n.off) else None] for n in self.played],
        }
        if self.press_phase is not None:
            series["press_phase"] = self.press_phase.tolist()
        if self.inferred_touch is not None:
            series["inferred_touch"] = self.inferred_touch.tolist()
        return series

    def summary(self) -> dict:
        """The run's numbers and verdict: result.json but its ``series`` (:meth:`series`) and its
        ``files`` (what :func:`write_imitation` wrote, in the summary it returns)."""
        px = self.vision_error_px()
        score = self.score
        contact = self.other_contact()
        return {
            "note_accurate": score.note_accurate,
            "on_the_beat": score.on_the_beat,
            "note_f1_onset": score.notes_onset.f1,
            "note_f1_onset_offset": score.notes_onset_offset.f1,
            "tempo_bpm": self.tempo_bpm,
            "tempo_changes": [[round(t, 3), bpm] for t, bpm in self.tempo_changes],
            "strict": {**score.to_dict(), "other_contact": contact},
            "verdict": f"{score.verdict()}; {contact['said']}",
            "press_forces": self.press_forces,
            "fingertip_seen_percent": 100.0 * float(self.fingertip_seen.mean()) if len(self.fingertip_seen) else None,
            "notes_demonstrated": self.notes_demonstrated,
            "notes_played": self.notes_played,
            "note_on_times_s": [round(t, 3) for t in self.note_on_times],
            "success": self.success,
            "clean_success": self.clean_success,
            "wrong_notes": self.wrong_notes,
            "errors_normalised": self.errors(),
            "vision_error_px": {"mean": float(px.mean()), "median": float(np.median(px)), "max": float(px.max())},
            "touch_error_percent": self.touch_error_percent(),
            "blind_eye": self.blind_eye,
            "void_searches": self.void_searches,
            "skipped_ticks": self.skipped_ticks,
            "learning_while_playing": {
                "mode": "on" if self.learning else "off",
                "columns_added": self.learned_columns,
                "seconds_probing": self.learning_seconds,
            },
            "control_ticks": len(self.times),
            "neighbours_per_tick": {
                "median": float(np.median(self.neighbours)),
                "min": int(self.neighbours.min()),
                "max": int(self.neighbours.max()),
            },
            "constrained_joints": self.constrained_joints,
            "constrained_max_deviation_deg": self.constrained_deviation_deg,
            "variant": self.variant,
            "wall_seconds": self.wall_seconds,
            "run": self.run,
        }


def imitation_scenario(scenario: Scenario, demonstration: Demonstration | None = None) -> Scenario:
    """The scenario imitation runs in: the held joints also braked when asked
    (``imitation.lock_constrained_joints``), and with a ``demonstration`` recorded at a tempo
    its eye and control at the rate it was recorded at (:func:`at_rate`, unless
    ``demonstration.rate_from_piece`` is off). Build the station and the senses from it
    (``MakeStation(imitation_scenario(scenario, demonstration))``); :func:`AddPianoImitation`
    checks they were."""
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


def baseline_heights(scenario: Scenario, demonstration: Demonstration) -> dict[str, float]:
    """The model-based baseline's pad heights, speeds and gain (a model-based user picks the
    ones the task needs, as the teacher's path does): the slow task's (25 mm above the keys,
    3 cm/s down, 8 cm/s at most, the error closed in a period); at a tempo (the
    demonstration's ``tempo_bpm``) the teacher's own: its finger ``tempo_clearance_m``
    above the keys, coming down in its press time (a ``tempo_press_beats`` of a beat), as fast
    as the teacher's finger moves at its fastest, the servo at
    :data:`~drake_mmimit.imitation.diffik.TEMPO_GAIN_PER_S` (at most one a period), the pad
    aimed :data:`~drake_mmimit.imitation.diffik.TEMPO_PRESS_DEPTH_M` into the key, its visual
    lead bounded by the teacher's move between keys (``tempo_move_beats`` of a beat)."""
    if demonstration.tempo_bpm <= 0:
        return {}
    d = copy.deepcopy(scenario.demonstration)
    d.tempo_bpm = demonstration.tempo_bpm
    press_s = d.tempo_press_beats * 60.0 / demonstration.fastest_tempo_bpm
    return {
        "clearance_m": d.tempo_clearance_m,
        "max_descent_m_s": (d.tempo_clearance_m + d.tempo_press_depth_m) / press_s,
        "max_speed_m_s": min(2.0, max(MAX_PAD_SPEED_M_S, *teacher_speeds(d).values())),
        "gain_per_s": min(TEMPO_GAIN_PER_S, 1.0 / scenario.imitation.period),
        "press_depth_m": TEMPO_PRESS_DEPTH_M,
        "move_s": d.tempo_move_beats * 60.0 / demonstration.fastest_tempo_bpm,
    }


def press_at_tempo(settings: ImitationConfig, scenario: Scenario, demonstration: Demonstration) -> ImitationConfig:
    """The learned press at a tempo: its approach, descent and lift at the teacher's own
    pace (its finger's stroke in its press time: 130 mm/s at 60 beats a minute, at most the
    press's bound of 200), not the slow task's 40, 15 and 25 mm/s, which press too late at a
    tempo (docs/decisions.md); a copy of ``settings``."""
    d = scenario.demonstration
    pace_mm_s = (
        1000.0
        * (d.tempo_clearance_m + d.tempo_press_depth_m)
        / (d.tempo_press_beats * 60.0 / demonstration.fastest_tempo_bpm)
    )
    out = copy.deepcopy(settings)
    press = out.search.press
    press.approach_mm_s = max(press.approach_mm_s, min(pace_mm_s, 200.0))
    press.descent_mm_s = max(press.descent_mm_s, min(pace_mm_s, 200.0))
    press.lift_mm_s = max(press.lift_mm_s, min(pace_mm_s, 200.0))
    return out


def _baseline(
    scenario: Scenario, senses, demonstration: Demonstration
) -> tuple[ImitationConfig, DiffIKImitationController, dict]:
    """The model-based baseline in the range search's slots: its settings (it reads the
    touch reference, press or not, never the skin), the controller (its heights
    :func:`baseline_heights`) and its extra input (the joint angles as the encoders sense
    them)."""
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
        **baseline_heights(scenario, demonstration),
    )
    return im, controller, {"joint_positions": senses.proprioception.GetOutputPort("position_sensed")}


def _variant(im: ImitationConfig) -> dict:
    return {
        "search": dataclasses.asdict(im.search),
        "modalities": list(im.modalities),
        "controller": im.controller,
        "lock_constrained_joints": im.lock_constrained_joints,
        "dead_skin": im.dead_skin,
        "infer_touch": im.infer_touch,
        "inference_method": im.inference_method,
        "deaf": im.deaf,
        "blind_s": im.blind_s,
        "lookahead": im.lookahead,
    }


@dataclass
class PianoImitation:
    """What :func:`AddPianoImitation` added to a diagram, and what reading the run needs
    (:func:`ReadImitationResult`): the imitation's systems, the press log, the eye's frame
    recorder (when asked), the station and the scenario the run is made in (its held joints
    braked when asked), the dataset and the demonstration."""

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
    """Where the arm starts this trial (:func:`~drake_mmimit.geometry.arm_start_deg`: home and
    the trial's jitter, as the station starts it), normalised as proprioception is (paper
    II-A): the posture :func:`AddImitation` holds the constrained joints at (paper III)."""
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
    elif controller is None and settings.search.press.mode == "phase" and demonstration.tempo_bpm > 0:
        settings = press_at_tempo(settings, scenario, demonstration)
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
    return PianoImitation(imitation, press_log, station, scenario, dataset, demonstration, settings, frames)


def ReadImitationResult(piano: PianoImitation, root_context: Context, *, wall_seconds: float = 0.0) -> ImitationResult:
    """The :class:`ImitationResult` of a run of ``piano`` (:func:`AddPianoImitation`) from the
    diagram's context after it: the executed and reference trajectories, the notes, the strict
    score with who pressed what how hard, the eye's frames when recorded; what ``imitate``
    returns and :func:`write_imitation` writes (figures, result.json, eye.mp4)."""
    imitation, station = piano.imitation, piano.station
    events = station.GetOutputPort("keyboard.note_events").Eval(station.GetMyContextFromRoot(root_context))
    result = _result(imitation, root_context, wall_seconds, piano.scenario, piano.dataset, piano.demonstration, events)
    forces = piano.press_log.read(root_context)
    _attach_presses(result, piano.demonstration, events, forces, station, imitation.start)
    if piano.frames is not None:
        reference = piano.demonstration.reference(result.visual, start=imitation.start)
        _attach_frames(result, piano.frames, root_context, reference)
    return result


def imitate(
    dataset: SensorimotorDataset | None,
    demonstration: Demonstration,
    scenario: Scenario,
    *,
    progress: bool = True,
    meshcat=None,
    record: bool = True,
) -> ImitationResult:
    """Plays the demonstration back on the iCub station by range search over ``dataset``
    (paper II-B), as ``scenario.imitation`` says; with ``record``, keeps the eye's frames
    and a Meshcat replay for :func:`write_imitation`. With ``imitation.controller`` =
    "diffik" the model-based baseline plays instead (``dataset`` unused, may be None).
    The wiring is :func:`AddPianoImitation`'s, the reading :func:`ReadImitationResult`'s."""
    scenario = imitation_scenario(scenario, demonstration)
    check_imitation_inputs(dataset, demonstration, scenario)
    if record and meshcat is None:
        meshcat = OfflineMeshcat()
    if meshcat is not None:
        LookAtKeyboard(meshcat, scenario)
    rig = StartRig(scenario, meshcat=meshcat)
    piano = AddPianoImitation(
        builder=rig.builder,
        station=rig.station,
        senses=rig.senses,
        scenario=scenario,
        dataset=dataset,
        demonstration=demonstration,
        record_frames=record,
    )
    run = BuildRun(rig, scenario, record=record)
    run.advance(piano.end_time, step=piano.settings.period, desc="imitation", unit="tick", progress=progress)
    result = ReadImitationResult(piano, run.context, wall_seconds=run.wall_seconds)
    if meshcat is not None and record:
        _draw_paths(meshcat, scenario, result, result.reference_values)
        result.replay = run
    return result


def _result(
    imitation: Imitation, root_context, wall_seconds: float, scenario: Scenario, dataset, demonstration, events
) -> ImitationResult:
    """The ImitationResult of a finished run, from the imitation's log and the note events."""
    logged = imitation.read(root_context)
    held, rows, start = imitation.held, imitation.rows, imitation.start
    home = np.deg2rad(arm_start_deg(scenario))  # where this trial's arm started
    q = logged["joint_positions"]
    executed = {m: logged[m] for m in rows if m != "proprioception"}
    reference = {m: logged[f"{m}_reference"] for m in rows if m != "proprioception"}
    if "proprioception" in rows:
        executed["proprioception"] = logged["proprioception"][:, held]
        reference["proprioception"] = logged["proprioception_reference"]
    counters = imitation.counters(root_context)
    cam = scenario.eye.camera
    inferred = imitation.inference is not None
    return ImitationResult(
        times=logged["time"],
        executed=executed,
        reference=reference,
        notes_demonstrated=list(demonstration.notes),
        notes_played=notes_played(events),
        note_on_times=[float(e.time - start) for e in events if e.on],
        # The baseline searches nothing: no neighbours, no void searches, no skipped ticks.
        neighbours=logged["neighbours"][:, 0].astype(int) if imitation.searches else np.zeros(len(q), int),
        void_searches=counters["void_searches"],
        skipped_ticks=counters["skipped_ticks"],
        learning=imitation.searches and scenario.imitation.learning.enabled,
        learned_columns=counters["learned_columns"],
        learning_seconds=counters["learning_ticks"] * scenario.imitation.period,
        constrained_joints=list(scenario.imitation.constrained_joints),
        constrained_deviation_deg=np.rad2deg(np.abs(q[:, held] - home[held]).max(axis=0)).tolist() if held else [],
        joint_positions=q,
        image_size=(cam.width, cam.height),
        variant=_variant(scenario.imitation),
        inferred_touch=logged["touch_inferred"][:, 0] if inferred else None,
        true_touch=logged["touch"][:, 0] if imitation.touch_dead else None,
        blind_eye=blind_eye_errors(logged, (cam.width, cam.height)) if imitation.blind_eye is not None else None,
        wall_seconds=wall_seconds,
        tolerance_s=scenario.imitation.score_tolerance_s,
        beat_tolerance_s=beat_tolerance_at(demonstration.fastest_tempo_bpm, scenario.imitation.beat_tolerance_s),
        tempo_bpm=demonstration.tempo_bpm,
        tempo_changes=demonstration.tempo_map()[1:] if demonstration.tempo_changes else [],
        fingertip_seen=logged["fingertip_seen"][:, 0] > 0.5,
        probing=(
            np.diff(np.r_[0.0, logged["learning_ticks"][:, 0]]) > 0
            if "learning_ticks" in logged
            else np.zeros(len(q), bool)
        ),
        run=_run_record(scenario, dataset, demonstration, imitation.lookahead),
        press_phase=(
            logged["press_phase"][:, 0].astype(int)
            if imitation.searches and scenario.imitation.search.press.mode == "phase"
            else None
        ),
        depth_near_mm=1000.0 * scenario.senses.tracker.depth_range_m[0],
        commands=logged["commands"] if "commands" in logged else np.zeros((len(q), 0)),
        depth_mm_per_unit=1000.0
        * (scenario.senses.tracker.depth_range_m[1] - scenario.senses.tracker.depth_range_m[0]),
        provenance={
            "dataset_provenance": dataset.provenance if dataset is not None else None,
            "demonstration_provenance": {k: v for k, v in demonstration.provenance.items() if k != "scenario_yaml"},
            "scenario_yaml": DumpScenario(scenario),
        },
    )


def blind_eye_errors(logged: dict[str, np.ndarray], image_size: tuple[int, int]) -> dict:
    """The blind eye's ticks and how far the fingertip's image point inferred from
    proprioception was from the marker the eye rendered there (px), where the eye saw it."""
    blind = logged["blind"][:, 0] > 0.5
    seen = blind & (logged["fingertip_eye_valid"][:, 0] > 0.5) if "fingertip_eye_valid" in logged else blind
    d = (logged["fingertip_inferred"] - logged["fingertip_eye"]) * np.asarray(image_size, float)
    px = np.linalg.norm(d, axis=1)[seen]
    return {
        "blind_ticks": int(blind.sum()),
        "compared_ticks": int(len(px)),
        "image_point_error_px": {
            "median": float(np.median(px)) if len(px) else None,
            "max": float(px.max()) if len(px) else None,
        },
    }


def _run_record(scenario: Scenario, dataset, demonstration, lookahead: Lookahead) -> dict:
    """How an imitation was made, for its result.json: enough to rebuild and rerun it."""
    im = scenario.imitation
    return {
        "package_version": package_version(),
        "random_seed": scenario.random_seed,
        "dataset_seed": dataset.seed if dataset is not None else None,
        "dataset_primitives": dataset.N if dataset is not None else None,
        "demonstration_seed": demonstration.provenance.get("seed"),
        "controller": im.controller,
        "variant": variant_name(im.search, im.modalities, im.lookahead)
        if im.controller == "range_search"
        else "diffik",
        "lookahead": lookahead.to_dict(),
        "modalities": list(im.modalities),
        "trial_noise": dataclasses.asdict(scenario.noise),
        "scenario_yaml": DumpScenario(scenario),
    }


def _attach_presses(result: ImitationResult, demonstration: Demonstration, events, forces, station, start) -> None:
    """The teacher's presses and the robot's notes on the imitation's clock, and who pressed
    each note how hard (the station's ``keyboard.press_forces``, logged every monitor tick)."""
    result.presses = demonstration.presses()
    result.played = spans_from_events(events, t0=start)  # a note still sounding at the end: off = inf
    names = station.GetSubsystemByName(f"{KEYBOARD_INSTANCE}.press_forces").presser_names
    result.press_forces = press_attribution(
        forces["time"] - start,
        forces["forces"],
        names,
        NOTE_NAMES,
        result.played,
        playing=f"{ARM_INSTANCE}::{PLAYING_TIP_GEOMETRY}",
    )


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


def _attach_frames(result: ImitationResult, frames, root_context, reference) -> None:
    recorder, frame_log = frames
    size = np.array(result.image_size, float)
    tracked = frame_log.read(root_context)
    frame_times = np.array(recorder.times)
    index = np.minimum(np.searchsorted(tracked["time"], frame_times + 1e-9), len(tracked["time"]) - 1)
    result.frames = list(recorder.frames)
    result.frame_times = frame_times
    result.frame_centres_px = tracked["centre"][index] * size
    result.frame_valid = tracked["valid"][index, 0] > 0.5
    result.reference_breaks, result.reference_values = reference


def back_project_to_plane(scenario: Scenario, pixels: np.ndarray, z: float) -> np.ndarray:
    """World points (K, 3) where the eye's rays through ``pixels`` (K, 2) meet the plane z."""
    fx, fy, cx, cy = intrinsics(scenario)
    X = X_WEye(scenario)
    rays_C = np.c_[(pixels[:, 0] - cx) / fx, (pixels[:, 1] - cy) / fy, np.ones(len(pixels))]
    rays_W = rays_C @ X[:3, :3].T
    origin = X[:3, 3]
    s = (z - origin[2]) / rays_W[:, 2]
    return origin + s[:, None] * rays_W


def _draw_paths(meshcat, scenario: Scenario, result: ImitationResult, values) -> None:
    """The hand's executed path (its centre, from the joint angles) and the visual
    reference back-projected onto the key plane, as Meshcat lines in the replay."""
    centre = np.r_[hand_centre(), 1.0]
    executed = np.array([(palm_pose(q) @ centre)[:3] for q in result.joint_positions])
    z = float(X_WKeyboard(scenario).translation()[2])
    reference = back_project_to_plane(scenario, values.T * np.asarray(result.image_size, float), z)
    meshcat.SetLine("/imitation/executed_hand_path", executed.T, 3.0, Rgba(0.1, 0.4, 1.0, 1.0))
    meshcat.SetLine("/imitation/reference_on_key_plane", reference.T, 3.0, Rgba(1.0, 0.6, 0.0, 1.0))


def reference_at(breaks: np.ndarray, values: np.ndarray, t: float) -> np.ndarray:
    """The zero-order-hold reference's value at time ``t``."""
    k = int(np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, values.shape[1] - 1))
    return values[:, k]


def write_performance(result: ImitationResult, out: Path) -> dict[str, str]:
    """The run as music: teacher.mid (the teacher's presses as the keyboard heard
    them), robot.mid (the robot's notes as they sounded, from the keyboard's events) and
    performance.wav (both as sound, teacher left and robot right, as long as the run), on the
    imitation's clock; the MIDI files at the piece's tempo map, as the teacher played it (120,
    MIDI's default, for the paper's slow task, whose notes are timed in seconds)."""
    t_end = float(result.times[-1])
    tempo, changes = result.tempo_bpm or 120.0, result.tempo_changes
    return {
        "teacher_midi": str(
            write_bytes_atomic(out / "teacher.mid", midi_bytes(result.presses, t_end, tempo, "teacher", changes))
        ),
        "robot_midi": str(
            write_bytes_atomic(out / "robot.mid", midi_bytes(result.played, t_end, tempo, "robot", changes))
        ),
        "sound": str(write_bytes_atomic(out / "performance.wav", wav_bytes([result.presses, result.played], t_end))),
    }


def write_imitation(result: ImitationResult, out: str | Path) -> dict:
    """Writes result.json, fig5_imitation.png, piano_roll.png, eye.mp4 (the robot's eye with
    the reference point and the tracked centre), piano.html (the Meshcat replay) and the
    performance as MIDI and sound (:func:`write_performance`) into ``out``."""
    out = ensure_output_dir(out)
    files = {
        "figure_5": str(write_bytes_atomic(out / "fig5_imitation.png", figure_5(result))),
        "piano_roll": str(
            write_bytes_atomic(
                out / "piano_roll.png",
                figure_piano_roll(result.score, result.played, NOTE_NAMES, t_end=float(result.times[-1]) + 0.5),
            )
        ),
    }
    if result.frames:
        breaks, values = result.reference_breaks, result.reference_values
        size = np.asarray(result.image_size, float)
        start = breaks[0]
        frames = [
            annotate(f, c, v, reference_at(breaks, values, t) * size if t >= start else None)
            for f, c, v, t in zip(
                result.frames, result.frame_centres_px, result.frame_valid, result.frame_times, strict=True
            )
        ]
        fps = 1.0 / float(np.median(np.diff(result.frame_times)))
        files["eye_video"] = str(write_video_atomic(out / "eye.mp4", frames, fps))
    if result.replay is not None:
        files["replay"] = str(result.replay.save_replay(out / "piano.html"))
    files.update(write_performance(result, out))
    files["result"] = str(out / "result.json")
    summary = {**result.summary(), "files": files}
    write_json_atomic(out / "result.json", {**summary, "series": result.series()})
    return summary
