"""Variants of the imitation controller, and the DiffIK baseline, on the same datasets and
demonstrations, over tasks across the keyboard (issue "The learned press", item 7).

A task is a piece the teacher plays (:data:`TASKS`: the paper's two keys, pairs at the
octave's edges, black keys, a wide jump, melodies with repeated notes, one shipped and one
not). For each seed, a dataset explored with that seed (N primitives) is made once (or read
from ``--datasets``) and shared by every task; each task's demonstration is recorded once;
each (task, variant, seed) result goes to ``OUT/<task>/<variant>/seed<k>.json`` as it
finishes, so an interrupted sweep resumes. Writes ``OUT/variants.json`` and
``OUT/variants.md``: per task and variant the strict score first (note-accurate runs, windows
right, pooled per-tick key F1, stray notes), then the press forces (median and largest peak
press), the paper's lenient success and the clean one beside it.

    python benchmarks/imitation_variants.py --tasks paper --seeds 0-9 --variants learned_press paper --out out/var
    python benchmarks/imitation_variants.py --tasks low_edge high_edge black jump --seeds 10-12 --out out/pairs
    python benchmarks/imitation_variants.py --tasks mary scale --tempo 60 --seeds 0-4 --out out/tempo
    python benchmarks/imitation_variants.py --midi tests/data/mary_100bpm.mid --seeds 0-4 --out out/midi

At a tempo (``--tempo``, issue #27) every task's notes are one beat each (the teacher presses
each on its beat) and its results go to ``OUT/<task>@<tempo>bpm/``; ``--midi FILE`` adds the
file's line as a task of its own (``midi:<name>``, following the file's tempo map unless
``--tempo``; ``--line top`` or ``bottom`` reads each file's melody or bass, ``midi:<name>#top``).
Beside the strict score stands mir_eval's note-level F1 (onsets within 50 ms; with offsets),
pooled over the runs by its counts.
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm import tqdm

from drake_mmimit.errors import InputError
from drake_mmimit.experiments.success import pooled_note_f1_of
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.io import ensure_output_dir, write_json_atomic, write_text_atomic
from drake_mmimit.melody import MELODIES, check_tempo
from drake_mmimit.music import LINES, read_midi_piece
from drake_mmimit.pipelines.demonstrate import run_demonstration, write_demonstration
from drake_mmimit.pipelines.explore import run_exploration, write_exploration
from drake_mmimit.pipelines.imitate import imitate
from drake_mmimit.scenario import LoadScenario, Scenario, ValidateScenario
from drake_mmimit.settings import VARIANT_NAMES, Variant

#: The tasks, by name: what the teacher plays. The paper's pair is where the variants were
#: tuned; the others are across the octave, where they were not.
TASKS = {
    "paper": "F4 G4",
    "low_edge": "C4 D4",  # white keys at the octave's low edge
    "high_edge": "B4 C5",  # white keys at its high edge
    "black": "C#4 D#4",  # two black keys
    "black_high": "A#4 G#4",  # two black keys, high
    "jump": "D4 A4",  # four white keys apart
    "wide_jump": "C4 G4",  # a fifth apart, from the edge
    "black_melody": MELODIES["black"],  # shipped ("black"): black keys only, at the keys' back, a rest
    "mary": MELODIES["mary"],  # shipped: repeated notes, C4 at the edge
    "scale": MELODIES["scale"],  # shipped: every white key, C4 to C5
    "ode": "E4 E4 F4 G4 G4 F4 E4 D4",  # not shipped: "Ode to Joy", its first phrase
    "twinkle": "C4 C4 G4 G4 A4 A4 G4",  # not shipped: "Twinkle, Twinkle", wide jumps
}

#: The model-based baseline, aimed with the hand's centre or the fingertip's marker.
BASELINES = ("diffik", "diffik_fingertip")


def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def _scenario(seed: int, scenario_file: str | None) -> Scenario:
    scenario = LoadScenario(filename=scenario_file) if scenario_file else Scenario()
    scenario.random_seed = seed
    return scenario


def _dataset(seed: int, n: int, folder: Path, scenario_file: str | None, first_of: str | None = None) -> str:
    """seed<k>/dataset.npz of ``folder`` (babbled if missing), or with ``first_of`` (a folder
    of seed<k>/dataset.npz of N' >= n) its first n columns, which babbling n records too."""
    path = folder / f"seed{seed}" / "dataset.npz"
    if path.is_file():
        return str(path)
    if first_of is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        SensorimotorDataset.load(Path(first_of) / f"seed{seed}" / "dataset.npz").first(n).save(path)
        return str(path)
    run = run_exploration(_scenario(seed, scenario_file), n, progress=False)
    write_exploration(run, path.parent)
    return str(path)


def _task_scenario(task: str, seed: int, scenario_file: str | None) -> Scenario:
    """The scenario of ``task``: a name of :data:`TASKS`, "scenario" (the scenario file's own
    demonstration), "midi:<path>" (with "#top" or "#bottom": that line of it, :data:`LINES`), each
    with an optional "@<tempo>bpm" (its notes a beat each; a MIDI file's at that tempo throughout)."""
    scenario = _scenario(seed, scenario_file)
    name, _, tempo = task.partition("@")
    demo = scenario.demonstration
    if name.startswith("midi:"):
        path, _, line = name.removeprefix("midi:").partition("#")
        piece = read_midi_piece(path, line=line or "strict")
        demo.keys, demo.tempo_bpm, demo.points = piece.tokens, piece.tempo_bpm, 0
        demo.tempo_changes = [] if tempo else piece.tempo_changes  # at --tempo: that tempo throughout
    elif name != "scenario":  # "scenario": whatever the scenario file's demonstration says
        demo.keys = TASKS[name].split()
        demo.points = 0 if name != "paper" or tempo else demo.points
    if tempo:
        demo.tempo_bpm, demo.points = float(tempo.removesuffix("bpm")), 0
    return scenario


def task_label(task: str, tempo: float | None) -> str:
    """A task's name in the results (and its folder): "mary", "mary@60bpm", "midi:<path>"."""
    return f"{task}@{tempo:g}bpm" if tempo else task


def _folder_name(task: str) -> str:
    return task.replace("midi:", "midi_").replace("/", "_")


def _demonstration(task: str, folder: Path, scenario_file: str | None) -> str:
    path = folder / _folder_name(task) / "demonstration.npz"
    if not path.is_file():
        write_demonstration(run_demonstration(_task_scenario(task, 0, scenario_file), progress=False), path.parent)
    return str(path)


def _one(
    task: str,
    variant: str,
    seed: int,
    dataset: str | None,
    demonstration: str,
    out: str,
    lock: bool,
    dead_skin: bool,
    scenario_file,
    learn: bool = False,
    deaf: bool = False,
) -> dict:
    scenario = _task_scenario(task, seed, scenario_file)
    scenario.imitation.learning.enabled = learn
    if variant in BASELINES:
        scenario.imitation.controller = "diffik"
        # The baseline aims with the imitated visual quantity: the hand's centre (the paper's
        # modalities) for "diffik", the fingertip's marker for "diffik_fingertip".
        # The fingertip's depth is imitated (logged) beside its marker; the baseline aims in the image.
        visual = ["fingertip", "fingertip_depth"] if variant == "diffik_fingertip" else ["vision"]
        scenario.imitation.modalities = ["proprioception", *visual, "touch"]
    else:
        name, _, changes = variant.partition("+")
        Variant(name).apply(scenario.imitation)
        for change in filter(None, changes.split("+")):
            set_field(scenario.imitation, change)
    scenario.imitation.lock_constrained_joints = lock
    scenario.imitation.dead_skin = dead_skin
    scenario.imitation.infer_touch = dead_skin
    scenario.imitation.deaf = deaf
    data = SensorimotorDataset.load(dataset) if variant not in BASELINES else None
    result = imitate(data, Demonstration.load(demonstration), scenario, progress=False, record=False)
    summary = {**result.summary(), "seed": seed, "variant_name": variant, "task": task}
    summary.pop("run", None)  # the scenario's YAML, once per run, is in the run's own result.json
    write_json_atomic(out, summary)
    return summary


def set_field(config, change: str) -> None:
    """Sets one field of ``config`` from "dotted.name=value" (a variant's "+" suffix, e.g.
    "learned_servo+search.servo.press_mm=1"), the value parsed as the field's type."""
    path, _, text = change.partition("=")
    *parents, leaf = path.split(".")
    target = config
    for name in parents:
        target = getattr(target, name, None)
    if target is None or not hasattr(target, leaf) or not text:
        raise InputError(
            f"--variants: {change!r}: expected <variant>+<imitation field>=<value>, e.g. +search.servo.press_mm=1"
        )
    kind = type(getattr(target, leaf))
    setattr(target, leaf, (text.lower() in ("1", "true", "yes")) if kind is bool else kind(text))


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def _signed(value: float | None) -> str:
    return "-" if value is None else f"{value:+.2f}"


def _pooled_f1(runs: list[dict]) -> float:
    tp, fp, fn = (sum(r["strict"]["tick_counts"][k] for r in runs) for k in ("tp", "fp", "fn"))
    return 2 * tp / (2 * tp + fp + fn) if tp + fp + fn else 1.0


def _row(task: str, variant: str, runs: list[dict]) -> dict:
    runs = sorted(runs, key=lambda r: r["seed"])
    px = [r["vision_error_px"]["median"] for r in runs]
    forces = [r["press_forces"] for r in runs]
    peaks = [f["peak_press_force_n"] for f in forces]
    return {
        "task": task,
        "notes": TASKS.get(task.partition("@")[0], task.removeprefix("midi:")),
        "variant": variant,
        "runs": len(runs),
        "note_accurate": sum(r["strict"]["note_accurate"] for r in runs),
        "on_the_beat": sum(r["strict"].get("on_the_beat", False) for r in runs),
        "median_onset_error_s": _median([e for r in runs for e in r["strict"].get("onset_errors_s", [])]),
        "median_release_error_s": _median([e for r in runs for e in r["strict"].get("release_errors_s", [])]),
        "windows_right": sum(r["strict"]["windows_right"] for r in runs),
        "windows": sum(len(r["strict"]["windows"]) for r in runs),
        "held_over": sum(sum(w.get("held_over", False) for w in r["strict"]["windows"]) for r in runs),
        "stray_notes": sum(len(r["strict"]["stray_notes"]) for r in runs),
        "pooled_tick_f1": _pooled_f1(runs),
        "note_f1_onset": pooled_note_f1_of(runs, "onset"),
        "note_f1_onset_offset": pooled_note_f1_of(runs, "onset_offset"),
        "beat_tolerance_s": runs[0]["strict"].get("beat_tolerance_s") if runs else None,
        "median_notes_per_run": float(np.median([len(r["notes_played"]) for r in runs])),
        "median_peak_press_force_n": float(np.median(peaks)),
        "max_peak_press_force_n": float(np.max(peaks)),
        "median_largest_other_force_n": float(np.median([f["largest_other_force_n"] for f in forces])),
        "success": sum(r["success"] for r in runs),
        "clean_success": sum(r["clean_success"] for r in runs),
        "median_vision_error_px": float(np.median(px)) if px else None,
        "median_yaw_deviation_deg": float(np.median([max(r["constrained_max_deviation_deg"]) for r in runs])),
        "void_searches": int(sum(r["void_searches"] for r in runs)),
        "learning": runs[0].get("learning_while_playing", {}).get("mode", "off") if runs else "off",
        "columns_added": int(sum(r.get("learning_while_playing", {}).get("columns_added", 0) for r in runs)),
        "seconds_probing": float(sum(r.get("learning_while_playing", {}).get("seconds_probing", 0.0) for r in runs)),
        "seeds_note_accurate": [r["seed"] for r in runs if r["strict"]["note_accurate"]],
        "seeds": [r["seed"] for r in runs],
    }


def table(results: dict[tuple[str, str], list[dict]]) -> tuple[list[dict], str]:
    rows = [_row(task, variant, runs) for (task, variant), runs in results.items() if runs]
    md = [
        "| task | variant | note-accurate | on the beat | onset error, median (s) | release error, median (s) "
        "| windows right | held over | stray notes | note F1, 50 ms onsets (with offsets) | pooled key F1 "
        "| peak press, median (max) (N) | lenient success | clean | notes/run | fingertip error (px) "
        "| held-joint dev (deg) | learning while playing: columns added (s probing) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        note_f1 = "-" if r["note_f1_onset"] is None else f"{r['note_f1_onset']:.2f} ({r['note_f1_onset_offset']:.2f})"
        md.append(
            f"| {r['task']} ({r['notes']}) | {r['variant']} | {r['note_accurate']}/{r['runs']} | "
            f"{r['on_the_beat']}/{r['runs']} | {_signed(r['median_onset_error_s'])} | "
            f"{_signed(r['median_release_error_s'])} | "
            f"{r['windows_right']}/{r['windows']} | {r['held_over']} | {r['stray_notes']} | {note_f1} | "
            f"{r['pooled_tick_f1']:.2f} | {r['median_peak_press_force_n']:.1f} ({r['max_peak_press_force_n']:.1f}) | "
            f"{r['success']}/{r['runs']} | {r['clean_success']}/{r['runs']} | {r['median_notes_per_run']:g} | "
            f"{r['median_vision_error_px']:.2f} | {r['median_yaw_deviation_deg']:.2f} | "
            + (f"{r['columns_added']} ({r['seconds_probing']:.0f} s) |" if r["learning"] == "on" else "off |")
        )
    totals = {}
    for r in rows:
        t = totals.setdefault(r["variant"], [0, 0, 0, 0])
        t[0] += r["note_accurate"]
        t[1] += r["runs"]
        t[2] += r["windows_right"]
        t[3] += r["windows"]
    md += ["", "| variant | note-accurate, all tasks | windows right, all tasks |", "|---|---|---|"]
    md += [f"| {v} | {t[0]}/{t[1]} | {t[2]}/{t[3]} |" for v, t in totals.items()]
    md.append("")
    im = Scenario().imitation
    tolerances = sorted({r["beat_tolerance_s"] for r in rows if r["beat_tolerance_s"] is not None})
    beat = " or ".join(f"{t:g}" for t in tolerances) or f"{im.beat_tolerance_s:g}"
    md.append(
        f"Medians over runs. note-accurate: each teacher press's window (+-{im.score_tolerance_s:g} s, never past "
        "the middle of the gap to the next press) sounds its key once, released by the window's end, and nothing "
        f"else sounds; on the beat: note-accurate with every onset within {beat} s of the teacher's (0.25 s, or a "
        "semiquaver at a tempo); onset and release errors: the robot's less the teacher's, over every window's "
        "note; note F1: mir_eval's note-level F1, onsets within 50 ms of the teacher's (with offsets: released "
        "within 20% of the press too), pooled over the runs."
    )
    return rows, "\n".join(md) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", default="0-9", help="seeds, e.g. 0-9 or 0,3,5")
    parser.add_argument("--tasks", nargs="+", default=None, choices=[*TASKS, "scenario"], help="default: paper")
    parser.add_argument("--tempo", type=float, default=None, help="play every task at this many beats a minute")
    parser.add_argument("--midi", nargs="+", default=[], help="MIDI files whose lines are tasks too")
    parser.add_argument("--line", choices=LINES, default="strict", help="which line of each --midi file (as the CLI)")
    parser.add_argument(
        "--variants",
        nargs="+",
        default=[*VARIANT_NAMES, *BASELINES],
        help=f"of {[*VARIANT_NAMES, *BASELINES]}; a variant's field changed: <variant>+<field>=<value>, "
        "e.g. learned_servo+search.servo.press_mm=1 (several '+' allowed)",
    )
    parser.add_argument("--primitives", type=int, default=50)
    parser.add_argument("--datasets", default=None, help="folder of seed<k>/dataset.npz (default: OUT/datasets)")
    parser.add_argument(
        "--first-of", default=None, help="a folder of seed<k>/dataset.npz of more primitives: use their first N"
    )
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--lock-joint", action="store_true")
    parser.add_argument("--dead-skin", action="store_true")
    parser.add_argument("--deaf", action="store_true", help="nothing heard: the press on touch alone (#31)")
    parser.add_argument("--learn", action="store_true", help="learning while playing on (range-search variants)")
    parser.add_argument("--scenario", default=None, help="scenario YAML for every run (default: built-in)")
    parser.add_argument("--out", default="out/variants")
    args = parser.parse_args()
    if args.tempo is not None:
        check_tempo("--tempo", args.tempo)
    for path in args.midi:
        read_midi_piece(path, line=args.line)  # a file that cannot be played: one line, before any run
    chosen = args.tasks if args.tasks is not None else ([] if args.midi else ["paper"])
    line = "" if args.line == "strict" else f"#{args.line}"
    args.tasks = [task_label(t, args.tempo) for t in chosen + [f"midi:{m}{line}" for m in args.midi]]
    for task in args.tasks:  # every task's piece checked before any run (its bounds, its speeds)
        ValidateScenario(_task_scenario(task, 0, args.scenario))
    for variant in args.variants:  # every variant named right before any run
        name = variant.partition("+")[0]
        if name not in (*VARIANT_NAMES, *BASELINES):
            raise InputError(f"--variants: {name!r}: expected one of {[*VARIANT_NAMES, *BASELINES]}")
        if "+" in variant:
            probe = Scenario().imitation
            Variant(name).apply(probe)
            for change in variant.split("+")[1:]:
                set_field(probe, change)
            probe.validate()
    out = ensure_output_dir(args.out)
    seeds = _seeds(args.seeds)
    datasets = Path(args.datasets) if args.datasets else out / "datasets"
    searching = [v for v in args.variants if v not in BASELINES]
    with ProcessPoolExecutor(args.workers) as pool:
        demos = {}
        jobs = {pool.submit(_demonstration, t, out / "demonstrations", args.scenario): t for t in args.tasks}
        paths = {}
        if searching:
            jobs |= {
                pool.submit(_dataset, s, args.primitives, datasets, args.scenario, args.first_of): ("seed", s)
                for s in seeds
            }
        for job in tqdm(as_completed(jobs), total=len(jobs), desc="demonstrations and datasets"):
            key = jobs[job]
            if isinstance(key, tuple):
                paths[key[1]] = job.result()
            else:
                demos[key] = job.result()
        results: dict[tuple[str, str], list[dict]] = {(t, v): [] for t in args.tasks for v in args.variants}
        jobs = {}
        for task in args.tasks:
            for variant in args.variants:
                for seed in seeds:
                    path = out / _folder_name(task) / variant / f"seed{seed}.json"
                    if path.is_file():
                        results[(task, variant)].append(json.loads(path.read_text()))
                        continue
                    job = pool.submit(
                        _one,
                        task,
                        variant,
                        seed,
                        paths.get(seed),
                        demos[task],
                        str(path),
                        args.lock_joint,
                        args.dead_skin,
                        args.scenario,
                        args.learn and variant not in BASELINES,
                        args.deaf,
                    )
                    jobs[job] = (task, variant)
        for job in tqdm(as_completed(jobs), total=len(jobs), desc="imitations"):
            results[jobs[job]].append(job.result())
    rows, md = table(results)
    write_json_atomic(
        out / "variants.json", {"seeds": seeds, "tasks": args.tasks, "primitives": args.primitives, "rows": rows}
    )
    write_text_atomic(out / "variants.md", md)
    print(md)
    print(f"wrote {out / 'variants.json'} and {out / 'variants.md'}")


if __name__ == "__main__":
    try:
        main()
    except InputError as e:  # bad input: one line, as the CLI says it
        raise SystemExit(f"imitation_variants.py: error: {e}") from None
