"""Music in and out (issue #27): a MIDI file's line as the teacher's piece, a performance as
MIDI and sound, and one line for every file that cannot be played."""

import io
import wave

import numpy as np
import pytest

from drake_mmimit.errors import InputFileError
from drake_mmimit.melody import parse_melody
from drake_mmimit.music import midi_bytes, read_midi_notes, read_midi_piece, wav_bytes
from drake_mmimit.score import NoteSpan
from midi_files import DATA, FILES, MARY, THREE, chord_bytes, line_bytes


def test_the_midi_files_in_tests_data_are_the_ones_the_helper_writes():
    for name, make in FILES.items():
        assert (DATA / name).read_bytes() == make(), f"python tests/midi_files.py rewrites {name}"


def test_a_midi_line_becomes_the_teachers_piece_in_beats_at_the_files_tempo():
    dut = read_midi_piece(DATA / "mary_100bpm.mid")
    assert dut.tempo_bpm == 100.0 and dut.track == 0
    notes = parse_melody(dut.tokens, "midi", "beats")
    assert [n.key for n in notes] == ["E4", "D4", "C4", "D4", "E4", "E4", "E4"]
    # Each note lasts until the next one's onset; the last as long as it sounds (0.9 of 2 beats).
    assert [n.value for n in notes[:-1]] == [1.0] * 6
    assert notes[-1].value == pytest.approx(1.8, abs=1 / 48)


def test_a_silence_of_a_beat_is_a_rest_and_the_silence_before_the_first_note_is_dropped():
    notes = parse_melody(read_midi_piece(DATA / "three_notes_60bpm.mid").tokens, "midi", "beats")
    assert [n.key for n in notes] == ["E4", "D4", None, "C4"]
    assert notes[0].value == 1.0  # the 4-beat lead-in is not a rest of the piece
    assert notes[1].value + notes[2].value == pytest.approx(2.0, abs=1e-5)  # D4 and its rest (tokens: 6 digits)


def test_a_line_an_octave_up_is_played_with_transpose_minus_one(tmp_path):
    path = tmp_path / "high.mid"
    path.write_bytes(line_bytes([(p + 12, b) for p, b in MARY], 100.0))
    with pytest.raises(InputFileError, match="try --transpose-octaves -1") as e:
        read_midi_piece(path)
    assert "E5" in str(e.value) and len(str(e.value).splitlines()) == 1
    assert [t.split(":")[0] for t in read_midi_piece(path, transpose_octaves=-1).tokens][:3] == ["E4", "D4", "C4"]


def _write(tmp_path, name: str, data: bytes):
    path = tmp_path / name
    path.write_bytes(data)
    return path


@pytest.mark.parametrize(
    "name, data, message",
    [
        ("empty.mid", b"", "the file is empty"),
        ("corrupt.mid", b"MThd\x00\x00\x00\x06\x00\x01\x00\x02\x01\xe0MTrk\xff\xff", "not a readable standard MIDI"),
        ("text.mid", b"this is not a MIDI file at all\n", "not a readable standard MIDI"),
        ("silent.mid", line_bytes([(None, 4)], 60.0), "holds no notes"),
        ("chord.mid", chord_bytes(), r"a chord at 1.00 s \(E4 with G4\)"),
        ("low.mid", line_bytes([(60, 1), (47, 1)], 60.0), "note B2 at 1.00 s is outside the keyboard's octave"),
        ("wide.mid", line_bytes([(48, 1), (84, 1)], 60.0), "spans more than the octave"),
    ],
)
def test_every_midi_file_that_cannot_be_played_is_one_line_naming_it_and_what(tmp_path, name, data, message):
    path = _write(tmp_path, name, data)
    with pytest.raises(InputFileError, match=message) as e:
        read_midi_piece(path)
    assert str(path) in str(e.value) and len(str(e.value).splitlines()) == 1


def test_a_midi_file_with_two_melodies_asks_for_a_track_and_plays_the_one_chosen(tmp_path):
    import pretty_midi

    midi = pretty_midi.PrettyMIDI(io.BytesIO(line_bytes(MARY, 100.0)))
    other = pretty_midi.PrettyMIDI(io.BytesIO(line_bytes(THREE, 100.0))).instruments[0]
    other.name = "second"
    midi.instruments.append(other)
    buffer = io.BytesIO()
    midi.write(buffer)
    path = _write(tmp_path, "two.mid", buffer.getvalue())
    with pytest.raises(InputFileError, match=r"2 tracks hold notes \(0: melody, 1: second\): choose one"):
        read_midi_piece(path)
    assert read_midi_piece(path, track=1).tokens[0] == "E4:1"
    with pytest.raises(InputFileError, match="--midi-track 2: expected one of the tracks"):
        read_midi_piece(path, track=2)


def test_a_midi_file_too_large_for_a_piece_is_refused_before_it_is_parsed(tmp_path):
    path = _write(tmp_path, "huge.mid", b"MThd" + b"\x00" * (5 * 1024 * 1024))
    with pytest.raises(InputFileError, match="expected a MIDI file of at most"):
        read_midi_piece(path)


def test_a_performance_written_as_midi_reads_back_as_the_notes_that_sounded():
    played = [NoteSpan("F4", 7.21, 10.4), NoteSpan("C#4", 12.0, 12.5), NoteSpan("G4", 18.3, float("inf"))]
    back = read_midi_notes(midi_bytes(played, t_end=25.0, tempo_bpm=60.0))
    assert [s.key for s in back] == ["F4", "C#4", "G4"]
    assert [s.on for s in back] == pytest.approx([7.21, 12.0, 18.3], abs=2e-3)
    assert back[-1].off == pytest.approx(25.0, abs=2e-3)  # never released: it sounds to the run's end
    # The same seconds whatever tempo the file is written at.
    assert [s.on for s in read_midi_notes(midi_bytes(played, 25.0, 120.0))] == pytest.approx(
        [7.21, 12.0, 18.3], abs=2e-3
    )


def _read_wav(data: bytes):
    with wave.open(io.BytesIO(data)) as f:
        rate, channels = f.getframerate(), f.getnchannels()
        pcm = np.frombuffer(f.readframes(f.getnframes()), "<i2").reshape(-1, channels)
    return rate, pcm.astype(float) / 32767


def test_the_sound_lasts_the_run_puts_each_note_at_its_pitch_and_time_and_never_clips():
    teacher = [NoteSpan("A4", 1.0, 2.0)]
    robot = [NoteSpan("A4", 1.2, 2.2), NoteSpan("C5", 3.0, float("inf"))]
    rate, sound = _read_wav(wav_bytes([teacher, robot], t_end=4.0))
    assert sound.shape == (4 * rate, 2)
    left, right = sound[:, 0], sound[:, 1]
    assert np.abs(left[:rate]).max() == 0 and np.abs(left[int(1.01 * rate) : int(1.2 * rate)]).max() > 0.1
    assert np.abs(right[: int(1.2 * rate)]).max() == 0  # the robot's first note starts 0.2 s later
    assert np.abs(left[int(2.2 * rate) :]).max() == 0  # released at 2 s, silent after its 0.1 s release
    spectrum = np.abs(np.fft.rfft(left[int(1.0 * rate) : int(1.5 * rate)]))
    assert np.fft.rfftfreq(int(0.5 * rate), 1 / rate)[spectrum.argmax()] == pytest.approx(440.0, abs=3)
    late = np.abs(np.fft.rfft(right[int(3.0 * rate) : int(3.5 * rate)]))
    assert np.fft.rfftfreq(int(0.5 * rate), 1 / rate)[late.argmax()] == pytest.approx(523.25, abs=3)
    assert 0.1 < np.abs(sound).max() <= 0.9  # audible, below full scale
    # A note decays while it is held, as a piano's does.
    head, tail = (
        np.abs(left[int(1.0 * rate) : int(1.1 * rate)]).max(),
        np.abs(left[int(1.85 * rate) : int(1.95 * rate)]).max(),
    )
    assert tail < 0.6 * head


def test_a_sound_longer_than_a_run_may_last_is_refused():
    with pytest.raises(InputFileError, match="t_end: expected seconds in"):
        wav_bytes([[]], t_end=1e9)
