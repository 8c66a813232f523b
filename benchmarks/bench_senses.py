"""Benchmark: the whole sensing loop (station + senses, camera at 15 Hz) while babbling.

Reports the wall time per simulated second, split into plant stepping, camera renders
and the tracker, and writes it to JSON. Not part of the test suite (issue #3, item 6):

    python benchmarks/bench_senses.py --seconds 10 --out out/bench
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from tqdm import tqdm

from drake_mmimit.experiments.explore import sample_primitives
from drake_mmimit.exploration.babbling import BabblingSource
from drake_mmimit.io import write_json_atomic
from drake_mmimit.senses import AddSenses
from drake_mmimit.station import MakeStation, Scenario


def build(scenario: Scenario, seconds: float, senses: bool):
    n = max(1, int(np.ceil((seconds - scenario.exploration.start) / scenario.exploration.duration)))
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeStation(scenario))
    babbling = builder.AddNamedSystem("babbling", BabblingSource(sample_primitives(scenario, n)))
    builder.Connect(babbling.GetOutputPort("velocity_command"), station.GetInputPort("icub.velocity_commanded"))
    builder.Connect(babbling.GetOutputPort("command_timestamp"), station.GetInputPort("icub.command_timestamp"))
    found = AddSenses(builder, station, scenario, export=False) if senses else None
    return builder.Build(), station, found


def run(scenario: Scenario, seconds: float, senses: bool) -> float:
    diagram, _, _ = build(scenario, seconds, senses)
    simulator = Simulator(diagram)
    simulator.Initialize()
    start = time.perf_counter()
    for t in tqdm(np.arange(0.5, seconds + 1e-9, 0.5), desc="senses" if senses else "plant", leave=False):
        simulator.AdvanceTo(t)
    return time.perf_counter() - start


def render_ms(scenario: Scenario, frames: int = 30) -> float:
    station = MakeStation(scenario)
    context = station.CreateDefaultContext()
    port = station.GetOutputPort("camera.rgb_image")
    port.Eval(context)
    plant = station.GetSubsystemByName("plant")
    plant_context = plant.GetMyMutableContextFromRoot(context)
    arm = plant.GetModelInstanceByName("icub")
    start = time.perf_counter()
    for _ in range(frames):
        q = plant.GetPositions(plant_context, arm)
        q[3] += 1e-3
        plant.SetPositions(plant_context, arm, q)
        port.Eval(context)
    return 1000 * (time.perf_counter() - start) / frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--out", default="out/bench")
    args = parser.parse_args()
    scenario = Scenario()
    with_senses = run(scenario, args.seconds, senses=True)
    plant_only = run(scenario, args.seconds, senses=False)
    frame_ms = render_ms(scenario)
    rate = 1.0 / scenario.senses.tracker.period
    result = {
        "simulated_seconds": args.seconds,
        "camera_hz": rate,
        "wall_per_simulated_second": with_senses / args.seconds,
        "plant_and_arm_only_wall_per_simulated_second": plant_only / args.seconds,
        "render_ms_per_frame": frame_ms,
        "render_share_per_simulated_second": rate * frame_ms / 1000,
        "time_step": scenario.plant_config.time_step,
        "machine": {
            "python": platform.python_version(),
            "processor": platform.processor(),
            "cpus": __import__("os").cpu_count(),
        },
    }
    path = write_json_atomic(Path(args.out) / "bench_senses.json", result)
    print(json.dumps(result, indent=2))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
