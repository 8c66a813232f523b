"""The simulated teacher's demonstration (issue #8, must-show 2 and 7)."""

import numpy as np
import pytest

from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.io import write_video_atomic
from drake_mmimit.pipelines.demonstrate import run_demonstration, write_demonstration
from drake_mmimit.scenario import Scenario

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def demo_run():
    # No trial noise: from_video is compared with the tracker on the same (clean) frames.
    return run_demonstration(Scenario().noiseless(), progress=False)


def test_the_default_demonstration_has_135_points_at_5hz_and_the_two_notes_in_order(demo_run):
    d = demo_run.demonstration
    scenario = Scenario()
    assert d.T == 135 and d.rate_hz == 5.0
    np.testing.assert_allclose(np.diff(d.times), 0.2, atol=1e-9)
    assert d.notes == scenario.demonstration.keys == ["F4", "G4"]
    on_events = [e.note for e in demo_run.note_events if e.on]
    assert on_events == ["F4", "G4"]  # one press each, nothing else sounded
    assert d.vision_valid[1:].all()


def test_the_touch_reference_is_one_exactly_while_the_teachers_key_is_down(demo_run):
    d = demo_run.demonstration
    t = d.times + Scenario().demonstration.record_start_s  # simulation time of each sample
    events = demo_run.note_events
    down = np.zeros(d.T, bool)
    for on, off in zip(events[0::2], events[1::2], strict=True):
        assert on.on and not off.on and on.note == off.note
        down |= (t >= on.time) & (t < off.time)
    # Sampled at 5 Hz: a sample sees the key down from the first tick after the note-on.
    mismatched = np.flatnonzero(down != (d.touch > 0.5))
    assert len(mismatched) == 0, mismatched
    assert 2 * 12 <= d.touch.sum() <= 2 * 20  # each key held about 3 s (of 5 samples a second)
    # Two on-stretches, one per note.
    assert np.count_nonzero(np.diff(d.touch) > 0) == 2


def test_the_demonstration_moves_the_hand_across_the_image_and_saves_loads_and_writes(demo_run, tmp_path):
    d = demo_run.demonstration
    px = d.vision * d.image_size
    travel = px.max(axis=0) - px.min(axis=0)
    assert travel.max() > 15.0  # the teacher's hand moved from key to key in the image
    summary = write_demonstration(demo_run, tmp_path)
    loaded = Demonstration.load(tmp_path / "demonstration.npz")
    np.testing.assert_array_equal(loaded.vision, d.vision)
    assert loaded.notes == d.notes and summary["points"] == 135
    assert (tmp_path / "demonstration_eye.mp4").stat().st_size > 10_000


def test_from_video_of_the_cameras_frames_gives_the_visual_reference_within_3px_median_8px_worst(demo_run, tmp_path):
    d = demo_run.demonstration
    fps = 1.0 / float(np.median(np.diff(demo_run.frame_times)))  # the eye's rate (5 Hz, #21)
    video = write_video_atomic(tmp_path / "raw.mp4", demo_run.frames, fps=fps)  # no overlays
    # The video's first frame is the eye's first (a step before the first sample): its clock
    # starts there.
    start = Scenario().demonstration.record_start_s - float(demo_run.frame_times[0])
    dut = Demonstration.from_video(video, touch=d.touch, notes=d.notes, rate=5.0, start=start)
    assert dut.T == d.T and dut.image_size == d.image_size
    error_px = np.abs((dut.vision - d.vision) * d.image_size).max(axis=1)
    # H.264 smears the colour edges of the fingertip's blue marker (issue #14) inside the hand,
    # and at the eye's 5 Hz (#21) the flow tracks three times the steps of 15 Hz on compressed
    # frames: measured median 1.0 px, 95th percentile 5.6 px, worst 6.9 px (at 15 Hz: 1.9
    # typical, 4.8 at worst).
    spread = (np.median(error_px), np.percentile(error_px, 95), error_px.max())
    print("from video: median {:.2f} px, 95th {:.2f}, max {:.2f}".format(*spread))
    assert np.median(error_px) <= 3.0 and np.percentile(error_px, 95) <= 6.0 and error_px.max() <= 8.0


def test_a_melody_with_a_black_key_and_a_repeated_note_is_demonstrated_press_for_press():
    """#17 must-show 1: the key events equal the melody; the repeat is two presses."""
    scenario = Scenario()
    d = scenario.demonstration
    d.keys = ["F#4", "G4", "G4:0.6"]
    d.lead_in_s, d.move_s, d.press_s, d.hold_s, d.points = 0.4, 2.0, 0.7, 0.8, 0
    dut = run_demonstration(scenario, progress=False).demonstration
    assert [e.key for e in dut.key_events] == ["F#4", "G4", "G4"]
    assert dut.notes == ["F#4", "G4", "G4"]
    first, second = dut.key_events[1:]
    assert first.off < second.on  # the finger lifted between: two presses
    assert dut.T == d.record_points() and dut.times[-1] >= d.path_seconds() - d.record_start_s
    assert dut.vision_valid.mean() > 0.9 and dut.fingertip_valid.mean() > 0.9
