"""MIDI files as sequencers write them (written event by event with mido by tests/midi_files.py):
the tempo map on whichever track, followed; a piano part's melody (or bass) read out of its
accompaniment; running status and note-offs as note-ons of velocity 0 read as any other file.
Pure: no simulation."""

import io
import warnings

import mido
import numpy as np
import pretty_midi
import pytest

from drake_mmimit.errors import ConfigError, DatasetError, InputFileError
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.melody import beats_to_seconds, parse_melody
from drake_mmimit.music import midi_bytes, read_midi_notes, read_midi_piece
from drake_mmimit.scenario import DemonstrationConfig
from drake_mmimit.score import NoteSpan
from drake_mmimit.teacher import tempo_schedule
from midi_files import MELODY, PART, chord_bytes, events_bytes, line_bytes

#: MELODY's notes a beat each after a beat of silence (a pickup bar's rest), each sounding 0.9.
LINE = [(p, b + 1, 0.9) for p, b in MELODY]
#: 60 beats a minute, then 90 from the file's beat 5 (the melody's beat 4).
SPEEDS_UP = ((0.0, 60.0), (5.0, 90.0))


def _write(tmp_path, name: str, data: bytes):
    path = tmp_path / name
    path.write_bytes(data)
    return path


def _file_onsets(data: bytes) -> list[float]:
    """The notes' onsets (s) as a well-formed copy of the file reads: every tempo on track 0."""
    return [n.start for n in pretty_midi.PrettyMIDI(io.BytesIO(data)).instruments[0].notes]


def _read_quietly(path, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        piece = read_midi_piece(path, **kwargs)
    assert not caught, [str(w.message) for w in caught]
    return piece


def test_a_tempo_on_the_note_track_is_the_pieces_tempo_and_no_library_warning_is_raised(tmp_path):
    data = events_bytes(LINE, ((0.0, 80.0),), tempo_on="notes")
    path = _write(tmp_path, "note_track_tempo.mid", data)
    with pytest.warns(RuntimeWarning, match="non-zero tracks"):  # what pretty_midi alone would say, at 120
        assert pretty_midi.PrettyMIDI(str(path)).get_tempo_changes()[1].tolist() == [120.0]
    dut = _read_quietly(path)
    assert dut.tempo_bpm == 80.0 and dut.tempo_changes == []
    assert dut.describe().endswith("track 0: 7 notes at 80 beats a minute")


@pytest.mark.parametrize("file_type, tempo_on", [(0, "conductor"), (1, "conductor"), (1, "notes")])
def test_a_tempo_change_is_followed_wherever_the_file_keeps_it(tmp_path, file_type, tempo_on):
    path = _write(tmp_path, "speeds_up.mid", events_bytes(LINE, SPEEDS_UP, file_type=file_type, tempo_on=tempo_on))
    dut = _read_quietly(path)
    # Beats counted from the first note (the silence before it dropped): the change at its beat 4.
    assert dut.tempo_bpm == 60.0 and dut.tempo_changes == [[4.0, 90.0]]
    assert [t.split(":")[0] for t in dut.tokens] == ["E4", "D4", "C4", "D4", "E4", "E4", "E4"]
    assert "at 60 beats a minute, 90 from beat 4" in dut.describe()


def test_the_teacher_plays_each_part_of_a_piece_that_speeds_up_at_its_own_tempo(tmp_path):
    data = events_bytes(LINE, SPEEDS_UP, tempo_on="notes")
    piece = _read_quietly(_write(tmp_path, "speeds_up.mid", data))
    config = DemonstrationConfig(keys=piece.tokens, tempo_bpm=piece.tempo_bpm, tempo_changes=piece.tempo_changes)
    config.validate()
    plan = tempo_schedule(config)
    onsets = np.array([n.beat_s for n in plan.notes if n.key is not None])
    wanted = np.array(_file_onsets(events_bytes(LINE, SPEEDS_UP)))  # 1 s apart, then 2/3 s
    assert np.diff(wanted) == pytest.approx([1, 1, 1, 1, 2 / 3, 2 / 3], abs=1e-6)
    assert np.abs((onsets - onsets[0]) - (wanted - wanted[0])).max() < 0.010
    # The change comes on the fifth note's onset, and the press serves the fastest tempo.
    assert len(plan.tempo_changes_s) == 1 and plan.tempo_changes_s[0] == pytest.approx((onsets[4], 90.0))
    assert plan.press_s == pytest.approx(0.15 * 60 / 90 * piece_shortest(piece.tokens))


def piece_shortest(tokens) -> float:
    return min(n.value for n in parse_melody(tokens, "t", "beats") if not n.is_rest)


def test_a_single_tempo_piece_is_timed_exactly_as_without_a_tempo_map():
    one = DemonstrationConfig(keys=["E4", "D4:0.5", "R:0.5", "C4:2"], tempo_bpm=72.0)
    same = DemonstrationConfig(keys=one.keys, tempo_bpm=72.0, tempo_changes=[[100.0, 72.0]])
    a, b = tempo_schedule(one).notes, tempo_schedule(same).notes
    assert [(n.key, n.beat_s, n.value_s) for n in a] == [
        (n.key, pytest.approx(n.beat_s), pytest.approx(n.value_s)) for n in b
    ]
    assert tempo_schedule(one).tempo_changes_s == ()
    assert beats_to_seconds(0.0, 3.0, 60.0, [[1.0, 120.0], [2.0, 30.0]]) == pytest.approx(1.0 + 0.5 + 2.0)


def test_running_status_and_velocity_0_note_offs_read_as_the_same_piece(tmp_path):
    plain = events_bytes(LINE, SPEEDS_UP)
    compact = events_bytes(LINE, SPEEDS_UP, velocity_0_offs=True)
    # Every note event a note_on on channel 0: mido leaves the repeated status byte out.
    track = mido.MidiFile(file=io.BytesIO(compact)).tracks[1]
    assert sum(m.type == "note_on" for m in track) == 2 * len(LINE)
    assert compact.count(b"\x90") == 1 and len(compact) < len(plain)
    a, b = (_read_quietly(_write(tmp_path, f"{k}.mid", d)) for k, d in (("plain", plain), ("compact", compact)))
    assert a.tokens == b.tokens and a.tempo_changes == b.tempo_changes


def test_a_melody_over_its_accompaniment_is_refused_by_default_naming_the_line_that_plays_it(tmp_path):
    path = _write(tmp_path, "part.mid", events_bytes(PART, ((0.0, 100.0),)))
    with pytest.raises(InputFileError, match=r"a chord at 0.00 s \(C3 with G3 and E4\).*--line top") as e:
        read_midi_piece(path)
    assert len(str(e.value).splitlines()) == 1 and str(path) in str(e.value)


def test_line_top_plays_the_melody_its_notes_and_times_and_counts_what_it_dropped(tmp_path):
    path = _write(tmp_path, "part.mid", events_bytes(PART, ((0.0, 100.0),), tempo_on="notes"))
    dut = _read_quietly(path, line="top")
    notes = parse_melody(dut.tokens, "midi", "beats")
    assert [n.key for n in notes] == ["E4", "D4", "C4", "D4", "E4", "E4", "E4"]
    # Each a beat (its onset to the next), the last the minim it sounds, held over the bass's last two.
    assert [n.value for n in notes[:-1]] == [1.0] * 6 and notes[-1].value == pytest.approx(1.9, abs=1 / 48)
    assert dut.dropped == len(PART) - len(MELODY) == 15
    assert dut.describe().endswith(
        "(--line top): 7 notes at 100 beats a minute; 15 accompaniment notes under the melody dropped"
    )


def test_line_bottom_plays_the_bass_and_is_refused_outside_the_octave_with_the_shift_that_fits(tmp_path):
    path = _write(tmp_path, "part.mid", events_bytes(PART, ((0.0, 100.0),)))
    with pytest.raises(InputFileError, match="note C3 at 0.00 s is outside .* try --transpose-octaves 1"):
        read_midi_piece(path, line="bottom")
    dut = read_midi_piece(path, line="bottom", transpose_octaves=1)
    assert [t.split(":")[0] for t in dut.tokens] == ["C4"] * 8
    assert dut.describe().endswith("14 notes above the bass line dropped")


def test_line_top_keeps_a_legato_line_and_plays_a_chord_by_its_highest_note(tmp_path):
    # Each note held a fifth of a beat into the next (down and up: the higher one held over the lower).
    up_and_down = [(60, 0, 1.2), (62, 1, 1.2), (64, 2, 1.2), (62, 3, 1.2), (60, 4, 1.2)]
    legato = _write(tmp_path, "legato.mid", events_bytes(up_and_down, ((0.0, 60.0),)))
    dut = read_midi_piece(legato, line="top")
    assert dut.tokens == ["C4:1", "D4:1", "E4:1", "D4:1", "C4:1.20833"] and dut.dropped == 0
    assert read_midi_piece(legato).tokens == dut.tokens  # as the strict reading reads it
    chord = _write(tmp_path, "chord.mid", chord_bytes())  # C4, then E4 and G4 together
    assert [t.split(":")[0] for t in read_midi_piece(chord, line="top").tokens] == ["C4", "G4"]
    assert [t.split(":")[0] for t in read_midi_piece(chord, line="bottom").tokens] == ["C4", "E4"]


def test_a_reading_that_is_not_one_of_the_three_is_one_line_naming_them(tmp_path):
    path = _write(tmp_path, "mary.mid", line_bytes([(64, 1)], 60.0))
    with pytest.raises(InputFileError, match="--line middle: expected one of strict, top, bottom"):
        read_midi_piece(path, line="middle")


def test_a_performance_written_at_a_tempo_map_carries_it_and_keeps_its_seconds():
    played = [NoteSpan("E4", 1.3, 2.1), NoteSpan("D4", 2.3, 2.9), NoteSpan("C4", 5.2, 5.6)]
    data = midi_bytes(played, t_end=8.0, tempo_bpm=60.0, name="teacher", tempo_changes=[(2.3, 90.0)])
    times, tempi = pretty_midi.PrettyMIDI(io.BytesIO(data)).get_tempo_changes()
    assert times == pytest.approx([0.0, 2.3], abs=1e-3) and tempi == pytest.approx([60.0, 90.0], abs=1e-3)
    back = read_midi_notes(data)
    assert [(s.key, s.on, s.off) for s in back] == [
        (k, pytest.approx(on, abs=1e-3), pytest.approx(off, abs=1e-3)) for k, on, off in played
    ]


def test_a_recorded_demonstration_keeps_its_tempo_map_through_its_file(tmp_path):
    t = np.arange(10) * 0.2
    d = Demonstration(
        times=t,
        vision=np.zeros((10, 2)),
        touch=np.zeros(10),
        notes=[],
        rate_hz=5.0,
        vision_valid=np.r_[False, np.ones(9, bool)],
        tempo_bpm=60.0,
        tempo_changes=[(1.0, 90.0), (1.5, 120.0)],
    )
    loaded = Demonstration.load(d.save(tmp_path / "d.npz"))
    assert loaded.tempo_changes == [(1.0, 90.0), (1.5, 120.0)] and loaded.fastest_tempo_bpm == 120.0
    assert np.allclose(loaded.tempo_map(), [(0.0, 60.0), (0.8, 90.0), (1.3, 120.0)])  # from the first valid sample
    with pytest.raises(DatasetError, match="tempo_changes: expected"):
        Demonstration(**{**d.__dict__, "tempo_changes": [(1.0, 90.0), (0.5, 60.0)], "key_events": None})


@pytest.mark.parametrize(
    "changes, message",
    [
        ([[0.0, 90.0]], r"tempo_changes\[0\]: expected a \[beat, bpm\] pair, its beat after 0"),
        ([[2.0, 90.0], [1.0, 60.0]], r"tempo_changes\[1\]: expected a \[beat, bpm\] pair, its beat after 2"),
        ([[2.0, 0.0]], r"tempo_changes\[0\]: expected beats a minute in \(0, 300\]"),
        ([[2.0]], r"tempo_changes\[0\]: expected a \[beat, bpm\] pair"),
    ],
)
def test_a_bad_tempo_map_is_one_line_naming_the_field(changes, message):
    with pytest.raises(ConfigError, match=message) as e:
        DemonstrationConfig(keys=["E4", "D4", "C4"], tempo_bpm=60.0, tempo_changes=changes).validate()
    assert str(e.value).startswith("demonstration.tempo_changes") and len(str(e.value).splitlines()) == 1
    with pytest.raises(ConfigError, match="tempo_changes: expected none for the paper's slow task"):
        DemonstrationConfig(tempo_changes=[[1.0, 90.0]]).validate()
