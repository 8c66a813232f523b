"""One results table from the experiments' own outputs, beside the paper's numbers.

``write_report(folder)`` reads whichever of the experiments' summaries are in ``folder``'s
subfolders (``success.json`` of each success run, ``table1.json``, ``inference.json``,
``learning_curve.json``) and writes ``folder/results.md`` and ``folder/results.json``:
nothing in it is typed by hand, every number comes from a run's files.
"""

from __future__ import annotations

import json
from pathlib import Path

from drake_mmimit.errors import InputFileError
from drake_mmimit.experiments.stats import format_median_iqr, wilson_interval
from drake_mmimit.io import write_json_atomic, write_text_atomic


def _load(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise InputFileError(f"{path}: not an experiment summary ({type(e).__name__})") from None


def collect(folder: str | Path) -> dict:
    folder = Path(folder)
    if not folder.is_dir():
        raise InputFileError(f"--out: {folder} is not a folder of experiments")
    found = {"success": [], "table1": [], "inference": [], "learning_curve": []}
    for name in found:
        for path in sorted(folder.glob(f"*/{name}.json")):
            found[name].append({"folder": path.parent.name, **_load(path)})
    return found


def _strict(s: dict) -> str:
    """The strict count with its interval, from a summary that has it ("-" for older runs)."""
    if "note_accurate" not in s:
        return "-"
    w = s.get("note_accurate_wilson95") or [s.get("note_accurate_wilson95_low"), s.get("note_accurate_wilson95_high")]
    return f"{s['note_accurate']}/{s['repetitions']} ({100 * w[0]:.0f}-{100 * w[1]:.0f}%)"


def _success_section(runs: list[dict]) -> list[str]:
    lo, hi = wilson_interval(45, 50)
    lines = [
        "## The two-key task (III-A)",
        "",
        "note-accurate: each teacher press's window sounds its key once and nothing else sounds (the headline); "
        "success: the paper's lenient criterion, the demonstrated notes in order among those played.",
        "",
        "| run (folder) | controller | N | note-accurate (95% Wilson) | on the beat | median onset error "
        "| pooled key F1 | note F1, 50 ms (with offsets) | success | 95% Wilson | clean | paper (lenient) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in runs:
        w = s["wilson95"]
        f1 = f"{s['pooled_tick_f1']:.2f}" if "pooled_tick_f1" in s else "-"
        beat = f"{s['on_the_beat']}/{s['repetitions']}" if "on_the_beat" in s else "-"
        onset = s.get("median_onset_error_s")
        onset = "-" if onset is None else f"{onset:+.2f} s"
        notes = s.get("pooled_note_f1_onset")
        notes = "-" if notes is None else f"{notes:.2f} ({s['pooled_note_f1_onset_offset']:.2f})"
        lines.append(
            f"| {s['folder']} | {s['controller']} | {s['primitives'] or '-'} | {_strict(s)} | {beat} | {onset} | "
            f"{f1} | {notes} | "
            f"{s['successes']}/{s['repetitions']} ({100 * s['rate']:.0f}%) | {100 * w[0]:.0f}-{100 * w[1]:.0f}% | "
            f"{s['clean_successes']}/{s['repetitions']} | 45/50 (90%, Wilson {100 * lo:.0f}-{100 * hi:.0f}%) |"
        )
    return [*lines, ""]


def _table1_section(t: dict) -> list[str]:
    lines = [
        f"## Table I (III-B, {t['rows'][0]['repetitions']} repetitions per row, variant {t['variant']!r})",
        "",
        "median[25th; 75th]; ours relative (each column over its largest value in the table) | paper",
        "",
        "| row | proprioception | vision | touch | note-accurate | successes | neighbours/tick "
        "| paper: proprio. | vision | touch |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in t["rows"]:
        ours = [format_median_iqr(row[f"{m}_relative"]) for m in ("proprioception", "vision", "touch")]
        paper = row.get("paper")
        theirs = [format_median_iqr(paper[m]) if paper else "-" for m in ("proprioception", "vision", "touch")]
        strict = f"{row['note_accurate']}/{row['repetitions']}" if "note_accurate" in row else "-"
        lines.append(
            f"| {row['row']} | {' | '.join(ours)} | {strict} | {row['successes']}/{row['repetitions']} | "
            f"{row['neighbours_median']:g} | {' | '.join(theirs)} |"
        )
    return [*lines, ""]


def _inference_section(i: dict) -> list[str]:
    dead, deaf = i["skin dead"], i["skin dead and deaf"]
    return [
        "## Inference on a missing modality (III-C)",
        "",
        f"| ticks with touch error != 0 | skin dead (mean of {dead['repetitions']}) | skin dead and deaf | paper |",
        "|---|---|---|---|",
        f"| executed touch | {dead['executed_percent_mean']:.1f}% | {deaf['executed_percent_mean']:.1f}% | "
        f"{i['paper']['executed_percent']}% |",
        f"| inferred touch | {dead['inferred_percent_mean']:.1f}% | {deaf['inferred_percent_mean']:.1f}% | "
        f"{i['paper']['inferred_percent']}% |",
        "",
    ]


def _curve_section(c: dict) -> list[str]:
    lines = [
        "## Learning curve (beyond the paper)",
        "",
        "| N | note-accurate (95% Wilson) | successes | 95% Wilson | clean |",
        "|---|---|---|---|---|",
    ]
    for r in c["rows"]:
        lines.append(
            f"| {r['primitives']} | {_strict(r)} | {r['successes']}/{r['repetitions']} | "
            f"{100 * r['wilson95_low']:.0f}-{100 * r['wilson95_high']:.0f}% | "
            f"{r['clean_successes']}/{r['repetitions']} |"
        )
    return [*lines, ""]


def report_markdown(found: dict) -> str:
    lines = ["# Results", ""]
    if found["success"]:
        lines += _success_section(found["success"])
    for t in found["table1"]:
        lines += _table1_section(t)
    for i in found["inference"]:
        lines += _inference_section(i)
    for c in found["learning_curve"]:
        lines += _curve_section(c)
    return "\n".join(lines)


def write_report(folder: str | Path) -> dict:
    found = collect(folder)
    text = report_markdown(found)
    files = {
        "markdown": str(write_text_atomic(Path(folder) / "results.md", text)),
        "json": str(write_json_atomic(Path(folder) / "results.json", found)),
    }
    return {"text": text, "files": files}
