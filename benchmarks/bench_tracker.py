"""Benchmark: the hand tracker's accuracy while babbling, with and without the speed-ups.

For each seed, 10 s of the default babbling; the tracked centre against the hand centre
projected through the camera model (mean error in px, and the correlation of their 0.5 s
displacements per image axis), with the eye's capsules drawn as capsules and as cylinders
(``eye.capsules_as_cylinders``), with a 4 ms plant step in place of 2 ms, with the trial
noise on (#15), and with the camera at 5 Hz (``senses.tracker.period``); each run's
wall time per simulated second and one render's cost. Not part of the test suite:

    python benchmarks/bench_tracker.py --seeds 0 1 2 --out out/bench
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

try:
    from benchmarks.bench_senses import render_ms
except ImportError:  # run as a script from inside benchmarks/
    from bench_senses import render_ms
from drake_mmimit.exploration.babbling import BabblingSource
from drake_mmimit.geometry import X_WEye, intrinsics
from drake_mmimit.io import write_json_atomic, write_text_atomic
from drake_mmimit.kinematics import project
from drake_mmimit.layout import hand_centre
from drake_mmimit.pipelines.explore import babbling_scenario, sample_primitives
from drake_mmimit.scenario import Scenario
from drake_mmimit.senses import AddSenses
from drake_mmimit.station import MakeStation


def _log(builder, port, size, period):
    sink = builder.AddSystem(VectorLogSink(size, period))
    builder.Connect(port, sink.get_input_port())
    return sink


def tracker_accuracy(scenario: Scenario, seconds: float = 10.2) -> dict:
    """Tracked vs projected hand centre over ``seconds`` of babbling."""
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeStation(scenario))
    senses = AddSenses(builder=builder, station=station, scenario=scenario)
    n = int(np.ceil(seconds / scenario.exploration.duration))
    babbling = builder.AddSystem(BabblingSource(sample_primitives(scenario, n)))
    builder.Connect(babbling.GetOutputPort("velocity"), station.GetInputPort("icub.velocity"))
    builder.Connect(babbling.GetOutputPort("command_timestamp"), station.GetInputPort("icub.command_timestamp"))
    period = scenario.senses.tracker.period
    hand = _log(builder, senses.hand_tracker.GetOutputPort("hand_position"), 2, period)
    valid = _log(builder, senses.hand_tracker.GetOutputPort("valid"), 1, period)
    joints = _log(builder, station.GetOutputPort("icub.position_measured"), 7, period)
    simulator = Simulator(builder.Build())
    wall = time.perf_counter()
    simulator.AdvanceTo(seconds)
    wall = time.perf_counter() - wall
    context = simulator.get_context()
    size = np.array([scenario.eye.camera.width, scenario.eye.camera.height], float)
    tracked = hand.FindLog(context).data().T * size
    ok = valid.FindLog(context).data()[0] > 0.5
    q = joints.FindLog(context).data().T
    plant = station.GetSubsystemByName("plant")
    pc = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("icub")
    body = plant.GetBodyByName("hand", arm)
    projected = []
    for qk in q:
        plant.SetPositions(pc, arm, qk)
        p_W = plant.EvalBodyPoseInWorld(pc, body).multiply(hand_centre())
        projected.append(project(X_WEye(scenario), p_W, *intrinsics(scenario)))
    projected = np.array(projected)
    error = np.linalg.norm(tracked - projected, axis=1)[ok]
    lag = int(round(0.5 / period))
    both = ok[lag:] & ok[:-lag]
    d_t = (tracked[lag:] - tracked[:-lag])[both]
    d_p = (projected[lag:] - projected[:-lag])[both]
    r = [float(np.corrcoef(d_t[:, a], d_p[:, a])[0, 1]) for a in (0, 1)]
    return {
        "mean_error_px": float(error.mean()),
        "r_x": r[0],
        "r_y": r[1],
        "valid_fraction": float(ok.mean()),
        "wall_s_per_sim_s": wall / seconds,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", default="out/bench")
    parser.add_argument("--quick", action="store_true", help="skip the capsules (the slowest setting)")
    args = parser.parse_args()
    rows = []
    # (name, cylinders, plant step, tracker period, trial noise)
    settings = [
        ("capsules, 2 ms, 15 Hz", False, 0.002, 1 / 15, False),
        ("cylinders, 2 ms, 15 Hz", True, 0.002, 1 / 15, False),
        ("cylinders, 4 ms, 15 Hz", True, 0.004, 1 / 15, False),
        ("cylinders, 4 ms, 15 Hz, noise", True, 0.004, 1 / 15, True),
        ("cylinders, 4 ms, 5 Hz, noise", True, 0.004, 0.2, True),
        ("cylinders, 4 ms, babbling's 5 Hz 1 ms ahead, noise", True, 0.004, "babbling", True),
    ]
    if args.quick:
        settings = settings[1:]
    for seed in args.seeds:
        for name, cylinders, step, period, noise in settings:
            scenario = copy.deepcopy(Scenario())
            if not noise:
                scenario.noiseless()
            scenario.random_seed = seed
            scenario.eye.capsules_as_cylinders = cylinders
            scenario.plant_config.time_step = step
            if period == "babbling":  # the babbling's eye: exploration.tracker_period, 1 ms ahead
                scenario = babbling_scenario(scenario)
            else:
                scenario.senses.tracker.period = period
            rows.append({"seed": seed, "setting": name, "render_ms": render_ms(scenario), **tracker_accuracy(scenario)})
            print(rows[-1])
    out = Path(args.out)
    write_json_atomic(out / "tracker.json", rows)
    md = [
        "| seed | eye, plant step | render (ms) | mean error (px) | r x | r y | valid | wall s / sim s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        md.append(
            f"| {r['seed']} | {r['setting']} | {r['render_ms']:.1f} | {r['mean_error_px']:.2f} | "
            f"{r['r_x']:.3f} | {r['r_y']:.3f} | {r['valid_fraction']:.3f} | {r['wall_s_per_sim_s']:.3f} |"
        )
    write_text_atomic(out / "tracker.md", "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
