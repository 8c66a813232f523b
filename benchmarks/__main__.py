"""Runs the speed benchmarks (issue #10) and writes OUT/<name>.json and OUT/benchmarks.md:

python -m benchmarks --out out/bench              # all of them, about 6 minutes here
python -m benchmarks --only controller diffik     # some
"""

from __future__ import annotations

import argparse
import json
import platform
import time

from drake_mmimit.io import ensure_output_dir, write_json_atomic, write_text_atomic
from drake_mmimit.pipelines.demonstrate import run_demonstration
from drake_mmimit.pipelines.explore import run_exploration
from drake_mmimit.scenario import Scenario

try:
    from benchmarks import speed
except ImportError:  # run as a script from inside benchmarks/
    import speed

NAMES = ("controller", "diffik", "loop", "profile", "piano")


def _markdown(results: dict) -> str:
    lines = [f"# Benchmarks ({results['machine']}, {results['date']})", ""]
    if "loop" in results:
        r = results["loop"]
        lines += [
            "## 1. Loop overhead (same episode)",
            "",
            "| simulated (s) | closed loop wall (s) | bare station + camera wall (s) | ratio | target |",
            "|---|---|---|---|---|",
            f"| {r['simulated_s']:.1f} | {r['closed_loop_wall_s']:.2f} | {r['bare_station_wall_s']:.2f} | "
            f"{r['ratio']:.3f} | <= {r['target_ratio']} |",
            "",
        ]
    if "controller" in results:
        lines += [
            "## 2. Controller update against N (synthetic datasets of the real shapes)",
            "",
            "| variant | N | columns | neighbours | kd-tree step (us) | brute-force step (us) | build (s) "
            "| build peak traced (MB, numpy allocations) |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in results["controller"]:
            lines.append(
                f"| {r['variant']} | {r['N']:,} | {r['columns']:,} | {r['neighbours']:,} | {r['step_kdtree_us']:.1f} | "
                f"{r['step_brute_us']:.1f} | {r['build_s']:.3f} | {r['build_peak_traced_MB']:.1f} |"
            )
        lines += [
            "",
            "Targets: <= 1000 us per step at N = 10^6; the build's traced peak at N = 10^6 <= 320 MB (#15).",
            "",
        ]
    if "diffik" in results:
        lines += [
            "## 3. One range-search update against one DiffIK update, side by side",
            "",
            "| variant | DiffIK aims | N | range-search update (us) | DiffIK update (us) "
            "| of which Drake's solve (us) | ratio | busy: range-search median / p90 / max (us) "
            "| busy p90 / quiet median |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for r in results["diffik"]:
            ratio = r["ratio_range_over_diffik"]
            solve = r.get("diffik_solve_only_us", float("nan"))
            busy = r.get("busy", {}).get("range_search")
            spread = f"{busy['median_us']:.1f} / {busy['p90_us']:.1f} / {busy['max_us']:.0f}" if busy else "-"
            tail = f"{r['busy_p90_over_quiet_median']:.2f}" if busy else "-"
            lines.append(
                f"| {r.get('variant', 'jacobian')} | {r.get('diffik_aim', 'vision')} | {r['N']:,} | "
                f"{r['range_search_us']:.1f} | {r['diffik_us']:.1f} | {solve:.1f} | {ratio:.2f} | {spread} | {tail} |"
            )
        lines += [
            "",
            "Targets: ratio <= 0.5 at every N up to 10^4 (#15); with another process keeping a core busy, the "
            "range-search update's p90 at most 2x its quiet median (#21).",
            "",
        ]
        kinds = [r for r in results["diffik"] if "ticks" in r]
        if kinds:
            lines += [
                "The learned controllers' ticks along the moving posture, by what they did: their k nearest kept, "
                "changed (the local map fitted again), or the kd-tree asked again; share of ticks, median (us).",
                "",
                "| variant | N | kept | refit | tree asked |",
                "|---|---|---|---|---|",
            ]
            for r in kinds:
                cells = []
                for kind in ("kept", "refit", "requery"):
                    k = r["ticks"][kind]
                    cost = f"{k['median_us']:.0f} us" if k["median_us"] is not None else "-"
                    cells.append(f"{100 * k['fraction']:.0f}%, {cost}")
                lines.append(f"| {r['variant']} | {r['N']:,} | " + " | ".join(cells) + " |")
            lines.append("")
    if "piano" in results:
        r = results["piano"]
        phases = ", ".join(f"{k} {v:.2f}" for k, v in r["sim_s_per_wall_s"].items())
        lines += [
            "## 4. Main job",
            "",
            f"`drake-mmimit piano` with its defaults: **{r['wall_s']:.0f} s** wall (target < {r['target_s']:.0f} s); "
            f"simulated seconds per wall second: {phases}; success {r['success']}, "
            f"played {' '.join(r['notes_played'])}.",
            "",
        ]
    if "profile" in results:
        r = results["profile"]
        lines += [
            "## 5. Where the closed loop's time goes (cProfile, tottime)",
            "",
            "| part | s | share |",
            "|---|---|---|",
        ]
        for k, v in sorted(r["seconds"].items(), key=lambda kv: -kv[1]):
            lines.append(f"| {k} | {v:.2f} | {100 * r['share'][k]:.0f}% |")
        lines += ["", "| function | tottime (s) | calls |", "|---|---|---|"]
        for t in r["top"]:
            lines.append(f"| `{t['function']}` | {t['tottime_s']:.2f} | {t['calls']} |")
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", default="out/bench", help="output folder")
    parser.add_argument("--only", nargs="+", choices=NAMES, default=list(NAMES), help="which benchmarks")
    parser.add_argument("--primitives", type=int, default=50, help="N of the babbling the loop benchmarks use")
    args = parser.parse_args(argv)
    out = ensure_output_dir(args.out)
    results = {
        "machine": f"{platform.processor() or platform.machine()}, {platform.python_version()}",
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }
    started = time.perf_counter()
    if "controller" in args.only:
        results["controller"] = speed.bench_controller()
    if "diffik" in args.only:
        results["diffik"] = speed.bench_diffik()
    if {"loop", "profile"} & set(args.only):
        scenario = Scenario()
        print(f"babbling {args.primitives} primitives and recording the demonstration for the loop benchmarks")
        dataset = run_exploration(scenario, args.primitives).dataset
        demonstration = run_demonstration(scenario).demonstration
        if "loop" in args.only:
            results["loop"] = speed.bench_loop(dataset, demonstration, scenario)
            print(results["loop"])
        if "profile" in args.only:
            results["profile"] = speed.bench_profile(dataset, demonstration, scenario)
    if "piano" in args.only:
        results["piano"] = speed.bench_piano(out)
        print(results["piano"])
    results["benchmark_wall_s"] = time.perf_counter() - started
    for name in NAMES:
        if name in results:
            write_json_atomic(out / f"{name}.json", results[name])
        elif (out / f"{name}.json").is_file():  # measured by an earlier run into the same folder
            results[name] = json.loads((out / f"{name}.json").read_text())
    text = _markdown(results) + f"\nThis run ({', '.join(args.only)}) took {results['benchmark_wall_s']:.0f} s.\n"
    write_text_atomic(out / "benchmarks.md", text)
    print(text)
    print(f"wrote {out / 'benchmarks.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
