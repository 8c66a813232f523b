"""The strict score of a performance against a demonstration: the right key at the right
moment (issue "Play the piece"; DESIGN.md, "Success"). Pure Python and numpy, no pydrake.

The paper (section III-A) counts a repetition as a success when the two demonstrated notes
were played; it does not say when, or what else sounded. Here, strictest first:

- **note-accurate**: each demonstrated press has a window, the teacher's key down widened by
  ``tolerance_s`` on each side (the robot may lag), but never past the middle of the gap to
  the neighbouring press (at a note a second, 1 s each side would overlap the next
  note's window), so that windows never overlap and a note is scored in exactly one: the
  one its onset falls in. Every window sounds exactly its key, once (a re-strike is an
  extra note), released by the window's end (a note held past it, through the gap or to
  the run's end, is "held over": wrong), and nothing sounds outside every window. At
  the paper's tempo (8 s between presses) the windows are the widened presses, as before.
- **on the beat**: note-accurate, and every window's note starting within
  ``beat_tolerance_s`` of the teacher's onset (0.25 s at the paper's tempo; at a tempo, a
  semiquaver of its beat when that is shorter: :func:`beat_tolerance_at`); each window's
  onset error and release error (the robot's less the teacher's, s) are reported.
- **note-level F1** (music transcription's measure: mir_eval's
  ``precision_recall_f1_overlap``): a note played matches a teacher's press of the same key
  whose onset is within 50 ms (:data:`NOTE_ONSET_TOLERANCE_S`), each matched once; "onset"
  counts those, "onset_offset" also needs the release within 20% of the press's length (at
  least 50 ms). Pooled over a set of runs by their counts (:func:`pooled_note_f1`).
- **per-tick key F1** (RoboPianist's key-press F1): at ticks ``tick_s`` apart, the keys down
  against the teacher's keys down, true/false positives and negatives pooled over the run;
  RoboPianist's per-tick mean (a tick silent on both sides scores 1) beside it. The mean is
  dominated by silence here and barely separates variants; the pooled F1 leads.

- **clean success** (:func:`clean_success`): the notes played, immediate repeats merged, are
  exactly the demonstrated ones, merged the same way; and the paper's lenient **success**
  (:func:`lenient_success`, section III-A): the demonstrated notes occur in order among
  those played, others allowed. Both read note names only, not when they sounded.

The notes are :class:`NoteSpan` (key, on, off) on one clock: the imitation's, where the
demonstration's first sample is t = 0.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import mir_eval
import numpy as np

from drake_mmimit.errors import ConfigError
from drake_mmimit.layout import NOTE_NAMES

#: Each demonstrated press's window is widened by this on each side by default (s).
DEFAULT_TOLERANCE_S = 1.0
#: The per-tick F1's sampling interval (s): the keyboard monitor's period.
DEFAULT_TICK_S = 0.01
#: How far a note may start from the teacher's to be on the beat (s): a sixteenth note at
#: 60 beats a minute, the scale of a beginner's timing errors (our choice).
DEFAULT_BEAT_TOLERANCE_S = 0.25
#: mir_eval's onset tolerance for a note-level match (s): music transcription's standard.
NOTE_ONSET_TOLERANCE_S = 0.05


def beat_tolerance_at(tempo_bpm: float, beat_tolerance_s: float = DEFAULT_BEAT_TOLERANCE_S) -> float:
    """How far a note may start from the teacher's and be on the beat, at ``tempo_bpm``
    beats a minute (0: the paper's slow task, in seconds): ``beat_tolerance_s``, or a
    semiquaver (a quarter of a beat) when that is shorter: 0.25 s at 60 beats a minute and
    below, 0.125 s at 120."""
    return min(beat_tolerance_s, 15.0 / tempo_bpm) if tempo_bpm > 0 else beat_tolerance_s


class NoteSpan(NamedTuple):
    """One note: its key name, and when it started and stopped sounding (s). ``off`` is
    ``inf`` for a note still sounding at the end of the run (never released)."""

    key: str
    on: float
    off: float


def spans_from_events(events: Iterable, t_end: float = math.inf, t0: float = 0.0) -> list[NoteSpan]:
    """Note spans from note on/off events (objects with ``time``, ``note``, ``on``, as the
    keyboard's :class:`~drake_mmimit.keyboard.NoteEvent`), their times shifted by ``-t0``;
    a note still on at the end gets ``off = t_end`` (default ``inf``: it was never
    released). Ordered by onset."""
    open_at: dict[str, float] = {}
    spans = []
    for e in sorted(events, key=lambda e: float(e.time)):
        t = float(e.time) - t0
        if e.on:
            if e.note in open_at:  # an on without its off: close the earlier one here
                spans.append(NoteSpan(e.note, open_at[e.note], t))
            open_at[e.note] = t
        elif e.note in open_at:
            spans.append(NoteSpan(e.note, open_at.pop(e.note), t))
    spans += [NoteSpan(k, on, t_end) for k, on in open_at.items()]
    return sorted(spans, key=lambda s: (s.on, s.key))


@dataclass(frozen=True)
class NoteCounts:
    """Note-level matches (mir_eval): ``matched`` notes of ``played`` played against
    ``demonstrated`` presses; precision, recall and F1 from them (1 when there is nothing on
    either side to count, 0 when only one side has notes), pooled by adding counts."""

    matched: int
    demonstrated: int
    played: int

    @property
    def precision(self) -> float:
        return self.matched / self.played if self.played else float(not self.demonstrated)

    @property
    def recall(self) -> float:
        return self.matched / self.demonstrated if self.demonstrated else float(not self.played)

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r else 0.0

    def __add__(self, other: NoteCounts) -> NoteCounts:
        return NoteCounts(
            self.matched + other.matched, self.demonstrated + other.demonstrated, self.played + other.played
        )

    def to_dict(self) -> dict:
        return {
            "precision": self.precision,
            "recall": self.recall,
            "f1": self.f1,
            "matched": self.matched,
            "demonstrated": self.demonstrated,
            "played": self.played,
        }


def _intervals(spans: Sequence[NoteSpan], t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """mir_eval's (intervals (K, 2) s, pitches (K,) Hz) of ``spans``; a note never released
    ends at ``t_end`` (or a millisecond after its onset, if later)."""
    intervals = np.array([[s.on, max(min(s.off, t_end), s.on + 1e-3)] for s in spans], float).reshape(-1, 2)
    pitches = np.array([440.0 * 2 ** ((60 + NOTE_NAMES.index(s.key) - 69) / 12) for s in spans], float)
    return intervals, pitches


def note_counts(
    demonstrated: Sequence[NoteSpan],
    played: Sequence[NoteSpan],
    t_end: float,
    *,
    offsets: bool = False,
    onset_tolerance_s: float = NOTE_ONSET_TOLERANCE_S,
) -> NoteCounts:
    """Note-level matches by mir_eval's ``match_notes`` (the module doc): onsets within
    ``onset_tolerance_s``, same key, and with ``offsets`` the release within mir_eval's
    default 20% of the press (at least 50 ms)."""
    if not demonstrated or not played:
        return NoteCounts(0, len(demonstrated), len(played))
    ref, ref_hz = _intervals(demonstrated, t_end)
    est, est_hz = _intervals(played, t_end)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pairs = mir_eval.transcription.match_notes(
            ref, ref_hz, est, est_hz, onset_tolerance=onset_tolerance_s, offset_ratio=0.2 if offsets else None
        )
    return NoteCounts(len(pairs), len(demonstrated), len(played))


def pooled_note_f1(counts: Iterable[NoteCounts]) -> float | None:
    """The note-level F1 of several runs pooled by their counts (None for no runs)."""
    total = None
    for c in counts:
        total = c if total is None else total + c
    return None if total is None else total.f1


@dataclass
class WindowResult:
    """One demonstrated press: its key, its window (s), the notes whose onsets fell in it, and
    the teacher's press itself (``press_on``, ``press_off``; nan when not given)."""

    key: str
    start: float
    end: float
    sounded: list[NoteSpan] = field(default_factory=list)
    press_on: float = math.nan
    press_off: float = math.nan

    @property
    def onset_error(self) -> float | None:
        """When the window's note of its key started, less when the teacher's did (s; None
        without one)."""
        own = [s for s in self.sounded if s.key == self.key]
        return own[0].on - self.press_on if own and math.isfinite(self.press_on) else None

    @property
    def release_error(self) -> float | None:
        """When that note was released, less when the teacher's was (s; None without one, or
        for a note never released)."""
        own = [s for s in self.sounded if s.key == self.key]
        if not own or not math.isfinite(own[0].off) or not math.isfinite(self.press_off):
            return None
        return own[0].off - self.press_off

    @property
    def held_over(self) -> bool:
        """A note of this window still sounds at its end (held through the gap, into the
        next window or to the run's end)."""
        return any(s.off > self.end for s in self.sounded)

    @property
    def right(self) -> bool:
        """The window sounded exactly its key, once, and released it by its end."""
        return len(self.sounded) == 1 and self.sounded[0].key == self.key and not self.held_over

    def describe(self) -> str:
        """What sounded, and why the window is wrong when it is."""
        notes = " ".join(s.key for s in self.sounded) or "(nothing)"
        if self.right:
            return notes
        if len(self.sounded) == 1 and self.sounded[0].key == self.key:
            off = self.sounded[0].off
            until = "the run's end" if math.isinf(off) else f"{off:.1f} s"
            return f"{notes} (wrong: held over, until {until})"
        return f"{notes} (wrong)"

    def to_dict(self) -> dict:
        return {
            "key": self.key,
            "window_s": [round(self.start, 3), round(self.end, 3)],
            "sounded": [s.key for s in self.sounded],
            "onsets_s": [round(s.on, 3) for s in self.sounded],
            "releases_s": [round(s.off, 3) if math.isfinite(s.off) else None for s in self.sounded],
            "held_over": self.held_over,
            "right": self.right,
            "onset_error_s": None if self.onset_error is None else round(self.onset_error, 3),
            "release_error_s": None if self.release_error is None else round(self.release_error, 3),
        }


@dataclass
class StrictScore:
    """The strict score of one run (see the module doc)."""

    windows: list[WindowResult]
    stray: list[NoteSpan]
    tolerance_s: float
    tick_s: float
    tp: int
    fp: int
    fn: int
    tick_mean_f1: float
    beat_tolerance_s: float = DEFAULT_BEAT_TOLERANCE_S
    notes_onset: NoteCounts = NoteCounts(0, 0, 0)
    notes_onset_offset: NoteCounts = NoteCounts(0, 0, 0)

    @property
    def note_accurate(self) -> bool:
        return all(w.right for w in self.windows) and not self.stray

    @property
    def onset_errors(self) -> list[float]:
        """Each window's onset error (s), for the windows where its key sounded."""
        return [w.onset_error for w in self.windows if w.onset_error is not None]

    @property
    def release_errors(self) -> list[float]:
        return [w.release_error for w in self.windows if w.release_error is not None]

    @property
    def on_the_beat(self) -> bool:
        """Note-accurate, and every note within ``beat_tolerance_s`` of the teacher's onset."""
        return self.note_accurate and all(abs(w.onset_error) <= self.beat_tolerance_s for w in self.windows)

    @property
    def windows_right(self) -> int:
        return sum(w.right for w in self.windows)

    @property
    def precision(self) -> float:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else 1.0

    @property
    def recall(self) -> float:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else 1.0

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r else 0.0

    def to_dict(self) -> dict:
        return {
            "note_accurate": self.note_accurate,
            "windows_right": self.windows_right,
            "windows": [w.to_dict() for w in self.windows],
            "stray_notes": [s.key for s in self.stray],
            "stray_onsets_s": [round(s.on, 3) for s in self.stray],
            "tolerance_s": self.tolerance_s,
            "tick_s": self.tick_s,
            "tick_counts": {"tp": self.tp, "fp": self.fp, "fn": self.fn},
            "tick_precision": self.precision,
            "tick_recall": self.recall,
            "tick_f1": self.f1,
            "tick_mean_f1_robopianist": self.tick_mean_f1,
            "on_the_beat": self.on_the_beat,
            "beat_tolerance_s": self.beat_tolerance_s,
            "onset_errors_s": [round(e, 3) for e in self.onset_errors],
            "release_errors_s": [round(e, 3) for e in self.release_errors],
            "median_onset_error_s": _median(self.onset_errors),
            "median_release_error_s": _median(self.release_errors),
            "note_f1": {
                "onset_tolerance_s": NOTE_ONSET_TOLERANCE_S,
                "onset": self.notes_onset.to_dict(),
                "onset_offset": self.notes_onset_offset.to_dict(),
            },
        }

    def verdict(self) -> str:
        """One line a user reads first: the verdict, then each window and the strays."""
        windows = "; ".join(f"{w.key} at {w.press_on:.1f}-{w.press_off:.1f} s: {w.describe()}" for w in self.windows)
        stray = " ".join(f"{s.key}@{s.on:.1f}s" for s in self.stray) or "none"
        if not self.windows:
            return f"NOTHING TO SCORE: the demonstration has no presses; notes played: {stray}"
        head = "NOTE-ACCURATE" if self.note_accurate else "NOT note-accurate"
        onsets = self.onset_errors
        beat = ""
        if onsets:
            late = sum(abs(e) > self.beat_tolerance_s for e in onsets)
            beat = (
                f"{'on the beat' if self.on_the_beat else 'not on the beat'} (onsets {_median(onsets):+.2f} s "
                f"from the teacher's, median; {late}/{len(onsets)} off by more than {self.beat_tolerance_s:g} s); "
            )
        return (
            f"{head} ({self.windows_right}/{len(self.windows)} windows right, +-{self.tolerance_s:g} s), "
            f"{beat}{windows}; stray notes: {stray}; key F1 {self.f1:.2f}; note F1 (mir_eval, onsets within "
            f"{1000 * NOTE_ONSET_TOLERANCE_S:.0f} ms) {self.notes_onset.f1:.2f}, with offsets "
            f"{self.notes_onset_offset.f1:.2f}"
        )


def _median(values: Sequence[float]) -> float | None:
    if not values:
        return None
    ordered = sorted(values)
    mid = len(ordered) // 2
    return float(ordered[mid] if len(ordered) % 2 else (ordered[mid - 1] + ordered[mid]) / 2)


def lenient_success_match(played: Sequence[str], demonstrated: Sequence[str]) -> tuple[bool, list[int]]:
    """Whether ``demonstrated`` occurs in order within ``played`` (other notes allowed: the
    paper's criterion, section III-A), and the indices of ``played`` that matched (earliest
    match)."""
    matched, k = [], 0
    for i, note in enumerate(played):
        if k < len(demonstrated) and note == demonstrated[k]:
            matched.append(i)
            k += 1
    return k == len(demonstrated), matched


def lenient_success(played: Sequence[str], demonstrated: Sequence[str]) -> bool:
    """The paper's success (III-A): the demonstrated notes in order among those played."""
    return lenient_success_match(played, demonstrated)[0]


def merged_repeats(notes: Sequence[str]) -> list[str]:
    """The notes with immediate repeats of one note merged (E4 E4 F4 -> E4 F4)."""
    out: list[str] = []
    for note in notes:
        if not out or out[-1] != note:
            out.append(note)
    return out


def clean_success(played: Sequence[str], demonstrated: Sequence[str]) -> bool:
    """The notes played, immediate repeats merged, are exactly the demonstrated ones merged the
    same way (a melody's repeated note, E4 E4 E4, is one run of E4 on both sides; the strict
    score counts its presses)."""
    return merged_repeats(played) == merged_repeats(demonstrated)


def _check(demonstrated: Sequence[NoteSpan], tolerance_s: float, tick_s: float) -> None:
    if not (math.isfinite(tolerance_s) and tolerance_s >= 0):
        raise ConfigError(f"tolerance_s: expected a number >= 0 s, got {tolerance_s!r}")
    if not (math.isfinite(tick_s) and tick_s > 0):
        raise ConfigError(f"tick_s: expected a number > 0 s, got {tick_s!r}")
    for s in demonstrated:
        if not s.off > s.on:
            raise ConfigError(f"demonstrated: expected each press to end after it starts, got {s}")


def _assign(windows: list[WindowResult], note: NoteSpan) -> WindowResult | None:
    """The window a note's onset falls in (windows never overlap; an onset on the boundary
    of two belongs to the earlier), or None."""
    return next((w for w in windows if w.start <= note.on <= w.end), None)


def _keys_down(spans: Sequence[NoteSpan], t: float) -> set[str]:
    return {s.key for s in spans if s.on <= t < s.off}


def strict_score(
    demonstrated: Sequence[NoteSpan],
    played: Sequence[NoteSpan],
    *,
    tolerance_s: float = DEFAULT_TOLERANCE_S,
    tick_s: float = DEFAULT_TICK_S,
    t_end: float | None = None,
    beat_tolerance_s: float = DEFAULT_BEAT_TOLERANCE_S,
) -> StrictScore:
    """Scores ``played`` against ``demonstrated`` (see the module doc). The per-tick F1 runs
    from t = 0 to ``t_end`` (default: the last window's end), ticks ``tick_s`` apart; a note
    is on the beat within ``beat_tolerance_s`` of the teacher's onset."""
    _check(demonstrated, tolerance_s, tick_s)
    if not (math.isfinite(beat_tolerance_s) and beat_tolerance_s >= 0):
        raise ConfigError(f"beat_tolerance_s: expected a number >= 0 s, got {beat_tolerance_s!r}")
    demonstrated = sorted(demonstrated, key=lambda s: s.on)
    played = sorted(played, key=lambda s: s.on)
    windows = []
    for i, s in enumerate(demonstrated):
        start, end = s.on - tolerance_s, s.off + tolerance_s
        if i > 0:  # never past the middle of the gap to the press before
            start = max(start, (demonstrated[i - 1].off + s.on) / 2)
        if i + 1 < len(demonstrated):  # nor to the press after
            end = min(end, (s.off + demonstrated[i + 1].on) / 2)
        windows.append(WindowResult(s.key, start, end, press_on=s.on, press_off=s.off))
    stray = []
    for note in played:
        window = _assign(windows, note)
        (window.sounded if window is not None else stray).append(note)
    if t_end is None:
        ends = [w.end for w in windows] + [s.on for s in played]
        t_end = max(ends) if ends else 0.0
    tp = fp = fn = 0
    tick_f1 = []
    n_ticks = int(math.floor(t_end / tick_s + 1e-9)) + 1
    for i in range(n_ticks):
        t = i * tick_s
        truth, down = _keys_down(demonstrated, t), _keys_down(played, t)
        a, b, c = len(truth & down), len(down - truth), len(truth - down)
        tp, fp, fn = tp + a, fp + b, fn + c
        p = a / (a + b) if a + b else 1.0  # RoboPianist: sklearn with zero_division = 1
        r = a / (a + c) if a + c else 1.0
        tick_f1.append(2 * p * r / (p + r) if p + r else 0.0)
    mean_f1 = sum(tick_f1) / len(tick_f1) if tick_f1 else 1.0
    return StrictScore(
        windows,
        stray,
        float(tolerance_s),
        float(tick_s),
        tp,
        fp,
        fn,
        mean_f1,
        float(beat_tolerance_s),
        note_counts(demonstrated, played, t_end),
        note_counts(demonstrated, played, t_end, offsets=True),
    )
