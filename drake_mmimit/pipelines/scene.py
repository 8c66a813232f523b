"""``drake-mmimit scene``: the station and its senses at the home pose, the middle finger
pressing the key below it once; the left eye's image (raw, and with the tracked hand
marked), the tracked trajectory and a Meshcat replay (taxels lit on the fingertips)
written to files."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_mmimit.errors import ConfigError
from drake_mmimit.io import ensure_output_dir, write_bytes_atomic, write_json_atomic, write_text_atomic
from drake_mmimit.keyboard import notes_played
from drake_mmimit.logs import PortLog
from drake_mmimit.pipelines.harness import BuildRun, LookAtKeyboard, StartRig
from drake_mmimit.plumbing import ARM_INSTANCE
from drake_mmimit.scenario import DumpScenario, Scenario
from drake_mmimit.scripted import pad_velocity_to_joint_velocity
from drake_mmimit.viz import OfflineMeshcat

PRESS_DEPTH = 0.042  # m: the 3 cm gap from home to the key tops plus the key's dip, and a little


def MakePressCommand(scenario: Scenario, seconds: float) -> TrajectorySource:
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


def encode_png(rgb: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError("could not encode the eye image as PNG")
    return buf.tobytes()


def run_scene(scenario: Scenario, seconds: float, out: str | Path, meshcat: Meshcat | None = None) -> dict:
    """Simulates ``seconds`` of the scene; writes eye.png (the raw image), eye_tracked.png
    (with the tracked hand marked), hand_track.csv, scene.html and scene.json in ``out``."""
    if not seconds > 0:
        raise ConfigError(f"seconds: expected > 0, got {seconds}")
    out = ensure_output_dir(out)
    meshcat = meshcat or OfflineMeshcat()
    LookAtKeyboard(meshcat, scenario)
    rig = StartRig(scenario, meshcat=meshcat)
    command = rig.builder.AddNamedSystem("press_command", MakePressCommand(scenario, seconds))
    rig.builder.Connect(command.get_output_port(), rig.station.GetInputPort(f"{ARM_INSTANCE}.velocity"))
    tracker = rig.senses.hand_tracker
    hand_log = PortLog(
        rig.builder,
        "hand_log",
        {
            "hand_position": tracker.GetOutputPort("hand_position"),
            "valid": tracker.GetOutputPort("valid"),
            "touch": rig.senses.tactile_binarizer.GetOutputPort("touch"),
        },
        scenario.senses.tracker.period,
    )
    run = BuildRun(rig, scenario, record=True)
    wall = run.advance(seconds, step=0.05, desc="scene")
    # Render once, at the end of the run: the camera is only ever read on purpose.
    image = run.eye_image()
    eye_png = write_bytes_atomic(out / "eye.png", encode_png(image))
    tracker_context = tracker.GetMyContextFromRoot(run.context)
    size = np.array([image.shape[1], image.shape[0]])
    tracked = tracker.GetOutputPort("hand_position").Eval(tracker_context) * size
    tracked_valid = bool(tracker.GetOutputPort("valid").Eval(tracker_context)[0])
    annotated = image.copy()
    draw_tracked_hand(annotated, tracked, tracked_valid)
    tracked_png = write_bytes_atomic(out / "eye_tracked.png", encode_png(annotated))
    log = hand_log.read(run.context)
    rows = np.column_stack([log["time"], log["hand_position"], log["valid"], log["touch"]])
    track_csv = write_text_atomic(
        out / "hand_track.csv",
        "time,hand_x,hand_y,valid,touch\n" + "".join(",".join(f"{v:.6g}" for v in r) + "\n" for r in rows),
    )
    html = run.save_replay(out / "scene.html")
    station_context = run.station_context()
    events = rig.station.GetOutputPort("keyboard.note_events").Eval(station_context)
    q = rig.station.GetOutputPort(f"{ARM_INSTANCE}.position_measured").Eval(station_context)
    summary = {
        "simulated_seconds": seconds,
        "wall_seconds": wall,
        "realtime_factor": seconds / wall,
        "notes_played": notes_played(events),
        "note_events": [e._asdict() for e in events],
        "final_joint_angles_deg": np.rad2deg(q).tolist(),
        "scenario_yaml": DumpScenario(scenario),
        "tracked_hand_px": tracked.tolist(),
        "tracked_hand_valid_fraction": float(log["valid"].mean()) if rows.size else 0.0,
        "touch_fraction": float(log["touch"].mean()) if rows.size else 0.0,
        "files": {
            "eye_image": str(eye_png),
            "eye_image_tracked": str(tracked_png),
            "replay": str(html),
            "hand_track": str(track_csv),
            "summary": str(out / "scene.json"),
        },
    }
    write_json_atomic(out / "scene.json", summary)
    return summary
