"""Music in, music out from the command line (issue #27): a MIDI file played, the performance
written as MIDI and sound; every bad piece refused in one line before anything runs."""

import json
import math
import wave

import pytest

from drake_mmimit.cli import main
from drake_mmimit.music import read_midi_notes
from drake_mmimit.score import NoteSpan
from midi_files import DATA, chord_bytes, line_bytes


def test_piano_plays_a_midi_file_and_writes_the_performance_as_midi_and_sound_as_long_as_the_run(tmp_path, capsys):
    out = tmp_path / "midi"
    midi = DATA / "three_notes_60bpm.mid"  # E4 D4, a rest, C4, at 60 beats a minute
    assert main(["piano", "--controller", "diffik", "--midi", str(midi), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "three_notes_60bpm.mid track 0: 3 notes at 60 beats a minute" in printed
    result = json.loads((out / "result.json").read_text())
    assert result["tempo_bpm"] == 60.0 and result["notes_demonstrated"] == ["E4", "D4", "C4"]
    f1 = result["strict"]["note_f1"]
    assert f1["onset_tolerance_s"] == 0.05 and {"onset", "onset_offset"} <= f1.keys()
    assert result["note_f1_onset"] == f1["onset"]["f1"] and 0.0 <= result["note_f1_onset"] <= 1.0
    assert f"note F1 (mir_eval, onsets within 50 ms) {f1['onset']['f1']:.2f}" in result["verdict"]
    assert result["strict"]["beat_tolerance_s"] == pytest.approx(0.25)  # a semiquaver at 60
    # The robot's MIDI, read back with the library, is the notes as the keyboard heard them.
    t_end = result["series"]["times"][-1]
    played = [NoteSpan(k, on, t_end if off is None else off) for k, on, off in result["series"]["robot_notes"]]
    back = read_midi_notes(out / "robot.mid")
    assert [s.key for s in back] == [s.key for s in played] and played
    assert all(
        math.isclose(a.on, b.on, abs_tol=1e-3) and math.isclose(a.off, b.off, abs_tol=1e-3)
        for a, b in zip(back, played, strict=True)
    )
    teacher = read_midi_notes(out / "teacher.mid")
    assert [s.key for s in teacher] == ["E4", "D4", "C4"]
    assert [s.on for s in teacher] == pytest.approx([p[1] for p in result["series"]["teacher_presses"]], abs=1e-3)
    # The sound: teacher left, robot right, as long as the run.
    with wave.open(str(out / "performance.wav")) as f:
        assert f.getnchannels() == 2
        assert f.getnframes() / f.getframerate() == pytest.approx(t_end, abs=1e-3)
    assert (out / "demonstration" / "teacher.mid").is_file() and (out / "demonstration" / "teacher.wav").is_file()
    for name in ("teacher_midi", "robot_midi", "sound"):
        assert f"wrote {result['files'][name]}" in printed


def _midi(tmp_path, name: str, data: bytes) -> str:
    path = tmp_path / name
    path.write_bytes(data)
    return str(path)


@pytest.mark.parametrize(
    "make_args, message",
    [
        (lambda d: ["--midi", _midi(d, "corrupt.mid", b"MThd\x00\x00\x00\x06garbage")], "not a readable standard MIDI"),
        (lambda d: ["--midi", _midi(d, "empty.mid", b"")], "the file is empty"),
        (lambda d: ["--midi", _midi(d, "chord.mid", chord_bytes())], "has a chord at 1.00 s"),
        (lambda d: ["--midi", _midi(d, "high.mid", line_bytes([(60, 1), (84, 1)], 60.0))], "C6 at 1.00 s is outside"),
        (lambda d: ["--melody", "E4", "--midi", str(DATA / "mary_100bpm.mid")], "expected one of them"),
        (lambda d: ["--tempo", "0"], "--tempo: expected beats a minute in (0, 300], got '0'"),
        (lambda d: ["--tempo", "-1"], "--tempo: expected beats a minute in (0, 300], got '-1'"),
        (lambda d: ["--tempo", "nan"], "--tempo: expected beats a minute in (0, 300], got 'nan'"),
        (lambda d: ["--tempo", "1e9"], "--tempo: expected beats a minute in (0, 300], got '1e9'"),
        (lambda d: ["--melody", "E4:1e9"], "'E4:1e9' has the duration '1e9': expected seconds > 0 and at most 1800"),
        (lambda d: ["--tempo", "60", "--melody", "E4:1e9"], "'E4:1e9' has the duration '1e9': expected beats > 0"),
        (lambda d: ["--melody", "E4 " * 10**7], "expected at most 1000 notes and rests"),
        (
            lambda d: ["--melody", "E4:1000 E4:1000"],
            "demonstration.keys: expected a piece the teacher plays in at most",
        ),
        (lambda d: ["--tempo", "300", "--melody", "C4:0.25 C5:0.25"], "demonstration.tempo_bpm: expected a tempo at"),
    ],
)
@pytest.mark.parametrize("command", ["demonstrate", "piano"])
def test_a_piece_that_cannot_be_played_is_refused_in_one_line_before_anything_runs(
    tmp_path, capsys, no_simulation, command, make_args, message
):
    out = tmp_path / "out"
    try:  # an option of the wrong kind is argparse's (exit 2, usage then one line); the rest main's
        code = main([command, *make_args(tmp_path), "--out", str(out)])
    except SystemExit as e:
        code = e.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1] and (len(err) == 1 or err[0].startswith("usage:")), err
    assert not out.exists()  # nothing left behind
