"""The strict score (issue "Play the piece", must-show 1), on hand-made event lists."""

import json
import math
from pathlib import Path
from typing import NamedTuple

import pytest

from drake_mmimit.errors import ConfigError
from drake_mmimit.score import (
    NoteSpan,
    beat_tolerance_at,
    clean_success,
    lenient_success,
    lenient_success_match,
    merged_repeats,
    pooled_note_f1,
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


# ----------------------------------------------------------------- at a tempo (issue #27)
FIXTURE = Path(__file__).resolve().parents[1] / "data" / "strict_score_paper_tempo.json"
#: The fixture's numbers are pure Python arithmetic on the same inputs; beyond the rounding
#: to_dict applies, a last-bit difference on another machine is all that may differ.
FIXTURE_TOLERANCE = 1e-9


def _close(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() <= b.keys() and all(_close(v, b[k]) for k, v in a.items())
    if isinstance(a, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) <= FIXTURE_TOLERANCE
    return a == b


def test_at_the_papers_tempo_the_bounded_windows_score_recorded_events_as_before_they_were_bounded():
    # 40 event sets at the paper's tempo (a note every 11 s: re-strikes, wrong keys, held
    # notes, strays), scored by the code before #27 (fc963dd) and recorded.
    cases = json.loads(FIXTURE.read_text())["cases"]
    for case in cases:
        played = [NoteSpan(k, on, math.inf if off is None else off) for k, on, off in case["played"]]
        dut = strict_score([NoteSpan(*d) for d in case["demonstrated"]], played, t_end=case["t_end"])
        now = dut.to_dict()
        before = dict(case["score"])
        assert dut.verdict().startswith(before.pop("verdict"))
        assert _close(before, now), case
    assert sum(c["score"]["note_accurate"] for c in cases) >= 2  # both verdicts are in it


def _mary_at(tempo_bpm: float) -> list[NoteSpan]:
    """The teacher's presses at a tempo, as the keyboard hears them: one a beat, down 0.36
    of it (the teacher's hold plus the sounding part of its press and lift)."""
    beat = 60.0 / tempo_bpm
    return [NoteSpan(k, 6.0 + i * beat, 6.0 + (i + 0.36) * beat) for i, k in enumerate("E4 D4 C4 D4 E4".split())]


def test_at_a_note_a_second_the_windows_never_overlap_and_end_in_the_middle_of_each_gap():
    teacher = _mary_at(60.0)
    dut = strict_score(teacher, teacher)
    assert dut.note_accurate and dut.on_the_beat
    for before, after in zip(dut.windows[:-1], dut.windows[1:], strict=True):
        assert before.end <= after.start
        assert before.end == pytest.approx((before.press_off + after.press_on) / 2)
    assert dut.windows[0].start == pytest.approx(teacher[0].on - 1.0)  # the first widened in full
    assert dut.windows[-1].end == pytest.approx(teacher[-1].off + 1.0)


def test_at_a_note_a_second_a_note_struck_late_into_the_next_window_is_wrong_once_in_that_window():
    teacher = _mary_at(60.0)
    played = list(teacher)
    late = NoteSpan("C4", teacher[3].on - 0.1, teacher[3].on + 0.2)  # C4, 0.9 s late: in D4's window
    played[2] = late
    dut = strict_score(teacher, played)
    assert not dut.note_accurate
    scored_in = [w for w in dut.windows if late in w.sounded]
    assert len(scored_in) == 1 and scored_in[0].key == "D4"  # counted once, where its onset fell
    assert [w.right for w in dut.windows] == [True, True, False, False, True]  # C4's empty, D4's doubled
    assert dut.windows[2].describe() == "(nothing) (wrong)"
    assert not dut.stray
    # Before #27 both windows (+-1 s) held the late note's onset; it belonged to neither alone.
    assert teacher[2].off + 1.0 > late.on > teacher[3].on - 1.0


def test_the_beat_tolerance_is_a_semiquaver_at_a_tempo_and_the_papers_quarter_second_without_one():
    assert beat_tolerance_at(0.0) == 0.25  # the paper's slow task
    assert beat_tolerance_at(60.0) == pytest.approx(0.25)
    assert beat_tolerance_at(30.0) == pytest.approx(0.25)  # never wider than the slow task's
    assert beat_tolerance_at(120.0) == pytest.approx(0.125)
    teacher = _mary_at(120.0)
    played = [NoteSpan(s.key, s.on + 0.15, s.off + 0.15) for s in teacher]
    assert strict_score(teacher, played, beat_tolerance_s=beat_tolerance_at(60.0)).on_the_beat
    assert not strict_score(teacher, played, beat_tolerance_s=beat_tolerance_at(120.0)).on_the_beat


def test_the_note_level_f1_is_mir_evals_onsets_within_50_ms_with_and_without_offsets():
    teacher = _mary_at(60.0)
    played = [NoteSpan(s.key, s.on + 0.03, s.off + 0.03) for s in teacher]  # every onset 30 ms late
    played[1] = NoteSpan("D4", teacher[1].on + 0.08, teacher[1].off)  # one 80 ms late
    played[4] = NoteSpan("E4", teacher[4].on, teacher[4].off + 0.6)  # one held 0.6 s too long
    dut = strict_score(teacher, played)
    assert (dut.notes_onset.matched, dut.notes_onset.demonstrated, dut.notes_onset.played) == (4, 5, 5)
    assert dut.notes_onset.f1 == pytest.approx(0.8)
    assert dut.notes_onset_offset.matched == 3
    f1 = dut.to_dict()["note_f1"]
    assert f1["onset"]["f1"] == pytest.approx(0.8) and f1["onset_offset"]["f1"] == pytest.approx(0.6)
    assert "note F1 (mir_eval, onsets within 50 ms) 0.80, with offsets 0.60" in dut.verdict()
    # Nothing played: recall 0; a wrong key at the right time matches nothing.
    assert strict_score(teacher, []).notes_onset.f1 == 0.0
    assert strict_score(teacher, [NoteSpan("F4", s.on, s.off) for s in teacher]).notes_onset.matched == 0
    # Pooled by counts over runs.
    assert pooled_note_f1([dut.notes_onset, strict_score(teacher, teacher).notes_onset]) == pytest.approx(0.9)
    assert pooled_note_f1([]) is None
