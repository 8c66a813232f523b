"""The teacher's demonstration (paper section III), simulated: the teacher's hand plays two
notes in front of the robot's left eye; the robot's HandTracker turns the frames into the
visual reference, the keyboard says when the teacher's key is down (the touch reference)
and which notes sounded.

``run_demonstration`` is built from public pieces a Drake user composes in a diagram of their
own: :func:`AddDemonstration` (the teacher's command and the eye's records, on a station
with the teacher's hand) and :func:`ReadDemonstrationRun` (the Demonstration from a context).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_mmimit.errors import ConfigError
from drake_mmimit.geometry import X_WKeyboard
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.io import ensure_output_dir, write_bytes_atomic, write_json_atomic, write_video_atomic
from drake_mmimit.keyboard import NoteEvent, notes_played
from drake_mmimit.logs import PortLog
from drake_mmimit.music import midi_bytes, wav_bytes
from drake_mmimit.naming import add_named, check_in_builder, check_prefix, prefixed
from drake_mmimit.pipelines.harness import BuildRun, StartRig
from drake_mmimit.plumbing import TEACHER_INSTANCE
from drake_mmimit.scenario import DemonstrationConfig, DumpScenario, LoadScenario, Scenario, at_piece_rate
from drake_mmimit.score import spans_from_events
from drake_mmimit.scripted import pad_position
from drake_mmimit.seeding import rng_for
from drake_mmimit.senses import ModalityNormalisation, Senses
from drake_mmimit.station import X_WTeacherBase
from drake_mmimit.teacher import TeacherPiece, teacher_pad_path, tempo_schedule
from drake_mmimit.viz import EyeFrameRecorder


def MakeTeacherCommand(scenario: Scenario) -> TrajectorySource:
    """The teacher hand's slides along :func:`teacher_pad_path` (positions and velocities,
    for the station's ``teacher.desired_state``): its pad from where the robot's hand rests
    to key A, down, held, up, across to key B, down, held, up; then still."""
    home = np.deg2rad(scenario.arm.home_deg)
    pad_home = pad_position(home)
    rng = rng_for(scenario.random_seed, "teacher.path") if scenario.demonstration.vary else None
    times, pads = teacher_pad_path(scenario.demonstration, pad_home, X_WKeyboard(scenario).GetAsMatrix4(), rng)
    R = X_WTeacherBase(scenario).rotation().matrix()
    slides = (pads - pad_home) @ R  # the slides run along the base frame's axes
    times = np.r_[times, times[-1] + 1000.0]
    slides = np.vstack([slides, slides[-1]])
    return TrajectorySource(PiecewisePolynomial.FirstOrderHold(times, slides.T), output_derivative_order=1)


@dataclass
class DemonstrationRun:
    """What the simulated demonstration produced: the Demonstration, the eye's frames at
    the tracker's rate (raw) with the tracked centre at each, and the note events."""

    demonstration: Demonstration
    frames: list[np.ndarray]
    frame_times: np.ndarray
    frame_centres_px: np.ndarray
    frame_valid: np.ndarray
    note_events: list[NoteEvent]
    wall_seconds: float
    frame_fingertip_px: np.ndarray | None = None  # the tracked fingertip marker at each frame


def teacher_scenario(scenario: Scenario) -> Scenario:
    """The scenario the demonstration runs in: at the piece's rate (:func:`at_piece_rate`),
    the tracker's colour range set to the teacher hand's
    (``demonstration.tracker_hsv_low``/``high``) when one is given."""
    scenario = at_piece_rate(scenario)
    demo = scenario.demonstration
    if not demo.tracker_hsv_low:
        return scenario
    changed = copy.deepcopy(scenario)
    changed.senses.tracker.flow.hsv_low = list(demo.tracker_hsv_low)
    changed.senses.tracker.flow.hsv_high = list(demo.tracker_hsv_high)
    return changed


def _recorded(scenario: Scenario, logged: dict, events) -> Demonstration:
    """The Demonstration from the samples logged at ``rate_hz`` and the keyboard's events:
    ``points`` samples from ``record_start_s``, on their own clock (0 at the first)."""
    demo = scenario.demonstration
    keep = logged["time"] >= demo.record_start_s - 1e-9
    times = logged["time"][keep][: demo.record_points()]
    if len(times) != demo.record_points():
        raise RuntimeError(f"demonstration: recorded {len(times)} samples, expected {demo.record_points()}")
    kept = {name: values[keep][: demo.record_points()] for name, values in logged.items()}
    return Demonstration(
        times=times - times[0],
        vision=kept["vision"],
        vision_valid=kept["valid"][:, 0] > 0.5,
        touch=(kept["sounding"].max(axis=1) > 0.5).astype(float),
        notes=notes_played(events),
        rate_hz=demo.rate_hz,
        normalisation={
            m: ModalityNormalisation(scenario)[m] for m in ("vision", "orientation", "fingertip", "fingertip_depth")
        },
        orientation=kept["orientation"][:, 0],
        fingertip=kept["fingertip"],
        fingertip_valid=kept["fingertip_valid"][:, 0] > 0.5,
        fingertip_depth=kept["fingertip_depth"][:, 0],
        # The teacher's presses as the keyboard heard them, on the samples' clock.
        key_events=spans_from_events(events, t_end=float(times[-1]), t0=float(times[0])),
        tempo_bpm=demo.tempo_bpm,
        tempo_changes=_tempo_changes_s(demo, float(times[0])),
        teacher=TeacherPiece.of(demo),
        provenance={
            "source": "simulation",
            "seed": scenario.random_seed,
            "record_start_s": demo.record_start_s,
            "scenario_yaml": DumpScenario(scenario),
        },
    )


def _tempo_changes_s(demo: DemonstrationConfig, t0: float) -> list[tuple[float, float]]:
    """The piece's tempo changes as the teacher played them, on the samples' clock (0 at
    ``t0``): for the MIDI files written of it (a varying teacher's are where it meant them)."""
    if demo.tempo_bpm <= 0 or not demo.tempo_changes:
        return []
    return [(t - t0, bpm) for t, bpm in tempo_schedule(demo).tempo_changes_s]


@dataclass
class DemonstrationRecorder:
    """What :func:`AddDemonstration` added: the teacher's command, the eye's frame recorder, the
    log of the samples at the demonstration's rate and the tracker's log at its own, and what
    reading them needs (:func:`ReadDemonstrationRun`)."""

    command: TrajectorySource
    recorder: EyeFrameRecorder
    samples: PortLog
    per_frame: PortLog
    station: Diagram
    scenario: Scenario

    @property
    def end_time(self) -> float:
        """When to stop simulating: the last sample recorded."""
        return self.scenario.demonstration.record_seconds() + 1e-6


def AddDemonstration(
    *, builder: DiagramBuilder, station: Diagram, senses: Senses, scenario: Scenario, prefix: str = ""
) -> DemonstrationRecorder:
    """The teacher's demonstration (paper III) added to a diagram of one's own: the teacher's
    hand moved along its path (:func:`MakeTeacherCommand`) on ``station`` (a MakeStation
    diagram with ``teacher=True``, in ``builder``, built from :func:`teacher_scenario`), seen by
    the robot's eye through ``senses`` (:func:`~drake_mmimit.senses.AddSenses`), and logged at
    ``demonstration.rate_hz`` with the keys sounding. Run it to ``end_time`` and read it with
    :func:`ReadDemonstrationRun`. ``prefix`` names every system added."""
    check_prefix(prefix)
    if not station.HasInputPort(f"{TEACHER_INSTANCE}.desired_state"):
        raise ConfigError("station: expected the teacher's hand in it (MakeStation(scenario, teacher=True))")
    if not senses.hand_tracker.HasOutputPort("hand_orientation"):
        raise ConfigError(
            "senses.hand_tracker: expected an output port 'hand_orientation' (the demonstration records it)"
        )
    check_in_builder(builder, {"station": station, **senses.systems()})
    demo = scenario.demonstration
    command = add_named(builder, prefixed(prefix, "teacher_command"), MakeTeacherCommand(scenario))
    builder.Connect(command.get_output_port(), station.GetInputPort(f"{TEACHER_INSTANCE}.desired_state"))
    cam = scenario.eye.camera
    period = scenario.senses.tracker.period
    recorder = add_named(builder, prefixed(prefix, "eye_frames"), EyeFrameRecorder(cam.width, cam.height, period))
    builder.Connect(station.GetOutputPort("camera.rgb_image"), recorder.GetInputPort("color_image"))
    tracker = senses.hand_tracker
    samples = PortLog(
        builder,
        prefixed(prefix, "demonstration_log"),
        {
            "vision": tracker.GetOutputPort("hand_position"),
            "valid": tracker.GetOutputPort("valid"),
            "orientation": tracker.GetOutputPort("hand_orientation"),
            "fingertip": senses.fingertip_tracker.GetOutputPort("fingertip_position"),
            "fingertip_valid": senses.fingertip_tracker.GetOutputPort("fingertip_valid"),
            "fingertip_depth": senses.fingertip_tracker.GetOutputPort("fingertip_depth"),
            "sounding": station.GetOutputPort("keyboard.notes_sounding"),
        },
        1.0 / demo.rate_hz,
    )
    per_frame = PortLog(
        builder,
        prefixed(prefix, "tracker_log"),
        {
            "centre": tracker.GetOutputPort("hand_position"),
            "valid": tracker.GetOutputPort("valid"),
            "fingertip": senses.fingertip_tracker.GetOutputPort("fingertip_position"),
            "fingertip_valid": senses.fingertip_tracker.GetOutputPort("fingertip_valid"),
        },
        period,
    )
    return DemonstrationRecorder(command, recorder, samples, per_frame, station, scenario)


def ReadDemonstrationRun(
    demonstration: DemonstrationRecorder, root_context: Context, *, wall_seconds: float = 0.0
) -> DemonstrationRun:
    """The Demonstration (``demonstration.record_points()`` samples at ``rate_hz``), the eye's
    frames with the tracked centre at each and the note events of a run of
    :func:`AddDemonstration`, from the diagram's context after it."""
    scenario, station, recorder = demonstration.scenario, demonstration.station, demonstration.recorder
    cam = scenario.eye.camera
    events = station.GetOutputPort("keyboard.note_events").Eval(station.GetMyContextFromRoot(root_context))
    recorded = _recorded(scenario, demonstration.samples.read(root_context), events)
    tracked = demonstration.per_frame.read(root_context)
    size = np.array([cam.width, cam.height], float)
    frame_times = np.array(recorder.times)
    # The tracked centre after each frame: the log's next sample (it publishes before the
    # tracker's tick at the same instant).
    index = np.searchsorted(tracked["time"], frame_times + 1e-9)
    index = np.minimum(index, len(tracked["time"]) - 1)
    return DemonstrationRun(
        demonstration=recorded,
        frames=list(recorder.frames),
        frame_times=frame_times,
        frame_centres_px=tracked["centre"][index] * size,
        frame_valid=tracked["valid"][index, 0] > 0.5,
        note_events=list(events),
        wall_seconds=wall_seconds,
        frame_fingertip_px=np.where(
            tracked["fingertip_valid"][index] > 0.5, tracked["fingertip"][index] * size, np.nan
        ),
    )


def run_demonstration(scenario: Scenario, *, progress: bool = True, meshcat=None) -> DemonstrationRun:
    """Runs the teacher through the station's camera and the robot's HandTracker and
    records the Demonstration (``demonstration.record_points()`` samples at ``rate_hz``)."""
    scenario = teacher_scenario(scenario)
    demo = scenario.demonstration
    rig = StartRig(scenario, meshcat=meshcat, teacher=True)
    recording = AddDemonstration(builder=rig.builder, station=rig.station, senses=rig.senses, scenario=scenario)
    run = BuildRun(rig, scenario, record=meshcat is not None)
    run.advance(recording.end_time, step=1.0 / demo.rate_hz, desc="demonstration", unit="sample", progress=progress)
    return ReadDemonstrationRun(recording, run.context, wall_seconds=run.wall_seconds)


def demonstrate(scenario: Scenario, **kwargs) -> Demonstration:
    """The paper's demonstration phase in the simulated scene: returns the Demonstration."""
    return run_demonstration(scenario, **kwargs).demonstration


def annotate(
    frame: np.ndarray, tracked_px=None, tracked_valid: bool = True, reference_px=None, fingertip_px=None
) -> np.ndarray:
    """A copy of ``frame`` with the tracked centre (a cross: green, red when held), the
    reference point (a yellow circle) and the tracked fingertip marker (a small magenta
    square, when given) drawn on it."""
    out = np.ascontiguousarray(frame[:, :, :3]).copy()
    if fingertip_px is not None and np.all(np.isfinite(fingertip_px)):
        cv2.drawMarker(out, tuple(int(round(c)) for c in fingertip_px), (255, 0, 255), cv2.MARKER_SQUARE, 8, 1)
    if reference_px is not None and np.all(np.isfinite(reference_px)):
        cv2.circle(out, tuple(int(round(c)) for c in reference_px), 6, (255, 215, 0), 2)
    if tracked_px is not None and np.all(np.isfinite(tracked_px)):
        colour = (0, 220, 0) if tracked_valid else (230, 0, 0)
        cv2.drawMarker(out, tuple(int(round(c)) for c in tracked_px), colour, cv2.MARKER_CROSS, 12, 2)
    return out


def write_demonstration(run: DemonstrationRun, out: str | Path, fps: float | None = None) -> dict:
    """Writes demonstration.npz, demonstration_eye.mp4 (the eye with the tracked centre)
    and demonstration.json into ``out``; returns the summary."""
    out = ensure_output_dir(out)
    d = run.demonstration
    fps = fps or (1.0 / np.median(np.diff(run.frame_times)) if len(run.frame_times) > 1 else 15.0)
    tips = run.frame_fingertip_px if run.frame_fingertip_px is not None else [None] * len(run.frames)
    frames = [
        annotate(f, c, v, fingertip_px=t)
        for f, c, v, t in zip(run.frames, run.frame_centres_px, run.frame_valid, tips, strict=True)
    ]
    t_end = float(d.times[-1])
    files = {
        "demonstration": str(d.save(out / "demonstration.npz")),
        # The teacher's presses as the keyboard heard them, as MIDI and sound.
        "teacher_midi": str(
            write_bytes_atomic(
                out / "teacher.mid", midi_bytes(d.key_events, t_end, d.tempo_bpm or 120.0, "teacher", d.tempo_changes)
            )
        ),
        "sound": str(write_bytes_atomic(out / "teacher.wav", wav_bytes([d.key_events], t_end))),
        "eye_video": str(write_video_atomic(out / "demonstration_eye.mp4", frames, fps)),
        "summary": str(out / "demonstration.json"),
    }
    size = np.asarray(d.image_size or (1, 1), float)
    px = d.vision[d.vision_valid] * size
    summary = {
        "points": d.T,
        "rate_hz": d.rate_hz,
        "seconds": float(d.times[-1]),
        "notes": d.notes,
        "tempo_bpm": d.tempo_bpm,
        "tempo_changes": [[round(t, 3), bpm] for t, bpm in d.tempo_changes],
        "key_events": [{"key": e.key, "on_s": round(e.on, 3), "off_s": round(e.off, 3)} for e in d.key_events],
        "touch_samples_on": int(d.touch.sum()),
        "vision_valid_fraction": float(d.vision_valid.mean()),
        "fingertip_valid_fraction": float(d.fingertip_valid.mean()) if d.fingertip is not None else None,
        "image_travel_px": (px.max(axis=0) - px.min(axis=0)).round(1).tolist() if len(px) else None,
        "wall_seconds": run.wall_seconds,
        "files": files,
    }
    write_json_atomic(out / "demonstration.json", summary)
    return summary


def record_demonstration(*, scenario_yaml: str, out: str) -> Demonstration:
    """Runs the demonstration of ``scenario_yaml`` and writes it into ``out`` (in a worker
    process: plain data in, the Demonstration out; its frames stay in the video)."""
    run = run_demonstration(LoadScenario(data=scenario_yaml), progress=False)
    write_demonstration(run, out)
    return run.demonstration
