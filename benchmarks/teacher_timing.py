"""When the teacher's notes are heard, against the beats its path presses them on.

The teacher's hand rides three servoed slides along its scripted path (``teacher_pad_path``):
each note's press reaches its bottom on the beat. The keyboard hears a note when the key is down
past its sounding point (7 mm of a 10 mm dip), so when it is heard depends on how far behind its
path the finger is and how deep the press goes (``demonstration.tempo_press_depth_m``). For a
piece at a tempo (optionally changing tempo) and each press depth asked for, one demonstration
is simulated with the slides, their commands and the keys' travel logged: per note its beat, when
it was heard, the slide's lag at the beat and the key's deepest travel just after it, and per
press of the recording how far the teacher's tracked fingertip at the press's first sample is
from where it is at the press's middle one (px: where it settled, what the controllers aim at).

    python benchmarks/teacher_timing.py --melody "E4 D4 C4 D4 E4 E4 E4" --tempo 60 \\
        --tempo-change 4 90 --depths-mm 8.5 9.5 --out out/teacher_timing

writes ``OUT/teacher_timing.json`` and prints a table a line per note.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from pydrake.systems.primitives import LogVectorOutput
from tqdm import tqdm

from drake_mmimit.errors import InputError
from drake_mmimit.imitation.timing import press_spans
from drake_mmimit.io import ensure_output_dir, write_json_atomic
from drake_mmimit.pipelines.demonstrate import AddDemonstration, ReadDemonstrationRun, teacher_scenario
from drake_mmimit.pipelines.harness import BuildRun, StartRig
from drake_mmimit.scenario import Scenario, ValidateScenario
from drake_mmimit.teacher import tempo_schedule

#: How long after a note's beat its key's deepest travel is read (s).
AFTER_BEAT_S = 0.1


def first_sample_off_settled_px(demonstration) -> list[float]:
    """Per press of ``demonstration`` (a run of its touch reference at 1), how far its tracked
    fingertip at the press's first sample is from where it is at the press's middle sample (px)."""
    rises, _, settled = press_spans(demonstration.touch)
    image = demonstration.fingertip * np.asarray(demonstration.image_size, float)
    return [round(float(np.linalg.norm(image[r] - image[m])), 2) for r, m in zip(rises, settled, strict=True)]


def teacher_timing(keys: list[str], tempo_bpm: float, changes: list[list[float]], depth_m: float) -> dict:
    """One demonstration of ``keys`` at ``tempo_bpm`` (and ``changes``) with the teacher pressing
    ``depth_m`` below the keys' tops: per note its beat, heard onset, the slide's lag at the beat
    (mm, the press's slide) and its key's deepest travel within :data:`AFTER_BEAT_S` after it."""
    scenario = Scenario()
    d = scenario.demonstration
    d.keys, d.tempo_bpm, d.tempo_changes, d.points, d.tempo_press_depth_m = keys, tempo_bpm, changes, 0, depth_m
    ValidateScenario(scenario)
    scenario = teacher_scenario(scenario)
    rig = StartRig(scenario, teacher=True)
    recording = AddDemonstration(builder=rig.builder, station=rig.station, senses=rig.senses, scenario=scenario)
    slides = LogVectorOutput(rig.station.GetOutputPort("teacher.state"), rig.builder, 0.002)
    commands = LogVectorOutput(recording.command.get_output_port(), rig.builder, 0.002)
    travel = LogVectorOutput(rig.station.GetOutputPort("keyboard.key_travel"), rig.builder, 0.002)
    run = BuildRun(rig, scenario)
    run.advance(recording.end_time, step=0.05, desc=f"demonstration, {1000 * depth_m:g} mm", unit="s")
    played = ReadDemonstrationRun(recording, run.context)
    events = [e for e in played.note_events if e.on]
    context = run.simulator.get_context()
    t = slides.FindLog(context).sample_times()
    lag = slides.FindLog(context).data()[2] - commands.FindLog(context).data()[2]  # the press's slide
    keys_travel = travel.FindLog(context).data()
    beats = [n.beat_s for n in tempo_schedule(scenario.demonstration).notes if n.key is not None]
    notes = []
    for beat, event in zip(beats, events, strict=False):
        at = int(np.searchsorted(t, beat))
        after = (t >= beat) & (t <= beat + AFTER_BEAT_S)
        notes.append(
            {
                "key": event.note,
                "beat_s": round(float(beat), 4),
                "heard_s": round(float(event.time), 4),
                "heard_minus_beat_ms": round(1000 * (event.time - beat), 1),
                "slide_lag_at_beat_mm": round(1000 * abs(float(lag[min(at, len(lag) - 1)])), 2),
                "key_travel_after_mm": round(1000 * float(keys_travel[:, after].max()), 2),
            }
        )
    heard = np.array([n["heard_s"] for n in notes])
    planned = np.array([n["beat_s"] for n in notes[: len(heard)]])
    relative = (heard - heard[0]) - (planned - planned[0]) if len(heard) else np.zeros(0)
    return {
        "press_depth_mm": 1000 * depth_m,
        "first_sample_off_settled_px": first_sample_off_settled_px(played.demonstration),
        "notes_planned": len(beats),
        "notes_heard": len(events),
        "heard_against_beats_max_ms": round(1000 * float(np.abs(relative).max(initial=0.0)), 1),
        "notes": notes,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--melody", default="E4 D4 C4 D4 E4 E4 E4", help="notes in beats (default: mary)")
    parser.add_argument("--tempo", type=float, default=60.0, help="beats a minute (default 60)")
    parser.add_argument("--tempo-change", type=float, nargs=2, metavar=("BEAT", "BPM"), default=None)
    parser.add_argument("--depths-mm", type=float, nargs="+", default=[8.5, 9.5], help="press depths (mm)")
    parser.add_argument("--out", required=True, help="output folder")
    args = parser.parse_args(argv)
    try:
        out = ensure_output_dir(args.out)
        changes = [list(args.tempo_change)] if args.tempo_change else []
        results = [
            teacher_timing(args.melody.split(), args.tempo, changes, depth / 1000.0)
            for depth in tqdm(args.depths_mm, desc="press depths", unit="depth")
        ]
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    write_json_atomic(out / "teacher_timing.json", {"melody": args.melody, "tempo_bpm": args.tempo, "runs": results})
    for r in results:
        print(
            f"press {r['press_depth_mm']:g} mm: {r['notes_heard']}/{r['notes_planned']} notes heard, "
            f"heard against the beats (from the first) at most {r['heard_against_beats_max_ms']:g} ms; "
            f"the fingertip at a press's first sample off where it settled: "
            f"{', '.join(f'{px:g}' for px in r['first_sample_off_settled_px'])} px"
        )
        for n in r["notes"]:
            print(
                f"  {n['key']:3s} beat {n['beat_s']:7.3f} s  heard {n['heard_minus_beat_ms']:+6.1f} ms  "
                f"slide lag {n['slide_lag_at_beat_mm']:.2f} mm  key down {n['key_travel_after_mm']:.2f} mm"
            )
    print(f"wrote {out / 'teacher_timing.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
