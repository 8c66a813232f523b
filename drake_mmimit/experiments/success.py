"""The success experiment (paper section III-A): "We have run 50 repetitions of the full
experiment, where the iCub robot is required to play consequentially two keys, as from the
teacher demonstration. The success achieved [...] was 45 over 50 (90%)."

Each repetition k has its own seed (the scenario's ``random_seed`` + k): a new exploration
of N primitives and its own trial noise (``scenario.noise``: the eye's pixels, the encoders,
the skin's blink and the arm's start; on by default); all imitate the one demonstration, or
with ``demonstration.vary`` each its own (``--demonstration-per-repetition``). A repetition
succeeds when the demonstrated notes sound in order (other notes allowed, the paper's
criterion, lenient); "clean" when nothing else sounds; "note-accurate" (the headline, the
strict score of :mod:`drake_mmimit.score`) when every teacher press's window sounds its
key once and nothing sounds outside them. Each rate comes with its 95% Wilson interval, and
the per-tick key F1 is pooled over the repetitions.
Writes ``success.json``, ``success.csv`` (one row per repetition), ``success.md`` and
``fig5_repetitions.png`` (executed against reference over the repetitions).
"""

from __future__ import annotations

import csv
import dataclasses
import io
from concurrent.futures import Executor
from pathlib import Path

import numpy as np

from drake_mmimit.experiments.repetitions import StartRepetitions
from drake_mmimit.experiments.stats import wilson_interval
from drake_mmimit.io import write_bytes_atomic, write_json_atomic, write_text_atomic
from drake_mmimit.pipelines.figures import figure_5_repetitions
from drake_mmimit.scenario import Scenario
from drake_mmimit.score import NOTE_ONSET_TOLERANCE_S, NoteCounts, pooled_note_f1

PAPER = {"successes": 45, "repetitions": 50, "rate": 0.9}


def per_repetition_row(result: dict) -> dict:
    """The CSV row of one repetition (what it measured; its wall time stays in its trial
    file, so that a resumed sweep's table is the uninterrupted one's)."""
    errors = result["errors_normalised"]
    strict = result["strict"]
    return {
        "seed": result["seed"],
        "primitives": result.get("n") or 0,
        "note_accurate": int(strict["note_accurate"]),
        "on_the_beat": int(strict.get("on_the_beat", False)),
        "median_onset_error_s": strict.get("median_onset_error_s"),
        "windows_right": strict["windows_right"],
        "windows": " / ".join(" ".join(w["sounded"]) or "-" for w in strict["windows"]),
        "stray_notes": len(strict["stray_notes"]),
        "tick_f1": strict["tick_f1"],
        "note_f1_onset": strict["note_f1"]["onset"]["f1"] if "note_f1" in strict else float("nan"),
        "note_f1_onset_offset": strict["note_f1"]["onset_offset"]["f1"] if "note_f1" in strict else float("nan"),
        "peak_press_force_n": result["press_forces"]["peak_press_force_n"],
        "largest_other_force_n": result["press_forces"]["largest_other_force_n"],
        "success": int(result["success"]),
        "clean_success": int(result["clean_success"]),
        "notes_played": " ".join(result["notes_played"]),
        "wrong_notes": len(result["wrong_notes"]),
        "error_proprioception": errors.get("proprioception", float("nan")),
        "error_vision": errors.get("vision", float("nan")),
        "error_touch": errors.get("touch", float("nan")),
        "vision_error_median_px": result["vision_error_px"]["median"],
        "held_joint_max_deviation_deg": max(result["constrained_max_deviation_deg"], default=0.0),
        "void_searches": result["void_searches"],
    }


def csv_text(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    return buffer.getvalue()


def pooled_note_f1_of(results: list[dict], kind: str) -> float | None:
    """mir_eval's note-level F1 (``kind``: "onset" or "onset_offset") pooled over the
    results (their summaries) by its counts; None when any was written before it."""
    counts = [r["strict"]["note_f1"][kind] for r in results if "note_f1" in r["strict"]]
    if len(counts) < len(results) or not counts:
        return None
    return pooled_note_f1(NoteCounts(c["matched"], c["demonstrated"], c["played"]) for c in counts)


def success_summary(results: list[dict]) -> dict:
    """Successes, clean successes and their 95% Wilson intervals."""
    n = len(results)
    wins = sum(r["success"] for r in results)
    clean = sum(r["clean_success"] for r in results)
    strict = sum(r["strict"]["note_accurate"] for r in results)
    tp, fp, fn = (sum(r["strict"]["tick_counts"][k] for r in results) for k in ("tp", "fp", "fn"))
    forces = sorted(r["press_forces"]["peak_press_force_n"] for r in results)
    beat = sum(r["strict"].get("on_the_beat", False) for r in results)
    onsets = sorted(e for r in results for e in r["strict"].get("onset_errors_s", []))
    return {
        "note_accurate": strict,
        "note_accurate_rate": strict / n,
        "note_accurate_wilson95": list(wilson_interval(strict, n)),
        "on_the_beat": beat,
        "on_the_beat_wilson95": list(wilson_interval(beat, n)),
        "median_onset_error_s": float(np.median(onsets)) if onsets else None,
        "pooled_tick_f1": 2 * tp / (2 * tp + fp + fn) if tp + fp + fn else 1.0,
        "pooled_note_f1_onset": pooled_note_f1_of(results, "onset"),
        "pooled_note_f1_onset_offset": pooled_note_f1_of(results, "onset_offset"),
        "median_peak_press_force_n": float(np.median(forces)) if forces else 0.0,
        "max_peak_press_force_n": float(max(forces, default=0.0)),
        **_blind_eye_summary(results),
        "repetitions": n,
        "successes": wins,
        "rate": wins / n,
        "wilson95": list(wilson_interval(wins, n)),
        "clean_successes": clean,
        "clean_rate": clean / n,
        "clean_wilson95": list(wilson_interval(clean, n)),
        "seeds_failed": [r["seed"] for r in results if not r["success"]],
    }


def _blind_eye_summary(results: list[dict]) -> dict:
    """With the eye blind around the presses: the median over the repetitions of
    each one's median error of the image point inferred from proprioception (px), and the
    largest error of any tick; nothing when the eye saw throughout."""
    blind = [r["blind_eye"] for r in results if r.get("blind_eye")]
    medians = [b["image_point_error_px"]["median"] for b in blind if b["image_point_error_px"]["median"] is not None]
    if not medians:
        return {}
    return {
        "blind_image_point_error_median_px": float(np.median(medians)),
        "blind_image_point_error_max_px": float(max(b["image_point_error_px"]["max"] for b in blind)),
    }


def run_success(
    scenario: Scenario,
    *,
    repetitions: int,
    primitives: int,
    out: str | Path,
    executor: Executor,
    datasets: str | Path | None = None,
    demonstration: str | None = None,
    progress: bool = True,
) -> dict:
    """Runs (or resumes) the success experiment in ``out``; returns its summary."""
    controller = scenario.imitation.controller
    primitives = None if controller == "diffik" else int(primitives)
    run = StartRepetitions(
        "success",
        scenario,
        {"primitives": primitives},
        repetitions=repetitions,
        out=out,
        datasets=datasets,
        demonstration=demonstration,
        progress=progress,
    )
    out, demo = run.out, run.demonstration
    if controller == "range_search":
        run.explore(scenario, primitives, executor, progress=progress)
    results = list(run.imitate("success", run.trials(scenario, primitives), executor, progress=progress).values())
    summary = {
        "experiment": "success (paper III-A)",
        "controller": controller,
        "primitives": primitives,
        "notes_demonstrated": demo.notes,
        **success_summary(results),
        "paper": PAPER,
        "criterion": "note-accurate: each teacher press's window (widened by tolerance_s) sounds its key once and "
        "nothing sounds outside them; lenient (the paper's): the demonstrated notes sound in order, other notes "
        "allowed; clean: nothing else",
        "tolerance_s": scenario.imitation.score_tolerance_s,
        "beat_tolerance_s": scenario.imitation.beat_tolerance_s,
        "lookahead": scenario.imitation.lookahead,
        "demonstrations": run.config["demonstrations"],
        "trial_noise": dataclasses.asdict(scenario.noise),
    }
    rows = [per_repetition_row(r) for r in results]
    files = {
        "csv": str(write_text_atomic(out / "success.csv", csv_text(rows))),
        "markdown": str(write_text_atomic(out / "success.md", success_markdown(summary, rows))),
        "figure_5": str(
            write_bytes_atomic(
                out / "fig5_repetitions.png",
                figure_5_repetitions({f"N = {primitives}" if primitives else controller: results}),
            )
        ),
    }
    if controller == "range_search":
        # Fig. 4 of the first seed's babbling, as it was run: the folder (seed<k>_n<N'>)
        # says how many primitives it drew when the cache served the first N of N' > N.
        babbling = run.cache.find(scenario, run.seeds[0], primitives).parent
        fig4 = babbling / "fig4_visual_trajectories.png"
        if fig4.is_file():
            name = f"fig4_visual_trajectories_{babbling.name}.png"
            files["figure_4"] = str(write_bytes_atomic(out / name, fig4.read_bytes()))
    summary["files"] = files
    write_json_atomic(out / "success.json", {**summary, "per_repetition": rows})
    return summary


def success_line(summary: dict) -> str:
    lo, hi = summary["wilson95"]
    paper = summary["paper"]
    slo, shi = summary["note_accurate_wilson95"]
    blind = (
        f"; blind around the presses, the inferred image point's error median "
        f"{summary['blind_image_point_error_median_px']:.1f} px "
        f"(largest {summary['blind_image_point_error_max_px']:.1f})"
        if "blind_image_point_error_median_px" in summary
        else ""
    )
    return (
        f"note-accurate {summary['note_accurate']}/{summary['repetitions']} = "
        f"{100 * summary['note_accurate_rate']:.0f}% (95% Wilson interval {100 * slo:.0f}-{100 * shi:.0f}%; "
        f"on the beat {summary.get('on_the_beat', 0)}/{summary['repetitions']}, median onset error "
        f"{_seconds(summary.get('median_onset_error_s'))}; "
        f"pooled key F1 {summary['pooled_tick_f1']:.2f}, "
        f"note F1 (mir_eval, 50 ms onsets) {_f1(summary.get('pooled_note_f1_onset'))}, "
        f"with offsets {_f1(summary.get('pooled_note_f1_onset_offset'))}, "
        f"median peak press {summary['median_peak_press_force_n']:.1f} N, largest "
        f"{summary.get('max_peak_press_force_n', 0.0):.1f} N)"
        f"; lenient, beside it: the paper's success {summary['successes']}/{summary['repetitions']} = "
        f"{100 * summary['rate']:.0f}% "
        f"(95% Wilson interval {100 * lo:.0f}-{100 * hi:.0f}%); clean {summary['clean_successes']}/"
        f"{summary['repetitions']}; the paper: {paper['successes']}/{paper['repetitions']} = {100 * paper['rate']:.0f}%"
        + blind
    )


def _seconds(value) -> str:
    return "-" if value is None else f"{value:+.2f} s"


def _f1(value) -> str:
    return "-" if value is None else f"{value:.2f}"


def success_markdown(summary: dict, rows: list[dict]) -> str:
    lo, hi = summary["wilson95"]
    clo, chi = summary["clean_wilson95"]
    babbled = f"N = {summary['primitives']}" if summary["primitives"] else "model-based, no babbling"
    lines = [
        f"# Success over {summary['repetitions']} repetitions ({summary['controller']}, {babbled})",
        "",
        f"Demonstrations: {summary.get('demonstrations', 'one, shared by every repetition')}; trial noise: "
        + ", ".join(f"{k} {v:g}" for k, v in summary.get("trial_noise", {}).items())
        + ".",
        "",
        "| | successes | rate | 95% Wilson interval |",
        "|---|---|---|---|",
        f"| ours: note-accurate (each press's window sounds its key once, nothing else; +-"
        f"{summary.get('tolerance_s', 1.0):g} s) | {summary['note_accurate']}/{summary['repetitions']} | "
        f"{100 * summary['note_accurate_rate']:.0f}% | {100 * summary['note_accurate_wilson95'][0]:.0f}-"
        f"{100 * summary['note_accurate_wilson95'][1]:.0f}% |",
        f"| ours: on the beat (note-accurate, every onset within {summary.get('beat_tolerance_s', 0.25):g} s "
        f"of the teacher's) | {summary.get('on_the_beat', 0)}/{summary['repetitions']} | "
        f"{100 * summary.get('on_the_beat', 0) / summary['repetitions']:.0f}% | "
        f"{100 * wilson_interval(summary.get('on_the_beat', 0), summary['repetitions'])[0]:.0f}-"
        f"{100 * wilson_interval(summary.get('on_the_beat', 0), summary['repetitions'])[1]:.0f}% |",
        f"| ours: demonstrated notes in order | {summary['successes']}/{summary['repetitions']} | "
        f"{100 * summary['rate']:.0f}% | {100 * lo:.0f}-{100 * hi:.0f}% |",
        f"| ours: clean (nothing else sounds) | {summary['clean_successes']}/{summary['repetitions']} | "
        f"{100 * summary['clean_rate']:.0f}% | {100 * clo:.0f}-{100 * chi:.0f}% |",
        f"| paper (III-A) | 45/50 | 90% | {100 * wilson_interval(45, 50)[0]:.0f}-"
        f"{100 * wilson_interval(45, 50)[1]:.0f}% |",
        "",
        f"Pooled per-tick key F1 {summary['pooled_tick_f1']:.2f}; note-level F1 (mir_eval, onsets within "
        f"{1000 * NOTE_ONSET_TOLERANCE_S:.0f} ms of the teacher's, pooled) {_f1(summary.get('pooled_note_f1_onset'))}, "
        f"with offsets {_f1(summary.get('pooled_note_f1_onset_offset'))}; median onset error (the robot's less the "
        f"teacher's) {_seconds(summary.get('median_onset_error_s'))}; median peak press force "
        f"{summary['median_peak_press_force_n']:.1f} N.",
        "",
        "| seed | note-accurate | on the beat | median onset error | in the windows | stray | note F1 (offsets) "
        "| success | clean | notes played | vision error median (px) | held joint max dev (deg) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['seed']} | {'yes' if r['note_accurate'] else 'no'} | {'yes' if r.get('on_the_beat') else 'no'} | "
            f"{_seconds(r.get('median_onset_error_s'))} | {r['windows']} | {r['stray_notes']} | "
            f"{r.get('note_f1_onset', float('nan')):.2f} ({r.get('note_f1_onset_offset', float('nan')):.2f}) | "
            f"{'yes' if r['success'] else 'no'} | {'yes' if r['clean_success'] else 'no'} | "
            f"{r['notes_played'] or '(none)'} | {r['vision_error_median_px']:.1f} | "
            f"{r['held_joint_max_deviation_deg']:.1f} |"
        )
    return "\n".join(lines) + "\n"
