"""A melody for the teacher to play (#17), pure: its notes, their holds and its rests.

The paper's demonstration "can include any number of keys, at different positions on the
keyboard contained in the robot's visual field" (section III). A melody is written as text,
one token per note or rest, separated by spaces:

- ``E4``: a key of the octave (``C4`` ... ``C5``, black keys with ``#``: ``F#4``), held for
  the demonstration's ``hold_s`` (default 3 s);
- ``E4:1.5``: the same key held for 1.5 s;
- ``R`` or ``R:2``: a rest, the hand lifted above the keys, for ``hold_s`` or 2 s.

A repeated note is pressed twice: the finger lifts between the two presses (the key
releases). :data:`MELODIES` holds the shipped ones, by name.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from drake_mmimit.errors import ConfigError
from drake_mmimit.layout import NOTE_NAMES

__all__ = ["MELODIES", "MelodyNote", "melody_text", "parse_melody"]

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


@dataclass(frozen=True)
class MelodyNote:
    """One token of a melody: ``key`` (a note name, or ``None`` for a rest) held for
    ``hold_s`` (``None``: the demonstration's ``hold_s``)."""

    key: str | None
    hold_s: float | None = None

    @property
    def is_rest(self) -> bool:
        return self.key is None

    def text(self) -> str:
        name = REST if self.key is None else self.key
        return name if self.hold_s is None else f"{name}:{self.hold_s:g}"


def _allowed() -> str:
    return f"one of {' '.join(NOTE_NAMES)}, or {REST} for a rest, each with an optional ':seconds'"


def parse_token(token: str, where: str = "melody") -> MelodyNote:
    """One token (see the module doc); a bad one is a one-line ConfigError naming it."""
    name, sep, hold = token.partition(":")
    seconds = None
    if sep:
        try:
            seconds = float(hold)
        except ValueError:
            raise ConfigError(f"{where}: {token!r} has the duration {hold!r}: expected seconds > 0") from None
        if not (math.isfinite(seconds) and seconds > 0):
            raise ConfigError(f"{where}: {token!r} has the duration {hold!r}: expected seconds > 0")
    if name.upper() == REST:
        return MelodyNote(None, seconds)
    if name in NOTE_NAMES:
        return MelodyNote(name, seconds)
    canonical = name[:1].upper() + name[1:]
    if canonical in NOTE_NAMES:
        return MelodyNote(canonical, seconds)
    written = re.fullmatch(r"([A-G])([#b]?)(-?\d+)", canonical)
    if written and written.group(2) == "b":
        raise ConfigError(f"{where}: {token!r}: write black keys with '#' (e.g. D#4 for Eb4): expected {_allowed()}")
    if written:
        raise ConfigError(f"{where}: note {token!r} is outside the keyboard's octave: expected {_allowed()}")
    raise ConfigError(f"{where}: {token!r} is not a note name: expected {_allowed()}")


def parse_melody(text: str | list[str], where: str = "melody") -> list[MelodyNote]:
    """The notes and rests of ``text`` (a string of tokens, a list of tokens, or the name of
    a shipped melody); refuses an empty melody, one of rests only, and any bad token."""
    if isinstance(text, str):
        text = MELODIES.get(text.strip(), text)
        tokens = text.split()
    else:
        tokens = [str(t) for t in text]
    if not tokens:
        raise ConfigError(
            f"{where}: the melody is empty: expected notes ({_allowed()}) or a shipped name {sorted(MELODIES)}"
        )
    notes = [parse_token(t, where) for t in tokens]
    if all(n.is_rest for n in notes):
        raise ConfigError(f"{where}: the melody has only rests: expected at least one note")
    return notes


def melody_text(notes: list[MelodyNote]) -> str:
    return " ".join(n.text() for n in notes)
