"""The teacher's scripted playing: its pad's path over the keys, its timing at a tempo, its speeds.

Pure numpy (no pydrake), below the scenario: :class:`~drake_mmimit.scenario.DemonstrationConfig`
validates a piece with these functions (how long the path takes, how fast the finger must
move, the rate a piece is played at), and the simulated demonstration
(:func:`drake_mmimit.pipelines.demonstrate.demonstrate`) slides the teacher's hand along
:func:`teacher_pad_path`. Each function takes a script of the teacher's playing, the piece and
the few durations and distances of how the hand plays it: a :class:`TeacherPiece` (what a
demonstration records of it), or the scenario's ``DemonstrationConfig``, which has every field of
one (the functions read only those).
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from drake_mmimit import icub_constants as K
from drake_mmimit.errors import ConfigError
from drake_mmimit.layout import key_top_point
from drake_mmimit.melody import MelodyNote, TimedNote, articulation_s, fastest_tempo, parse_melody, timed_notes


@dataclass
class TeacherPiece:
    """What the teacher played, as a demonstration records it, and what the functions here read
    of a script of its playing: the piece (``keys``, their values in beats at ``tempo_bpm`` under
    ``tempo_changes``, (beat, bpm) pairs; in seconds for the paper's slow task, ``tempo_bpm`` 0),
    how the hand played it (the durations, heights and beats of its legs, and how much a varying
    teacher varied) and how it was recorded (``points``, 0: as many as the path needed, from
    ``record_start_s``; the rate from the piece when ``rate_from_piece``). The fields are those
    of :class:`~drake_mmimit.scenario.DemonstrationConfig` of the same names, documented there:
    :meth:`of` reads them off one, :meth:`onto` writes them back."""

    keys: list[str]
    tempo_bpm: float
    tempo_changes: list[list[float]]
    lead_in_s: float
    move_s: float
    press_s: float
    hold_s: float
    clearance_m: float
    press_depth_m: float
    tempo_press_beats: float
    tempo_move_beats: float
    tempo_clearance_m: float
    tempo_press_depth_m: float
    vary: bool
    timing_jitter: float
    target_jitter_m: float
    points: int
    record_start_s: float
    rate_from_piece: bool

    def __post_init__(self):
        """Each field as its type (a field that is not: one line naming it), so that a piece
        read from a file, or given numpy scalars, saves and compares as plain values."""
        if isinstance(self.keys, str) or not isinstance(self.keys, (list, tuple)):
            raise ConfigError(f"teacher.keys: expected a list of notes, got {self.keys!r}")
        self.keys = [str(k) for k in self.keys]
        try:
            self.tempo_changes = [[float(b), float(bpm)] for b, bpm in self.tempo_changes]
        except (TypeError, ValueError):
            raise ConfigError(
                f"teacher.tempo_changes: expected [beat, bpm] pairs, got {self.tempo_changes!r}"
            ) from None
        for f in dataclasses.fields(self):
            if f.name in ("keys", "tempo_changes"):
                continue
            kind = {"bool": bool, "int": int}.get(str(f.type), float)
            value = getattr(self, f.name)
            if kind is bool and not isinstance(value, (bool, np.bool_)):
                raise ConfigError(f"teacher.{f.name}: expected true or false, got {value!r}")
            try:
                number = kind(value)
            except (TypeError, ValueError):
                raise ConfigError(f"teacher.{f.name}: expected a {kind.__name__}, got {value!r}") from None
            if kind is int and number != value:
                raise ConfigError(f"teacher.{f.name}: expected a whole number, got {value!r}")
            setattr(self, f.name, number)

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]

    @classmethod
    def of(cls, script: Any, **changes) -> TeacherPiece:
        """The piece of ``script`` (a DemonstrationConfig, or anything with these fields), a copy;
        ``changes`` replace fields."""
        return cls(**{name: copy.deepcopy(getattr(script, name)) for name in cls.names()} | changes)

    def onto(self, script: Any) -> None:
        """Writes the piece into ``script`` (a DemonstrationConfig), field by field."""
        for name in self.names():
            setattr(script, name, copy.deepcopy(getattr(self, name)))

    def to_dict(self) -> dict:
        return {name: getattr(self, name) for name in self.names()}

    def melody(self) -> list[MelodyNote]:
        return parse_melody(self.keys, "teacher.keys", "beats" if self.tempo_bpm > 0 else "seconds")

    @property
    def fastest_tempo_bpm(self) -> float:
        return fastest_tempo(self.tempo_bpm, self.tempo_changes)


#: The fastest the teacher's playing pad may move (m/s): a pianist's hand in a quick leap
#: (our bound; a piece at a tempo that needs more is refused by ``DemonstrationConfig.validate``).
TEACHER_MAX_SPEED_M_S = 2.0


def teacher_pad_path(
    script: TeacherPiece, pad_home: np.ndarray, X_WKeyboard: np.ndarray, rng: np.random.Generator | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The teacher's playing pad along its scripted path: (times (K,), positions (K, 3)),
    to be joined by straight lines (``script``: the piece and how the hand plays it, a
    :class:`~drake_mmimit.scenario.DemonstrationConfig`).

    The paper's slow task (``script.tempo_bpm`` 0): from the robot hand's resting pad
    position, wait, move to ``clearance_m`` above the black keys' tops over the first key,
    press down to ``press_depth_m`` below the key's top, hold, lift, move across to the next
    key at the same clearance (clear of every key between: the path runs above the black
    keys' tops), press, hold, lift, and so on for each note of ``script.melody()``; a rest
    waits where the hand is, lifted. At a tempo: :func:`_path_at_tempo`. With ``rng`` (a
    varying teacher, ``script.vary``) each key's point is off by up to ``target_jitter_m``
    along and across the keys and each leg's duration by up to ``timing_jitter`` of it.
    """
    if script.tempo_bpm > 0:
        return _path_at_tempo(script, pad_home, X_WKeyboard, rng)
    white_top = (np.asarray(X_WKeyboard) @ np.array([0.0, 0.0, 0.0, 1.0]))[2]
    lift = white_top + K.BLACK_KEY_RISE + script.clearance_m  # clear of the black keys' tops
    legs = [(script.lead_in_s, pad_home)]
    here = np.asarray(pad_home, float)
    for note in script.melody():
        hold = script.hold_s if note.value is None else note.value
        if note.is_rest:  # the hand stays where it is, lifted
            legs.append((hold, here))
            continue
        top = _jittered(key_top_point(note.key, X_WKeyboard), script, rng)
        above = np.array([top[0], top[1], lift])
        down = top - [0.0, 0.0, script.press_depth_m]
        legs += [(script.move_s, above), (script.press_s, down), (hold, down), (script.press_s, above)]
        here = above
    times, points = [0.0], [np.asarray(pad_home, float)]
    for duration, point in legs:
        if rng is not None and duration > 0:
            duration *= rng.uniform(1 - script.timing_jitter, 1 + script.timing_jitter)
        times.append(times[-1] + duration)
        points.append(np.asarray(point, float))
    return np.array(times), np.array(points)


def _jittered(top: np.ndarray, script: TeacherPiece, rng: np.random.Generator | None) -> np.ndarray:
    if rng is None:
        return top
    return top + np.r_[rng.uniform(-script.target_jitter_m, script.target_jitter_m, 2), 0.0]


@dataclass(frozen=True)
class TempoSchedule:
    """The teacher's timing at a tempo (s): the wait, the approach from rest to above the
    first key, the press (and lift) and the move between keys, and each note's start and
    length (:class:`~drake_mmimit.melody.TimedNote`)."""

    lead_in_s: float
    approach_s: float
    press_s: float
    move_s: float
    notes: list[TimedNote]
    #: When the tempo changes (s on the path's clock) and to what (beats a minute): the
    #: piece's tempo map as it was played, for the MIDI files written of it.
    tempo_changes_s: tuple[tuple[float, float], ...] = ()

    @property
    def end_s(self) -> float:
        """When the path ends: the last note's lift (or the piece's last rest)."""
        last = self.notes[-1]
        return last.beat_s + last.value_s - self.press_s - self.move_s


def tempo_schedule(script: TeacherPiece, rng: np.random.Generator | None = None) -> TempoSchedule:
    """The teacher's timing at ``script.tempo_bpm``, and under its tempo map
    (``script.tempo_changes``: (beat, bpm) pairs) when it has one.

    The hand waits ``lead_in_s``, comes over the first key in ``move_s`` (the slow approach,
    from rest) and presses it in the press time: the first beat. Each note is then pressed on
    its beat and held for its value less the lift, the move to the next key and that key's
    press (``tempo_press_beats`` and ``tempo_move_beats`` of a beat each, of the shortest note
    when it is shorter: :func:`~drake_mmimit.melody.articulation_s`; under a tempo map, of a
    beat at its fastest tempo, as one finger's stroke must serve the whole piece). Each note
    lasts its beats under the tempo map. With ``rng`` the wait, the approach and each note's
    length vary by up to ``timing_jitter`` of it."""
    notes = script.melody()
    changes = [tuple(c) for c in script.tempo_changes]
    fastest = fastest_tempo(script.tempo_bpm, changes)
    press_s, move_s = articulation_s(notes, fastest, script.tempo_press_beats, script.tempo_move_beats)

    def varied(seconds: float) -> float:
        return seconds if rng is None else seconds * rng.uniform(1 - script.timing_jitter, 1 + script.timing_jitter)

    lead_in, approach = varied(script.lead_in_s), varied(script.move_s)
    timed, t = [], lead_in + approach + press_s
    for n in timed_notes(notes, script.tempo_bpm, 0.0, changes):
        value = varied(n.value_s)
        timed.append(TimedNote(n.key, t, value))
        t += value
    return TempoSchedule(lead_in, approach, press_s, move_s, timed, _change_times(notes, timed, changes))


def _change_times(notes: list, timed: list[TimedNote], changes: list[tuple[float, float]]) -> tuple:
    """When each tempo change of ``changes`` ((beat, bpm)) comes in the teacher's playing of
    ``timed`` (s): within the note it falls in, in proportion to that note's beats."""
    out, beat = [], 0.0
    spans = []
    for note, played in zip(notes, timed, strict=True):
        beats = 1.0 if note.value is None else note.value
        spans.append((beat, beats, played))
        beat += beats
    for at, bpm in changes:
        start, beats, played = next(((b, n, p) for b, n, p in spans if at < b + n - 1e-9), spans[-1])
        fraction = (at - start) / beats
        out.append((played.beat_s + fraction * played.value_s, float(bpm)))
    return tuple(out)


def _path_at_tempo(
    script: TeacherPiece, pad_home: np.ndarray, X_WKeyboard: np.ndarray, rng: np.random.Generator | None
) -> tuple[np.ndarray, np.ndarray]:
    """The pad's path at a tempo (:func:`tempo_schedule`'s timing): between notes the finger
    stays ``tempo_clearance_m`` above its key's top, as a pianist's does at tempo (a white key
    is pressed 3 cm behind its front, where no black key is, so moving between white keys
    passes over none; a black key's point is raised by its rise), each press
    ``tempo_press_depth_m`` below the key's top."""
    plan = tempo_schedule(script, rng)
    home = np.asarray(pad_home, float)
    waypoints = [(0.0, home), (plan.lead_in_s, home)]
    last_above = None
    for n in plan.notes:
        if n.key is None:
            continue
        top = _jittered(key_top_point(n.key, X_WKeyboard), script, rng)
        above = top + [0.0, 0.0, script.tempo_clearance_m]
        down = top - [0.0, 0.0, script.tempo_press_depth_m]
        arrive = n.beat_s - plan.press_s
        if last_above is not None:  # waits lifted through a rest, then moves across
            waypoints.append((arrive - plan.move_s, last_above))
        hold = n.value_s - 2 * plan.press_s - plan.move_s
        waypoints += [
            (arrive, above),
            (n.beat_s, down),
            (n.beat_s + hold, down),
            (n.beat_s + hold + plan.press_s, above),
        ]
        last_above = above
    waypoints.append((plan.end_s, last_above))  # a piece ending in rests waits them out
    times = np.array([t for t, _ in waypoints])
    points = np.array([p for _, p in waypoints])
    keep = np.r_[True, np.diff(times) > 1e-9]  # legs of no length (no rest between notes) add nothing
    return times[keep], points[keep]


def teacher_speeds(script: TeacherPiece) -> dict[str, float]:
    """The teacher pad's fastest speeds along its path at a tempo (m/s, in the keyboard's
    frame: the keys' relative positions do not depend on where the keyboard stands), by leg
    kind ("press", "move"), for the bound :data:`TEACHER_MAX_SPEED_M_S`."""
    plan = tempo_schedule(script)
    times, points = _path_at_tempo(script, np.zeros(3), np.eye(4), None)
    after = times[:-1] >= plan.lead_in_s + plan.approach_s - 1e-9  # after the approach from rest
    dt, dp = np.diff(times)[after], np.diff(points, axis=0)[after]
    speed = np.linalg.norm(dp, axis=1) / dt
    across = np.linalg.norm(dp[:, :2], axis=1) > 1e-9
    return {
        "press": float(speed[~across].max()) if (~across).any() else 0.0,
        "move": float(speed[across].max()) if across.any() else 0.0,
    }
