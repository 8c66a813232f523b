"""Touch from the fingertip skin (paper section II-A, "Touch data"). Pure numpy, no pydrake.

p_l in {0, 1} per taxel (l = 1..60); p = mean of the 60; p~ = p filtered over a window
against blinking, then thresholded to {0, 1}.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_mmimit.errors import ConfigError, InputFileError

FINGERTIP_TAXELS = 60


@dataclass(frozen=True)
class TaxelTable:
    """Taxel centres and normals in the hand frame, with the part each sits on."""

    parts: tuple[str, ...]  # "index", ..., "thumb", "palm"
    positions: np.ndarray  # (L, 3) m
    normals: np.ndarray  # (L, 3)
    radii: np.ndarray  # (L,) m
    pressure: np.ndarray  # (L,) bool: False for the palm's thermal pads

    @staticmethod
    def load(path: str | Path) -> TaxelTable:
        path = Path(path)
        if not path.is_file():
            raise InputFileError(f"taxel table: {path} does not exist")
        with path.open() as f:
            rows = list(csv.DictReader(f))
        expected = ["index", "part", "x", "y", "z", "nx", "ny", "nz", "radius", "kind"]
        if not rows or list(rows[0].keys()) != expected:
            raise InputFileError(f"taxel table {path}: expected columns {expected}")
        return TaxelTable(
            parts=tuple(r["part"] for r in rows),
            positions=np.array([[float(r[k]) for k in ("x", "y", "z")] for r in rows]),
            normals=np.array([[float(r[k]) for k in ("nx", "ny", "nz")] for r in rows]),
            radii=np.array([float(r["radius"]) for r in rows]),
            pressure=np.array([r["kind"] == "pressure" for r in rows]),
        )

    def select(self, include_palm: bool) -> TaxelTable:
        n = len(self.parts) if include_palm else FINGERTIP_TAXELS
        return TaxelTable(self.parts[:n], self.positions[:n], self.normals[:n], self.radii[:n], self.pressure[:n])


def taxel_activation(
    contact_points_H: np.ndarray, contact_parts: list[str], table: TaxelTable, out: np.ndarray | None = None
) -> np.ndarray:
    """p_l: 1 for each taxel with a contact point on its own part within its radius.

    ``contact_points_H`` (M, 3) in the hand frame, ``contact_parts`` the part each point is
    on (the fingertip or palm geometry it touched).
    """
    active = np.zeros(len(table.parts), bool) if out is None else out
    active[:] = False
    parts = np.asarray(table.parts)
    for p, part in zip(np.asarray(contact_points_H).reshape(-1, 3), contact_parts, strict=True):
        on_part = parts == part
        d = np.linalg.norm(table.positions - p, axis=1)
        active |= on_part & (d <= table.radii) & table.pressure
    return active


def blink(active: np.ndarray, probability: float, rng: np.random.Generator) -> np.ndarray:
    """The skin's blinking: each taxel flips with ``probability`` (independently)."""
    if probability <= 0:
        return active
    return active ^ (rng.random(active.shape) < probability)


class WindowFilter:
    """Moving mean over the last ``window`` samples, then a threshold: the paper's p~.

    One rule, used by the TactileBinarizer tick by tick (:meth:`push` on a buffer the
    system keeps in its Context) and by :meth:`filter` over a whole series. Causal: until
    ``window`` samples have been seen, the mean is over what there is.
    """

    def __init__(self, window: int, threshold: float):
        if int(window) != window or int(window) < 1:
            raise ConfigError(f"window: expected a whole number >= 1 of samples, got {window}")
        if not 0 < threshold < 1:
            raise ConfigError(f"threshold: expected in (0, 1), got {threshold}")
        self.window = int(window)
        self.threshold = float(threshold)

    @property
    def buffer_size(self) -> int:
        """Length of the buffer :meth:`push` works on: the ring of samples and a count."""
        return self.window + 1

    def push(self, buffer: np.ndarray, sample: float) -> float:
        """Adds ``sample`` to ``buffer`` (ring of ``window`` samples, then the count seen),
        in place; returns the filtered mean."""
        W = self.window
        seen = int(buffer[W])
        buffer[seen % W] = sample
        seen += 1
        buffer[W] = seen
        n = min(seen, W)
        return buffer[:W].sum() / n if seen >= W else buffer[:n].sum() / n

    def is_on(self, mean: float) -> bool:
        return mean > self.threshold

    def filter(self, samples: np.ndarray) -> np.ndarray:
        """Filtered mean of a whole series, sample by sample as :meth:`push` does."""
        buffer = np.zeros(self.buffer_size)
        return np.array([self.push(buffer, float(x)) for x in np.asarray(samples, float)])

    def binarise(self, samples: np.ndarray) -> np.ndarray:
        return (self.filter(samples) > self.threshold).astype(float)
