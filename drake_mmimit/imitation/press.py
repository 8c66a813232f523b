"""The press as a phase of its own (issue "The learned press"), pure numpy: no pydrake.

The paper imitates touch as one more row of the wanted displacement (section II-B: e_T =
p~* - p~), searched and solved like vision and proprioception. A binary row fitted linearly
re-strikes, slides and presses at the servo's limit. Here a press is made as a
pianist makes it, from what the robot senses and what it learned while babbling:

- **follow**: the touch reference is 0: the fingertip follows its visual references (image
  point and depth). It does not go deeper while it is off its reference across the press
  direction (a neighbour is not brushed on the way in); on its key it no longer slides, and
  goes down with the teacher's fingertip at the press's pace (waiting on the key's top
  for the reference to turn, it sounded the key late), and a note it
  sounds before the reference wants it is held, not lifted (lifting it to press it again
  would strike it twice). A touch or a note off the reference (a neighbour) is lifted from.
- **descend**: the touch reference is 1: along the press direction, at most ``approach``
  a tick until the fingertip touches, then ``descent`` a tick, until the key is heard; it
  waits at its height while off its reference across the press direction (and lifts to come
  again if it touched down that far off), and lifts to try again when it is ``overshoot``
  deeper than the reference's depth with nothing heard (it pressed on something that does
  not sound).
- **hold**: the key is heard and wanted: hold still (the servo keeps pressing, bounded).
- **lift**: the reference no longer wants the key: up along the press direction until
  neither touch nor sound is left, then follow (or descend again, for a repeated note).

The press direction is the teacher's (:func:`teacher_direction`): the way the teacher's
fingertip moved in the eye's image and depth over the last references before its key sounded
(it came straight down onto the key), taken when the reference turns to wanting the key down.
Before the first press, or when the teacher's references did not go deeper, it is the one
learned from babbling (:func:`learn_press_direction`): the mean change of the strokes that
made touch less the mean change of those that lost it, on the fingertip's rows. Babbling's is
a poor press on its own: the strokes that reached the keys were also those that moved the hand
forwards (measured on seeds 0-4: 21 mm down for 10 mm forwards, so a press along it slides off
a black key's front), which is why the teacher's is taken when there is one.
Units: the dataset's normalised spaces.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.settings import PressSettings

FOLLOW = 0
DESCEND = 1
HOLD = 2
LIFT = 3
PHASE_NAMES = ("follow", "descend", "hold", "lift")


@dataclass(frozen=True)
class PressDirection:
    """The press direction on the solve's rows (unit length in their normalised units, 0 on
    every row but the fingertip's image point and depth), what one millimetre of depth along
    it is in those units (``per_mm``), and how many babbled strokes made and lost touch."""

    vector: np.ndarray
    per_mm: float
    onsets: int
    releases: int


@dataclass(frozen=True)
class PressGeometry:
    """Where the press's rows sit among the solve's rows: the image point's two rows and the
    depth's one, the image's size (px) and the depth's range (mm per normalised unit)."""

    image_rows: tuple[int, int]
    depth_row: int
    image_size: tuple[float, float]
    depth_mm_per_unit: float

    def lateral_px(self, e: np.ndarray) -> float:
        """The size (px) of the image part of a displacement on the solve's rows."""
        x, y = self.image_rows
        return float(np.hypot(e[x] * self.image_size[0], e[y] * self.image_size[1]))


def press_geometry(rows: Mapping[str, Sequence[int]], normalisation: Mapping[str, dict]) -> PressGeometry:
    """The :class:`PressGeometry` of the solve's ``rows`` (modality -> indices, in order), from
    the dataset's normalisation of the fingertip's image point and depth."""
    if "fingertip" not in rows or "fingertip_depth" not in rows or len(rows["fingertip"]) != 2:
        raise ConfigError(
            f"press.mode 'phase': expected the fingertip's image point and depth among the modalities, got {list(rows)}"
        )
    offsets, k = {}, 0
    for name, idx in rows.items():
        offsets[name] = k
        k += len(idx)
    image = normalisation.get("fingertip", {})
    depth = normalisation.get("fingertip_depth", {})
    if "width" not in image or "near" not in depth:
        raise DatasetError("normalisation: expected the fingertip's image size and depth range (babble again)")
    x = offsets["fingertip"]
    return PressGeometry(
        image_rows=(x, x + 1),
        depth_row=offsets["fingertip_depth"],
        image_size=(float(image["width"]), float(image["height"])),
        depth_mm_per_unit=1000.0 * (float(depth["far"]) - float(depth["near"])),
    )


def learn_press_direction(
    dataset: SensorimotorDataset, rows: Mapping[str, Sequence[int]], geometry: PressGeometry, include_return: bool
) -> PressDirection:
    """The press direction on the solve's ``rows``, from the babbled strokes whose touch turned
    on (their mean change) and off (less their mean change), first half-strokes and, with
    ``include_return``, the returns; on the fingertip's rows only. Without any such stroke, or
    when they do not go away from the eye on the whole: straight away from the eye in depth
    (``onsets`` and ``releases`` still count the strokes found)."""
    if "touch" not in dataset.blocks:
        raise DatasetError("touch: the press direction is learned from the strokes that made touch (babble with it)")
    blocks = [(dataset.blocks, dataset.valid)]
    if include_return and dataset.A_return.shape[1]:
        blocks.append((dataset.return_blocks, dataset.return_valid))
    S = np.hstack([np.vstack([b[m][list(r)] for m, r in rows.items()])[:, v] for b, v in blocks])
    touch = np.hstack([b["touch"][0][v] for b, v in blocks])
    keep = np.zeros(S.shape[0], bool)
    keep[list(geometry.image_rows)] = True
    keep[geometry.depth_row] = True
    S[~keep] = 0.0
    on, off = touch > 0.5, touch < -0.5
    vector = np.zeros(S.shape[0])
    if on.any():
        vector += S[:, on].mean(axis=1)
    if off.any():
        vector -= S[:, off].mean(axis=1)
    if not (on.any() or off.any()) or vector[geometry.depth_row] <= 0:
        vector = np.zeros(S.shape[0])
        vector[geometry.depth_row] = 1.0
    vector /= np.linalg.norm(vector)
    per_mm = 1.0 / (vector[geometry.depth_row] * geometry.depth_mm_per_unit)  # units of vector per mm of depth
    return PressDirection(vector, per_mm, int(on.sum()), int(off.sum()))


#: the least the teacher's references must have gone deeper over the lookback for their change
#: to be taken as the press direction (mm of depth): the depth's noise is about 1 mm a sample
TEACHER_MIN_DESCENT_MM = 3.0


def teacher_direction(history: np.ndarray, geometry: PressGeometry, fallback: PressDirection) -> PressDirection:
    """The press direction from the teacher's references on the solve's rows over the last
    ticks (``history``, (L, M), oldest first): their change on the fingertip's rows, when it
    went at least :data:`TEACHER_MIN_DESCENT_MM` deeper; else ``fallback``."""
    change = np.zeros(history.shape[1])
    rows = [*geometry.image_rows, geometry.depth_row]
    change[rows] = history[-1, rows] - history[0, rows]
    if change[geometry.depth_row] * geometry.depth_mm_per_unit < TEACHER_MIN_DESCENT_MM:
        return fallback
    vector = change / np.linalg.norm(change)
    return PressDirection(vector, 1.0 / (vector[geometry.depth_row] * geometry.depth_mm_per_unit), 0, 0)


def next_phase(
    phase: int,
    *,
    touch_reference: bool,
    touching: bool,
    heard: bool,
    lateral_px: float,
    overshoot_mm: float,
    settings: PressSettings,
    deaf: bool = False,
) -> int:
    """The phase after this tick's senses (see the module doc). ``lateral_px``: how far the
    fingertip is off its reference across the press direction (px); ``overshoot_mm``: how
    much deeper than the reference's depth it is along the press direction (mm, < 0 above it).

    A touch counts only within ``contact_band_mm`` above the reference's depth (or deeper): one
    sensed far above where the teacher's fingertip is cannot be the key it goes to (a wrong
    reading, such as an inferred touch's, section II-C), and a lift ends once the fingertip is
    back above the reference's depth with nothing heard, whatever touch says.

    ``deaf`` (nothing heard, the press made on touch alone): a descent holds once
    the fingertip touches on its key ``deaf_hold_mm`` deeper than the reference's depth (the
    teacher's fingertip with its key down), where a hearing press would hold on the note heard."""
    far_off = lateral_px > 2 * settings.lateral_tolerance_px
    touching = touching and overshoot_mm > -settings.contact_band_mm
    if phase == FOLLOW:
        if touch_reference:
            return DESCEND
        # A key under the fingertip before the reference wants it: on the teacher's key (the
        # teacher is coming down onto it), wait there; off it (a neighbour), lift off.
        return LIFT if ((touching or heard) and far_off) else FOLLOW
    if phase == DESCEND:
        if not touch_reference:
            return LIFT if (touching or heard) else FOLLOW
        if heard or (deaf and touching and not far_off and overshoot_mm >= settings.deaf_hold_mm):
            return HOLD
        if touching and far_off:  # touched down off the key: lift and come again
            return LIFT
        return LIFT if overshoot_mm > settings.overshoot_mm else DESCEND
    if phase == HOLD:
        return HOLD if touch_reference else LIFT
    # LIFT: until neither touch nor sound is left (or, with nothing heard, back above the
    # reference's depth; or far above it, whatever is heard: it cannot be this press's key)
    free = not heard and (not touching or overshoot_mm < 0)
    if free or overshoot_mm < -2 * settings.contact_band_mm:
        return DESCEND if touch_reference else FOLLOW
    return LIFT


def split_displacement(
    e: np.ndarray, vector: np.ndarray, geometry: PressGeometry, out: np.ndarray
) -> tuple[float, float]:
    """e = reference - state split along the press direction ``vector`` and across it: how
    much deeper the reference is along it (its units), the size of the image part across it
    (px); the across part written into ``out`` (with the held joints' rows)."""
    along = float(e @ vector)
    np.multiply(vector, along, out=out)
    np.subtract(e, out, out=out)
    return along, geometry.lateral_px(out)


def wanted_displacement(
    phase: int,
    e: np.ndarray,
    *,
    touching: bool,
    direction: PressDirection,
    geometry: PressGeometry,
    settings: PressSettings,
    period: float,
    out: np.ndarray,
    split: tuple[float, float] | None = None,
) -> bool:
    """The displacement the solve should make this tick in ``phase`` (written into ``out``,
    on the solve's rows), from e = reference - state; False when the arm should hold still
    (nothing to solve). A touch counts as :func:`next_phase` counts it. ``split``: what
    :func:`split_displacement` of ``e`` returned, with its across part in ``out`` (not made
    again)."""
    if phase == HOLD:
        out[:] = 0.0
        return False
    p = direction.vector
    if split is None:
        along, lateral_px = split_displacement(e, p, geometry, out)
    else:  # ``out`` holds e across the press direction already
        along, lateral_px = split
    touching = touching and along / direction.per_mm < settings.contact_band_mm
    off = lateral_px > settings.lateral_tolerance_px
    per_tick = direction.per_mm * period
    if phase == LIFT:
        out[list(geometry.image_rows)] = 0.0
        out[geometry.depth_row] = 0.0
        out -= settings.lift_mm_s * per_tick * p
        return True
    if touching:  # no sliding on a key: only the held joints' rows and the press itself
        out[list(geometry.image_rows)] = 0.0
        out[geometry.depth_row] = 0.0
        descent = settings.descent_mm_s * per_tick
        # Descending, press on; following, go down with the teacher's fingertip (it is pressing
        # this key: its note sounds when the teacher's does) at the press's pace, or up with it.
        out += (descent if phase == DESCEND else min(along, descent)) * p
        return True
    if phase == DESCEND and not off:
        step = min(max(along, settings.descent_mm_s * per_tick), settings.approach_mm_s * per_tick)
    else:  # follow; or descend while off the reference: rise with it, go no deeper while off it
        step = min(along, settings.approach_mm_s * per_tick) if not off else min(along, 0.0)
    out += step * p
    return True
