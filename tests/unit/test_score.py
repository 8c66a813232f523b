"""The strict score (issue "Play the piece", must-show 1), on hand-made event lists."""

import math
from typing import NamedTuple

import pytest

from drake_mmimit.errors import ConfigError
from drake_mmimit.score import (
    NoteSpan,
    clean_success,
    lenient_success,
    lenient_success_match,
    merged_repeats,
    spans_from_events,
    strict_score,
)

TEACHER = [NoteSpan("F4", 7.0, 10.5), NoteSpan("G4", 18.0, 21.5)]


def test_the_run_quoted_in_the_issue_is_a_paper_success_but_not_note_accurate_and_its_windows_are_listed():
    # drake-mmimit piano, seed 0, before this issue: F4 G4 F4 E4 D4 F4 F4.
    played = [
        NoteSpan("F4", 3.79, 4.5),
        NoteSpan("G4", 7.15, 7.6),
        NoteSpan("F4", 7.17, 9.0),
        NoteSpan("E4", 9.58, 10.2),
        NoteSpan("D4", 9.62, 10.4),
        NoteSpan("F4", 11.04, 12.0),
        NoteSpan("F4", 18.49, 21.0),
    ]
    dut = strict_score(TEACHER, played)
    assert not dut.note_accurate
    assert [s.key for s in dut.windows[0].sounded] == ["G4", "F4", "E4", "D4", "F4"]
    assert [s.key for s in dut.windows[1].sounded] == ["F4"]
    assert [s.key for s in dut.stray] == ["F4"] and dut.stray[0].on == pytest.approx(3.79)
    assert dut.windows_right == 0
    assert "NOT note-accurate" in dut.verdict() and "G4 F4 E4 D4 F4" in dut.verdict()


@pytest.mark.parametrize("lag", [0.0, 0.4, 0.8])
def test_a_perfect_play_is_note_accurate_and_so_is_one_lagging_up_to_the_tolerance(lag):
    played = [NoteSpan(s.key, s.on + lag, s.off + lag) for s in TEACHER]
    dut = strict_score(TEACHER, played)
    assert dut.note_accurate and dut.windows_right == 2
    assert dut.to_dict()["windows"][1]["sounded"] == ["G4"]
    if lag == 0:
        assert dut.f1 == 1.0 and dut.tick_mean_f1 == 1.0


def test_a_stray_note_outside_the_windows_fails():
    played = [NoteSpan("F4", 7.2, 10.4), NoteSpan("A4", 14.0, 14.5), NoteSpan("G4", 18.3, 21.4)]
    dut = strict_score(TEACHER, played)
    assert dut.windows_right == 2 and not dut.note_accurate
    assert [s.key for s in dut.stray] == ["A4"]


def test_a_re_strike_of_the_right_key_inside_its_window_fails():
    played = [NoteSpan("F4", 7.2, 8.0), NoteSpan("F4", 8.3, 10.4), NoteSpan("G4", 18.3, 21.4)]
    dut = strict_score(TEACHER, played)
    assert not dut.note_accurate and not dut.windows[0].right and dut.windows[1].right
    assert not dut.stray


def test_a_wrong_key_at_the_right_moment_fails():
    played = [NoteSpan("F4", 7.2, 10.4), NoteSpan("A4", 18.3, 21.4)]
    assert not strict_score(TEACHER, played).note_accurate


def test_the_tick_f1_worked_by_hand():
    # Teacher F4 on [1, 3), robot F4 on [2, 4); ticks 1 s apart at t = 0..4:
    # t=0 silent both; t=1 teacher only (FN); t=2 both (TP); t=3 robot only (FP); t=4 silent.
    # Pooled: P = R = 1/2, F1 = 1/2. RoboPianist's per-tick mean: (1 + 0 + 1 + 0 + 1) / 5.
    dut = strict_score([NoteSpan("F4", 1.0, 3.0)], [NoteSpan("F4", 2.0, 4.0)], tick_s=1.0, t_end=4.0)
    assert (dut.tp, dut.fp, dut.fn) == (1, 1, 1)
    assert dut.precision == pytest.approx(0.5) and dut.recall == pytest.approx(0.5) and dut.f1 == pytest.approx(0.5)
    assert dut.tick_mean_f1 == pytest.approx(0.6)


def test_a_note_is_assigned_to_the_window_of_its_own_key_when_windows_overlap():
    teacher = [NoteSpan("C4", 1.0, 2.0), NoteSpan("D4", 2.5, 3.5)]  # windows overlap at +-1 s
    played = [NoteSpan("C4", 1.2, 2.0), NoteSpan("D4", 2.6, 3.4)]
    dut = strict_score(teacher, played)
    assert dut.note_accurate


class _Event(NamedTuple):
    time: float
    note: str
    on: bool


def test_spans_from_note_events_shift_the_clock_and_close_a_note_still_sounding():
    events = [_Event(1.4, "F4", True), _Event(2.4, "F4", False), _Event(3.4, "G4", True)]
    spans = spans_from_events(events, t_end=5.0, t0=0.4)
    assert [s.key for s in spans] == ["F4", "G4"]
    assert [t for s in spans for t in (s.on, s.off)] == pytest.approx([1.0, 2.0, 3.0, 5.0])
    assert spans_from_events(events[:1])[0].off == math.inf


@pytest.mark.parametrize("kwargs", [{"tolerance_s": -1.0}, {"tick_s": 0.0}, {"tick_s": math.nan}])
def test_bad_score_settings_are_refused_naming_the_field(kwargs):
    with pytest.raises(ConfigError, match=next(iter(kwargs))):
        strict_score(TEACHER, [], **kwargs)


def test_a_demonstration_without_presses_is_said_to_have_nothing_to_score():
    dut = strict_score([], [NoteSpan("F4", 1.0, 2.0)])
    assert dut.verdict().startswith("NOTHING TO SCORE") and "F4@1.0s" in dut.verdict()
    assert not dut.note_accurate  # the note it played is a stray


def test_a_note_held_past_its_window_through_the_gap_and_the_next_window_is_wrong_and_said_held_over():
    # The issue's case: F4 sounds from 7.2 s to 21 s, through the gap and G4's window.
    played = [NoteSpan("F4", 7.2, 21.0)]
    dut = strict_score(TEACHER, played)
    assert not dut.note_accurate and dut.windows_right == 0
    assert dut.windows[0].held_over and not dut.windows[0].right
    assert "F4 (wrong: held over, until 21.0 s)" in dut.verdict()
    assert dut.to_dict()["windows"][0]["releases_s"] == [21.0] and dut.to_dict()["windows"][0]["held_over"]


def test_a_last_note_held_to_the_end_of_the_run_is_wrong():
    played = [NoteSpan("F4", 7.2, 10.4), NoteSpan("G4", 18.3, math.inf)]
    dut = strict_score(TEACHER, played, t_end=30.0)
    assert not dut.note_accurate and dut.windows[0].right and not dut.windows[1].right
    assert "G4 (wrong: held over, until the run's end)" in dut.verdict()
    assert dut.to_dict()["windows"][1]["releases_s"] == [None]


@pytest.mark.parametrize("release", [22.4, 22.5])
def test_a_note_released_by_its_windows_end_is_right(release):
    dut = strict_score(TEACHER, [NoteSpan("F4", 7.2, 10.4), NoteSpan("G4", 18.3, release)])
    assert dut.note_accurate  # the window ends at 21.5 + 1 = 22.5 s


def test_the_lenient_and_clean_criteria_read_note_names_only():
    assert lenient_success_match(["E4", "F4", "F4", "A4", "G4"], ["F4", "G4"]) == (True, [1, 4])
    assert not lenient_success(["G4", "F4"], ["F4", "G4"])
    assert merged_repeats(["F4", "F4", "G4", "G4"]) == ["F4", "G4"]
    assert clean_success(["F4", "F4", "G4"], ["F4", "G4"]) and not clean_success(["E4", "F4", "G4"], ["F4", "G4"])
    assert clean_success(["E4", "D4", "E4", "E4"], ["E4", "D4", "E4", "E4", "E4"])  # a melody's repeat merged


def test_each_windows_onset_and_release_errors_and_on_the_beat_with_its_tolerance():
    # The teacher: F4 7.0-10.5, G4 18.0-21.5. The robot 0.2 s late on F4 and 0.4 s on G4.
    played = [NoteSpan("F4", 7.2, 10.6), NoteSpan("G4", 18.4, 21.4)]
    dut = strict_score(TEACHER, played)
    assert dut.note_accurate and not dut.on_the_beat  # G4 is 0.4 s late: more than 0.25 s
    assert [w.onset_error for w in dut.windows] == pytest.approx([0.2, 0.4])
    assert [w.release_error for w in dut.windows] == pytest.approx([0.1, -0.1])
    assert dut.to_dict()["median_onset_error_s"] == pytest.approx(0.3)
    assert "not on the beat (onsets +0.30 s from the teacher's, median; 1/2 off by more than 0.25 s)" in dut.verdict()
    assert strict_score(TEACHER, played, beat_tolerance_s=0.5).on_the_beat
    early = [NoteSpan("F4", 6.9, 10.4), NoteSpan("G4", 17.8, 21.4)]  # early by 0.1 and 0.2 s
    assert strict_score(TEACHER, early).on_the_beat
    assert not strict_score(TEACHER, [NoteSpan("F4", 7.0, 10.5)]).on_the_beat  # G4 not played
    held = strict_score(TEACHER, [NoteSpan("F4", 7.0, 10.5), NoteSpan("G4", 18.0, math.inf)])
    assert held.windows[1].onset_error == 0.0 and held.windows[1].release_error is None and not held.on_the_beat
