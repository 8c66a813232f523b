"""Timing like a pianist, pure numpy: the references read a lead time ahead.

Both controllers play back a demonstration recorded before the run starts: the whole
reference is known in advance. A controller that closes its loop once a control period
answers a moving reference a period late (its command at tick k reaches r(t_k) at t_k+1),
plus the time the arm takes to answer a command, plus the eye's frame lead; a press that
must descend before the key sounds answers the touch reference's rise that much later
again. :class:`Lookahead` reads every reference ``references_s`` ahead, and the touch
reference's rises (the teacher's key sounding) ``press_s`` further ahead
(:func:`lead_touch_rises`); with both 0 the references are exactly those of
the paper's playback (a test keeps them bit for bit).

The leads are never tuned per piece: the range search's is learned from its own babbling
(:func:`response_lag_s`: how late the arm's joints answered the babbled commands), the
model-based baseline's is calibrated from its own model (how long its pad takes to descend).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_mmimit.errors import ConfigError
from drake_mmimit.exploration.dataset import SensorimotorDataset

#: At a tempo a controller's visual references are read ahead by its lead (DiffIK's press
#: lead, the learned servo's lag), but by no more than this fraction of the teacher's move
#: between keys: read further ahead, the pad leaves the key it holds while the teacher's finger
#: is still lifting from it (DiffIK at 120 beats a minute, against the teacher heard late and a
#: press aimed at its own time: the full 0.1 s lead left the C4 of "Mary" silent on every
#: seed). A quarter was enough against a teacher heard 30-60 ms after its beats; against one
#: heard on them (pressing through the sounding point) DiffIK's descent began with the pad
#: still moving across and the black melody's keys stalled short of sounding (0/5 at 60 beats
#: a minute); at a half, 5/5 (docs/decisions.md).
LATERAL_LEAD_OF_MOVE = 0.5

#: the least commanded velocity a stroke must have on a joint to time that joint's answer
#: (rad/s): 2 deg/s, twice the encoders' noise over a half-stroke
MIN_TIMED_VELOCITY = np.deg2rad(2.0)


@dataclass(frozen=True)
class Lookahead:
    """How far ahead a controller reads its references (s): every one by ``references_s``,
    the touch reference's rises by ``press_s`` more (see the module doc), the visual ones (where
    the teacher's hand is seen) by ``visual_s`` more (:func:`read_ahead`: a controller whose
    press is led must be over its key when its descent begins)."""

    references_s: float = 0.0
    press_s: float = 0.0
    visual_s: float = 0.0

    def __post_init__(self):
        for name in ("references_s", "press_s", "visual_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and 0.0 <= value <= 10.0):
                raise ConfigError(f"lookahead.{name}: expected a lead in [0, 10] s, got {value!r}")

    def to_dict(self) -> dict:
        out = {"references_s": round(self.references_s, 4), "press_s": round(self.press_s, 4)}
        if self.visual_s:  # said only when there is one: the results without it read as before
            out["visual_s"] = round(self.visual_s, 4)
        return out


def lateral_lead_s(lead_s: float, move_s: float | None) -> float:
    """How much further ahead a controller's visual references are read between presses at a
    tempo (s, the lookahead's ``visual_s``): its ``lead_s``, but no more than
    :data:`LATERAL_LEAD_OF_MOVE` of the teacher's move between keys (``move_s``; None: not
    bounded)."""
    return lead_s if move_s is None else min(lead_s, LATERAL_LEAD_OF_MOVE * move_s)


def response_lag_s(dataset: SensorimotorDataset) -> float:
    """How late the arm answers a velocity command, learned from babbling (s): a joint
    commanded v over a half-stroke d/2 and answering tau late moved v (d/2 - tau) by its end,
    so tau = d/2 - dq / v for each joint and stroke commanded at least
    :data:`MIN_TIMED_VELOCITY` and whose touch did not change (one that made or lost touch met
    a key, which held it; one that stayed on a key throughout is not told apart); the median of
    them (0 when nothing can be timed, or for a dataset without proprioception)."""
    if "proprioception" not in dataset.blocks or dataset.blocks["proprioception"].shape[0] != dataset.J:
        return 0.0
    span = dataset.joint_upper - dataset.joint_lower
    moved = dataset.blocks["proprioception"] * span[:, None]
    free = dataset.valid.copy()
    if "touch" in dataset.blocks:
        free &= dataset.blocks["touch"][0] == 0
    timed = (np.abs(dataset.A) >= MIN_TIMED_VELOCITY) & free[None, :]
    if not timed.any():
        return 0.0
    lag = dataset.duration / 2 - moved[timed] / dataset.A[timed]
    return float(max(0.0, np.median(lag)))


def lead_touch_rises(
    breaks: np.ndarray, values: np.ndarray, press_s: float, onsets: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """A zero-order-hold touch reference ((K+1,) breaks, (1, K+1) values, as
    :meth:`~drake_mmimit.imitation.demonstration.Demonstration.reference` gives it) with each
    rise from 0 to 1 moved earlier by ``press_s``, rounded to the nearest of the reference's
    samples, never onto the sample after the fall before it; the falls stay. ``onsets``: when
    the teacher's keys went down (one per rise, on the breaks' clock, from the demonstration's
    key events): the lead is taken from them, not from the rises' samples, which lag the key
    by up to a sample (measured on the baseline: led from the samples and rounded down, the
    second note of F4 G4 sounded 0.24-0.29 s late on every seed, the first 0.05-0.11 s; rounded
    to the nearest, five notes of "Mary" 0.22-0.29 s late). With ``press_s`` 0, the same
    arrays."""
    if press_s == 0.0:
        return breaks, values
    on = values[0] > 0.5
    out = values.copy()
    rises = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    if onsets is not None and len(onsets) != len(rises):
        onsets = None  # the events do not pair with the samples' presses: lead from the samples
    for i, k in enumerate(rises):
        half = 0.5 * (breaks[k] - breaks[k - 1])
        down = breaks[k] if onsets is None else min(float(onsets[i]), breaks[k])
        earlier = (breaks < breaks[k]) & (breaks >= down - press_s - half - 1e-12)
        previous_on = np.flatnonzero(on[:k])
        if previous_on.size:  # a press never merges with the one before it
            earlier &= np.arange(len(breaks)) > previous_on[-1] + 1
        out[0, earlier] = 1.0
    return breaks, out


def read_ahead(breaks: np.ndarray, values: np.ndarray, lead_s: float, touch: np.ndarray | None = None) -> np.ndarray:
    """A zero-order-hold reference ((K+1,) breaks, (rows, K+1) values) read ``lead_s`` ahead on
    its own breaks: at each break the value it has ``lead_s`` later (the last one held past its
    end); with ``touch`` (a touch reference (1, K+1) on the same breaks, as read ahead) only
    where it is 0: in a press the reference stays at its own time, where the teacher pressed
    (read ahead, a visual reference in the press's last ``lead_s`` is the teacher's finger
    lifting, and aimed at the press's height it pulled the pad across its key: a black key
    released and struck again, in "black" at 60 beats a minute). With ``lead_s`` 0, the same
    array."""
    if lead_s == 0.0:
        return values
    # A lead of whole samples lands on a break: 1 ns of slack keeps rounding from reading one short.
    later = np.searchsorted(breaks, breaks + lead_s + 1e-9, side="right") - 1
    out = values[:, np.minimum(later, values.shape[1] - 1)]
    if touch is not None:
        pressed = touch[0] > 0.5
        out[:, pressed] = values[:, pressed]
    return out


def aim_where_pressed(values: np.ndarray, touch: np.ndarray, touch_led: np.ndarray) -> np.ndarray:
    """A visual reference ((rows, K+1) values on the touch reference's breaks) that, through
    each press (``touch`` 1) and on the samples where :func:`lead_touch_rises` turned the touch
    reference to 1 early before it (``touch_led`` 1, ``touch`` still 0), reads the value it has
    at that press's middle sample: the point where the teacher's fingertip pressed its key, once
    settled. Read at its own time before the press, it is the teacher's fingertip still above
    the key, and an aim that back-projects it to the press's height along the eye's ray lands
    behind the key, towards the black keys (measured on B4 C5 and D4 A4: the pad stalled short
    of sounding or struck twice). Read at the press's first sample, it is the fingertip still
    coming down when the key sounds before the press's bottom (a teacher pressing through the
    sounding point, heard on its beat): 0.1-0.9 px off where it settles (Mary at 60 beats a minute,
    ``benchmarks/teacher_timing.py``; 0 for most presses at 8.5 mm), and aimed there DiffIK's
    pad stalled short of sounding on the black keys (the black melody at 60 beats a minute: 0/5
    runs, 4/30 windows; aimed at the middle, with its lateral lead, 5/5: docs/results.md).
    Elsewhere, and with no press led early, the same values."""
    early = (touch_led[0] > 0.5) & (touch[0] <= 0.5)
    if not early.any():
        return values
    out = values.copy()
    rises, falls, settled = press_spans(touch[0])
    for rise, fall, middle in zip(rises, falls, settled, strict=True):
        out[:, rise:fall] = values[:, [middle]]
    for k in np.flatnonzero(early):
        after = int(np.searchsorted(rises, k, side="right"))  # the press this sample was led into
        if after < len(rises):
            out[:, k] = values[:, settled[after]]
    return out


def press_spans(touch: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The presses of a touch reference's samples ((K+1,), 1 while pressed, a press at the first
    or last sample included): each press's first sample, the sample after its last, and its
    middle sample (where :func:`aim_where_pressed` takes the teacher's fingertip as settled)."""
    on = np.asarray(touch) > 0.5
    rises = np.flatnonzero(on & ~np.r_[False, on[:-1]])
    falls = np.flatnonzero(on & ~np.r_[on[1:], False]) + 1
    return rises, falls, rises + (falls - rises) // 2
