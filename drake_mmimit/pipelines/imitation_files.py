"""An imitation written out: :func:`write_imitation` writes result.json, fig5_imitation.png,
piano_roll.png, eye.mp4, piano.html and the performance as MIDI and sound
(:func:`write_performance`).
"""

from pathlib import Path

import numpy as np

from drake_mmimit.io import ensure_output_dir, write_bytes_atomic, write_json_atomic, write_video_atomic
from drake_mmimit.layout import NOTE_NAMES
from drake_mmimit.music import midi_bytes, wav_bytes
from drake_mmimit.pipelines.demonstrate import annotate
from drake_mmimit.pipelines.figures import figure_5, figure_piano_roll
from drake_mmimit.pipelines.imitation_result import ImitationResult


def reference_at(breaks: np.ndarray, values: np.ndarray, t: float) -> np.ndarray:
    """The zero-order-hold reference's value at time ``t``."""
    k = int(np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, values.shape[1] - 1))
    return values[:, k]


def write_performance(result: ImitationResult, out: Path) -> dict[str, str]:
    """The run as music: teacher.mid (the teacher's presses as the keyboard heard
    them), robot.mid (the robot's notes as they sounded, from the keyboard's events) and
    performance.wav (both as sound, teacher left and robot right, as long as the run), on the
    imitation's clock; the MIDI files at the piece's tempo map, as the teacher played it (120,
    MIDI's default, for the paper's slow task, whose notes are timed in seconds)."""
    t_end = float(result.times[-1])
    tempo, changes = result.tempo_bpm or 120.0, result.tempo_changes
    return {
        "teacher_midi": str(
            write_bytes_atomic(out / "teacher.mid", midi_bytes(result.presses, t_end, tempo, "teacher", changes))
        ),
        "robot_midi": str(
            write_bytes_atomic(out / "robot.mid", midi_bytes(result.played, t_end, tempo, "robot", changes))
        ),
        "sound": str(write_bytes_atomic(out / "performance.wav", wav_bytes([result.presses, result.played], t_end))),
    }


def write_imitation(result: ImitationResult, out: str | Path) -> dict:
    """Writes result.json, fig5_imitation.png, piano_roll.png, eye.mp4 (the robot's eye with
    the reference point and the tracked centre), piano.html (the Meshcat replay) and the
    performance as MIDI and sound (:func:`write_performance`) into ``out``."""
    out = ensure_output_dir(out)
    files = {
        "figure_5": str(write_bytes_atomic(out / "fig5_imitation.png", figure_5(result))),
        "piano_roll": str(
            write_bytes_atomic(
                out / "piano_roll.png",
                figure_piano_roll(result.score, result.played, NOTE_NAMES, t_end=float(result.times[-1]) + 0.5),
            )
        ),
    }
    if result.frames:
        breaks, values = result.reference_breaks, result.reference_values
        size = np.asarray(result.image_size, float)
        start = breaks[0]
        frames = [
            annotate(f, c, v, reference_at(breaks, values, t) * size if t >= start else None)
            for f, c, v, t in zip(
                result.frames, result.frame_centres_px, result.frame_valid, result.frame_times, strict=True
            )
        ]
        fps = 1.0 / float(np.median(np.diff(result.frame_times)))
        files["eye_video"] = str(write_video_atomic(out / "eye.mp4", frames, fps))
    if result.replay is not None:
        files["replay"] = str(result.replay.save_replay(out / "piano.html"))
    files.update(write_performance(result, out))
    files["result"] = str(out / "result.json")
    summary = {**result.summary(), "files": files}
    write_json_atomic(out / "result.json", {**summary, "series": result.series()})
    return summary
