"""Named solver variants of the imitation controller, measured side by side on the same
datasets and demonstration (see the closing notes of issue #8 and
``benchmarks/imitation_variants.py``). ``paper`` is the paper's variant (section II-B):
first half-strokes only, a radius, w = pinv(S~) e."""

from drake_mmimit.errors import ConfigError
from drake_mmimit.imitation.search import SearchSettings


def _variants() -> dict[str, SearchSettings]:
    return {
        "paper": SearchSettings(radius=0.3),
        "return": SearchSettings(radius=0.3, include_return=True),
        "knn20": SearchSettings(k_nearest=20, include_return=True, row_weights={"touch": 0.25}),
        "knn30": SearchSettings(k_nearest=30, include_return=True, row_weights={"touch": 0.25}),
        "nnls": SearchSettings(radius=0.3, include_return=True, solver="nnls"),
        "jacobian": SearchSettings(k_nearest=30, include_return=True, row_weights={"touch": 0.25}, solver="jacobian"),
        "jacobian_posture": SearchSettings(
            k_nearest=30, include_return=True, row_weights={"touch": 0.25}, solver="jacobian", posture_gain=1.0
        ),
    }


VARIANT_NAMES = tuple(_variants())


def Variant(name: str) -> SearchSettings:
    """The SearchSettings of the named variant (a fresh copy)."""
    variants = _variants()
    if name not in variants:
        raise ConfigError(f"variant: expected one of {list(variants)}, got {name!r}")
    return variants[name]
