"""Every solver variant of the imitation controller on the same datasets and demonstration.

For each seed, a dataset explored with that seed (N primitives) is made once (or read from
``--datasets``), and the one demonstration is played back by every variant; each result
goes to ``OUT/<variant>/seed<k>.json`` as it finishes, so an interrupted sweep resumes.
Writes ``OUT/variants.json`` and ``OUT/variants.md``: the strict score first (note-accurate
runs, windows right, pooled per-tick key F1), the paper's lenient success and the clean one
beside it, the peak press force, the largest force from anything but the playing fingertip,
notes per run and the errors. ``diffik`` is the model-based baseline in the same table.

    python benchmarks/imitation_variants.py --seeds 0-9 --variants paper return knn20 --out out/variants
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm import tqdm

from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.io import ensure_output_dir, write_json_atomic, write_text_atomic
from drake_mmimit.pipelines.demonstrate import run_demonstration, write_demonstration
from drake_mmimit.pipelines.explore import run_exploration, write_exploration
from drake_mmimit.pipelines.imitate import imitate
from drake_mmimit.scenario import LoadScenario, Scenario
from drake_mmimit.settings import VARIANT_NAMES, Variant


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


def _one(
    variant: str,
    seed: int,
    dataset: str,
    demonstration: str,
    out: str,
    lock: bool,
    dead_skin: bool,
    scenario_file,
    learn: bool = False,
) -> dict:
    scenario = _scenario(seed, scenario_file)
    scenario.imitation.learning.enabled = learn
    if variant in BASELINES:
        scenario.imitation.controller = "diffik"
        # The baseline aims with the imitated visual quantity: the hand's centre (the paper's
        # modalities) for "diffik", the fingertip's marker for "diffik_fingertip".
        visual = "fingertip" if variant == "diffik_fingertip" else "vision"
        scenario.imitation.modalities = ["proprioception", visual, "touch"]
    else:
        preset = Variant(variant)
        scenario.imitation.search = preset.search
        scenario.imitation.modalities = preset.modalities
    scenario.imitation.lock_constrained_joints = lock
    scenario.imitation.dead_skin = dead_skin
    scenario.imitation.infer_touch = dead_skin
    result = imitate(
        SensorimotorDataset.load(dataset), Demonstration.load(demonstration), scenario, progress=False, record=False
    )
    summary = {**result.summary(), "seed": seed, "variant_name": variant}
    write_json_atomic(out, summary)
    return summary


# The model-based baseline, aimed with the hand's centre or the fingertip's marker, measured
# beside the variants.
BASELINES = ("diffik", "diffik_fingertip")


def _pooled_f1(runs: list[dict]) -> float:
    tp, fp, fn = (sum(r["strict"]["tick_counts"][k] for r in runs) for k in ("tp", "fp", "fn"))
    return 2 * tp / (2 * tp + fp + fn) if tp + fp + fn else 1.0


def table(results: dict[str, list[dict]]) -> tuple[list[dict], str]:
    rows = []
    for variant, runs in results.items():
        runs = sorted(runs, key=lambda r: r["seed"])
        px = [r["vision_error_px"]["median"] for r in runs]
        forces = [r["press_forces"] for r in runs]
        rows.append(
            {
                "variant": variant,
                "runs": len(runs),
                "note_accurate": sum(r["strict"]["note_accurate"] for r in runs),
                "windows_right": sum(r["strict"]["windows_right"] for r in runs),
                "windows": sum(len(r["strict"]["windows"]) for r in runs),
                "pooled_tick_f1": _pooled_f1(runs),
                "median_notes_per_run": float(np.median([len(r["notes_played"]) for r in runs])),
                "median_peak_press_force_n": float(np.median([f["peak_press_force_n"] for f in forces])),
                "median_largest_other_force_n": float(np.median([f["largest_other_force_n"] for f in forces])),
                "success": sum(r["success"] for r in runs),
                "clean_success": sum(r["clean_success"] for r in runs),
                "median_vision_error_px": float(np.median(px)) if px else None,
                "median_yaw_deviation_deg": float(np.median([max(r["constrained_max_deviation_deg"]) for r in runs])),
                "void_searches": int(sum(r["void_searches"] for r in runs)),
                "learning": runs[0].get("learning_while_playing", {}).get("mode", "off") if runs else "off",
                "columns_added": int(sum(r.get("learning_while_playing", {}).get("columns_added", 0) for r in runs)),
                "seconds_probing": float(
                    sum(r.get("learning_while_playing", {}).get("seconds_probing", 0.0) for r in runs)
                ),
                "seeds_note_accurate": [r["seed"] for r in runs if r["strict"]["note_accurate"]],
                "seeds_failed": [r["seed"] for r in runs if not r["success"]],
            }
        )
    md = [
        "| variant | runs | note-accurate | windows right | pooled key F1 | lenient success | clean | notes/run "
        "| peak press (N) | largest other force (N) | vision error (px) | held-joint dev (deg) | void searches "
        "| learning while playing: columns added (s probing) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        md.append(
            f"| {r['variant']} | {r['runs']} | {r['note_accurate']}/{r['runs']} | "
            f"{r['windows_right']}/{r['windows']} | "
            f"{r['pooled_tick_f1']:.2f} | {r['success']}/{r['runs']} | {r['clean_success']}/{r['runs']} | "
            f"{r['median_notes_per_run']:g} | {r['median_peak_press_force_n']:.1f} | "
            f"{r['median_largest_other_force_n']:.1f} | {r['median_vision_error_px']:.2f} | "
            f"{r['median_yaw_deviation_deg']:.2f} | {r['void_searches']} | "
            + (f"{r['columns_added']} ({r['seconds_probing']:.0f} s) |" if r["learning"] == "on" else "off |")
        )
    md.append("")
    md.append(
        "Medians over runs. note-accurate: each teacher press's window (+-1 s) sounds its key once, nothing else."
    )
    return rows, "\n".join(md) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", default="0-9", help="seeds, e.g. 0-9 or 0,3,5")
    parser.add_argument(
        "--variants", nargs="+", default=[*VARIANT_NAMES, *BASELINES], choices=[*VARIANT_NAMES, *BASELINES]
    )
    parser.add_argument("--primitives", type=int, default=50)
    parser.add_argument("--datasets", default=None, help="folder of seed<k>/dataset.npz (default: OUT/datasets)")
    parser.add_argument(
        "--first-of", default=None, help="a folder of seed<k>/dataset.npz of more primitives: use their first N"
    )
    parser.add_argument("--demonstration", default=None, help="demonstration.npz (default: made in OUT)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--lock-joint", action="store_true")
    parser.add_argument("--dead-skin", action="store_true")
    parser.add_argument("--learn", action="store_true", help="learning while playing on (range-search variants)")
    parser.add_argument("--scenario", default=None, help="scenario YAML for every run (default: built-in)")
    parser.add_argument("--out", default="out/variants")
    args = parser.parse_args()
    out = ensure_output_dir(args.out)
    seeds = _seeds(args.seeds)
    datasets = Path(args.datasets) if args.datasets else out / "datasets"
    demonstration = args.demonstration
    if demonstration is None:
        demonstration = str(out / "demonstration" / "demonstration.npz")
        if not Path(demonstration).is_file():
            write_demonstration(run_demonstration(_scenario(0, args.scenario), progress=False), out / "demonstration")
    with ProcessPoolExecutor(args.workers) as pool:
        paths = {}
        jobs = {pool.submit(_dataset, s, args.primitives, datasets, args.scenario, args.first_of): s for s in seeds}
        for job in tqdm(as_completed(jobs), total=len(jobs), desc="datasets"):
            paths[jobs[job]] = job.result()
        results: dict[str, list[dict]] = {v: [] for v in args.variants}
        jobs = {}
        for variant in args.variants:
            for seed in seeds:
                path = out / variant / f"seed{seed}.json"
                if path.is_file():
                    results[variant].append(json.loads(path.read_text()))
                    continue
                job = pool.submit(
                    _one,
                    variant,
                    seed,
                    paths[seed],
                    demonstration,
                    str(path),
                    args.lock_joint,
                    args.dead_skin,
                    args.scenario,
                    args.learn and variant not in BASELINES,
                )
                jobs[job] = variant
        for job in tqdm(as_completed(jobs), total=len(jobs), desc="imitations"):
            results[jobs[job]].append(job.result())
    rows, md = table(results)
    write_json_atomic(out / "variants.json", {"seeds": seeds, "primitives": args.primitives, "rows": rows})
    write_text_atomic(out / "variants.md", md)
    print(md)
    print(f"wrote {out / 'variants.json'} and {out / 'variants.md'}")


if __name__ == "__main__":
    main()
