"""The Demonstration as data: checks, references, files (issue #8, bad input)."""

import numpy as np
import pytest

from drake_mmimit.errors import DatasetError, InputFileError
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.scenario import DemonstrationConfig
from drake_mmimit.score import NoteSpan
from drake_mmimit.teacher import teacher_pad_path


def _demo(T=10):
    t = np.arange(T) * 0.2
    return Demonstration(
        times=t,
        vision=np.c_[0.3 + 0.01 * np.arange(T), np.full(T, 0.5)],
        touch=(np.arange(T) >= 5).astype(float),
        notes=["F4", "G4"],
        rate_hz=5.0,
        vision_valid=np.r_[False, np.ones(T - 1, bool)],
        normalisation={"vision": {"kind": "image", "width": 320, "height": 240}},
    )


def test_a_demonstration_saves_and_loads_bit_for_bit(tmp_path):
    d = _demo()
    loaded = Demonstration.load(d.save(tmp_path / "d.npz"))
    for name in ("times", "vision", "touch", "vision_valid"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(d, name))
    assert loaded.notes == d.notes and loaded.image_size == (320, 240)


def test_references_start_at_the_first_valid_sample_and_hold_the_last():
    breaks, values = _demo().reference("vision", start=1.0)
    assert breaks[0] == 1.0 and len(breaks) == 10  # 9 valid samples and one held period
    np.testing.assert_allclose(values[:, 0], [0.31, 0.5])
    np.testing.assert_allclose(values[:, -1], values[:, -2])


@pytest.mark.parametrize(
    "change, message",
    [
        ({"times": [0.0]}, "times: expected at least 2 samples"),
        ({"vision": np.full((10, 2), np.nan)}, "vision: contains NaN"),
        ({"touch": np.full(10, 0.5)}, "touch: expected values in {0, 1}"),
        ({"notes": ["F4", "H9"]}, "notes: ['H9'] are not keys"),
        ({"rate_hz": 0.0}, "rate_hz: expected > 0"),
    ],
)
def test_a_bad_demonstration_is_refused_with_one_line_naming_the_field(change, message):
    d = _demo()
    fields = dict(
        times=d.times, vision=d.vision, touch=d.touch, notes=d.notes, rate_hz=d.rate_hz, vision_valid=d.vision_valid
    )
    fields.update(change)
    if "times" in change:
        fields.update(vision=d.vision[:1], touch=d.touch[:1], vision_valid=d.vision_valid[:1])
    with pytest.raises(DatasetError) as info:
        Demonstration(**fields)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_truncated_or_foreign_file_is_one_line_naming_it(tmp_path):
    path = _demo().save(tmp_path / "d.npz")
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(DatasetError, match="truncated"):
        Demonstration.load(path)
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, x=np.zeros(3))
    with pytest.raises(DatasetError, match="not a drake_mmimit demonstration"):
        Demonstration.load(foreign)


def test_a_dataset_of_another_camera_is_refused():
    with pytest.raises(DatasetError, match=r"normalisation\['vision'\]\['width'\]"):
        _demo().check_against({"vision": 2, "touch": 1}, {"vision": {"width": 640, "height": 480}})
    with pytest.raises(DatasetError, match="modalities"):
        _demo().check_against({"touch": 1}, {})


def test_a_missing_or_unreadable_video_is_one_line_naming_it(tmp_path):
    with pytest.raises(InputFileError, match="does not exist"):
        Demonstration.from_video(tmp_path / "nope.mp4", touch=[0, 0], notes=[])
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"not a video at all")
    with pytest.raises(InputFileError) as info:
        Demonstration.from_video(junk, touch=[0, 0], notes=[])
    assert str(junk) in str(info.value) and "\n" not in str(info.value)


def test_the_teachers_path_visits_both_keys_and_clears_the_black_keys():
    config = DemonstrationConfig()
    X = np.eye(4)
    X[:3, 3] = [-0.22, -0.29, -0.02]
    home = np.array([-0.3, -0.15, 0.01])
    times, pads = teacher_pad_path(config, home, X)
    assert times[-1] == pytest.approx(config.path_seconds())
    assert np.all(np.diff(times) > 0)
    lowest_move = min(pads[2, 2], pads[5, 2], pads[6, 2])  # above A, after lifting, above B
    assert lowest_move >= -0.02 + 0.0064 + config.clearance_m - 1e-9
    assert pads[3, 2] == pytest.approx(-0.02 - config.press_depth_m)


def test_the_teachers_key_events_save_and_load_and_shift_to_the_imitation_clock(tmp_path):
    d = _demo()
    # Without recorded events: one press per run of touch = 1, for each note in turn (touch
    # is on from sample 5 to the end, at 5 Hz); none when runs and notes do not pair up.
    one = Demonstration(times=d.times, vision=d.vision, touch=d.touch, notes=["F4"], rate_hz=5.0)
    assert [tuple(e) for e in one.key_events] == [("F4", 1.0, pytest.approx(2.0))]
    assert d.key_events == []  # two notes, one run of touch
    d = Demonstration(
        times=d.times,
        vision=d.vision,
        touch=d.touch,
        notes=["F4", "G4"],
        rate_hz=5.0,
        vision_valid=d.vision_valid,
        key_events=[NoteSpan("F4", 0.9, 1.3), NoteSpan("G4", 1.5, 1.9)],
    )
    loaded = Demonstration.load(d.save(tmp_path / "d.npz"))
    assert loaded.key_events == d.key_events
    # The first sample is not valid: the imitation's clock starts at the second (0.2 s).
    assert [e.on for e in loaded.presses()] == pytest.approx([0.7, 1.3])


def test_a_demonstration_file_of_schema_1_is_refused_in_one_line(tmp_path):
    path = _demo().save(tmp_path / "d.npz")
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files if not k.startswith("key_")}
    arrays["schema_version"] = np.array(1)
    np.savez(path, **arrays)
    with pytest.raises(DatasetError, match="schema_version: expected 2, got 1 .written before key events"):
        Demonstration.load(path)


def test_what_the_teacher_played_saves_and_loads_and_a_file_without_it_loads_as_before(tmp_path):
    import dataclasses
    import json

    from drake_mmimit.teacher import TeacherPiece

    config = DemonstrationConfig(keys=["C4:0.5", "R:0.5", "G4"], tempo_bpm=120.0, tempo_changes=[[1.0, 90.0]])
    d = dataclasses.replace(_demo(), tempo_bpm=120.0, teacher=TeacherPiece.of(config))
    loaded = Demonstration.load(d.save(tmp_path / "d.npz"))
    assert loaded.teacher == d.teacher and loaded.teacher.keys == ["C4:0.5", "R:0.5", "G4"]
    assert loaded.teacher.tempo_changes == [[1.0, 90.0]] and loaded.teacher.fastest_tempo_bpm == 120.0
    # A file written before the piece was recorded (a video's, an older one's) records none.
    assert Demonstration.load(_demo().save(tmp_path / "old.npz")).teacher is None
    with np.load(tmp_path / "d.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["teacher_json"] = np.array(json.dumps({"keys": ["C4"]}))
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(DatasetError, match="teacher_json: expected the fields") as info:
        Demonstration.load(tmp_path / "bad.npz")
    assert len(str(info.value).splitlines()) == 1
    with pytest.raises(DatasetError, match="teacher.tempo_bpm: expected the demonstration's tempo 0"):
        dataclasses.replace(d, tempo_bpm=0.0)


def test_bad_key_events_are_refused_naming_the_field():
    d = _demo()
    kwargs = dict(times=d.times, vision=d.vision, touch=d.touch, notes=d.notes, rate_hz=5.0)
    with pytest.raises(DatasetError, match="key_events: 'H9' is not a key"):
        Demonstration(**kwargs, key_events=[NoteSpan("H9", 0.0, 1.0)])
    with pytest.raises(DatasetError, match="key_events: expected each press to end after it starts"):
        Demonstration(**kwargs, key_events=[NoteSpan("F4", 1.0, 1.0)])


def test_a_varying_teacher_stays_within_its_stated_bounds_and_repeats_with_its_seed():
    """#15: each leg's duration within +-timing_jitter, each key point within
    +-target_jitter_m, from the generator (the same seed, the same path)."""
    from drake_mmimit.geometry import X_WKeyboard
    from drake_mmimit.scenario import Scenario

    scenario = Scenario()
    d = scenario.demonstration
    X = X_WKeyboard(scenario).GetAsMatrix4()
    home = np.array([-0.3, -0.2, 0.05])
    t0, p0 = teacher_pad_path(d, home, X)
    t1, p1 = teacher_pad_path(d, home, X, np.random.default_rng(4))
    t2, p2 = teacher_pad_path(d, home, X, np.random.default_rng(4))
    assert np.array_equal(t1, t2) and np.array_equal(p1, p2)
    ratio = np.diff(t1) / np.diff(t0)
    assert np.all(np.abs(ratio - 1) <= d.timing_jitter) and np.ptp(ratio) > 0
    offset = p1 - p0
    assert np.abs(offset[:, :2]).max() <= d.target_jitter_m + 1e-12 and np.all(offset[:, 2] == 0)
    assert t1[-1] <= t0[-1] * (1 + d.timing_jitter)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"keys": 5}, "teacher_json: teacher.keys: expected a list of notes, got 5"),
        ({"tempo_changes": [[1.0]]}, r"teacher_json: teacher.tempo_changes: expected \[beat, bpm\] pairs"),
        ({"tempo_bpm": "fast"}, "teacher_json: teacher.tempo_bpm: expected a float, got 'fast'"),
        ({"points": 1.5}, "teacher_json: teacher.points: expected a whole number, got 1.5"),
    ],
)
def test_a_recorded_piece_of_the_wrong_types_is_refused_in_one_line_naming_its_field(tmp_path, change, message):
    import dataclasses
    import json

    from drake_mmimit.teacher import TeacherPiece

    d = dataclasses.replace(_demo(), teacher=TeacherPiece.of(DemonstrationConfig(points=np.int64(135))))
    path = d.save(tmp_path / "d.npz")  # numpy scalars save as plain values
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["teacher_json"] = np.array(json.dumps({**d.teacher.to_dict(), **change}))
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(DatasetError, match=message) as info:
        Demonstration.load(tmp_path / "bad.npz")
    assert len(str(info.value).splitlines()) == 1
