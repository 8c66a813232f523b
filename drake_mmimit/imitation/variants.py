"""Named variants of the imitation controller, measured side by side on the same datasets
and demonstration (``benchmarks/imitation_variants.py``; the numbers are in the closing
notes of issue #8). ``paper`` is the paper's variant (section II-B): the paper's three
modalities, first half-strokes only, a radius of 0.3, w = pinv(S~) e."""

from dataclasses import dataclass, field

from drake_mmimit.errors import ConfigError
from drake_mmimit.imitation.search import SearchSettings

PAPER_MODALITIES = ["proprioception", "vision", "touch"]
WITH_ORIENTATION = [*PAPER_MODALITIES, "orientation"]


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
    }


VARIANT_NAMES = tuple(_presets())

#: The default of ImitationConfig: the variant that measured best on the two-key task over
#: exploration seeds 0-9 at N = 50 (most successes without leaving the held joint's 5 deg).
DEFAULT_VARIANT = "jacobian"


def Variant(name: str) -> ImitationPreset:
    """The named variant (a fresh copy)."""
    presets = _presets()
    if name not in presets:
        raise ConfigError(f"variant: expected one of {list(presets)}, got {name!r}")
    return presets[name]
