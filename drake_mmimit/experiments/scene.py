"""``drake-mmimit scene``: the station and its senses at the home pose, the middle finger
pressing the key below it once; the left-eye image (with the tracked hand marked), the
tracked trajectory and a Meshcat replay (taxels lit on the fingertips) written to files."""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from tqdm import tqdm

from drake_mmimit.experiments.logs import PortLog
from drake_mmimit.io import write_bytes_atomic, write_json_atomic, write_text_atomic
from drake_mmimit.keyboard import notes_played
from drake_mmimit.scripted import pad_velocity_to_joint_velocity
from drake_mmimit.senses import AddSenses
from drake_mmimit.station import ARM_INSTANCE, MakeStation, Scenario, scenario_dict
from drake_mmimit.viz import find_visualizer, save_replay

PRESS_DEPTH = 0.042  # m: the 3 cm gap from home to the key tops plus the key's dip, and a little


def press_command(scenario: Scenario, seconds: float) -> TrajectorySource:
    """Velocity command: the pad down by PRESS_DEPTH in the first half, back up in the second."""
    q = np.deg2rad(scenario.arm.home_deg)
    half = seconds / 2
    v_down = pad_velocity_to_joint_velocity(q, [0.0, 0.0, -PRESS_DEPTH / (0.6 * half)])
    # Press for 60% of each half, rest for the other 40% (the key is held at its stop).
    breaks = [0.0, 0.6 * half, half, 1.6 * half, seconds]
    values = np.column_stack([v_down, np.zeros(7), -v_down, np.zeros(7), np.zeros(7)])
    return TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, values))


def draw_tracked_hand(image: np.ndarray, centre_px: np.ndarray, valid: bool) -> None:
    """A marker at the tracked hand centre (green when valid, red when held)."""
    colour = (0, 220, 0) if valid else (230, 0, 0)
    x, y = (int(round(c)) for c in centre_px)
    cv2.drawMarker(image, (x, y), colour, cv2.MARKER_CROSS, 14, 2)


def encode_png(rgba: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", cv2.cvtColor(np.ascontiguousarray(rgba[:, :, :3]), cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError("could not encode the eye image as PNG")
    return buf.tobytes()


def run_scene(scenario: Scenario, seconds: float, out: str | Path, meshcat: Meshcat | None = None) -> dict:
    """Simulates ``seconds`` of the scene, writes eye.png, scene.html and scene.json in ``out``."""
    if not seconds > 0:
        raise ValueError(f"seconds: expected > 0, got {seconds}")
    out = Path(out)
    meshcat = meshcat or Meshcat()
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeStation(scenario, meshcat=meshcat))
    command = builder.AddNamedSystem("press_command", press_command(scenario, seconds))
    builder.Connect(command.get_output_port(), station.GetInputPort(f"{ARM_INSTANCE}.velocity_commanded"))
    senses = AddSenses(builder, station, scenario, meshcat=meshcat, export=False)
    period = scenario.senses.tracker.period
    hand_log = PortLog(
        builder,
        "hand_log",
        {
            "hand_position": senses.hand_tracker.GetOutputPort("hand_position"),
            "valid": senses.hand_tracker.GetOutputPort("valid"),
            "touch": senses.tactile_binarizer.GetOutputPort("touch"),
        },
        period,
    )
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator_config, simulator)
    visualizer = find_visualizer(station)
    context = simulator.get_mutable_context()
    visualizer.StartRecording(False)
    simulator.Initialize()
    wall = time.perf_counter()
    steps = max(1, int(np.ceil(seconds / 0.05)))
    for k in tqdm(range(1, steps + 1), desc="scene", unit="tick", leave=False):
        simulator.AdvanceTo(min(seconds, k * 0.05))
    wall = time.perf_counter() - wall
    station_context = station.GetMyContextFromRoot(context)
    # Render once, at the end of the run: the camera is only ever read on purpose.
    image = station.GetOutputPort("camera.rgb_image").Eval(station_context).data[:, :, :3].copy()
    tracker_context = senses.hand_tracker.GetMyContextFromRoot(context)
    size = np.array([image.shape[1], image.shape[0]])
    tracked = senses.hand_tracker.GetOutputPort("hand_position").Eval(tracker_context) * size
    tracked_valid = bool(senses.hand_tracker.GetOutputPort("valid").Eval(tracker_context)[0])
    draw_tracked_hand(image, tracked, tracked_valid)
    eye_png = write_bytes_atomic(out / "eye.png", encode_png(image))
    log = hand_log.read(context)
    rows = np.column_stack([log["time"], log["hand_position"], log["valid"], log["touch"]])
    track_csv = write_text_atomic(
        out / "hand_track.csv",
        "time,hand_x,hand_y,valid,touch\n" + "".join(",".join(f"{v:.6g}" for v in r) + "\n" for r in rows),
    )
    html = save_replay(visualizer, meshcat, out / "scene.html")
    events = station.GetOutputPort("keyboard.note_events").Eval(station_context)
    q = station.GetOutputPort(f"{ARM_INSTANCE}.position_measured").Eval(station_context)
    summary = {
        "simulated_seconds": seconds,
        "wall_seconds": wall,
        "realtime_factor": seconds / wall,
        "notes_played": notes_played(events),
        "note_events": [e._asdict() for e in events],
        "final_joint_angles_deg": np.rad2deg(q).tolist(),
        "scenario": scenario_dict(scenario),
        "tracked_hand_px": tracked.tolist(),
        "tracked_hand_valid_fraction": float(log["valid"].mean()) if rows.size else 0.0,
        "touch_fraction": float(log["touch"].mean()) if rows.size else 0.0,
        "files": {"eye_image": str(eye_png), "replay": str(html), "hand_track": str(track_csv)},
    }
    write_json_atomic(out / "scene.json", summary)
    return summary
