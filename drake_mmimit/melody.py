"""A melody for the teacher to play, pure: its notes, their holds and its rests.

The paper's demonstration "can include any number of keys, at different positions on the
keyboard contained in the robot's visual field" (section III). A melody is written as text,
one token per note or rest, separated by spaces:

- ``E4``: a key of the octave (``C4`` ... ``C5``, black keys with ``#``: ``F#4``), held for
  the demonstration's ``hold_s`` (default 3 s);
- ``E4:1.5``: the same key held for 1.5 s;
- ``R`` or ``R:2``: a rest, the hand lifted above the keys, for ``hold_s`` or 2 s.

That is the paper's slow task, in seconds. **At a tempo** (``demonstration.tempo_bpm``,
``--tempo 60``) the values are note values in beats instead, as a score writes them: ``E4`` is a
crotchet (one beat), ``E4:0.5`` a quaver, ``E4:2`` a minim, ``R:1`` a crotchet rest; the teacher
presses each note on its beat (:func:`drake_mmimit.teacher.teacher_pad_path`).

A repeated note is pressed twice: the finger lifts between the two presses (the key
releases). :data:`MELODIES` holds the shipped ones, by name. A piece of more than
:data:`~drake_mmimit.bounds.MAX_NOTES` notes, or a value longer than a run may last, is a
one-line error before anything is allocated.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from drake_mmimit.bounds import MAX_NOTES, MAX_PIECE_S, MAX_TEMPO_BPM
from drake_mmimit.errors import ConfigError
from drake_mmimit.layout import NOTE_NAMES

__all__ = [
    "MELODIES",
    "MelodyNote",
    "beat_s",
    "beats_to_seconds",
    "check_tempo",
    "check_tempo_changes",
    "fastest_tempo",
    "melody_text",
    "parse_melody",
    "tempo_at",
]

#: A rest's name in a melody.
REST = "R"

#: The shipped melodies, by name (``drake-mmimit piano --melody mary``).
MELODIES = {
    # "Mary Had a Little Lamb", its first phrase (7 notes, the last three one key repeated).
    "mary": "E4 D4 C4 D4 E4 E4 E4",
    # The octave's white keys, up.
    "scale": "C4 D4 E4 F4 G4 A4 B4 C5",
    # "Hot Cross Buns" on black keys only (in F# major): A#4 G#4 F#4, twice, a rest between.
    "black": "A#4 G#4 F#4 R A#4 G#4 F#4",
    # The paper's two notes (section III-A).
    "paper": "F4 G4",
}


#: The longest value one token may have, in seconds and in beats (at the slowest tempo that
#: keeps a piece within :data:`~drake_mmimit.bounds.MAX_PIECE_S`, a token's beats are bounded
#: by the piece's length at the fastest tempo).
MAX_VALUE = {"seconds": MAX_PIECE_S, "beats": MAX_PIECE_S * MAX_TEMPO_BPM / 60.0}


@dataclass(frozen=True)
class MelodyNote:
    """One token of a melody: ``key`` (a note name, or ``None`` for a rest) and its
    ``value``: how long it is held, in seconds (the paper's slow task) or in beats (at a
    tempo); ``None``: the default (the demonstration's ``hold_s``, or one beat)."""

    key: str | None
    value: float | None = None

    @property
    def is_rest(self) -> bool:
        return self.key is None

    def text(self) -> str:
        name = REST if self.key is None else self.key
        return name if self.value is None else f"{name}:{self.value:g}"


def beat_s(tempo_bpm: float) -> float:
    """One beat's length (s) at ``tempo_bpm`` beats a minute."""
    return 60.0 / tempo_bpm


def check_tempo(where: str, tempo_bpm: float) -> None:
    """Refuses a tempo that is not a number of beats a minute in (0, MAX_TEMPO_BPM]."""
    if not (isinstance(tempo_bpm, int | float) and math.isfinite(tempo_bpm) and 0 < tempo_bpm <= MAX_TEMPO_BPM):
        raise ConfigError(f"{where}: expected beats a minute in (0, {MAX_TEMPO_BPM:g}], got {tempo_bpm!r}")


def check_tempo_changes(where: str, tempo_changes) -> None:
    """Refuses a tempo map that is not a list of [beat, bpm] pairs, the beats (counted from the
    piece's first note) after 0 and increasing, each tempo one :func:`check_tempo` takes."""
    if len(tempo_changes) > MAX_NOTES:
        raise ConfigError(f"{where}: expected at most {MAX_NOTES} tempo changes, got {len(tempo_changes)}")
    last = 0.0
    for k, pair in enumerate(tempo_changes):
        expected = f"a [beat, bpm] pair, its beat after {last:g} (beats from the first note)"
        if not (isinstance(pair, list | tuple) and len(pair) == 2 and all(isinstance(v, int | float) for v in pair)):
            raise ConfigError(f"{where}[{k}]: expected {expected}, got {pair!r}")
        beat, bpm = pair
        if not (math.isfinite(beat) and beat > last):
            raise ConfigError(f"{where}[{k}]: expected {expected}, got {list(pair)!r}")
        check_tempo(f"{where}[{k}]", bpm)
        last = beat


def _allowed(unit: str) -> str:
    return f"one of {' '.join(NOTE_NAMES)}, or {REST} for a rest, each with an optional ':{unit}'"


def parse_token(token: str, where: str = "melody", unit: str = "seconds") -> MelodyNote:
    """One token (see the module doc; ``unit``: "seconds" or "beats", what its value
    counts); a bad one is a one-line ConfigError naming it."""
    name, sep, written = token.partition(":")
    value = None
    if sep:
        expected = f"expected {unit} > 0 and at most {MAX_VALUE[unit]:g}"
        try:
            value = float(written)
        except ValueError:
            raise ConfigError(f"{where}: {token!r} has the duration {written!r}: {expected}") from None
        if not (math.isfinite(value) and 0 < value <= MAX_VALUE[unit]):
            raise ConfigError(f"{where}: {token!r} has the duration {written!r}: {expected}")
    if name.upper() == REST:
        return MelodyNote(None, value)
    if name in NOTE_NAMES:
        return MelodyNote(name, value)
    canonical = name[:1].upper() + name[1:]
    if canonical in NOTE_NAMES:
        return MelodyNote(canonical, value)
    spelled = re.fullmatch(r"([A-G])([#b]?)(-?\d+)", canonical)
    if spelled and spelled.group(2) == "b":
        raise ConfigError(
            f"{where}: {token!r}: write black keys with '#' (e.g. D#4 for Eb4): expected {_allowed(unit)}"
        )
    if spelled:
        raise ConfigError(f"{where}: note {token!r} is outside the keyboard's octave: expected {_allowed(unit)}")
    raise ConfigError(f"{where}: {token!r} is not a note name: expected {_allowed(unit)}")


def parse_melody(text: str | list[str], where: str = "melody", unit: str = "seconds") -> list[MelodyNote]:
    """The notes and rests of ``text`` (a string of tokens, a list of tokens, or the name of
    a shipped melody), their values in ``unit`` ("seconds", or "beats" at a tempo); refuses
    an empty melody, one of rests only, one of more than MAX_NOTES tokens (counted before
    it is split) and any bad token."""
    if isinstance(text, str):
        text = MELODIES.get(text.strip(), text)
        # Measured before splitting: a melody of 10^7 notes is refused without a list of them
        # (no token is longer than 16 characters: "C#4:0.0625 " is 11).
        if len(text) > 16 * MAX_NOTES:
            raise ConfigError(
                f"{where}: expected at most {MAX_NOTES} notes and rests, got {len(text)} characters of them"
            )
        tokens = text.split()
        if len(tokens) > MAX_NOTES:
            raise ConfigError(f"{where}: expected at most {MAX_NOTES} notes and rests, got {len(tokens)}")
    else:
        if len(text) > MAX_NOTES:
            raise ConfigError(f"{where}: expected at most {MAX_NOTES} notes and rests, got {len(text)}")
        tokens = [str(t) for t in text]
    if not tokens:
        raise ConfigError(
            f"{where}: the melody is empty: expected notes ({_allowed(unit)}) or a shipped name {sorted(MELODIES)}"
        )
    notes = [parse_token(t, where, unit) for t in tokens]
    if all(n.is_rest for n in notes):
        raise ConfigError(f"{where}: the melody has only rests: expected at least one note")
    return notes


def melody_text(notes: list[MelodyNote]) -> str:
    return " ".join(n.text() for n in notes)


# ------------------------------------------------------------------------- at a tempo
@dataclass(frozen=True)
class TimedNote:
    """A note (or rest) of a piece at a tempo: ``beat_s``, when it starts (the key reached
    the bottom of the teacher's press, s), and ``value_s``, how long it lasts until the next
    note's start (s)."""

    key: str | None
    beat_s: float
    value_s: float


def articulation_s(notes: list[MelodyNote], tempo_bpm: float, press_beats: float, move_beats: float):
    """How long the teacher's press (and lift) and its move between keys take at a tempo
    (s): ``press_beats`` and ``move_beats`` of a beat, or of the piece's shortest note when
    that is shorter than a beat (a pianist's finger is quicker in quavers)."""
    shortest = min(1.0 if n.value is None else n.value for n in notes if not n.is_rest)
    unit = beat_s(tempo_bpm) * min(1.0, shortest)
    return press_beats * unit, move_beats * unit


def fastest_tempo(tempo_bpm: float, tempo_changes=()) -> float:
    """The fastest tempo of a piece that starts at ``tempo_bpm`` and changes as
    ``tempo_changes`` says ((beat, bpm) pairs): what a setting that must serve the whole
    piece takes (the press time, the beat tolerance)."""
    return max([float(tempo_bpm), *(float(bpm) for _, bpm in tempo_changes)])


def tempo_at(beat: float, tempo_bpm: float, tempo_changes=()) -> float:
    """The tempo (beats a minute) at ``beat`` (counted from the piece's first note) of a piece
    that starts at ``tempo_bpm`` and from each ``(beat, bpm)`` of ``tempo_changes`` on goes at
    that ``bpm``."""
    tempo = float(tempo_bpm)
    for at, bpm in tempo_changes:
        if at <= beat + 1e-9:
            tempo = float(bpm)
    return tempo


def beats_to_seconds(start: float, end: float, tempo_bpm: float, tempo_changes=()) -> float:
    """How long (s) the beats from ``start`` to ``end`` last under the tempo map (``tempo_bpm``
    from beat 0, then each ``(beat, bpm)`` of ``tempo_changes`` on)."""
    edges = [(0.0, float(tempo_bpm)), *((float(b), float(bpm)) for b, bpm in tempo_changes)]
    seconds = 0.0
    for k, (at, bpm) in enumerate(edges):
        until = edges[k + 1][0] if k + 1 < len(edges) else math.inf
        lo, hi = max(start, at if k else -math.inf), min(end, until)
        if hi > lo:
            seconds += (hi - lo) * beat_s(bpm)
    return seconds


def timed_notes(notes: list[MelodyNote], tempo_bpm: float, first_beat_s: float, tempo_changes=()) -> list[TimedNote]:
    """Each note's start and length (s) at ``tempo_bpm``, the first starting at
    ``first_beat_s``; a value of ``None`` is one beat. With ``tempo_changes`` ((beat, bpm)
    pairs, beats counted from the first note's onset) each note lasts its beats under the
    tempo map: a piece that speeds up plays each part at its own tempo."""
    out, t, beat = [], first_beat_s, 0.0
    for note in notes:
        beats = 1.0 if note.value is None else note.value
        if tempo_changes:
            value = beats_to_seconds(beat, beat + beats, tempo_bpm, tempo_changes)
        else:  # one tempo: the same arithmetic as ever, so a single-tempo piece is timed bit for bit as before
            value = beat_s(tempo_bpm) * beats
        out.append(TimedNote(note.key, t, value))
        t += value
        beat += beats
    return out
