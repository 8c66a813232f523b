"""Music in, music out from the command line (issue #27): a MIDI file played, the performance
written as MIDI and sound; every bad piece refused in one line before anything runs."""

import json
import math
import wave

import numpy as np
import pretty_midi
import pytest

from drake_mmimit.cli import main
from drake_mmimit.imitation.demonstration import Demonstration
from drake_mmimit.music import read_midi_notes
from drake_mmimit.scenario import LoadScenario
from drake_mmimit.score import NoteSpan
from drake_mmimit.teacher import tempo_schedule
from midi_files import DATA, PART, chord_bytes, events_bytes, line_bytes

pytestmark = pytest.mark.slow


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


def test_a_melody_over_its_accompaniment_is_refused_by_default_in_one_line_naming_line_top(
    tmp_path, capsys, no_simulation
):
    path = _midi(tmp_path, "part.mid", events_bytes(PART, ((0.0, 100.0),)))
    for command in ("demonstrate", "piano"):
        assert main([command, "--midi", path, "--out", str(tmp_path / command)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "has a chord at 0.00 s" in err[0] and "--line top" in err[0], err


def test_a_teacher_pressing_through_the_sounding_point_is_heard_at_the_files_times_within_10_ms(tmp_path):
    """The piano part, demonstrated as the scenario says by default (the teacher pressing 9.5 mm,
    through the key's sounding point): every note, after a move or re-struck, sounds within 10
    ms of the file's times (relative to the first); pressed 8.5 mm deep, onto the sounding point,
    the notes after a move sound 30-60 ms late."""
    midi = _midi(tmp_path, "part.mid", events_bytes(PART, ((0.0, 60.0), (4.0, 90.0)), tempo_on="notes"))
    wanted = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 4.0 + 2 / 3, 4.0 + 4 / 3])
    shallow = tmp_path / "shallow.yaml"
    shallow.write_text("demonstration:\n  tempo_press_depth_m: 0.0085\n")
    errors = {}
    for name, scenario in (("default", []), ("8.5 mm", ["--scenario", str(shallow)])):
        out = tmp_path / name
        assert main(["demonstrate", *scenario, "--midi", midi, "--line", "top", "--out", str(out)]) == 0
        events = json.loads((out / "demonstration.json").read_text())["key_events"]
        heard = np.array([e["on_s"] for e in events])
        errors[name] = (heard - heard[0]) - wanted
    assert np.abs(errors["default"]).max() < 0.010
    assert 0.03 < np.ptp(errors["8.5 mm"]) < 0.08  # the notes after a move 30-60 ms later than the re-struck


def test_piano_plays_a_piano_parts_melody_at_the_files_tempo_map_and_writes_it_into_its_midi(tmp_path, capsys):
    """The tempo on the note track (where pretty_midi alone warns and reads 120), speeding up
    from 60 to 90 at the melody's fifth note, the melody over a bass and an inner voice."""
    data = events_bytes(PART, ((0.0, 60.0), (4.0, 90.0)), tempo_on="notes")
    out = tmp_path / "part"
    midi = _midi(tmp_path, "part.mid", data)
    assert main(["piano", "--controller", "diffik", "--midi", midi, "--line", "top", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert (
        "part.mid track 0 (--line top): 7 notes at 60 beats a minute, 90 from beat 4; 15 accompaniment notes under "
        "the melody dropped" in captured.out
    )
    assert "Warning" not in captured.out + captured.err
    result = json.loads((out / "result.json").read_text())
    assert result["notes_demonstrated"] == ["E4", "D4", "C4", "D4", "E4", "E4", "E4"]
    assert result["strict"]["beat_tolerance_s"] == pytest.approx(15.0 / 90)  # a semiquaver at the fastest
    # The teacher's beats (each key at the bottom of its press) at the file's melody's times.
    wanted = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 4.0 + 2 / 3, 4.0 + 4 / 3])
    recorded = Demonstration.load(out / "demonstration" / "demonstration.npz")
    plan = tempo_schedule(LoadScenario(data=recorded.provenance["scenario_yaml"]).demonstration)
    beats = np.array([n.beat_s for n in plan.notes])
    assert np.abs((beats - beats[0]) - wanted).max() < 0.010
    # As the keyboard heard them, within 10 ms (the teacher presses through the sounding point).
    played = np.array([p[1] for p in result["series"]["teacher_presses"]])
    assert np.abs((played - played[0]) - wanted).max() < 0.010
    # Both MIDI files carry the tempo map they were played at: 60, then 90 from the fifth beat.
    (change_s, bpm), *more = result["tempo_changes"]
    assert bpm == 90.0 and not more and change_s == pytest.approx(played[4], abs=0.02)
    for name in ("teacher.mid", "robot.mid"):
        times, tempi = pretty_midi.PrettyMIDI(str(out / name)).get_tempo_changes()
        assert tempi.tolist() == pytest.approx([60.0, 90.0], abs=1e-3)
        assert times[1] == pytest.approx(change_s, abs=2e-3)
