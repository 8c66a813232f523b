"""Table I of the paper (section III-B): the effect of the radius r and of the number N of
primitives on the imitation, over 10 repetitions, as median [25th; 75th percentile] of the
per-modality errors.

Rows: r in {0.05, 0.1, 0.25, 0.3, 0.35} at N = 50, and N in {20, 50} at r = 0.3 (the rows
N = 50 and r = 0.3 are the same configuration, computed once). The paper's rows are r = 0.25,
0.3, 0.35 and N = 20, 50; we add r = 0.05 and 0.1 to show where r starts to matter. In our
normalised units a column's touch change is 0 or +-1 and its other rows move by ~0.1 or
less, so a radius selects first by touch: from r ~ 0.3 up it takes nearly every column of
the wanted touch change (measured, N = 50: a median of 50 and 49 neighbours at r = 0.3 and
0.35, no void ticks), which is why those rows agree; below, it starts to select by vision
and proprioception too and leaves ticks void (13% at r = 0.25, 25% at 0.1, 69% at 0.05).
The variant is the paper's (range search, w = pinv(S~) e; ``--variant`` picks another).

Errors, per repetition: the mean over the control ticks of |executed - reference| in the
modality's normalised space (proprioception: the held joint's angle as a fraction of its
range; vision: image coordinates over the image size; touch: p~ in {0, 1}, so the error is
the fraction of ticks where touch is wrong). The paper says only that "normalisation is
applied to the error measures"; to set ours beside its values we also divide each column
by its largest per-repetition value over the whole table ("relative", in [0, 1]).
Writes ``table1.csv``, ``table1.md``, ``table1.png``, ``table1.json`` and
``fig5_repetitions.png`` (N = 20 against N = 50, like the paper's Fig. 5).
"""

from __future__ import annotations

import copy
from concurrent.futures import Executor
from pathlib import Path

import numpy as np

from drake_mmimit.experiments.repetitions import StartRepetitions, check_repetitions
from drake_mmimit.experiments.stats import format_median_iqr, median_iqr
from drake_mmimit.experiments.success import csv_text
from drake_mmimit.io import write_bytes_atomic, write_json_atomic, write_text_atomic
from drake_mmimit.pipelines.figures import figure_5_repetitions, figure_table1
from drake_mmimit.scenario import Scenario
from drake_mmimit.settings import Variant

MODALITIES = ("proprioception", "vision", "touch")
#: (label, N, r) of each row; the paper's rows first in its order, then ours.
ROWS = (
    ("r = 0.25", 50, 0.25),
    ("r = 0.3", 50, 0.3),
    ("r = 0.35", 50, 0.35),
    ("N = 20", 20, 0.3),
    ("N = 50", 50, 0.3),
    ("r = 0.05", 50, 0.05),
    ("r = 0.1", 50, 0.1),
)
#: Table I of the paper: median, 25th, 75th percentile per modality.
PAPER = {
    "r = 0.25": {"proprioception": (0.34, 0.17, 0.40), "vision": (0.26, 0.12, 0.87), "touch": (0.35, 0.28, 0.78)},
    "r = 0.3": {"proprioception": (0.59, 0.32, 0.68), "vision": (0.27, 0.12, 0.34), "touch": (0.28, 0.21, 0.50)},
    "r = 0.35": {"proprioception": (0.71, 0.41, 0.81), "vision": (0.37, 0.24, 0.54), "touch": (0.57, 0.35, 0.71)},
    "N = 20": {"proprioception": (0.86, 0.76, 0.89), "vision": (0.86, 0.69, 0.93), "touch": (0.20, 0.13, 0.40)},
    "N = 50": {"proprioception": (0.16, 0.09, 0.28), "vision": (0.08, 0.01, 0.21), "touch": (0.70, 0.33, 0.73)},
}


def _trial_key(n: int, r: float, seed) -> str:
    return f"N{n}_r{r:g}_seed{seed}"


def table_rows(results: dict[str, dict], seeds: list[int], rows_spec=ROWS) -> list[dict]:
    """One row per Table I row: the errors' median [25th; 75th] raw and relative, the
    successes, and how many neighbours the search found."""
    column_max = {
        m: max((r["errors_normalised"].get(m, 0.0) for r in results.values()), default=0.0) or 1.0 for m in MODALITIES
    }
    rows = []
    for label, n, r in rows_spec:
        runs = [results[_trial_key(n, r, s)] for s in seeds]
        row = {"row": label, "N": n, "r": r, "repetitions": len(runs)}
        for m in MODALITIES:
            values = [run["errors_normalised"][m] for run in runs]
            row[m] = median_iqr(values)
            row[f"{m}_relative"] = median_iqr(np.asarray(values) / column_max[m])
        row["note_accurate"] = sum(run["strict"]["note_accurate"] for run in runs)
        row["successes"] = sum(run["success"] for run in runs)
        row["clean_successes"] = sum(run["clean_success"] for run in runs)
        row["neighbours_median"] = float(np.median([run["neighbours_per_tick"]["median"] for run in runs]))
        row["void_searches_fraction"] = float(
            sum(run["void_searches"] for run in runs) / max(1, sum(run["control_ticks"] for run in runs))
        )
        row["paper"] = PAPER.get(label)
        rows.append(row)
    return rows


def table_csv(rows: list[dict]) -> str:
    flat = []
    for row in rows:
        out = {"row": row["row"], "N": row["N"], "r": row["r"], "repetitions": row["repetitions"]}
        for m in MODALITIES:
            for kind in ("", "_relative"):
                med, q25, q75 = row[f"{m}{kind}"]
                out.update({f"{m}{kind}_median": med, f"{m}{kind}_p25": q25, f"{m}{kind}_p75": q75})
            paper = (row["paper"] or {}).get(m)
            out.update({f"paper_{m}_median": paper[0] if paper else "", f"paper_{m}_p25": paper[1] if paper else ""})
            out[f"paper_{m}_p75"] = paper[2] if paper else ""
        out.update(
            {
                "note_accurate": row["note_accurate"],
                "successes": row["successes"],
                "clean_successes": row["clean_successes"],
                "neighbours_median": row["neighbours_median"],
                "void_searches_fraction": row["void_searches_fraction"],
            }
        )
        flat.append(out)
    return csv_text(flat)


def table_markdown(rows: list[dict], variant: str) -> str:
    lines = [
        f"# Table I: effect of r and N ({rows[0]['repetitions']} repetitions per row, variant {variant!r})",
        "",
        "median[25th; 75th percentile]. Ours relative: each modality's error over its largest value in the table; "
        "ours raw: mean |executed - reference| in the normalised space (held joint / its range, image / its size, "
        "touch in {0, 1}). Paper: its Table I (its normalisation is not stated).",
        "",
        "| row | proprioception (ours, relative) | vision (ours, relative) | touch (ours, relative) "
        "| proprioception (paper) | vision (paper) | touch (paper) | note-accurate | lenient successes "
        "| neighbours per tick | void ticks |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        ours = [format_median_iqr(row[f"{m}_relative"]) for m in MODALITIES]
        paper = [format_median_iqr(row["paper"][m]) if row["paper"] else "(not in the paper)" for m in MODALITIES]
        lines.append(
            f"| {row['row']} | {' | '.join(ours)} | {' | '.join(paper)} | "
            f"{row['note_accurate']}/{row['repetitions']} | "
            f"{row['successes']}/{row['repetitions']} | "
            f"{row['neighbours_median']:g} | {100 * row['void_searches_fraction']:.0f}% |"
        )
    lines += [
        "",
        "Raw errors (normalised spaces):",
        "",
        "| row | proprioception | vision | touch |",
        "|---|---|---|---|",
    ]
    for row in rows:
        lines.append(f"| {row['row']} | " + " | ".join(format_median_iqr(row[m], 3) for m in MODALITIES) + " |")
    return "\n".join(lines) + "\n"


def run_table1(
    scenario: Scenario,
    *,
    repetitions: int,
    out: str | Path,
    executor: Executor,
    variant: str = "paper",
    datasets: str | Path | None = None,
    demonstration: str | None = None,
    rows: tuple = ROWS,
    progress: bool = True,
) -> dict:
    """Runs (or resumes) Table I in ``out``; returns its rows. ``rows``: (label, N, r) of
    each row (default :data:`ROWS`; a smaller table for a quick look, e.g. in a notebook)."""
    check_repetitions(repetitions)
    scenario = copy.deepcopy(scenario)
    Variant(variant).apply(scenario.imitation)
    scenario.imitation.controller = "range_search"
    run = StartRepetitions(
        "table1",
        scenario,
        {"variant": variant, "rows": [list(r) for r in rows]},
        repetitions=repetitions,
        out=out,
        datasets=datasets,
        demonstration=demonstration,
        progress=progress,
    )
    out, seeds = run.out, run.seeds
    run.explore(scenario, max(n for _, n, _ in rows), executor, progress=progress)
    trials = []
    for n, r in dict.fromkeys((n, r) for _, n, r in rows):  # N = 50 and r = 0.3 once
        with_r = copy.deepcopy(scenario)
        with_r.imitation.search.neighbours.radius = r
        trials += run.trials(with_r, n, prefix=_trial_key(n, r, "")[: -len("seed")])
    results = run.imitate("table1", trials, executor, progress=progress)
    rows_spec, rows = rows, table_rows(results, seeds, rows)
    # Fig. 5 of the paper: the rows that vary N, against each other.
    fig5 = {label: [results[_trial_key(n, r, s)] for s in seeds] for label, n, r in rows_spec if label.startswith("N")}
    files = {
        "csv": str(write_text_atomic(out / "table1.csv", table_csv(rows))),
        "markdown": str(write_text_atomic(out / "table1.md", table_markdown(rows, variant))),
        "figure": str(write_bytes_atomic(out / "table1.png", figure_table1(rows, MODALITIES))),
        "figure_5": str(write_bytes_atomic(out / "fig5_repetitions.png", figure_5_repetitions(fig5))),
    }
    summary = {"experiment": "Table I (paper III-B)", "variant": variant, "rows": rows, "files": files}
    write_json_atomic(out / "table1.json", summary)
    return summary
