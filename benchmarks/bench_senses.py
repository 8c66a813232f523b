"""Benchmark: the whole sensing loop (station + senses, the eye at the senses' rate) while
babbling.

Reports the wall time per simulated second, split into plant stepping, camera renders
and the tracker, the cost of one colour frame and of one depth frame (the fingertip's depth,
issue #22), and writes it to JSON. Not part of the test suite (issue #3, item 6):

    python benchmarks/bench_senses.py --seconds 10 --out out/bench
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from drake_mmimit.exploration.babbling import BabblingSource
from drake_mmimit.io import write_json_atomic
from drake_mmimit.pipelines.explore import sample_primitives
from drake_mmimit.pipelines.harness import BuildRun, StartRig
from drake_mmimit.scenario import Scenario
from drake_mmimit.station import MakeStation


def run(scenario: Scenario, seconds: float, senses: bool) -> float:
    """Wall time of ``seconds`` of babbling, with or without the senses."""
    n = max(1, int(np.ceil((seconds - scenario.exploration.start) / scenario.exploration.duration)))
    rig = StartRig(scenario, senses=senses)
    babbling = rig.builder.AddNamedSystem("babbling", BabblingSource(sample_primitives(scenario, n)))
    rig.builder.Connect(babbling.GetOutputPort("velocity"), rig.station.GetInputPort("icub.velocity"))
    rig.builder.Connect(babbling.GetOutputPort("command_timestamp"), rig.station.GetInputPort("icub.command_timestamp"))
    return BuildRun(rig, scenario).advance(seconds, step=0.5, desc="senses" if senses else "plant")


def render_ms(scenario: Scenario, frames: int = 30, image: str = "camera.rgb_image") -> float:
    """Milliseconds of one frame of the eye's ``image`` port (the arm moved a little between
    frames, so that each one renders)."""
    station = MakeStation(scenario)
    context = station.CreateDefaultContext()
    port = station.GetOutputPort(image)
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
        "depth_render_ms_per_frame": render_ms(scenario, image="camera.depth_image"),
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
