"""Demonstrations of other key pairs, each played back and scored strictly (issue #14,
must-show 3 and 4): for each pair of white keys (adjacent and one apart, across the
octave) the teacher plays it, and the controller plays it back: the model-based baseline
aimed at the fingertip's marker as the eye sees it (``--controller diffik_fingertip``, the
default), aimed at the hand's centre (``diffik``), or a named range-search variant over one
babbling per seed (``--variant NAME --seeds 0-9``; the k-th pair goes with the k-th seed).

Each result goes to ``OUT/<controller>/<pair>[_seed<k>].json`` as it finishes (a rerun
resumes); ``OUT/<controller>/pairs.md`` and ``pairs.json`` hold the table.

    python benchmarks/key_pairs.py --out out/pairs --workers 2
    python benchmarks/key_pairs.py --variant fingertip --seeds 0-9 --out out/pairs --workers 2
"""

from __future__ import annotations

import argparse
import json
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
from drake_mmimit.scenario import Scenario
from drake_mmimit.settings import FINGERTIP_MODALITIES, VARIANT_NAMES, Variant

#: Ten pairs of white keys across the octave: six adjacent, four one apart.
PAIRS = (
    ("C4", "D4"),
    ("D4", "E4"),
    ("E4", "F4"),
    ("G4", "A4"),
    ("A4", "B4"),
    ("B4", "C5"),
    ("C4", "E4"),
    ("D4", "F4"),
    ("F4", "A4"),
    ("A4", "C5"),
)


def _demonstration(pair: tuple[str, str], folder: Path) -> str:
    path = folder / f"{pair[0]}-{pair[1]}" / "demonstration.npz"
    if not path.is_file():
        scenario = Scenario()
        scenario.demonstration.keys = list(pair)
        write_demonstration(run_demonstration(scenario, progress=False), path.parent)
    return str(path)


def _dataset(seed: int, n: int, folder: Path) -> str:
    path = folder / f"seed{seed}" / "dataset.npz"
    if not path.is_file():
        scenario = Scenario()
        scenario.random_seed = seed
        write_exploration(run_exploration(scenario, n, progress=False), path.parent)
    return str(path)


def _one(controller: str, pair, seed, demonstration: str, dataset: str | None, out: str) -> dict:
    scenario = Scenario()
    scenario.random_seed = 0 if seed is None else seed
    if controller.startswith("diffik"):
        scenario.imitation.controller = "diffik"
        if controller == "diffik_fingertip":
            scenario.imitation.modalities = list(FINGERTIP_MODALITIES)
    else:
        preset = Variant(controller)
        scenario.imitation.search, scenario.imitation.modalities = preset.search, preset.modalities
    data = SensorimotorDataset.load(dataset) if dataset else None
    result = imitate(data, Demonstration.load(demonstration), scenario, progress=False, record=False)
    summary = {**result.summary(), "pair": list(pair), "seed": seed, "controller": controller}
    write_json_atomic(out, summary)
    return summary


def table(runs: list[dict]) -> str:
    lines = [
        "| pair | seed | note-accurate | windows (what sounded) | stray | key F1 | peak press (N) | other force (N) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in runs:
        s, f = r["strict"], r["press_forces"]
        windows = " / ".join(f"{w['key']}: {' '.join(w['sounded']) or '-'}" for w in s["windows"])
        lines.append(
            f"| {'-'.join(r['pair'])} | {r['seed'] if r['seed'] is not None else '-'} | "
            f"{'yes' if s['note_accurate'] else 'no'} | {windows} | {' '.join(s['stray_notes']) or '-'} | "
            f"{s['tick_f1']:.2f} | {f['peak_press_force_n']:.2f} | {f['largest_other_force_n']:.2f} |"
        )
    wins = sum(r["strict"]["note_accurate"] for r in runs)
    peaks = [r["press_forces"]["peak_press_force_n"] for r in runs]
    lines += [
        "",
        f"note-accurate {wins}/{len(runs)}; peak press force median {np.median(peaks):.2f} N, max {max(peaks):.2f} N",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--controller",
        "--variant",
        dest="controller",
        default="diffik_fingertip",
        choices=["diffik_fingertip", "diffik", *VARIANT_NAMES],
    )
    parser.add_argument("--seeds", default=None, help="exploration seeds for a range-search variant, e.g. 0-9")
    parser.add_argument("--primitives", type=int, default=50)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="out/pairs")
    args = parser.parse_args()
    out = ensure_output_dir(args.out)
    searches = not args.controller.startswith("diffik")
    seeds: list[int | None] = [None] * len(PAIRS)
    if searches:
        a, b = (args.seeds or "0-9").split("-")
        seeds = list(range(int(a), int(b) + 1))[: len(PAIRS)]
    pairs = PAIRS[: len(seeds)]
    folder = out / args.controller
    with ProcessPoolExecutor(args.workers) as pool:
        demos = dict(zip(pairs, pool.map(_demonstration, pairs, [out / "demonstrations"] * len(pairs)), strict=True))
        data = {}
        if searches:
            data = dict(
                zip(
                    seeds,
                    pool.map(_dataset, seeds, [args.primitives] * len(seeds), [out / "datasets"] * len(seeds)),
                    strict=True,
                )
            )
        runs, jobs = [], {}
        for pair, seed in zip(pairs, seeds, strict=True):
            path = folder / (f"{pair[0]}-{pair[1]}" + (f"_seed{seed}" if seed is not None else "") + ".json")
            if path.is_file():
                runs.append(json.loads(path.read_text()))
                continue
            job = pool.submit(_one, args.controller, pair, seed, demos[pair], data.get(seed), str(path))
            jobs[job] = pair
        for job in tqdm(as_completed(jobs), total=len(jobs), desc=f"{args.controller} pairs"):
            runs.append(job.result())
    runs.sort(key=lambda r: PAIRS.index(tuple(r["pair"])))
    md = table(runs)
    write_json_atomic(folder / "pairs.json", {"controller": args.controller, "runs": runs})
    write_text_atomic(folder / "pairs.md", md)
    print(md)
    print(f"wrote {folder / 'pairs.md'} and {folder / 'pairs.json'}")


if __name__ == "__main__":
    main()
