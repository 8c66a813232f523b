"""The imitation's settings as data (paper section II-B): how the range search finds
neighbours and how it combines them (:class:`SearchSettings`), and the named variants
measured side by side on the same datasets and demonstration
(``benchmarks/imitation_variants.py``; the numbers are in the closing notes of issues #8
and #14). ``paper`` is the paper's variant: the paper's three modalities, first
half-strokes only, a radius of 0.3, w = pinv(S~) e.

Plain data with its own checks, below both the scenario (whose imitation defaults these
are) and the pure search that uses them; pure numpy.
"""

from dataclasses import dataclass, field

import numpy as np

from drake_mmimit.errors import ConfigError

SOLVERS = ("pinv", "nnls", "jacobian")


@dataclass
class LearningSettings:
    """Learning while playing (paper section III-B: when a search is void the robot "should
    go back to exploring"; #17). Off by default (``enabled``).

    When a search is void, or the wanted displacement's norm has not fallen below
    (1 - ``stall_fraction``) of its best for ``stall_ticks`` control ticks (2 s at 5 Hz), the
    controller babbles ``probes`` small primitives around the current posture: each
    +v for ``half_stroke_ticks`` control ticks, then -v as long (so it returns), with v
    drawn uniformly within babbling's velocity ranges (``exploration.vmin_deg_s`` ...
    ``vmax_deg_s``) times ``scale`` and the held joints at 0. Each stroke's effect on the
    active rows, with its velocity scaled to babbling's half-stroke, becomes a column of S
    and A searched from the next tick on (both strokes when the variant searches returns),
    at most ``max_columns`` in a run. It never starts while the touch reference says a key
    should be down, and a probe stops (its strokes unrecorded) when that reference turns on.
    """

    enabled: bool = False
    stall_ticks: int = 10
    stall_fraction: float = 0.05
    probes: int = 2
    half_stroke_ticks: int = 3
    scale: float = 0.5
    max_columns: int = 40

    def validate(self, prefix: str = "") -> None:
        for name, low in (("stall_ticks", 1), ("probes", 1), ("half_stroke_ticks", 1), ("max_columns", 1)):
            value = getattr(self, name)
            if int(value) != value or value < low:
                raise ConfigError(f"{prefix}{name}: expected a whole number >= {low}, got {value!r}")
        if not (np.isfinite(self.stall_fraction) and 0 <= self.stall_fraction < 1):
            raise ConfigError(f"{prefix}stall_fraction: expected in [0, 1), got {self.stall_fraction!r}")
        if not (np.isfinite(self.scale) and 0 < self.scale <= 1):
            raise ConfigError(f"{prefix}scale: expected in (0, 1] (of babbling's ranges), got {self.scale!r}")


@dataclass
class SearchSettings:
    """How neighbours are found and combined (defaults: the paper's variant, section II-B).

    ``radius``: r of the range search, in the normalised units of S. ``k_nearest`` > 0
    takes the k nearest columns instead (then ``radius`` is unused). ``include_return``
    adds each primitive's return stroke (-v_i and its effect) as a column. ``row_weights``
    maps a modality to the weight of its rows in the search and the solve (default 1).
    ``solver``: "pinv" (w = pinv(S~) e by SVD), "nnls" (w >= 0) or "jacobian" (v = M+ e
    with M = S~ A~' (A~ A~' + ridge I)^-1). ``gain`` scales the command (1: reach the
    wanted displacement in one control period). ``posture_gain`` (1/s, jacobian only): the
    null-space pull towards the start posture. ``hold_in_contact``: while touch is sensed
    and its reference says the key should be down, the controller holds still (a key
    pressed where it should be is not corrected sideways).
    """

    radius: float = 0.3
    k_nearest: int = 0
    include_return: bool = False
    row_weights: dict[str, float] = field(default_factory=dict)
    solver: str = "pinv"
    gain: float = 1.0
    rcond: float = 1e-6
    ridge: float = 1e-4
    posture_gain: float = 0.0
    hold_in_contact: bool = False

    def validate(self, prefix: str = "") -> None:
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise ConfigError(f"{prefix}radius: expected a number > 0, got {self.radius!r}")
        if int(self.k_nearest) != self.k_nearest or self.k_nearest < 0:
            raise ConfigError(f"{prefix}k_nearest: expected a whole number >= 0, got {self.k_nearest!r}")
        if self.solver not in SOLVERS:
            raise ConfigError(f"{prefix}solver: expected one of {list(SOLVERS)}, got {self.solver!r}")
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise ConfigError(f"{prefix}gain: expected a number > 0, got {self.gain!r}")
        if not (np.isfinite(self.ridge) and self.ridge >= 0):
            raise ConfigError(f"{prefix}ridge: expected a number >= 0, got {self.ridge!r}")
        if not (np.isfinite(self.posture_gain) and self.posture_gain >= 0):
            raise ConfigError(f"{prefix}posture_gain: expected a number >= 0 (1/s), got {self.posture_gain!r}")
        if self.posture_gain > 0 and self.solver != "jacobian":
            raise ConfigError(
                f"{prefix}posture_gain: expected 0 unless solver is 'jacobian', got {self.posture_gain!r}"
            )
        for name, weight in self.row_weights.items():
            if not (np.isfinite(weight) and weight > 0):
                raise ConfigError(f"{prefix}row_weights[{name!r}]: expected a number > 0, got {weight!r}")


PAPER_MODALITIES = ["proprioception", "vision", "touch"]
WITH_ORIENTATION = [*PAPER_MODALITIES, "orientation"]
#: The playing fingertip's marker in place of the hand's centre as the imitated visual quantity.
FINGERTIP_MODALITIES = ["proprioception", "fingertip", "touch"]


@dataclass
class ImitationPreset:
    """The search settings and the imitated modalities of one named variant."""

    search: SearchSettings
    modalities: list[str] = field(default_factory=lambda: list(PAPER_MODALITIES))


def _jacobian(**kwargs) -> SearchSettings:
    return SearchSettings(k_nearest=30, include_return=True, row_weights={"touch": 0.25}, solver="jacobian", **kwargs)


def _presets() -> dict[str, ImitationPreset]:
    return {
        "paper": ImitationPreset(SearchSettings(radius=0.3)),
        "return": ImitationPreset(SearchSettings(radius=0.3, include_return=True)),
        "knn20": ImitationPreset(SearchSettings(k_nearest=20, include_return=True, row_weights={"touch": 0.25})),
        "knn20_orientation": ImitationPreset(
            SearchSettings(k_nearest=20, include_return=True, row_weights={"touch": 0.25}), list(WITH_ORIENTATION)
        ),
        "nnls": ImitationPreset(SearchSettings(radius=0.3, include_return=True, solver="nnls")),
        "jacobian": ImitationPreset(_jacobian()),
        "jacobian_posture": ImitationPreset(_jacobian(posture_gain=1.0)),
        "jacobian_orientation": ImitationPreset(_jacobian(), list(WITH_ORIENTATION)),
        "jacobian_posture_orientation": ImitationPreset(_jacobian(posture_gain=1.0), list(WITH_ORIENTATION)),
        "jacobian_hold": ImitationPreset(_jacobian(hold_in_contact=True)),
        "fingertip": ImitationPreset(_jacobian(), list(FINGERTIP_MODALITIES)),
        "fingertip_hold": ImitationPreset(_jacobian(hold_in_contact=True), list(FINGERTIP_MODALITIES)),
        "knn20_fingertip": ImitationPreset(
            SearchSettings(k_nearest=20, include_return=True, row_weights={"touch": 0.25}), list(FINGERTIP_MODALITIES)
        ),
        "knn20_fingertip_hold": ImitationPreset(
            SearchSettings(k_nearest=20, include_return=True, row_weights={"touch": 0.25}, hold_in_contact=True),
            list(FINGERTIP_MODALITIES),
        ),
    }


VARIANT_NAMES = tuple(_presets())

#: The default of ImitationConfig: the variant with the best strict score on the two-key task
#: over exploration seeds 0-9 at N = 50 (benchmarks/imitation_variants.py, issue #14): the 20
#: nearest columns (return strokes, touch weighted 0.25), w = pinv(S~) e, imitating the
#: fingertip's marker in place of the hand's centre. It measured 1/10 note-accurate, 6/20
#: windows right, pooled key F1 0.50; the former default, "jacobian" on the hand's centre,
#: 0/10, 0/20, 0.21; "paper" 0/10, 1/20, 0.15.
DEFAULT_VARIANT = "knn20_fingertip"


def variant_name(search: SearchSettings, modalities: list[str]) -> str:
    """The name of the variant these settings are, or "custom" when they are none of them."""
    for name, preset in _presets().items():
        if preset.search == search and list(preset.modalities) == list(modalities):
            return name
    return "custom"


def Variant(name: str) -> ImitationPreset:
    """The named variant (a fresh copy)."""
    presets = _presets()
    if name not in presets:
        raise ConfigError(f"variant: expected one of {list(presets)}, got {name!r}")
    return presets[name]
