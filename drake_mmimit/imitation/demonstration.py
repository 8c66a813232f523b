"""The teacher's demonstration (paper section III) and the references made from it.

A :class:`Demonstration` is what the robot recorded while a teacher played two notes in
front of its eye: the visual trajectory of the teacher's hand in the robot's image (the
paper's N_target = 135 points at about 5 Hz), the touch reference p~* (1 while the
teacher's key is down, else 0: the paper's piecewise-constant reference), the notes the
teacher played, and the times. Pure numpy (no pydrake): saved and loaded like the
dataset (.npz, schema version, no pickle, atomic write, a one-line error per malformed
field). ``Demonstration.from_video`` makes one from a recorded video file through the
same optical-flow core the robot's HandTracker uses.

The teacher's scripted path is :func:`drake_mmimit.teacher.teacher_pad_path` (pure
geometry, below the scenario); the simulated demonstration itself
(:func:`drake_mmimit.pipelines.demonstrate.demonstrate`) runs it in the station with the
robot's camera and tracker.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_mmimit.bounds import MAX_TEMPO_BPM
from drake_mmimit.errors import ConfigError, DatasetError, InputFileError
from drake_mmimit.io import write_atomic
from drake_mmimit.layout import NOTE_NAMES
from drake_mmimit.npz import NpzFields, flags, json_mapping, number, numbers, strings, text, whole_number
from drake_mmimit.perception.optical_flow import FlowTrackerConfig, track_video
from drake_mmimit.score import NoteSpan
from drake_mmimit.teacher import TeacherPiece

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
    clock, beats a minute) pairs, when it follows a tempo map (empty: one tempo). ``teacher``:
    what the teacher played and how (:class:`~drake_mmimit.teacher.TeacherPiece`: the piece in
    beats, its tempo map, the hand's timing and heights), what the imitation's tuning at a tempo
    and its scenario are made from (None: not recorded, as in a video's or an older file's).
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
    teacher: TeacherPiece | None = None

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
        if self.teacher is not None and self.teacher.tempo_bpm != self.tempo_bpm:
            raise DatasetError(
                f"teacher.tempo_bpm: expected the demonstration's tempo {self.tempo_bpm:g}, "
                f"got {self.teacher.tempo_bpm:g}"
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
        if self.teacher is not None:  # only then, so that a piece-less file is as it always was
            arrays["teacher_json"] = np.array(json.dumps(self.teacher.to_dict(), sort_keys=True))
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
        teacher = None
        if "teacher_json" in f:  # written before the piece was recorded: none
            played = f.read("teacher_json", json_mapping)
            if sorted(played) != sorted(TeacherPiece.names()):
                raise DatasetError(
                    f.where + f"teacher_json: expected the fields {TeacherPiece.names()}, got {sorted(played)}"
                )
            try:
                teacher = TeacherPiece(**played)
            except ConfigError as e:
                raise DatasetError(f.where + f"teacher_json: {e}") from None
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
                tempo_bpm=f.read("tempo_bpm", number) if "tempo_bpm" in f else 0.0,  # written before tempi were: none
                tempo_changes=changes,
                teacher=teacher,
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
