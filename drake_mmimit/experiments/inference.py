"""Inference on a missing modality (paper section III-C): "the tactile information is no
longer available during the imitation task, and we calculate the inferred touch, given the
proprioception information. The task now consists of playing only one note, while
maintaining a constant contact with the keyboard. [...] The percentage scores obtained for
the executed and inferred trajectories were 14.8% and 4%."

The teacher plays one key (``demonstration.keys``, default F4) and holds it ``hold_s``
(default 12 s) in a demonstration of ``points`` (default 105) samples; the robot imitates
with its skin dead, its controller fed the touch inferred from the senses left (section
II-C; ``imitation.inference_method``: "state", the default, from the fingertip's image point,
depth and posture over babbled states; "change", the paper's variant, integrated
from proprioception's change, :class:`~drake_mmimit.imitation.inference.ModalityInference`).
As the paper ran it (the skin dead, the press still hearing the key) and harder (the skin dead
and the robot deaf: the press made on the inferred touch alone). Per repetition, the
percentage of control ticks where the touch error eps_T is not zero, for the executed touch
(the true skin, measured but hidden from the controller) and for the inferred touch.
Writes ``inference.json``, ``inference.csv`` and ``inference.md``.
"""

from __future__ import annotations

import copy
from concurrent.futures import Executor
from pathlib import Path

import numpy as np

from drake_mmimit.experiments.repetitions import StartRepetitions
from drake_mmimit.experiments.stats import median_iqr
from drake_mmimit.experiments.success import csv_text
from drake_mmimit.io import write_json_atomic, write_text_atomic
from drake_mmimit.scenario import Scenario

PAPER = {"executed_percent": 14.8, "inferred_percent": 4.0}


def inference_scenario(scenario: Scenario, key: str = "F4", hold_s: float = 12.0, points: int = 105) -> Scenario:
    """The III-C task: one key held, the skin dead, touch inferred."""
    changed = copy.deepcopy(scenario)
    changed.demonstration.keys = [key]
    changed.demonstration.hold_s = hold_s
    changed.demonstration.points = points
    changed.imitation.dead_skin = True
    changed.imitation.infer_touch = True
    changed.imitation.controller = "range_search"
    return changed


def run_inference(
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
    """Runs (or resumes) the III-C experiment in ``out``; ``scenario`` is taken as given
    (build it with :func:`inference_scenario`). Returns its summary."""
    run = StartRepetitions(
        "inference",
        scenario,
        {"primitives": int(primitives)},
        repetitions=repetitions,
        out=out,
        datasets=datasets,
        demonstration=demonstration,
        progress=progress,
    )
    out, demo = run.out, run.demonstration
    run.explore(scenario, primitives, executor, progress=progress)
    deaf = copy.deepcopy(scenario)
    deaf.imitation.deaf = True
    trials = run.trials(scenario, primitives) + run.trials(deaf, primitives, prefix="deaf_")
    results = run.imitate("inference", trials, executor, progress=progress)
    summary = {
        "experiment": "inference on a missing modality (paper III-C)",
        "note": demo.notes,
        "primitives": int(primitives),
        "inference_method": scenario.imitation.inference_method,
        "paper": PAPER,
    }
    rows = []
    for condition, prefix in CONDITIONS:
        part = [_row(results[f"{prefix}seed{s}"], s, condition, demo.notes[0]) for s in run.seeds]
        rows += part
        executed = [r["executed_percent"] for r in part]
        inferred = [r["inferred_percent"] for r in part]
        summary[condition] = {
            "repetitions": len(part),
            "executed_percent_mean": float(np.mean(executed)),
            "inferred_percent_mean": float(np.mean(inferred)),
            "executed_percent_median_iqr": list(median_iqr(executed)),
            "inferred_percent_median_iqr": list(median_iqr(inferred)),
            "played_the_note": sum(r["played_the_note"] for r in part),
            "peak_force_n_max": max(r["peak_force_n"] for r in part),
        }
    summary["repetitions"] = summary["skin dead"]["repetitions"]
    files = {
        "csv": str(write_text_atomic(out / "inference.csv", csv_text(rows))),
        "markdown": str(write_text_atomic(out / "inference.md", inference_markdown(summary, rows))),
    }
    summary["files"] = files
    write_json_atomic(out / "inference.json", {**summary, "per_repetition": rows})
    return summary


#: The two conditions (name, trial key prefix): the paper's III-C, and harder (nothing heard).
CONDITIONS = (("skin dead", ""), ("skin dead and deaf", "deaf_"))


def _row(r: dict, seed: int, condition: str, note: str) -> dict:
    return {
        "condition": condition,
        "seed": seed,
        "executed_percent": r["touch_error_percent"]["executed"],
        "inferred_percent": r["touch_error_percent"]["inferred"],
        "notes_played": " ".join(r["notes_played"]),
        "played_the_note": int(note in r["notes_played"]),
        "peak_force_n": float((r.get("press_forces") or {}).get("peak_press_force_n", 0.0)),
    }


def inference_line(summary: dict) -> str:
    parts = []
    for condition, _ in CONDITIONS:
        c = summary[condition]
        parts.append(
            f"{condition}: executed {c['executed_percent_mean']:.1f}%, inferred {c['inferred_percent_mean']:.1f}%, "
            f"the note sounded in {c['played_the_note']}/{c['repetitions']}, peak {c['peak_force_n_max']:.1f} N"
        )
    return (
        f"ticks with touch error != 0, mean over {summary['repetitions']} repetitions ("
        f"{summary['inference_method']} inference): " + "; ".join(parts) + f" (paper III-C, skin dead: "
        f"{PAPER['executed_percent']}% and {PAPER['inferred_percent']}%)"
    )


def inference_markdown(summary: dict, rows: list[dict]) -> str:
    lines = [
        f"# Inference on a missing modality (III-C): one note ({' '.join(summary['note'])}) held",
        "",
        f"The touch inferred by the {summary['inference_method']!r} inference.",
        "",
        "| | executed touch | inferred touch | note sounded | peak press |",
        "|---|---|---|---|---|",
    ]
    for condition, _ in CONDITIONS:
        c = summary[condition]
        e, i = c["executed_percent_median_iqr"], c["inferred_percent_median_iqr"]
        lines += [
            f"| {condition}, mean of {c['repetitions']} | {c['executed_percent_mean']:.1f}% | "
            f"{c['inferred_percent_mean']:.1f}% | {c['played_the_note']}/{c['repetitions']} | "
            f"{c['peak_force_n_max']:.1f} N |",
            f"| {condition}, median [25th; 75th] | {e[0]:.1f} [{e[1]:.1f}; {e[2]:.1f}]% | "
            f"{i[0]:.1f} [{i[1]:.1f}; {i[2]:.1f}]% | | |",
        ]
    lines += [
        f"| paper (skin dead) | {PAPER['executed_percent']}% | {PAPER['inferred_percent']}% | | |",
        "",
        "Percentage of control ticks where the touch error is not zero.",
        "",
        "| condition | seed | executed | inferred | notes played | peak press |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['condition']} | {r['seed']} | {r['executed_percent']:.1f}% | {r['inferred_percent']:.1f}% | "
            f"{r['notes_played']} | {r['peak_force_n']:.1f} N |"
        )
    return "\n".join(lines) + "\n"
