"""An imitation's run read back from the diagram's context (its logs, the keyboard's note
events, the press forces and the eye's frames): :func:`ReadImitationResult`, the
:class:`~drake_mmimit.pipelines.imitation_result.ImitationResult` ``imitate`` returns.
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import Context

from drake_mmimit.geometry import arm_start_deg
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.imitation.timing import Lookahead
from drake_mmimit.imitation.wiring import Imitation
from drake_mmimit.keyboard import notes_played, press_attribution
from drake_mmimit.layout import NOTE_NAMES, PLAYING_TIP_GEOMETRY
from drake_mmimit.pipelines.imitation_result import ImitationResult
from drake_mmimit.pipelines.piano_imitation import PianoImitation
from drake_mmimit.plumbing import ARM_INSTANCE, KEYBOARD_INSTANCE, package_version
from drake_mmimit.scenario import DumpScenario, ImitationConfig, Scenario
from drake_mmimit.score import (
    beat_tolerance_at,
    spans_from_events,
)
from drake_mmimit.settings import variant_name


def ReadImitationResult(piano: PianoImitation, root_context: Context, *, wall_seconds: float = 0.0) -> ImitationResult:
    """The :class:`ImitationResult` of a run of ``piano``
    (:func:`~drake_mmimit.pipelines.piano_imitation.AddPianoImitation`) from the diagram's context
    after it: the executed and reference trajectories, the notes, the strict score with who pressed
    what how hard, the eye's frames when recorded; what ``imitate`` returns and
    :func:`~drake_mmimit.pipelines.imitation_files.write_imitation` writes (figures, result.json,
    eye.mp4)."""
    imitation, station = piano.imitation, piano.station
    events = station.GetOutputPort("keyboard.note_events").Eval(station.GetMyContextFromRoot(root_context))
    result = _result(imitation, root_context, wall_seconds, piano.scenario, piano.dataset, piano.demonstration, events)
    forces = piano.press_log.read(root_context)
    _attach_presses(result, piano.demonstration, events, forces, station, imitation.start)
    if piano.frames is not None:
        reference = piano.demonstration.reference(result.visual, start=imitation.start)
        _attach_frames(result, piano.frames, root_context, reference)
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
