"""The teacher's demonstration (paper section III) and the references made from it.

A :class:`Demonstration` is what the robot recorded while a teacher played two notes in
front of its eye: the visual trajectory of the teacher's hand in the robot's image (the
paper's N_target = 135 points at about 5 Hz), the touch reference p~* (1 while the
teacher's key is down, else 0: the paper's piecewise-constant reference), the notes the
teacher played, and the times. Pure numpy (no pydrake): saved and loaded like the
dataset (.npz, schema version, no pickle, atomic write, a one-line error per malformed
field). ``Demonstration.from_video`` makes one from a recorded video file through the
same optical-flow core the robot's HandTracker uses.

``teacher_pad_path`` is the teacher's scripted path (pure geometry); the simulated
demonstration itself (:func:`drake_mmimit.pipelines.demonstrate.demonstrate`) runs it in
the station with the robot's camera and tracker.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_mmimit import icub_constants as K
from drake_mmimit.bounds import MAX_TEMPO_BPM
from drake_mmimit.errors import DatasetError, InputFileError
from drake_mmimit.io import write_atomic
from drake_mmimit.layout import NOTE_NAMES, key_layout
from drake_mmimit.melody import TimedNote, articulation_s, fastest_tempo, timed_notes
from drake_mmimit.npz import NpzFields, flags, json_mapping, number, numbers, strings, text, whole_number
from drake_mmimit.perception.optical_flow import FlowTrackerConfig, track_video
from drake_mmimit.score import NoteSpan

#: 2: the teacher's key events (key_names, key_on_s, key_off_s); version 1 files had none.
SCHEMA_VERSION = 2


@dataclass
class Demonstration:
    """The demonstrated references (paper section III), sampled at ``rate_hz``.

    ``times`` (T,) s from the first sample; ``vision`` (T, 2) the teacher hand's centre in
    the image, normalised by (width, height) as the dataset's vision block is
    (``normalisation["vision"]``); ``vision_valid`` (T,); ``touch`` (T,) in {0, 1};
    ``notes`` the notes the teacher played, in order; ``orientation`` (T,) the hand region's
    principal axis in the image, normalised to [0, 1] (optional: our second visual row).
    ``key_events``: the teacher's presses as :class:`~drake_mmimit.score.NoteSpan` (key,
    on, off), on the samples' clock (s from the first sample), as the keyboard heard them;
    when not given, one press per run of ``touch`` = 1, for each note in turn.
    ``fingertip`` (T, 2) the teacher's playing fingertip (its marker) in the image,
    normalised like ``vision``, with ``fingertip_valid`` (T,) (optional); ``fingertip_depth``
    (T,) its depth from the eye, normalised like the dataset's ``fingertip_depth`` block
    (optional; valid where ``fingertip_valid`` is). ``tempo_bpm``: the piece's tempo, beats a
    minute (0: the paper's slow task, or not known): what the score's beat tolerance and the
    written MIDI files read; ``tempo_changes``: the piece's later tempi as (s on the samples'
    clock, beats a minute) pairs, when it follows a tempo map (empty: one tempo).
    """

    times: np.ndarray
    vision: np.ndarray
    touch: np.ndarray
    notes: list[str]
    rate_hz: float
    vision_valid: np.ndarray | None = None
    normalisation: dict[str, dict] = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)
    orientation: np.ndarray | None = None
    key_events: list[NoteSpan] | None = None
    fingertip: np.ndarray | None = None
    fingertip_valid: np.ndarray | None = None
    fingertip_depth: np.ndarray | None = None
    tempo_bpm: float = 0.0
    tempo_changes: list[tuple[float, float]] = field(default_factory=list)

    def __post_init__(self):
        self.times = np.asarray(self.times, float)
        if self.orientation is not None:
            self.orientation = np.asarray(self.orientation, float)
        if self.fingertip is not None:
            self.fingertip = np.asarray(self.fingertip, float)
            valid = np.ones(len(self.fingertip), bool) if self.fingertip_valid is None else self.fingertip_valid
            self.fingertip_valid = np.asarray(valid, bool)
        if self.fingertip_depth is not None:
            self.fingertip_depth = np.asarray(self.fingertip_depth, float)
        self.vision = np.asarray(self.vision, float)
        self.touch = np.asarray(self.touch, float)
        self.notes = [str(n) for n in self.notes]
        self.tempo_changes = [(float(t), float(bpm)) for t, bpm in self.tempo_changes]
        T = self.times.shape[0] if self.times.ndim == 1 else -1
        if self.vision_valid is None:
            self.vision_valid = np.ones(max(T, 0), bool)
        self.vision_valid = np.asarray(self.vision_valid, bool)
        self.validate()
        if self.key_events is None:
            self.key_events = self._presses_from_touch()
        self.key_events = [NoteSpan(str(k), float(on), float(off)) for k, on, off in self.key_events]
        self._validate_key_events()

    @property
    def T(self) -> int:
        return len(self.times)

    @property
    def image_size(self) -> tuple[int, int] | None:
        vision = self.normalisation.get("vision", {})
        return (int(vision["width"]), int(vision["height"])) if "width" in vision else None

    def validate(self) -> None:
        if self.times.ndim != 1 or len(self.times) < 2:
            raise DatasetError(f"times: expected at least 2 samples, got shape {self.times.shape}")
        T = len(self.times)
        if not np.all(np.diff(self.times) > 0):
            raise DatasetError("times: expected increasing sample times")
        if self.vision.shape != (T, 2):
            raise DatasetError(f"vision: expected shape ({T}, 2), got {self.vision.shape}")
        if self.fingertip is not None and (self.fingertip.shape != (T, 2) or self.fingertip_valid.shape != (T,)):
            raise DatasetError(
                f"fingertip: expected shape ({T}, 2) with fingertip_valid ({T},), got {self.fingertip.shape}"
            )
        if self.fingertip_depth is not None:
            if self.fingertip is None or self.fingertip_depth.shape != (T,):
                raise DatasetError(f"fingertip_depth: expected shape ({T},) beside the fingertip's image point")
            if not np.all(np.isfinite(self.fingertip_depth[self.fingertip_valid])):
                raise DatasetError("fingertip_depth: contains NaN or infinite values where the fingertip is valid")
        if self.touch.shape != (T,):
            raise DatasetError(f"touch: expected shape ({T},), got {self.touch.shape}")
        if self.vision_valid.shape != (T,):
            raise DatasetError(f"vision_valid: expected shape ({T},), got {self.vision_valid.shape}")
        if self.orientation is not None and self.orientation.shape != (T,):
            raise DatasetError(f"orientation: expected shape ({T},), got {self.orientation.shape}")
        for name in ("times", "vision", "touch", "orientation"):
            value = getattr(self, name)
            if value is not None and not np.all(np.isfinite(value)):
                raise DatasetError(f"{name}: contains NaN or infinite values")
        if not np.all((self.touch == 0) | (self.touch == 1)):
            raise DatasetError("touch: expected values in {0, 1}")
        unknown = [n for n in self.notes if n not in NOTE_NAMES]
        if unknown:
            raise DatasetError(f"notes: {unknown} are not keys of the keyboard ({', '.join(NOTE_NAMES)})")
        if not (np.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise DatasetError(f"rate_hz: expected > 0, got {self.rate_hz!r}")
        if not (np.isfinite(self.tempo_bpm) and 0 <= self.tempo_bpm <= MAX_TEMPO_BPM):
            raise DatasetError(f"tempo_bpm: expected beats a minute in [0, {MAX_TEMPO_BPM:g}], got {self.tempo_bpm!r}")
        times = [t for t, _ in self.tempo_changes]
        if self.tempo_changes and (
            self.tempo_bpm <= 0
            or not all(np.isfinite(times))
            or np.any(np.diff(times) <= 0)
            or not all(0 < bpm <= MAX_TEMPO_BPM for _, bpm in self.tempo_changes)
        ):
            raise DatasetError(
                f"tempo_changes: expected (s, bpm) pairs at increasing times, each tempo in (0, {MAX_TEMPO_BPM:g}], "
                f"beside a tempo_bpm > 0, got {self.tempo_changes[:3]!r}"
            )

    def _presses_from_touch(self) -> list[NoteSpan]:
        """One press per run of touch = 1 (from its first sample to the sample after its
        last), for each demonstrated note in turn; none when they do not pair up."""
        on = np.r_[0.0, self.touch, 0.0] if self.T else np.zeros(2)
        starts = np.flatnonzero(np.diff(on) > 0.5)
        ends = np.flatnonzero(np.diff(on) < -0.5)
        if len(starts) != len(self.notes):
            return []
        step = 1.0 / self.rate_hz
        t = self.times
        return [
            NoteSpan(note, float(t[a]), float(t[b] if b < self.T else t[-1] + step))
            for note, a, b in zip(self.notes, starts, ends, strict=True)
        ]

    def _validate_key_events(self) -> None:
        for e in self.key_events:
            if e.key not in NOTE_NAMES:
                raise DatasetError(f"key_events: {e.key!r} is not a key of the keyboard ({', '.join(NOTE_NAMES)})")
            if not (np.isfinite(e.on) and np.isfinite(e.off) and e.off > e.on):
                raise DatasetError(f"key_events: expected each press to end after it starts, got {tuple(e)}")

    def presses(self) -> list[NoteSpan]:
        """The teacher's presses on the imitation's clock: 0 at the first valid sample, as
        the references (:meth:`reference`) and the imitation's result count time."""
        t0 = float(self.times[self.first_valid()])
        return [NoteSpan(e.key, e.on - t0, e.off - t0) for e in self.key_events]

    @property
    def fastest_tempo_bpm(self) -> float:
        """The piece's fastest tempo (beats a minute; 0 for the paper's slow task): what a
        controller's setting at a tempo, which must serve the whole piece, is made for."""
        return max([self.tempo_bpm, *(bpm for _, bpm in self.tempo_changes)])

    def tempo_map(self) -> list[tuple[float, float]]:
        """The tempo map on the imitation's clock (0 at the first valid sample, as
        :meth:`presses`): (s, beats a minute) pairs, the first at 0 s (the tempo then), the
        rest when it changes; 120 (MIDI's default) for the paper's slow task."""
        t0 = float(self.times[self.first_valid()])
        tempo, later = (self.tempo_bpm or 120.0), []
        for t, bpm in self.tempo_changes:
            if t - t0 <= 0:
                tempo = bpm
            else:
                later.append((t - t0, bpm))
        return [(0.0, tempo), *later]

    def check_against(self, modalities: dict[str, int], normalisation: dict[str, dict]) -> None:
        """Refuses (one line) a dataset whose modalities or normalisation differ from this
        demonstration's (``modalities``: name -> rows of the dataset's blocks)."""
        if modalities.get("vision") != 2:
            raise DatasetError(f"modalities: the demonstration has vision (2 rows), the dataset has {modalities}")
        if "touch" in modalities and modalities["touch"] != 1:
            raise DatasetError(f"modalities: the demonstration's touch has 1 row, the dataset's {modalities['touch']}")
        mine, theirs = self.normalisation.get("vision", {}), normalisation.get("vision", {})
        for key in ("width", "height"):
            if key in mine and key in theirs and mine[key] != theirs[key]:
                raise DatasetError(
                    f"normalisation['vision'][{key!r}]: the demonstration's image is {mine[key]} px, "
                    f"the dataset's {theirs[key]} px (the same camera must see both)"
                )

    # -- references ----------------------------------------------------------------------
    def first_valid(self) -> int:
        """The first sample whose visual reference is valid (the tracker's first is not)."""
        valid = np.flatnonzero(self.vision_valid)
        if not len(valid):
            raise DatasetError("vision_valid: the teacher's hand was never tracked")
        return int(valid[0])

    def reference(self, name: str, start: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(breaks, values) of a zero-order-hold reference for ``name`` ("vision" (2, T),
        "touch" (1, T)), from the first valid sample, shifted to begin at ``start`` s; the
        last value is held one more sample period."""
        k0 = self.first_valid()
        t = self.times[k0:] - self.times[k0] + start
        if name == "vision":
            values = self.vision[k0:].T
        elif name == "touch":
            values = self.touch[k0:][None, :]
        elif name == "orientation" and self.orientation is not None:
            values = self.orientation[k0:][None, :]
        elif name == "fingertip" and self.fingertip is not None:
            values = self._held_before_first_valid(self.fingertip, self.fingertip_valid)[k0:].T
        elif name == "fingertip_depth" and self.fingertip_depth is not None:
            depth = self._held_before_first_valid(self.fingertip_depth[:, None], self.fingertip_valid)
            values = depth[k0:].T
        else:
            raise DatasetError(
                "reference: expected 'vision', 'touch', or 'orientation', 'fingertip' or 'fingertip_depth' "
                f"(if recorded), got {name!r}"
            )
        breaks = np.r_[t, t[-1] + 1.0 / self.rate_hz]
        return breaks, np.hstack([values, values[:, -1:]])

    @staticmethod
    def _held_before_first_valid(values: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """``values`` with the samples before the first valid one set to it (a reference
        must not aim at where a tracker sat before it first saw its target)."""
        out = values.copy()
        first = np.flatnonzero(valid)
        if len(first):
            out[: first[0]] = values[first[0]]
        return out

    @property
    def duration(self) -> float:
        """Seconds from the first valid sample to the last (the imitation's length)."""
        return float(self.times[-1] - self.times[self.first_valid()])

    # -- files ---------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        arrays = {
            "schema_version": np.array(SCHEMA_VERSION),
            "kind": np.array("drake_mmimit.demonstration"),
            "times": self.times,
            "vision": self.vision,
            "vision_valid": self.vision_valid,
            "touch": self.touch,
            "notes": np.array(self.notes, dtype=str).reshape(-1),
            "rate_hz": np.array(float(self.rate_hz)),
            "tempo_bpm": np.array(float(self.tempo_bpm)),
            "normalisation_json": np.array(json.dumps(self.normalisation, sort_keys=True)),
            "provenance_json": np.array(json.dumps(self.provenance, sort_keys=True)),
        }
        if self.tempo_changes:  # only then, so that a one-tempo piece's file is as it always was
            arrays["tempo_change_s"] = np.array([t for t, _ in self.tempo_changes], float)
            arrays["tempo_change_bpm"] = np.array([bpm for _, bpm in self.tempo_changes], float)
        if self.orientation is not None:
            arrays["orientation"] = self.orientation
        if self.fingertip is not None:
            arrays["fingertip"] = self.fingertip
            arrays["fingertip_valid"] = self.fingertip_valid
        if self.fingertip_depth is not None:
            arrays["fingertip_depth"] = self.fingertip_depth
        arrays["key_names"] = np.array([e.key for e in self.key_events], dtype=str).reshape(-1)
        arrays["key_on_s"] = np.array([e.on for e in self.key_events], float).reshape(-1)
        arrays["key_off_s"] = np.array([e.off for e in self.key_events], float).reshape(-1)
        return write_atomic(path, lambda f: np.savez(f, **arrays), mode="wb")

    @staticmethod
    def load(path: str | Path) -> Demonstration:
        """Reads a demonstration written by :meth:`save`; a one-line DatasetError naming the
        file and the field if it cannot."""
        f = NpzFields(path, "demonstration")
        if "kind" not in f or f.read("kind", text) != "drake_mmimit.demonstration":
            raise DatasetError(f.where + "kind missing (not a drake_mmimit demonstration)")
        version = f.read("schema_version", whole_number)
        if version != SCHEMA_VERSION:
            why = " (written before key events were recorded: record it again)" if version == 1 else ""
            raise DatasetError(f.where + f"schema_version: expected {SCHEMA_VERSION}, got {version}{why}")
        changes = []
        if "tempo_change_s" in f:  # written before tempo maps were followed: one tempo
            at, bpm = f.read("tempo_change_s", numbers), f.read("tempo_change_bpm", numbers)
            if len(at) != len(bpm):
                raise DatasetError(f.where + "tempo_change_s/tempo_change_bpm: expected one of each per change")
            changes = list(zip(at.tolist(), bpm.tolist(), strict=True))
        names = f.read("key_names", strings)
        on, off = f.read("key_on_s", numbers), f.read("key_off_s", numbers)
        if not len(names) == len(on) == len(off):
            raise DatasetError(f.where + "key_names/key_on_s/key_off_s: expected one of each per press")
        try:
            return Demonstration(
                times=f.read("times", numbers),
                vision=f.read("vision", numbers),
                vision_valid=f.read("vision_valid", flags),
                touch=f.read("touch", numbers),
                notes=f.read("notes", strings),
                rate_hz=f.read("rate_hz", number),
                normalisation=f.read("normalisation_json", json_mapping),
                provenance=f.read("provenance_json", json_mapping),
                orientation=f.read("orientation", numbers) if "orientation" in f else None,
                key_events=[NoteSpan(k, float(a), float(b)) for k, a, b in zip(names, on, off, strict=True)],
                fingertip=f.read("fingertip", numbers) if "fingertip" in f else None,
                fingertip_valid=f.read("fingertip_valid", flags) if "fingertip" in f else None,
                fingertip_depth=f.read("fingertip_depth", numbers) if "fingertip_depth" in f else None,
                tempo_bpm=f.read("tempo_bpm", number) if "tempo_bpm" in f else 0.0,  # before #27: none
                tempo_changes=changes,
            )
        except DatasetError as e:
            raise f.error(e) from None

    @staticmethod
    def from_video(
        path: str | Path,
        touch: Sequence[float],
        notes: Sequence[str],
        rate: float = 5.0,
        start: float = 0.0,
        fps: float | None = None,
        config: FlowTrackerConfig | None = None,
    ) -> Demonstration:
        """A demonstration from a video file of the teacher (the robot's view), tracked by
        the optical-flow core: one sample every 1/``rate`` s from ``start`` s; ``touch``
        holds the touch reference at those samples and ``notes`` the notes played.
        ``fps``: the video's frame rate (default: as the file says)."""
        import cv2  # only to read the file's frame rate

        path = Path(path)
        if not path.is_file():
            raise InputFileError(f"video: {path} does not exist")
        if fps is None:
            capture = cv2.VideoCapture(str(path))
            fps = capture.get(cv2.CAP_PROP_FPS) if capture.isOpened() else 0.0
            capture.release()
        if not fps or not np.isfinite(fps) or fps <= 0:
            raise InputFileError(f"video: {path} has no frame rate (expected a readable video file, or pass fps)")
        tracked = track_video(path, config)
        n_frames = len(tracked["valid"])
        touch = np.asarray(touch, float).reshape(-1)
        T = len(touch)
        frame_of = np.round((start + np.arange(T) / rate) * fps).astype(int)
        if T < 2 or frame_of[-1] >= n_frames:
            raise InputFileError(
                f"video: {path} has {n_frames} frames at {fps:g} fps, expected at least "
                f"{frame_of[-1] + 1 if T else 0} for {T} samples at {rate:g} Hz from {start:g} s"
            )
        frame = next(iter(_first_frame(path)))
        height, width = frame.shape[:2]
        return Demonstration(
            times=np.arange(T) / rate,
            vision=tracked["hand_position"][frame_of],
            vision_valid=tracked["valid"][frame_of],
            touch=touch,
            notes=list(notes),
            rate_hz=rate,
            normalisation={"vision": {"kind": "image", "width": int(width), "height": int(height)}},
            provenance={"source": "video", "path": str(path), "fps": float(fps), "start": float(start)},
            orientation=tracked["orientation"][frame_of],
        )


def _first_frame(path: Path):
    import cv2

    capture = cv2.VideoCapture(str(path))
    try:
        ok, bgr = capture.read()
        if not ok:
            raise InputFileError(f"video: {path} could not be read")
        yield bgr
    finally:
        capture.release()


# -------------------------------------------------------------------------------- the path
def key_top_point(note: str, X_WKeyboard: np.ndarray) -> np.ndarray:
    """Where a finger presses ``note``: 3 cm behind a white key's front edge (the part a
    black key does not cover) or a black key's centre, on the key's top (world frame)."""
    keys = {k["name"]: k for k in key_layout()}
    key = keys[note]
    x = key["x"] if key["black"] else -0.03
    top = K.BLACK_KEY_RISE if key["black"] else 0.0
    return (np.asarray(X_WKeyboard) @ np.array([x, key["y"], top, 1.0]))[:3]


#: The fastest the teacher's playing pad may move (m/s): a pianist's hand in a quick leap
#: (our bound; a piece at a tempo that needs more is refused by ``DemonstrationConfig.validate``).
TEACHER_MAX_SPEED_M_S = 2.0


def teacher_pad_path(
    config, pad_home: np.ndarray, X_WKeyboard: np.ndarray, rng: np.random.Generator | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The teacher's playing pad along its scripted path: (times (K,), positions (K, 3)),
    to be joined by straight lines (``config`` is a DemonstrationConfig).

    The paper's slow task (``config.tempo_bpm`` 0): from the robot hand's resting pad
    position, wait, move to ``clearance_m`` above the black keys' tops over the first key,
    press down to ``press_depth_m`` below the key's top, hold, lift, move across to the next
    key at the same clearance (clear of every key between: the path runs above the black
    keys' tops), press, hold, lift, and so on for each note of ``config.melody()``; a rest
    waits where the hand is, lifted. At a tempo: :func:`_path_at_tempo`. With ``rng`` (a
    varying teacher, ``config.vary``) each key's point is off by up to ``target_jitter_m``
    along and across the keys and each leg's duration by up to ``timing_jitter`` of it.
    """
    if config.tempo_bpm > 0:
        return _path_at_tempo(config, pad_home, X_WKeyboard, rng)
    white_top = (np.asarray(X_WKeyboard) @ np.array([0.0, 0.0, 0.0, 1.0]))[2]
    lift = white_top + K.BLACK_KEY_RISE + config.clearance_m  # clear of the black keys' tops
    legs = [(config.lead_in_s, pad_home)]
    here = np.asarray(pad_home, float)
    for note in config.melody():
        hold = config.hold_s if note.value is None else note.value
        if note.is_rest:  # the hand stays where it is, lifted
            legs.append((hold, here))
            continue
        top = _jittered(key_top_point(note.key, X_WKeyboard), config, rng)
        above = np.array([top[0], top[1], lift])
        down = top - [0.0, 0.0, config.press_depth_m]
        legs += [(config.move_s, above), (config.press_s, down), (hold, down), (config.press_s, above)]
        here = above
    times, points = [0.0], [np.asarray(pad_home, float)]
    for duration, point in legs:
        if rng is not None and duration > 0:
            duration *= rng.uniform(1 - config.timing_jitter, 1 + config.timing_jitter)
        times.append(times[-1] + duration)
        points.append(np.asarray(point, float))
    return np.array(times), np.array(points)


def _jittered(top: np.ndarray, config, rng) -> np.ndarray:
    if rng is None:
        return top
    return top + np.r_[rng.uniform(-config.target_jitter_m, config.target_jitter_m, 2), 0.0]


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


def tempo_schedule(config, rng: np.random.Generator | None = None) -> TempoSchedule:
    """The teacher's timing at ``config.tempo_bpm`` (issue #27), and under its tempo map
    (``config.tempo_changes``: (beat, bpm) pairs) when it has one.

    The hand waits ``lead_in_s``, comes over the first key in ``move_s`` (the slow approach,
    from rest) and presses it in the press time: the first beat. Each note is then pressed on
    its beat and held for its value less the lift, the move to the next key and that key's
    press (``tempo_press_beats`` and ``tempo_move_beats`` of a beat each, of the shortest note
    when it is shorter: :func:`~drake_mmimit.melody.articulation_s`; under a tempo map, of a
    beat at its fastest tempo, as one finger's stroke must serve the whole piece). Each note
    lasts its beats under the tempo map. With ``rng`` the wait, the approach and each note's
    length vary by up to ``timing_jitter`` of it."""
    notes = config.melody()
    changes = [tuple(c) for c in config.tempo_changes]
    fastest = fastest_tempo(config.tempo_bpm, changes)
    press_s, move_s = articulation_s(notes, fastest, config.tempo_press_beats, config.tempo_move_beats)

    def varied(seconds: float) -> float:
        return seconds if rng is None else seconds * rng.uniform(1 - config.timing_jitter, 1 + config.timing_jitter)

    lead_in, approach = varied(config.lead_in_s), varied(config.move_s)
    timed, t = [], lead_in + approach + press_s
    for n in timed_notes(notes, config.tempo_bpm, 0.0, changes):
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


def _path_at_tempo(config, pad_home, X_WKeyboard, rng) -> tuple[np.ndarray, np.ndarray]:
    """The pad's path at a tempo (:func:`tempo_schedule`'s timing): between notes the finger
    stays ``tempo_clearance_m`` above its key's top, as a pianist's does at tempo (a white key
    is pressed 3 cm behind its front, where no black key is, so moving between white keys
    passes over none; a black key's point is raised by its rise)."""
    plan = tempo_schedule(config, rng)
    home = np.asarray(pad_home, float)
    waypoints = [(0.0, home), (plan.lead_in_s, home)]
    last_above = None
    for n in plan.notes:
        if n.key is None:
            continue
        top = _jittered(key_top_point(n.key, X_WKeyboard), config, rng)
        above = top + [0.0, 0.0, config.tempo_clearance_m]
        down = top - [0.0, 0.0, config.press_depth_m]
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


def teacher_speeds(config) -> dict[str, float]:
    """The teacher pad's fastest speeds along its path at a tempo (m/s, in the keyboard's
    frame: the keys' relative positions do not depend on where the keyboard stands), by leg
    kind ("press", "move"), for the bound :data:`TEACHER_MAX_SPEED_M_S`."""
    plan = tempo_schedule(config)
    times, points = _path_at_tempo(config, np.zeros(3), np.eye(4), None)
    after = times[:-1] >= plan.lead_in_s + plan.approach_s - 1e-9  # after the approach from rest
    dt, dp = np.diff(times)[after], np.diff(points, axis=0)[after]
    speed = np.linalg.norm(dp, axis=1) / dt
    across = np.linalg.norm(dp[:, :2], axis=1) > 1e-9
    return {
        "press": float(speed[~across].max()) if (~across).any() else 0.0,
        "move": float(speed[across].max()) if across.any() else 0.0,
    }
