"""Music in and out, pure: a MIDI file as the teacher's piece, a performance as
MIDI and as sound. No pydrake.

- :func:`read_midi_piece`: a line of a MIDI file (one track, read with pretty_midi after mido
  moved every tempo event to track 0) as melody tokens in beats (:mod:`drake_mmimit.melody`)
  and the file's tempo map, transposed by whole octaves when asked: the track's one note at a
  time, or its melody (the highest note at each onset) or bass (:data:`LINES`). Chords, notes
  outside the keyboard's octave, an empty, oversized or corrupt file: one-line
  :class:`~drake_mmimit.errors.InputFileError`
  naming what and where.
- :func:`midi_bytes`: notes (:class:`~drake_mmimit.score.NoteSpan`, the keyboard's events)
  as a standard MIDI file, one track, the piano's program, at the tempo map they were played at.
- :func:`wav_bytes`: notes as sound a user can play: each a decaying piano-like tone (a few
  harmonics, each dying away faster than the one below, released when its key comes up),
  one 16-bit channel per performance (teacher left, robot right).
"""

from __future__ import annotations

import bisect
import heapq
import io
import itertools
import math
import warnings
import wave
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mido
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


#: The readings of a track (``--line``): "strict", one note at a time or refused (a chord
#: names the one that would play it); "top", the highest note sounding at each onset (the
#: "skyline" that music-information retrieval uses for a melody: Uitdenbogerd and Zobel,
#: 1999); "bottom", the lowest (a bass line).
LINES = ("strict", "top", "bottom")
#: An earlier note still sounding this long (beats) after an onset is held over it (a melody
#: note over its accompaniment's later notes); a shorter overlap is a legato join into the
#: next note, as a pianist's line has.
HELD_BEATS = REST_BEATS
#: The meta events pretty_midi reads from track 0 only (and warns about elsewhere): a
#: sequencer may write them on the note track, so they are moved to track 0 before reading.
CONDUCTOR_EVENTS = ("set_tempo", "time_signature", "key_signature")


@dataclass(frozen=True)
class MidiPiece:
    """A MIDI file's line as the teacher's piece: ``tokens`` (melody tokens, values in beats),
    ``tempo_bpm`` (the tempo at its first note) and ``tempo_changes`` (the tempo map after it:
    [beat, bpm] pairs, beats from the first note, as ``demonstration.tempo_changes`` takes),
    the ``track`` read, where it came from, the reading (``line``, :data:`LINES`) and how many
    of the track's notes it left out (``dropped``)."""

    tokens: list[str]
    tempo_bpm: float
    track: int
    source: str
    tempo_changes: list[list[float]] = field(default_factory=list)
    line: str = "strict"
    dropped: int = 0

    def describe(self) -> str:
        notes = sum(not t.startswith("R") for t in self.tokens)
        tempi = f"{self.tempo_bpm:g} beats a minute"
        if len(self.tempo_changes) > 3:
            everything = [self.tempo_bpm, *(bpm for _, bpm in self.tempo_changes)]
            tempi = f"{min(everything):g} to {max(everything):g} beats a minute ({len(self.tempo_changes)} changes)"
        elif self.tempo_changes:
            tempi += "".join(f", {bpm:g} from beat {beat:g}" for beat, bpm in self.tempo_changes)
        reading = f" (--line {self.line})" if self.line != "strict" else ""
        what = "accompaniment notes under the melody" if self.line == "top" else "notes above the bass line"
        dropped = f"; {self.dropped} {what} dropped" if self.dropped else ""
        return f"{self.source} track {self.track}{reading}: {notes} notes at {tempi}{dropped}"


def _conductor_on_track_0(midi: mido.MidiFile) -> mido.MidiFile:
    """``midi`` with every tempo, time and key signature event moved to track 0, where the
    standard (and pretty_midi) reads them: a file whose tempo is on its note track then plays
    at that tempo, and pretty_midi has nothing to warn about."""
    moved = []
    for track in midi.tracks[1:]:
        tick, pending, kept = 0, 0, mido.MidiTrack()
        for msg in track:
            tick += msg.time
            if msg.is_meta and msg.type in CONDUCTOR_EVENTS:
                moved.append(msg.copy(time=tick))
                pending += msg.time
            else:
                kept.append(msg.copy(time=msg.time + pending))
                pending = 0
        track[:] = kept
    if moved:
        conductor, last = mido.MidiTrack(), 0
        for msg in sorted(moved, key=lambda m: m.time):
            conductor.append(msg.copy(time=msg.time - last))
            last = msg.time
        midi.tracks[0] = mido.merge_tracks([midi.tracks[0], conductor])
    return midi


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
        # What the libraries warn of is handled here (the conductor events moved to track 0) or
        # does not change the piece; the user reads our one line, not theirs.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return pretty_midi.PrettyMIDI(mido_object=_conductor_on_track_0(mido.MidiFile(str(path))))
    except Exception as e:  # mido and pretty_midi raise many kinds for a damaged file
        reason = str(e).splitlines()[0][:120] if str(e) else type(e).__name__
        raise InputFileError(f"{where}: not a readable standard MIDI file ({reason})") from None


def _skyline(starts: list[float], ends: list[float], pitches: list[int], top: bool) -> list[int]:
    """The indices of the notes of one line (``starts`` ordered): at each onset (notes within
    :data:`CHORD_BEATS` of it), the highest note starting there (``top``; else the lowest),
    unless an earlier note higher (lower) still sounds :data:`HELD_BEATS` past it."""
    sign = -1 if top else 1  # the heap's first is the highest (top) or the lowest note
    held: list[tuple[int, float]] = []
    line, i = [], 0
    while i < len(starts):
        onset, group = starts[i], []
        while i < len(starts) and starts[i] - onset < CHORD_BEATS:
            group.append(i)
            i += 1
        # Ordered by pitch: a note that has stopped sounding leaves once it would be the one compared.
        while held and held[0][1] <= onset + HELD_BEATS:
            heapq.heappop(held)
        best = min(group, key=lambda k: sign * pitches[k])
        if not held or sign * pitches[best] <= held[0][0]:
            line.append(best)
        for k in group:
            heapq.heappush(held, (sign * pitches[k], ends[k]))
    return line


def _refuse_chords(where: str, track: int, notes, starts: list[float], pitches: list[int]) -> None:
    """A one-line refusal of the first chord (notes struck within :data:`CHORD_BEATS`)."""
    for i in range(len(notes) - 1):
        if starts[i + 1] - starts[i] < CHORD_BEATS:
            struck = [
                pretty_midi.note_number_to_name(p)
                for p, s in zip(pitches, starts, strict=True)
                if 0 <= s - starts[i] < CHORD_BEATS
            ]
            raise InputFileError(
                f"{where}: track {track} has a chord at {notes[i].start:.2f} s ({struck[0]} with "
                f"{' and '.join(struck[1:])}): expected one note at a time (a monophonic line), or --line top to play "
                "its highest notes (a melody over its accompaniment)"
            )


def _melody_tokens(starts: list[float], ends: list[float], names: list[str]) -> list[str]:
    """The line as melody tokens (:mod:`drake_mmimit.melody`): each note lasts until the next
    one's onset, or, when a gap of :data:`REST_BEATS` or more follows it, its own length and then
    a rest for the gap."""
    tokens: list[str] = []
    for i, (s, e, name) in enumerate(zip(starts, ends, names, strict=True)):
        if i + 1 < len(names):
            following = starts[i + 1]
            gap = following - min(e, following)
            if gap >= REST_BEATS:
                tokens += [f"{name}:{e - s:g}", f"R:{gap:g}"]
            else:
                tokens.append(f"{name}:{following - s:g}")
        else:
            tokens.append(f"{name}:{e - s:g}")
    return tokens


def read_midi_piece(
    path: str | Path, track: int | None = None, transpose_octaves: int = 0, line: str = "strict"
) -> MidiPiece:
    """The line of ``track`` (an index among the file's tracks that hold notes; ``None``: the
    only one), read as ``line`` says (:data:`LINES`), as the teacher's piece, each note
    ``transpose_octaves`` octaves up (down when negative), timed by the file's tempo map (every
    tempo event, on any track). A note's value runs from its onset to the next note's (a gap of
    :data:`REST_BEATS` or more is a rest); the silence before the first note is dropped."""
    path = Path(path)
    where = f"--midi {path}"
    if line not in LINES:
        raise InputFileError(f"--line {line}: expected one of {', '.join(LINES)}")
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
    if line == "strict" and len(notes) > MAX_NOTES:
        raise InputFileError(f"{where}: track {track} holds {len(notes)} notes: expected at most {MAX_NOTES}")
    resolution = float(midi.resolution)

    def beats(seconds: float) -> float:
        return round(midi.time_to_tick(seconds) / resolution * GRID) / GRID

    starts = [beats(n.start) for n in notes]
    ends = [max(beats(n.end), s + 1.0 / GRID) for n, s in zip(notes, starts, strict=True)]
    everything = len(notes)
    if line != "strict":
        kept = _skyline(starts, ends, [n.pitch for n in notes], top=line == "top")
        if len(kept) > MAX_NOTES:
            raise InputFileError(
                f"{where}: track {track}'s --line {line} holds {len(kept)} notes: expected at most {MAX_NOTES}"
            )
        notes, starts, ends = [notes[k] for k in kept], [starts[k] for k in kept], [ends[k] for k in kept]
    low, high = C4_MIDI, C4_MIDI + len(NOTE_NAMES) - 1
    shift = 12 * int(transpose_octaves)
    pitches = [n.pitch + shift for n in notes]
    # A chord first: a piano part's accompaniment is often outside the octave, and the reading
    # that plays its melody is then what the user needs to hear of, not a transposition.
    _refuse_chords(where, track, notes, starts, pitches)
    for n, p in zip(notes, pitches, strict=True):
        if not low <= p <= high:
            lo, hi = min(pitches) - shift, max(pitches) - shift
            fits = [k for k in range(-10, 11) if low <= lo + 12 * k and hi + 12 * k <= high]
            hint = f": try --transpose-octaves {fits[0]}" if fits else " (its line spans more than the octave)"
            raise InputFileError(
                f"{where}: track {track}'s note {pretty_midi.note_number_to_name(p)} at {n.start:.2f} s is outside "
                f"the keyboard's octave C4-C5 after transposing by {transpose_octaves} octaves{hint}"
            )
    tokens = _melody_tokens(starts, ends, [NOTE_NAMES[p - low] for p in pitches])
    tempo, changes = _tempo_map(midi, beats, starts[0], ends[-1])
    return MidiPiece(tokens, tempo, track, str(path), changes, line, everything - len(notes))


def _tempo_map(midi: pretty_midi.PrettyMIDI, beats, first: float, last: float) -> tuple[float, list[list[float]]]:
    """The tempo at the line's first note (beat ``first`` of the file) and its changes after it
    and before ``last`` as [beat from the first note, bpm] pairs (a change to the tempo already
    playing is none); 120, MIDI's default, for a file that sets none."""
    times, tempi = midi.get_tempo_changes()
    tempo, changes = 120.0, []
    for t, bpm in zip(times, tempi, strict=True):
        at = beats(float(t)) - first
        current = changes[-1][1] if changes else tempo
        if at <= 0:
            tempo = round(float(bpm), 6)  # as the file's one tempo always was
        elif at < last - first and round(float(bpm), 4) != current:
            # 4 decimals undo the file's whole microseconds a beat (90 a minute is stored as 666667 us: 89.99996)
            changes.append([at, round(float(bpm), 4)])
    return tempo, changes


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


def midi_bytes(
    spans: Sequence[NoteSpan],
    t_end: float,
    tempo_bpm: float = 120.0,
    name: str = "piano",
    tempo_changes: Sequence[tuple[float, float]] = (),
) -> bytes:
    """A standard MIDI file of ``spans`` (key, on, off in s; a note never released ends at
    ``t_end``), one piano track named ``name`` after a conductor track with the tempo map: at
    ``tempo_bpm`` from 0 s, and from each (s, bpm) of ``tempo_changes`` on at that bpm (the
    tempo map the piece was played at, so that a sequencer shows its bars; the notes' times in
    seconds are kept whatever it is). Written with mido, ticks of 1 ms or less."""
    ticks_per_beat = 960
    edges = [(0.0, float(tempo_bpm)), *((float(t), float(bpm)) for t, bpm in tempo_changes if t > 0)]
    first_tick = [0]
    for (t0, bpm), (t1, _) in itertools.pairwise(edges):
        first_tick.append(first_tick[-1] + mido.second2tick(t1 - t0, ticks_per_beat, mido.bpm2tempo(bpm)))

    def tick(t: float) -> int:
        k = max(bisect.bisect_right([e[0] for e in edges], t) - 1, 0)
        return first_tick[k] + mido.second2tick(t - edges[k][0], ticks_per_beat, mido.bpm2tempo(edges[k][1]))

    conductor = [
        (first_tick[k], 0, mido.MetaMessage("set_tempo", tempo=mido.bpm2tempo(bpm))) for k, (_, bpm) in enumerate(edges)
    ]
    events = [(0, 0, mido.MetaMessage("track_name", name=name)), (0, 0, mido.Message("program_change", program=0))]
    for s in _finite(spans, t_end):
        pitch = midi_number(s.key)
        # At one tick a note-off goes first: a key struck again at once must not be cut by its old release.
        events.append((tick(s.on), 2, mido.Message("note_on", note=pitch, velocity=80)))
        events.append((tick(max(s.off, s.on + 1e-3)), 1, mido.Message("note_off", note=pitch, velocity=0)))
    midi = mido.MidiFile(type=1, ticks_per_beat=ticks_per_beat)
    for timed in (conductor, events):
        track, last = mido.MidiTrack(), 0
        for at, _, msg in sorted(timed, key=lambda e: (e[0], e[1])):
            track.append(msg.copy(time=at - last))
            last = at
        midi.tracks.append(track)
    buffer = io.BytesIO()
    midi.save(file=buffer)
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
