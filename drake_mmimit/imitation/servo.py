"""The baseline's control law on learned models (paper II-B's imitation on-the-fly, played as
a servo), pure numpy/scipy: no pydrake, no model of the robot, the camera or the keyboard.

The model-based baseline (:mod:`drake_mmimit.imitation.diffik`) plays at a tempo with one law:
the references read ahead by the loop's own lag, a gain per second with bounded speeds, a
target height switched by the touch reference, the held joint still, the joint limits kept and
a posture pulled in the null space of the task. It needs two models: a Jacobian from joint
motion to the tracked point, and where the keys are. The robot learned both while babbling and
watching:

- **the Jacobian**: the columns babbled nearest the posture fit a local map from joint
  velocity to the change of the fingertip's image point and depth (S~ = M A~, as the learned
  press's solve does): a visual-motor Jacobian estimated from observed motion, as uncalibrated
  visual servoing does (Jagersand and Nelson, 1996). It is refitted only when the neighbours
  change.
- **the keys' heights**: the teacher's own fingertip as the eye saw it. Between notes the
  fingertip aims where the teacher's was (a pianist's centimetre above the keys), ``hover_mm``
  higher; in a press (the touch reference on) at the teacher's depth ``press_mm`` deeper.

Phases remain only where a sense must decide (:func:`next_phase`): the key heard while wanted,
hold; a touch or a note where none is wanted, lift; a press that reaches its aim without
sounding goes on towards the stop, at most ``overshoot_mm`` further.

Units: the dataset's normalised spaces in (image point / frame size, depth / its range), rad/s
out; the settings in px, mm and seconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.imitation.neighbours import NearestColumns
from drake_mmimit.imitation.search import QUERY_THREADS, limit_query_threads
from drake_mmimit.settings import ServoSettings

FOLLOW = 0
PRESS = 1
HOLD = 2
LIFT = 3
PHASE_NAMES = ("follow", "press", "hold", "lift")

#: The normalised posture kept this far inside each joint's limits (the joint limits kept).
LIMIT_MARGIN = 0.02
#: How long the teacher's fingertip is looked at before its key goes down for its hover (s).
HOVER_LOOKBACK_S = 1.0


@dataclass(frozen=True)
class TeacherPace:
    """What the demonstration shows of how the teacher plays: its fingertip's fastest speed
    across the image (px/s) and in depth (mm/s), and how far it came down onto a key (mm of
    depth from its hover to the key going down, the median over its presses)."""

    lateral_px_s: float
    depth_mm_s: float
    descent_mm: float


def teacher_pace(
    times: np.ndarray,
    fingertip: np.ndarray,
    depth: np.ndarray,
    touch: np.ndarray,
    image_size: tuple[float, float],
    depth_mm_per_unit: float,
    valid: np.ndarray | None = None,
) -> TeacherPace:
    """The :class:`TeacherPace` of a demonstration's samples: ``times`` (T,) s, ``fingertip``
    (T, 2) and ``depth`` (T,) normalised, ``touch`` (T,) in {0, 1}, ``valid`` (T,) where the
    fingertip was seen. Speeds from consecutive valid samples, each the fastest over two
    sample periods (a sample's noise is not a speed)."""
    t = np.asarray(times, float)
    ok = np.ones(len(t), bool) if valid is None else np.asarray(valid) > 0.5
    px = np.asarray(fingertip, float)[ok] * np.asarray(image_size, float)
    mm = np.asarray(depth, float)[ok] * depth_mm_per_unit
    tv = t[ok]
    if len(tv) < 3:
        raise DatasetError("fingertip_valid: expected at least three samples of the teacher's fingertip")
    dt = tv[2:] - tv[:-2]
    lateral = float(np.max(np.hypot(*(px[2:] - px[:-2]).T) / dt))
    vertical = float(np.max(np.abs(mm[2:] - mm[:-2]) / dt))
    on = np.asarray(touch, float)[ok] > 0.5
    rises = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    descents = []
    for k in rises:
        before = (tv >= tv[k] - HOVER_LOOKBACK_S) & (tv < tv[k])
        if before.any():
            descents.append(mm[k] - mm[before].min())
    descent = float(np.median(descents)) if descents else 0.0
    return TeacherPace(lateral, vertical, max(descent, 0.0))


def next_phase(phase: int, *, touch_reference: bool, touching: bool, heard: bool, far_off: bool) -> int:
    """The phase after this tick's senses: only what a sense must decide. ``far_off``: the
    fingertip is more than the lateral tolerance off its reference in the image (a key
    touched there is a neighbour)."""
    contact = touching or heard
    if phase == FOLLOW:
        if touch_reference:
            return PRESS
        return LIFT if contact and far_off else FOLLOW
    if phase == PRESS:
        if not touch_reference:
            return LIFT if contact else FOLLOW
        return HOLD if heard else PRESS
    if phase == HOLD:
        return HOLD if touch_reference else LIFT
    # LIFT: until neither touch nor sound is left
    if contact:
        return LIFT
    return PRESS if touch_reference else FOLLOW


class ServoState:
    """The servo's state between ticks, as named views into the arrays the caller keeps
    (a LeafSystem's discrete state groups): ``phase`` (1), ``aim`` (the press's depth aim, 1),
    ``reference`` (the last tick's reference, 3), ``posture`` (the posture the null space
    pulls to, J), ``started`` (1: 0 before the first tick), ``offset`` (how much deeper than
    the teacher's fingertip its own has sounded its keys, and on how many presses: 2)."""

    def __init__(self, phase, aim, reference, posture, started, offset):
        self.phase, self.aim, self.reference, self.posture, self.started = phase, aim, reference, posture, started
        self.offset = offset

    @staticmethod
    def sizes(J: int) -> dict[str, int]:
        return {"phase": 1, "aim": 1, "reference": 3, "posture": J, "started": 1, "offset": 2}


class LearnedServo:
    """The servo over a babbled dataset's columns (see the module doc), one tick at a time,
    with its workspace made once.

    ``starts`` (J, N): the normalised posture each column's stroke started from; ``S`` (3, N):
    its change of the fingertip's image point and depth over the half-stroke ``half_stroke_s``
    (d/2); ``A`` (J, N): its joint velocities (rad/s). ``held``: the joints kept still;
    ``span``: each joint's range (rad: the normalisation's); ``image_size`` (px) and
    ``depth_mm_per_unit``: the senses' units; ``pace``: the teacher's
    (:func:`teacher_pace`); ``max_joint_speed``: the arm's velocity limit (rad/s)."""

    def __init__(
        self,
        starts: np.ndarray,
        S: np.ndarray,
        A: np.ndarray,
        *,
        half_stroke_s: float,
        period: float,
        held: Sequence[int],
        span: np.ndarray,
        image_size: tuple[float, float],
        depth_mm_per_unit: float,
        pace: TeacherPace,
        settings: ServoSettings,
        max_joint_speed: float,
        k: int = 20,
        ridge: float = 1e-4,
    ):
        settings.validate("servo.")
        starts, S, A = (np.ascontiguousarray(a, float) for a in (starts, S, A))
        J, N = A.shape
        if S.shape != (3, N) or starts.shape != (J, N):
            raise DatasetError(f"columns: expected S (3, {N}) and starts ({J}, {N}), got {S.shape} and {starts.shape}")
        if N < 1 or not (np.isfinite(S).all() and np.isfinite(A).all() and np.isfinite(starts).all()):
            raise DatasetError("columns: expected at least one finite babbled column")
        if not (np.isfinite(period) and period > 0 and np.isfinite(half_stroke_s) and half_stroke_s > 0):
            raise ConfigError(f"period, half_stroke_s: expected seconds > 0, got {period!r}, {half_stroke_s!r}")
        self.settings, self.pace = settings, pace
        self.J, self.N, self.period = J, N, float(period)
        self.k = min(int(k), N)
        self.ridge = float(ridge)
        self.half_stroke_s = float(half_stroke_s)
        self.free = np.array([j for j in range(J) if j not in set(int(h) for h in held)], dtype=np.intp)
        self.span = np.asarray(span, float)
        self.max_joint_speed = float(max_joint_speed)
        self._S, self._A = S, A
        limit_query_threads(QUERY_THREADS)  # one query of one point: OpenMP's team costs more than it saves
        self._nearest = NearestColumns(starts.T, self.k)  # asked again only when the answer can change
        # The senses' units: one normalised unit of each row in px or mm.
        self.units = np.array([float(image_size[0]), float(image_size[1]), float(depth_mm_per_unit)])
        self.per_mm = 1.0 / float(depth_mm_per_unit)
        # The speeds bounded per second: as fast as the teacher's fingertip at its fastest, never
        # slower than the floor (a slow piece's teacher barely moves).
        self.lateral_px_s = max(settings.speed_margin * pace.lateral_px_s, settings.min_lateral_px_s)
        self.depth_mm_s = max(settings.speed_margin * pace.depth_mm_s, settings.min_depth_mm_s)
        # At most the whole error closed in one period (a slower loop cannot take a higher gain).
        self.gain_per_s = min(settings.gain_per_s, 1.0 / self.period)
        # Workspace, made once.
        self._fitted_at = 0  # the neighbour list's changes the map was fitted at (none yet)
        self._M = np.zeros((3, J))
        self._Mf = np.zeros((3, len(self.free)))
        self._Mf_pinv = np.zeros((len(self.free), 3))
        self._null = np.zeros((len(self.free), len(self.free)))
        self.target = np.zeros(3)
        self.V = np.zeros(3)
        self.v = np.zeros(J)
        self._ff = np.zeros(3)
        Jf = len(self.free)
        self._pull, self._posture, self._q = np.zeros(Jf), np.zeros(Jf), np.zeros(Jf)
        self._span = self.span[self.free].copy()
        self._vf, self._vn = np.zeros(Jf), np.zeros(Jf)
        self._lo, self._hi = np.zeros(J), np.zeros(J)
        self.neighbours = 0
        self.fits = 0  # how often the local map was fitted (once per change of neighbours)

    @property
    def neighbour_list(self) -> NearestColumns:
        """The k nearest postures kept between ticks (its ``calls``, ``queries``, ``changes``)."""
        return self._nearest

    # -- the learned Jacobian ------------------------------------------------------------
    def _fit(self, q: np.ndarray) -> None:
        """The local map at posture ``q`` from the k columns babbled nearest it (refitted only
        when they change), its free joints' damped pseudo-inverse and null space."""
        idx = self._nearest(q)
        if self._nearest.changes == self._fitted_at:
            return
        self._fitted_at = self._nearest.changes
        self.fits += 1
        S, A = self._S[:, idx], self._A[:, idx]
        # S~ = M A~ in least squares with a ridge: M^T = (A~ A~^T + ridge I)^-1 A~ S~^T.
        G = A @ A.T
        G.flat[:: self.J + 1] += self.ridge
        self._M[:] = cho_solve(cho_factor(G), A @ S.T).T
        # Per second: a joint velocity v moves the rows by M v over a half-stroke.
        Mf = self._M[:, self.free] / self.half_stroke_s
        self._Mf[:] = Mf
        # Damped least squares, in the rows' own units (px, px, mm) so that no row dominates.
        Mu = Mf * self.units[:, None]
        H = Mu @ Mu.T
        H.flat[::4] += self.settings.damping**2 * max(1.0, float(np.trace(H)) / 3.0)
        self._Mf_pinv[:] = (cho_solve(cho_factor(H), Mu)).T * self.units[None, :]
        self._null[:] = -self._Mf_pinv @ Mf
        self._null.flat[:: len(self.free) + 1] += 1.0

    # -- one tick ------------------------------------------------------------------------
    def step(
        self,
        state: ServoState,
        q: np.ndarray,
        s: np.ndarray,
        r: np.ndarray,
        *,
        touch_reference: bool,
        touching: bool,
        heard: bool,
        out: np.ndarray,
    ) -> int:
        """The joint velocities (rad/s, into ``out``) for the next period at posture ``q`` (J,
        normalised) with the fingertip at ``s`` and its reference ``r`` (image point and depth,
        normalised, 3 each); the phase, kept in ``state`` (updated)."""
        cfg = self.settings
        if state.started[0] < 0.5:
            state.reference[:] = r
            state.posture[:] = q
            state.phase[0] = FOLLOW
            state.started[0] = 1.0
        lateral_px = float(np.hypot((r[0] - s[0]) * self.units[0], (r[1] - s[1]) * self.units[1]))
        before = int(state.phase[0])
        phase = next_phase(
            before,
            touch_reference=touch_reference,
            touching=touching,
            heard=heard,
            far_off=lateral_px > cfg.lateral_tolerance_px,
        )
        state.phase[0] = phase
        if phase == HOLD:  # the key heard where it is wanted: still (the arm's servo holds it down)
            if before != HOLD and self.settings.learn_offset:
                # Where its own fingertip sounds a key against where the teacher's did: its
                # marker is not the teacher's, nor is its finger held alike (a running mean).
                n = state.offset[1] + 1.0
                state.offset[0] += (s[2] - r[2] - state.offset[0]) / n
                state.offset[1] = n
            out[:] = 0.0
            state.reference[:] = r
            return phase
        self._fingertip_velocity(state, s, r, phase, before, lateral_px, touching, heard)
        self._joint_velocity(state, q, out)
        return phase

    def _aim(self, state: ServoState, s, r, phase: int, before: int, lateral_px: float, touching, heard) -> None:
        """Where the fingertip should be (``target``) following or pressing: the teacher's
        fingertip, at its depth (following) or deeper (pressing: on towards the stop while
        the key does not sound)."""
        cfg, target = self.settings, self.target
        target[:] = r
        if phase == FOLLOW:
            target[2] += state.offset[0]
            if lateral_px > cfg.lateral_tolerance_px:  # moving across: higher, clear of the keys passed
                target[2] -= cfg.hover_mm * self.per_mm
            if heard:  # a note sounding early on its own key: no deeper (struck twice when lifted)
                target[2] = min(target[2], s[2])
            return
        aim = r[2] + state.offset[0] + cfg.press_mm * self.per_mm
        if before != PRESS:
            state.aim[0] = aim
        state.aim[0] = max(state.aim[0], aim)
        if touching or s[2] >= state.aim[0] - 0.5 * self.per_mm:  # on the key or at its aim, unheard
            deepest = r[2] + state.offset[0] + (cfg.press_mm + cfg.overshoot_mm) * self.per_mm
            state.aim[0] = min(state.aim[0] + cfg.onward_mm_s * self.per_mm * self.period, deepest)
        target[2] = state.aim[0]
        if touching or heard:  # on a key: no sliding across it
            target[0], target[1] = s[0], s[1]
        elif lateral_px > cfg.lateral_tolerance_px:  # not over its key yet: no deeper
            target[2] = min(target[2], s[2])

    def _fingertip_velocity(self, state: ServoState, s, r, phase, before, lateral_px, touching, heard) -> None:
        """The fingertip's wanted velocity ``V`` (normalised per second): straight up in a
        lift; else the gain on the error to its aim plus the reference's own motion fed
        forward; bounded across the image and in depth."""
        cfg, T, V = self.settings, self.period, self.V
        contact = touching or heard
        if phase == LIFT:
            # Straight up off the key at the teacher's pace, no sliding across it.
            V[0] = V[1] = 0.0
            V[2] = -self.depth_mm_s * self.per_mm
        else:
            self._aim(state, s, r, phase, before, lateral_px, touching, heard)
            np.subtract(self.target, s, out=V)
            V *= self.gain_per_s
            if cfg.feedforward:
                ff = self._ff
                np.subtract(r, state.reference, out=ff)
                ff /= T
                # Down onto a key the fingertip comes at its own gain, slowing towards its aim
                # (the teacher's descent fed forward strikes the key at the teacher's speed),
                # and the image point with it: a descent moves the teacher's image point too
                # (the eye looks down at it), which fed forward alone would move the hand across.
                if ff[2] > 0.0:
                    ff[:] = 0.0
                if phase == PRESS:
                    ff[2] = 0.0
                    if contact or before != PRESS:  # on a key; or the reference's jump to where it pressed
                        ff[:2] = 0.0
                V += ff
        state.reference[:] = r
        if touching and phase in (FOLLOW, PRESS):  # on a key, not yet heard: pressed, not struck
            V[2] = min(V[2], cfg.onward_mm_s * self.per_mm)
        # Speeds bounded per second, across the image and in depth.
        lateral = float(np.hypot(V[0] * self.units[0], V[1] * self.units[1]))
        if lateral > self.lateral_px_s:
            V[:2] *= self.lateral_px_s / lateral
        depth_mm_s = abs(V[2]) * self.units[2]
        if depth_mm_s > self.depth_mm_s:
            V[2] *= self.depth_mm_s / depth_mm_s

    def _joint_velocity(self, state: ServoState, q: np.ndarray, out: np.ndarray) -> None:
        """The joints (rad/s, into ``out``) that make ``V``: the learned map's damped inverse on
        the free joints, the posture pulled in its null space, the held joints still; the joint
        limits kept (the normalised posture within its margin one period from now) and the
        arm's velocity limit (the whole command scaled: its direction kept)."""
        T = self.period
        self._fit(q)
        self.neighbours = self.k
        v = self.v
        v[:] = 0.0
        pull = self._pull
        np.take(state.posture, self.free, out=self._posture)
        np.take(q, self.free, out=self._q)
        np.subtract(self._posture, self._q, out=pull)
        np.multiply(self.settings.posture_gain, pull, out=pull)
        np.multiply(pull, self._span, out=pull)
        np.matmul(self._Mf_pinv, self.V, out=self._vf)
        np.matmul(self._null, pull, out=self._vn)
        np.add(self._vf, self._vn, out=self._vf)
        v[self.free] = self._vf
        lo, hi = self._lo, self._hi
        np.subtract(LIMIT_MARGIN, q, out=lo)
        np.multiply(lo, self.span, out=lo)
        np.divide(lo, T, out=lo)
        np.minimum(lo, 0.0, out=lo)
        np.subtract(1.0 - LIMIT_MARGIN, q, out=hi)
        np.multiply(hi, self.span, out=hi)
        np.divide(hi, T, out=hi)
        np.maximum(hi, 0.0, out=hi)
        np.clip(v, lo, hi, out=v)
        fastest = float(np.max(np.abs(v)))
        if fastest > self.max_joint_speed:
            v *= self.max_joint_speed / fastest
        out[:] = v

    def press_lead_s(self) -> float:
        """How much earlier than the other references the touch reference's rises are read
        (s), as ``touch_lead`` says: "lag", the lag of its depth loop behind a descent it
        follows (1/gain: the descent is not fed forward); "descent", its own loop, tick by tick,
        from the teacher's hover (``hover_mm`` higher) down to where the teacher's key went
        down, aimed ``press_mm`` past it; "none"."""
        cfg, T = self.settings, self.period
        if cfg.touch_lead == "none" or self.pace.descent_mm <= 0:
            return 0.0
        if cfg.touch_lead == "lag":
            return 1.0 / self.gain_per_s
        z, ticks = -(self.pace.descent_mm + cfg.hover_mm), 0
        while z < 0.0 and ticks < 1000:
            z += T * min(self.gain_per_s * (cfg.press_mm - z), self.depth_mm_s)
            ticks += 1
        return ticks * T
