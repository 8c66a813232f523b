"""MIDI files for the tests, written with pretty_midi (issue #27): a monophonic line, a chord,
a line out of the octave. ``python tests/midi_files.py`` rewrites the ones in tests/data."""

from __future__ import annotations

import io
from pathlib import Path

import pretty_midi

DATA = Path(__file__).resolve().parent / "data"

#: "Mary Had a Little Lamb"'s first phrase as (MIDI note, beats), at 100 beats a minute (the
#: tempo a person plays it at), its last note a minim; tests/data/mary_100bpm.mid.
MARY = [(64, 1), (62, 1), (60, 1), (62, 1), (64, 1), (64, 1), (64, 2)]
#: Three crotchets and a crotchet rest before the last, at 60 beats a minute, after a bar's
#: silence: tests/data/three_notes_60bpm.mid, the short piece the tests play.
THREE = [(64, 1), (62, 1), (None, 1), (60, 1)]


def line_bytes(notes, tempo_bpm: float, *, lead_beats: float = 0.0, legato: float = 0.9, program: int = 0) -> bytes:
    """A one-track MIDI file of ``notes`` ((MIDI number or None for a rest, beats)), each
    sounding ``legato`` of its value, after ``lead_beats`` of silence."""
    midi = pretty_midi.PrettyMIDI(initial_tempo=tempo_bpm)
    track = pretty_midi.Instrument(program=program, name="melody")
    beat = 60.0 / tempo_bpm
    t = lead_beats * beat
    for pitch, beats in notes:
        if pitch is not None:
            track.notes.append(pretty_midi.Note(velocity=80, pitch=pitch, start=t, end=t + legato * beats * beat))
        t += beats * beat
    midi.instruments.append(track)
    out = io.BytesIO()
    midi.write(out)
    return out.getvalue()


def chord_bytes() -> bytes:
    """C4 alone, then E4 and G4 struck together."""
    midi = pretty_midi.PrettyMIDI(initial_tempo=60.0)
    track = pretty_midi.Instrument(program=0)
    track.notes += [
        pretty_midi.Note(velocity=80, pitch=60, start=0.0, end=0.9),
        pretty_midi.Note(velocity=80, pitch=64, start=1.0, end=1.9),
        pretty_midi.Note(velocity=80, pitch=67, start=1.0, end=1.9),
    ]
    midi.instruments.append(track)
    out = io.BytesIO()
    midi.write(out)
    return out.getvalue()


FILES = {
    "mary_100bpm.mid": lambda: line_bytes(MARY, 100.0),
    "three_notes_60bpm.mid": lambda: line_bytes(THREE, 60.0, lead_beats=4.0),
}


if __name__ == "__main__":
    for name, make in FILES.items():
        (DATA / name).write_bytes(make())
        print(f"wrote {DATA / name}")
