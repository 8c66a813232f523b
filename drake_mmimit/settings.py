"""The imitation's settings as data (paper section II-B): which neighbours the range search
finds, how it combines them and how a press is made (:class:`SearchSettings`, by stage), and
the named variants measured side by side on the same datasets and demonstrations
(``benchmarks/imitation_variants.py``; the numbers behind them: docs/decisions.md).
``paper`` is the paper's variant: the paper's three modalities, first
half-strokes only, a radius of 0.3, w = pinv(S~) e, touch as a row.

Plain data with its own checks, below both the scenario (whose imitation defaults these
are) and the pure search that uses them; pure numpy.
"""

import copy
from dataclasses import dataclass, field

import numpy as np

from drake_mmimit.errors import ConfigError

SOLVERS = ("pinv", "nnls", "jacobian", "servo")


@dataclass
class LearningSettings:
    """Learning while playing (paper section III-B: when a search is void the robot "should
    go back to exploring"). Off by default (``enabled``).

    When a search is void, or the wanted displacement's norm has not fallen below
    (1 - ``stall_fraction``) of its best for ``stall_s`` seconds, the controller babbles
    ``probes`` small primitives around the current posture: each +v for ``half_stroke_s``
    seconds, then -v as long (so it returns), with v
    drawn uniformly within babbling's velocity ranges (``exploration.vmin_deg_s`` ...
    ``vmax_deg_s``) times ``scale`` and the held joints at 0. Each stroke's effect on the
    active rows, with its velocity scaled to babbling's half-stroke, becomes a column of S
    and A searched from the next tick on (both strokes when the variant searches returns),
    at most ``max_columns`` in a run. It never starts while the touch reference says a key
    should be down, and a probe stops (its strokes unrecorded) when that reference turns on.
    """

    enabled: bool = False
    stall_s: float = 2.0
    stall_fraction: float = 0.05
    probes: int = 2
    half_stroke_s: float = 0.6
    scale: float = 0.5
    max_columns: int = 40

    def validate(self, prefix: str = "") -> None:
        for name, low in (("probes", 1), ("max_columns", 1)):
            value = getattr(self, name)
            if int(value) != value or value < low:
                raise ConfigError(f"{prefix}{name}: expected a whole number >= {low}, got {value!r}")
        # Seconds, not control ticks: a change of rate is not a change of behaviour.
        for name in ("stall_s", "half_stroke_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and 0 < value <= 60.0):
                raise ConfigError(f"{prefix}{name}: expected seconds in (0, 60], got {value!r}")

        if not (np.isfinite(self.stall_fraction) and 0 <= self.stall_fraction < 1):
            raise ConfigError(f"{prefix}stall_fraction: expected in [0, 1), got {self.stall_fraction!r}")
        if not (np.isfinite(self.scale) and 0 < self.scale <= 1):
            raise ConfigError(f"{prefix}scale: expected in (0, 1] (of babbling's ranges), got {self.scale!r}")

    @staticmethod
    def ticks(seconds: float, period: float) -> int:
        """``seconds`` as whole control ticks of ``period`` (at least one)."""
        return max(1, int(round(seconds / period)))


NEAR = ("displacement", "posture")
PRESS_MODES = ("row", "phase")
PRESS_DIRECTIONS = ("teacher", "babbling")


@dataclass
class NeighbourSettings:
    """Which neighbours (stage 1 of the search, paper section II-B).

    ``radius``: r of the range search, in the normalised units of S; ``k_nearest`` > 0 takes
    the k nearest columns instead (then ``radius`` is unused). ``near``: what a column must be
    near: "displacement", its change near the wanted one (the paper's), or "posture", its
    stroke babbled near the current posture (the columns' start postures, recorded by the
    dataset: the local sensorimotor map there, wherever the wanted change points).
    ``include_return`` adds each primitive's return stroke (-v_i and its effect) as a column.
    ``row_weights`` maps a modality to the weight of its rows in the search and the solve
    (default 1; with ``near="posture"`` the search is over postures, and the weights act in the
    solve only).
    """

    radius: float = 0.3
    k_nearest: int = 0
    near: str = "displacement"
    include_return: bool = False
    row_weights: dict[str, float] = field(default_factory=dict)

    def validate(self, prefix: str = "") -> None:
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise ConfigError(f"{prefix}radius: expected a number > 0, got {self.radius!r}")
        if int(self.k_nearest) != self.k_nearest or self.k_nearest < 0:
            raise ConfigError(f"{prefix}k_nearest: expected a whole number >= 0, got {self.k_nearest!r}")
        if self.near not in NEAR:
            raise ConfigError(f"{prefix}near: expected one of {list(NEAR)}, got {self.near!r}")
        if self.near == "posture" and self.k_nearest < 1:
            raise ConfigError(
                f"{prefix}k_nearest: expected >= 1 with near 'posture' (a radius in posture is not "
                f"in the wanted change's units), got {self.k_nearest!r}"
            )
        for name, weight in self.row_weights.items():
            if not (np.isfinite(weight) and weight > 0):
                raise ConfigError(f"{prefix}row_weights[{name!r}]: expected a number > 0, got {weight!r}")


@dataclass
class SolveSettings:
    """Which solve (stage 2): ``solver`` "pinv" (w = pinv(S~) e by SVD, v* = A~ w: the
    paper's), "nnls" (w >= 0) or "jacobian" (the neighbours fit a local linear model S~ = M A~
    with a ``ridge``, and v* = M+ e: the least joint motion that makes the wanted change).
    ``gain`` scales the command (1: reach the wanted displacement in one control period).
    ``posture_gain`` (1/s, jacobian only): the null-space pull towards the start posture."""

    solver: str = "pinv"
    gain: float = 1.0
    rcond: float = 1e-6
    ridge: float = 1e-4
    posture_gain: float = 0.0

    def validate(self, prefix: str = "") -> None:
        if self.solver not in SOLVERS:
            raise ConfigError(f"{prefix}solver: expected one of {list(SOLVERS)}, got {self.solver!r}")
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise ConfigError(f"{prefix}gain: expected a number > 0, got {self.gain!r}")
        if not (np.isfinite(self.rcond) and 0 < self.rcond < 1):
            raise ConfigError(f"{prefix}rcond: expected a number in (0, 1), got {self.rcond!r}")
        if not (np.isfinite(self.ridge) and self.ridge >= 0):
            raise ConfigError(f"{prefix}ridge: expected a number >= 0, got {self.ridge!r}")
        if not (np.isfinite(self.posture_gain) and self.posture_gain >= 0):
            raise ConfigError(f"{prefix}posture_gain: expected a number >= 0 (1/s), got {self.posture_gain!r}")
        if self.posture_gain > 0 and self.solver != "jacobian":
            raise ConfigError(
                f"{prefix}posture_gain: expected 0 unless solver is 'jacobian', got {self.posture_gain!r}"
            )


@dataclass
class PressSettings:
    """How a press is made (stage 3). ``mode`` "row": touch is one more row of the wanted
    displacement, searched and solved like the others (the paper's: e_T = p~* - p~);
    ``hold_in_contact`` then holds still while touch is sensed where its reference wants it.
    "phase": the press is a phase of its own (:mod:`drake_mmimit.imitation.press`), made from
    the touch reference, the sensed touch and the key heard: follow the visual references
    (image point and depth), descend along the press direction (``direction`` "teacher": the
    way the teacher's references moved over the last ``lookback_s`` before its key sounded,
    when they went deeper; "babbling": the mean change of the strokes that made touch, less
    that of the strokes that lost it; the teacher's falls back on babbling's), at most
    ``approach_mm_s`` of depth until touch, then ``descent_mm_s`` until the key is heard; hold
    while it is wanted; lift at ``lift_mm_s`` until touch and sound are gone. A descent waits
    while the fingertip is more than ``lateral_tolerance_px`` off its reference across the press
    direction (and lifts to come again when it touched down twice that far off); it gives up
    and lifts when ``overshoot_mm`` deeper than the reference's depth with nothing heard. A
    touch counts only within ``contact_band_mm`` above the reference's depth (a touch sensed
    far above where the teacher's fingertip is is a wrong reading), and a lift ends above the
    reference's depth when nothing is heard. Deaf (``imitation.deaf``), a descent
    holds once it touches ``deaf_hold_mm`` deeper than the reference's depth."""

    mode: str = "row"
    hold_in_contact: bool = False
    direction: str = "teacher"
    lookback_s: float = 0.6
    approach_mm_s: float = 40.0
    descent_mm_s: float = 15.0
    lift_mm_s: float = 25.0
    lateral_tolerance_px: float = 3.0
    overshoot_mm: float = 6.0
    contact_band_mm: float = 12.0
    deaf_hold_mm: float = 1.5

    def validate(self, prefix: str = "") -> None:
        if self.mode not in PRESS_MODES:
            raise ConfigError(f"{prefix}mode: expected one of {list(PRESS_MODES)}, got {self.mode!r}")
        if self.hold_in_contact and self.mode != "row":
            raise ConfigError(f"{prefix}hold_in_contact: expected false with mode 'phase' (the phase holds itself)")
        if self.direction not in PRESS_DIRECTIONS:
            raise ConfigError(f"{prefix}direction: expected one of {list(PRESS_DIRECTIONS)}, got {self.direction!r}")
        limits = (
            ("approach_mm_s", 200.0),
            ("descent_mm_s", 200.0),
            ("lift_mm_s", 200.0),
            ("lookback_s", 5.0),
            ("lateral_tolerance_px", 50.0),
            ("overshoot_mm", 50.0),
            ("contact_band_mm", 100.0),
            ("deaf_hold_mm", 50.0),
        )
        for name, top in limits:
            value = getattr(self, name)
            if not (np.isfinite(value) and 0 < value <= top):
                raise ConfigError(f"{prefix}{name}: expected a number in (0, {top:g}], got {value!r}")


TOUCH_LEADS = ("none", "lag", "descent")
VISUAL_LEADS = ("none", "lag")


@dataclass
class ServoSettings:
    """The baseline's law on the learned models (``solve.solver`` "servo",
    :mod:`drake_mmimit.imitation.servo`).

    The fingertip's image point and depth are servoed at ``gain_per_s`` (1/s) towards their
    references read ahead, the references' own motion fed forward (``feedforward``; never
    downwards: onto a key the fingertip comes at its own gain), its touch reference's rises
    read earlier (``touch_lead``: "lag", by its depth loop's lag behind a descent it follows,
    1/``gain_per_s``; "descent", by its own loop's whole descent from the teacher's hover;
    "none"), at a tempo its image references read further ahead between presses
    (``visual_lead``: "lag", by 1/``gain_per_s``, at most half the teacher's move between keys:
    ``LearnedServoController.lateral_lead_s``; "none"), at most ``speed_margin`` times as fast
    as the teacher's fingertip
    moved at its fastest (never slower than ``min_lateral_px_s`` across the image and
    ``min_depth_mm_s`` in depth).

    Between notes it aims where the teacher's fingertip was, ``hover_mm`` higher while more
    than ``lateral_tolerance_px`` off it across the image. In a press it aims ``press_mm``
    deeper than the teacher's fingertip (and, with ``learn_offset``, than where its own
    fingertip sounded the keys before, on the mean), on towards the stop at ``onward_mm_s``
    while the key does not sound (never faster than that while touching a key unheard:
    pressed, not struck), at most ``overshoot_mm`` further; the key heard, still; no deeper
    while more than ``lateral_tolerance_px`` off its reference (a touch there, with none
    wanted, is lifted from). The start posture is pulled in the learned map's
    null space at ``posture_gain`` (1/s); ``damping``: the damped least squares', relative to
    the map's scale; ``max_joint_speed_deg_s``: the arm's velocity limit (the whole command
    scaled down to it)."""

    gain_per_s: float = 10.0
    feedforward: bool = True
    touch_lead: str = "none"
    visual_lead: str = "lag"
    hover_mm: float = 0.0
    press_mm: float = 1.5
    learn_offset: bool = True
    onward_mm_s: float = 40.0
    overshoot_mm: float = 10.0
    lateral_tolerance_px: float = 5.5
    speed_margin: float = 3.0
    min_lateral_px_s: float = 40.0
    min_depth_mm_s: float = 30.0
    posture_gain: float = 0.5
    damping: float = 0.05
    max_joint_speed_deg_s: float = 100.0

    def validate(self, prefix: str = "") -> None:
        limits = (
            ("gain_per_s", 0.0, 100.0, False),
            ("hover_mm", 0.0, 50.0, True),
            ("press_mm", 0.0, 20.0, True),
            ("onward_mm_s", 0.0, 200.0, False),
            ("overshoot_mm", 0.0, 50.0, True),
            ("lateral_tolerance_px", 0.0, 100.0, False),
            ("speed_margin", 0.0, 10.0, False),
            ("min_lateral_px_s", 0.0, 5000.0, False),
            ("min_depth_mm_s", 0.0, 2000.0, False),
            ("posture_gain", 0.0, 100.0, True),
            ("damping", 0.0, 1.0, True),
            ("max_joint_speed_deg_s", 0.0, 1000.0, False),
        )
        if self.touch_lead not in TOUCH_LEADS:
            raise ConfigError(f"{prefix}touch_lead: expected one of {list(TOUCH_LEADS)}, got {self.touch_lead!r}")
        if self.visual_lead not in VISUAL_LEADS:
            raise ConfigError(f"{prefix}visual_lead: expected one of {list(VISUAL_LEADS)}, got {self.visual_lead!r}")
        for name, low, top, zero in limits:
            value = getattr(self, name)
            ok = np.isfinite(value) and (low <= value if zero else low < value) and value <= top
            if not ok:
                bracket = "[" if zero else "("
                raise ConfigError(f"{prefix}{name}: expected a number in {bracket}{low:g}, {top:g}], got {value!r}")


@dataclass
class SearchSettings:
    """How the range search plays (paper section II-B), by stage: which ``neighbours``, which
    ``solve``, how a ``press`` is made. The defaults are the paper's variant: a radius of 0.3
    around the wanted change over the first half-strokes, w = pinv(S~) e, touch as a row."""

    neighbours: NeighbourSettings = field(default_factory=NeighbourSettings)
    solve: SolveSettings = field(default_factory=SolveSettings)
    press: PressSettings = field(default_factory=PressSettings)
    servo: ServoSettings = field(default_factory=ServoSettings)

    def validate(self, prefix: str = "") -> None:
        self.neighbours.validate(f"{prefix}neighbours.")
        self.solve.validate(f"{prefix}solve.")
        self.press.validate(f"{prefix}press.")
        self.servo.validate(f"{prefix}servo.")
        if self.solve.solver == "servo" and not (self.neighbours.near == "posture" and self.press.mode == "phase"):
            raise ConfigError(
                f"{prefix}solve.solver: 'servo' expects neighbours.near 'posture' and press.mode 'phase' "
                "(the local map at the posture; touch makes the phases, it is not a row)"
            )
        if self.press.mode == "phase" and "touch" in self.neighbours.row_weights:
            raise ConfigError(
                f"{prefix}neighbours.row_weights['touch']: expected none with press.mode 'phase' "
                "(touch makes the press's phase, it is not a row of the search)"
            )


PAPER_MODALITIES = ["proprioception", "vision", "touch"]
#: The playing fingertip's marker in place of the hand's centre as the imitated visual quantity.
FINGERTIP_MODALITIES = ["proprioception", "fingertip", "touch"]
#: The fingertip's marker and its depth from the eye.
DEPTH_MODALITIES = ["proprioception", "fingertip", "fingertip_depth", "touch"]


LOOKAHEADS = ("off", "learned")


@dataclass
class ImitationPreset:
    """The search settings, the imitated modalities and the lookahead of one named variant
    (``lookahead`` "off": the references read at their own time, the paper's; "learned": a
    lead learned from babbling, :mod:`drake_mmimit.imitation.timing`)."""

    search: SearchSettings
    modalities: list[str] = field(default_factory=lambda: list(PAPER_MODALITIES))
    lookahead: str = "off"

    def apply(self, imitation) -> None:
        """Sets an ``ImitationConfig``'s search, modalities and lookahead to this variant's (the
        one way a variant is chosen: the CLI, the experiments and the benchmarks call it)."""
        imitation.search = copy.deepcopy(self.search)
        imitation.modalities = list(self.modalities)
        imitation.lookahead = self.lookahead


def _knn20(**kwargs) -> NeighbourSettings:
    return NeighbourSettings(k_nearest=20, include_return=True, row_weights={"touch": 0.25}, **kwargs)


def _presets() -> dict[str, ImitationPreset]:
    """The named variants (the few that teach something; the rest were measured and retired,
    docs/decisions.md)."""
    learned = NeighbourSettings(k_nearest=20, near="posture", include_return=True)
    return {
        # The paper's: a radius of 0.3 around the wanted change, first half-strokes, pinv, the
        # hand's centre, touch as a row.
        "paper": ImitationPreset(SearchSettings()),
        # The 20 nearest changes with the return strokes, touch weighted 0.25, the fingertip's
        # marker: the default before the learned press (it pressed far too hard, docs/decisions.md).
        "knn20_fingertip": ImitationPreset(SearchSettings(_knn20()), list(FINGERTIP_MODALITIES)),
        # The learned press: the 20 columns babbled nearest the posture fit the local
        # sensorimotor map, the least joint motion makes the wanted change of the fingertip's
        # image point and depth, and the press is a phase of its own.
        "learned_press": ImitationPreset(
            SearchSettings(learned, SolveSettings(solver="jacobian"), PressSettings(mode="phase")),
            list(DEPTH_MODALITIES),
            "learned",
        ),
        # The baseline's law on the learned models: the local map at the posture as the
        # Jacobian, the teacher's fingertip as the keys' heights, phases only where a sense
        # decides (imitation/servo.py).
        "learned_servo": ImitationPreset(
            SearchSettings(learned, SolveSettings(solver="servo"), PressSettings(mode="phase")),
            list(DEPTH_MODALITIES),
            "learned",
        ),
        # The same press, its neighbours by the wanted change (the paper's search).
        "press_by_change": ImitationPreset(
            SearchSettings(
                NeighbourSettings(k_nearest=20, include_return=True),  # touch is not searched in a press phase
                SolveSettings(solver="jacobian"),
                PressSettings(mode="phase"),
            ),
            list(DEPTH_MODALITIES),
            "learned",
        ),
        # The learned map without the press phase: touch a row of the search again.
        "posture_map": ImitationPreset(
            SearchSettings(
                NeighbourSettings(k_nearest=20, near="posture", include_return=True, row_weights={"touch": 0.25}),
                SolveSettings(solver="jacobian"),
            ),
            list(DEPTH_MODALITIES),
            "learned",
        ),
    }


VARIANT_NAMES = tuple(_presets())

#: The default of ImitationConfig: the variant with the best strict score measured over keys it
#: was not tuned on (benchmarks/imitation_variants.py's tasks).
DEFAULT_VARIANT = "learned_press"


def variant_name(search: SearchSettings, modalities: list[str], lookahead: str | None = None) -> str:
    """The name of the variant these settings are, or "custom" when they are none of them."""
    for name, preset in _presets().items():
        same = preset.search == search and list(preset.modalities) == list(modalities)
        if same and (lookahead is None or preset.lookahead == lookahead):
            return name
    return "custom"


def Variant(name: str) -> ImitationPreset:
    """The named variant (a fresh copy)."""
    presets = _presets()
    if name not in presets:
        raise ConfigError(f"variant: expected one of {list(presets)}, got {name!r}")
    return presets[name]
