"""MIDI files for the tests: written with pretty_midi (issue #27: a monophonic line, a chord,
a line out of the octave) and, event by event, with mido (files as sequencers write them: type
0 and type 1, the tempo on the conductor track or on the note track, tempo changes, running
status, note-offs as note-ons of velocity 0, a melody over its accompaniment in one track).
``python tests/midi_files.py`` rewrites the ones in tests/data."""

from __future__ import annotations

import io
from pathlib import Path

import mido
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


#: A piano part in one track, as (MIDI note, onset beat, beats sounding): a melody of eight
#: crotchets in the octave (its last a minim, held over two beats of the accompaniment), each
#: struck with a bass note and a chord note below the octave (C3 and G3-ish, under the keyboard).
MELODY = [(64, 0), (62, 1), (60, 2), (62, 3), (64, 4), (64, 5), (64, 6)]
PART = [
    *((p, b, 0.9) for p, b in MELODY[:-1]),
    (MELODY[-1][0], MELODY[-1][1], 1.9),
    *((48, b, 0.9) for b in range(8)),  # the bass: C3 on every beat, the last two under the held minim
    *((55, b, 0.45) for b in range(7)),  # G3 on each beat of the melody's first seven
]


def events_bytes(
    notes,
    tempi=((0.0, 120.0),),
    *,
    file_type: int = 1,
    tempo_on: str = "conductor",
    velocity_0_offs: bool = False,
    ticks_per_beat: int = 480,
) -> bytes:
    """A MIDI file written event by event with mido: ``notes`` ((MIDI note, onset beat, beats
    sounding)) on one piano track, ``tempi`` ((beat, bpm)) as set_tempo events on the
    conductor track (``tempo_on`` "conductor": track 0, with the time signature) or on the note
    track ("notes", track 0 then holding the time signature only, as many sequencers write);
    ``file_type`` 0 puts everything on one track. Note-offs are note_off messages, or note_on
    of velocity 0 (``velocity_0_offs``); mido writes running status (a status byte is left out
    when it repeats), so a track of note_on messages only is read through running status."""

    def at(beat: float) -> int:
        return round(beat * ticks_per_beat)

    tempo_events = [(at(b), 0, mido.MetaMessage("set_tempo", tempo=mido.bpm2tempo(bpm))) for b, bpm in tempi]
    conductor = [(0, 0, mido.MetaMessage("time_signature", numerator=4, denominator=4))]
    part = [(0, 0, mido.MetaMessage("track_name", name="piano")), (0, 0, mido.Message("program_change", program=0))]
    (conductor if tempo_on == "conductor" else part).extend(tempo_events)
    for pitch, onset, beats in notes:
        part.append((at(onset), 2, mido.Message("note_on", note=pitch, velocity=80)))
        off = ("note_on", 0) if velocity_0_offs else ("note_off", 64)
        part.append((at(onset + beats), 1, mido.Message(off[0], note=pitch, velocity=off[1])))
    tracks = [conductor + part] if file_type == 0 else [conductor, part]
    midi = mido.MidiFile(type=file_type, ticks_per_beat=ticks_per_beat)
    for events in tracks:
        track, last = mido.MidiTrack(), 0
        for tick, _, msg in sorted(events, key=lambda e: (e[0], e[1])):
            track.append(msg.copy(time=tick - last))
            last = tick
        midi.tracks.append(track)
    out = io.BytesIO()
    midi.save(file=out)
    return out.getvalue()


FILES = {
    "mary_100bpm.mid": lambda: line_bytes(MARY, 100.0),
    "three_notes_60bpm.mid": lambda: line_bytes(THREE, 60.0, lead_beats=4.0),
    # A piano part as a sequencer writes it: its tempo on the note track, 60 then 90 from beat 4.
    "piano_part_60_90bpm.mid": lambda: events_bytes(PART, ((0.0, 60.0), (4.0, 90.0)), tempo_on="notes"),
}


if __name__ == "__main__":
    for name, make in FILES.items():
        (DATA / name).write_bytes(make())
        print(f"wrote {DATA / name}")
