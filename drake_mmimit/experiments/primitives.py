"""Beyond the paper: the learning curve, success against the amount of babbling.

The paper tried N = 20 and N = 50 (Table I). Here the two-key task is repeated for each N
in ``Ns`` (default 10, 20, 30, 50, 100), with the same seeds at every N: seed k babbles
once, max(Ns) primitives, and each N imitates with that run's first N (bit for bit what
babbling only N primitives records, :meth:`SensorimotorDataset.first`). Writes
``learning_curve.json``, ``learning_curve.csv`` and ``learning_curve.png`` (success rate
with its 95% Wilson interval against N).
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import Executor
from pathlib import Path

import numpy as np

from drake_mmimit.errors import ConfigError
from drake_mmimit.experiments.repetitions import StartRepetitions
from drake_mmimit.experiments.stats import wilson_interval
from drake_mmimit.experiments.success import csv_text
from drake_mmimit.io import write_bytes_atomic, write_json_atomic, write_text_atomic
from drake_mmimit.pipelines.figures import figure_learning_curve
from drake_mmimit.scenario import Scenario

DEFAULT_NS = (10, 20, 30, 50, 100)


def learning_curve_rows(results: dict[str, dict], Ns: Sequence[int], seeds: Sequence[int]) -> list[dict]:
    rows = []
    for n in Ns:
        runs = [results[f"N{n}_seed{s}"] for s in seeds]
        wins = sum(r["success"] for r in runs)
        clean = sum(r["clean_success"] for r in runs)
        strict = sum(r["strict"]["note_accurate"] for r in runs)
        lo, hi = wilson_interval(wins, len(runs))
        slo, shi = wilson_interval(strict, len(runs))
        rows.append(
            {
                "primitives": n,
                "repetitions": len(runs),
                "note_accurate": strict,
                "note_accurate_wilson95_low": slo,
                "note_accurate_wilson95_high": shi,
                "successes": wins,
                "rate": wins / len(runs),
                "wilson95_low": lo,
                "wilson95_high": hi,
                "clean_successes": clean,
                "median_vision_error_px": float(np.median([r["vision_error_px"]["median"] for r in runs])),
                "void_searches": int(sum(r["void_searches"] for r in runs)),
            }
        )
    return rows


def run_learning_curve(
    scenario: Scenario,
    *,
    repetitions: int,
    out: str | Path,
    executor: Executor,
    Ns: Sequence[int] = DEFAULT_NS,
    datasets: str | Path | None = None,
    demonstration: str | None = None,
    progress: bool = True,
) -> dict:
    """Runs (or resumes) the learning curve in ``out``; returns its summary."""
    Ns = sorted({int(n) for n in Ns})
    if not Ns or Ns[0] < 1:
        raise ConfigError(f"primitives: expected whole numbers >= 1, got {list(Ns)}")
    if scenario.imitation.controller != "range_search":
        raise ConfigError("imitation.controller: the learning curve is the range search's (expected 'range_search')")
    run = StartRepetitions(
        "learning_curve",
        scenario,
        {"primitives": Ns},
        repetitions=repetitions,
        out=out,
        datasets=datasets,
        demonstration=demonstration,
        progress=progress,
    )
    out = run.out
    run.explore(scenario, Ns[-1], executor, progress=progress)
    trials = [t for n in Ns for t in run.trials(scenario, n, prefix=f"N{n}_")]
    results = run.imitate("learning_curve", trials, executor, progress=progress)
    rows = learning_curve_rows(results, Ns, run.seeds)
    files = {
        "csv": str(write_text_atomic(out / "learning_curve.csv", csv_text(rows))),
        "markdown": str(write_text_atomic(out / "learning_curve.md", learning_curve_table(rows))),
        "figure": str(write_bytes_atomic(out / "learning_curve.png", figure_learning_curve(rows))),
    }
    summary = {"experiment": "learning curve (beyond the paper)", "rows": rows, "files": files}
    write_json_atomic(out / "learning_curve.json", summary)
    return summary


def learning_curve_table(rows: list[dict]) -> str:
    lines = [
        "| N | note-accurate | 95% Wilson | lenient success | 95% Wilson | clean | median vision error (px) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['primitives']} | {r['note_accurate']}/{r['repetitions']} | "
            f"{100 * r['note_accurate_wilson95_low']:.0f}-{100 * r['note_accurate_wilson95_high']:.0f}% | "
            f"{r['successes']}/{r['repetitions']} | {100 * r['wilson95_low']:.0f}-"
            f"{100 * r['wilson95_high']:.0f}% | {r['clean_successes']}/{r['repetitions']} | "
            f"{r['median_vision_error_px']:.1f} |"
        )
    return "\n".join(lines) + "\n"
