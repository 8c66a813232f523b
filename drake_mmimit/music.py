"""Music in and out (issue #27), pure: a MIDI file as the teacher's piece, a performance as
MIDI and as sound. No pydrake.

- :func:`read_midi_piece`: a monophonic line of a MIDI file (one track, read with
  pretty_midi) as melody tokens in beats (:mod:`drake_mmimit.melody`) at the file's tempo,
  transposed by whole octaves when asked. Chords, notes outside the keyboard's octave, an
  empty, oversized or corrupt file: one-line :class:`~drake_mmimit.errors.InputFileError`
  naming what and where.
- :func:`midi_bytes`: notes (:class:`~drake_mmimit.score.NoteSpan`, the keyboard's events)
  as a standard MIDI file, one track, the piano's program.
- :func:`wav_bytes`: notes as sound a user can play: each a decaying piano-like tone (a few
  harmonics, each dying away faster than the one below, released when its key comes up),
  one 16-bit channel per performance (teacher left, robot right).
"""

from __future__ import annotations

import io
import math
import wave
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pretty_midi

from drake_mmimit.bounds import MAX_MIDI_BYTES, MAX_NOTES, MAX_PIECE_S
from drake_mmimit.errors import InputFileError
from drake_mmimit.layout import NOTE_NAMES
from drake_mmimit.score import NoteSpan

__all__ = ["MidiPiece", "midi_bytes", "midi_number", "read_midi_piece", "read_midi_notes", "wav_bytes"]

#: The keyboard's lowest key (C4) as a MIDI note number (pretty_midi's and General MIDI's
#: convention: middle C = C4 = 60).
C4_MIDI = 60
#: Notes starting within this of each other (beats) sound together: a chord.
CHORD_BEATS = 1.0 / 32
#: A silence of at least this (beats) between two notes is a rest; a shorter one is the
#: articulation of the note before it (the teacher's own lift covers it).
REST_BEATS = 0.25
#: Note values are rounded to this grid (beats): a MIDI file's ticks in 48ths of a beat
#: (triplets of semiquavers) without the float noise of tick arithmetic.
GRID = 48
#: The sound's sampling rate (Hz).
SAMPLE_RATE = 22050


def midi_number(note: str) -> int:
    """The MIDI note number of a key of the octave (C4 = 60)."""
    return C4_MIDI + NOTE_NAMES.index(note)


@dataclass(frozen=True)
class MidiPiece:
    """A MIDI file's line as the teacher's piece: ``tokens`` (melody tokens, values in beats),
    ``tempo_bpm`` (the file's first tempo), the ``track`` read, where it came from, and how many
    tempo changes it has after the first (not followed)."""

    tokens: list[str]
    tempo_bpm: float
    track: int
    source: str
    tempo_changes: int

    def describe(self) -> str:
        notes = sum(not t.startswith("R") for t in self.tokens)
        later = f" (its {self.tempo_changes} later tempo changes not followed)" if self.tempo_changes else ""
        return f"{self.source} track {self.track}: {notes} notes at {self.tempo_bpm:g} beats a minute{later}"


def _load(path: Path) -> pretty_midi.PrettyMIDI:
    where = f"--midi {path}"
    if not path.is_file():
        raise InputFileError(f"{where}: no such file")
    size = path.stat().st_size
    if size > MAX_MIDI_BYTES:
        raise InputFileError(
            f"{where}: {size} bytes: expected a MIDI file of at most {MAX_MIDI_BYTES} bytes (a piece of at most "
            f"{MAX_NOTES} notes)"
        )
    if size == 0:
        raise InputFileError(f"{where}: the file is empty: expected a standard MIDI file")
    try:
        return pretty_midi.PrettyMIDI(str(path))
    except Exception as e:  # mido and pretty_midi raise many kinds for a damaged file
        reason = str(e).splitlines()[0][:120] if str(e) else type(e).__name__
        raise InputFileError(f"{where}: not a readable standard MIDI file ({reason})") from None


def read_midi_piece(path: str | Path, track: int | None = None, transpose_octaves: int = 0) -> MidiPiece:
    """The monophonic line of ``track`` (an index among the file's tracks that hold notes;
    ``None``: the only one) as the teacher's piece, each note ``transpose_octaves`` octaves
    up (down when negative). A note's value runs from its onset to the next note's (a gap of
    :data:`REST_BEATS` or more is a rest); the silence before the first note is dropped."""
    path = Path(path)
    where = f"--midi {path}"
    midi = _load(path)
    tracks = [k for k, inst in enumerate(midi.instruments) if inst.notes and not inst.is_drum]
    if not tracks:
        raise InputFileError(f"{where}: the file holds no notes (expected a track with a melody)")
    listing = ", ".join(f"{i}: {midi.instruments[k].name or 'unnamed'}" for i, k in enumerate(tracks))
    if track is None:
        if len(tracks) > 1:
            raise InputFileError(f"{where}: {len(tracks)} tracks hold notes ({listing}): choose one with --midi-track")
        track = 0
    if not 0 <= track < len(tracks):
        raise InputFileError(f"{where}: --midi-track {track}: expected one of the tracks with notes ({listing})")
    notes = sorted(midi.instruments[tracks[track]].notes, key=lambda n: (n.start, n.pitch))
    if len(notes) > MAX_NOTES:
        raise InputFileError(f"{where}: track {track} holds {len(notes)} notes: expected at most {MAX_NOTES}")
    resolution = float(midi.resolution)

    def beats(seconds: float) -> float:
        return round(midi.time_to_tick(seconds) / resolution * GRID) / GRID

    starts = [beats(n.start) for n in notes]
    ends = [max(beats(n.end), s + 1.0 / GRID) for n, s in zip(notes, starts, strict=True)]
    low, high = C4_MIDI, C4_MIDI + len(NOTE_NAMES) - 1
    shift = 12 * int(transpose_octaves)
    pitches = [n.pitch + shift for n in notes]
    for n, p in zip(notes, pitches, strict=True):
        if not low <= p <= high:
            lo, hi = min(pitches) - shift, max(pitches) - shift
            fits = [k for k in range(-10, 11) if low <= lo + 12 * k and hi + 12 * k <= high]
            hint = f": try --transpose-octaves {fits[0]}" if fits else " (its line spans more than the octave)"
            raise InputFileError(
                f"{where}: track {track}'s note {pretty_midi.note_number_to_name(p)} at {n.start:.2f} s is outside "
                f"the keyboard's octave C4-C5 after transposing by {transpose_octaves} octaves{hint}"
            )
    tokens: list[str] = []
    for i, (s, e, p) in enumerate(zip(starts, ends, pitches, strict=True)):
        name = NOTE_NAMES[p - low]
        if i + 1 < len(notes):
            following = starts[i + 1]
            if following - s < CHORD_BEATS:
                other = NOTE_NAMES[pitches[i + 1] - low] if low <= pitches[i + 1] <= high else pitches[i + 1]
                raise InputFileError(
                    f"{where}: track {track} has a chord at {notes[i].start:.2f} s ({name} with {other}): expected one "
                    "note at a time (a monophonic line)"
                )
            gap = following - min(e, following)
            if gap >= REST_BEATS:
                tokens += [f"{name}:{e - s:g}", f"R:{gap:g}"]
            else:
                tokens.append(f"{name}:{following - s:g}")
        else:
            tokens.append(f"{name}:{e - s:g}")
    tempo_times, tempi = midi.get_tempo_changes()
    tempo = float(tempi[0]) if len(tempi) else 120.0
    changes = int(np.sum(np.abs(np.diff(tempi)) > 1e-6)) if len(tempi) > 1 else 0
    return MidiPiece(tokens, round(tempo, 6), track, str(path), changes)


def read_midi_notes(data: bytes | str | Path) -> list[NoteSpan]:
    """The notes of a MIDI file (bytes or a path) as spans (key, on, off in s), every track,
    ordered by onset: how a written performance reads back."""
    midi = pretty_midi.PrettyMIDI(io.BytesIO(data) if isinstance(data, bytes) else str(data))
    spans = []
    for inst in midi.instruments:
        for n in inst.notes:
            name = NOTE_NAMES[n.pitch - C4_MIDI] if 0 <= n.pitch - C4_MIDI < len(NOTE_NAMES) else str(n.pitch)
            spans.append(NoteSpan(name, float(n.start), float(n.end)))
    return sorted(spans, key=lambda s: (s.on, s.key))


def _finite(spans: Sequence[NoteSpan], t_end: float) -> list[NoteSpan]:
    """The spans with a note never released ended at ``t_end``, and those starting after it
    (or before 0) left out."""
    return [NoteSpan(s.key, max(s.on, 0.0), min(s.off, t_end)) for s in spans if 0 <= s.on < t_end]


def midi_bytes(spans: Sequence[NoteSpan], t_end: float, tempo_bpm: float = 120.0, name: str = "piano") -> bytes:
    """A standard MIDI file of ``spans`` (key, on, off in s; a note never released ends at
    ``t_end``), one piano track named ``name``, at ``tempo_bpm`` (what a score editor shows;
    the notes' times in seconds are kept whatever it is)."""
    midi = pretty_midi.PrettyMIDI(resolution=960, initial_tempo=float(tempo_bpm))  # ticks of 1 ms or less
    track = pretty_midi.Instrument(program=0, name=name)
    for s in _finite(spans, t_end):
        track.notes.append(
            pretty_midi.Note(velocity=80, pitch=midi_number(s.key), start=s.on, end=max(s.off, s.on + 1e-3))
        )
    midi.instruments.append(track)
    buffer = io.BytesIO()
    midi.write(buffer)
    return buffer.getvalue()


def _tone(frequency: float, length_s: float, held_s: float, rate: int) -> np.ndarray:
    """One piano-like note: six harmonics, each decaying faster than the one below, a 5 ms
    attack, and a 0.1 s release once the key comes up at ``held_s``."""
    t = np.arange(int(length_s * rate)) / rate
    out = np.zeros_like(t)
    for k in range(1, 7):
        if k * frequency >= rate / 2:
            break
        out += (0.6**k) * np.exp(-t * (0.8 + 0.9 * k)) * np.sin(2 * math.pi * k * frequency * t)
    envelope = np.minimum(t / 0.005, 1.0) * np.clip(1.0 - (t - held_s) / 0.1, 0.0, 1.0)
    return out * envelope


def wav_bytes(channels: Sequence[Sequence[NoteSpan]], t_end: float, rate: int = SAMPLE_RATE) -> bytes:
    """A 16-bit WAV of ``t_end`` seconds, one channel per list of notes (the teacher's and the
    robot's: stereo, left and right), every channel at the same gain so that they compare."""
    if not (math.isfinite(t_end) and 0 < t_end <= MAX_PIECE_S + 60):
        raise InputFileError(f"wav: t_end: expected seconds in (0, {MAX_PIECE_S + 60:g}], got {t_end!r}")
    samples = int(round(t_end * rate))
    sound = np.zeros((samples, len(channels)))
    for c, spans in enumerate(channels):
        for s in _finite(spans, t_end):
            start = int(round(s.on * rate))
            held = s.off - s.on
            length = min(held + 0.1, t_end - s.on)
            tone = _tone(440.0 * 2 ** ((midi_number(s.key) - 69) / 12), length, held, rate)
            sound[start : start + len(tone), c] += 0.3 * tone[: samples - start]
    peak = float(np.abs(sound).max()) if sound.size else 0.0
    if peak > 0.9:  # overlapping tails: scale every channel alike, never clip
        sound *= 0.9 / peak
    pcm = np.round(sound * 32767).astype("<i2")
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as f:
        f.setnchannels(len(channels))
        f.setsampwidth(2)
        f.setframerate(rate)
        f.writeframes(pcm.tobytes())
    return buffer.getvalue()
