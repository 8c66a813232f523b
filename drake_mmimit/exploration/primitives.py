"""Actuation primitives (paper section II-A, Eq. 1 and Eq. 6). Pure numpy, no pydrake.

Primitive i, joint j: velocity +v_ji on [t0_i, t0_i + d/2), -v_ji on [t0_i + d/2, t0_i + d),
v_ji ~ U(vmin_j, vmax_j); one duration d for all; primitives run back to back from
``start``: t0_i = start + i d.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from drake_mmimit.errors import ConfigError


@dataclass(frozen=True)
class ActuationPrimitives:
    """N primitives for J joints: magnitudes (N, J) in rad/s, one duration d (s)."""

    magnitudes: np.ndarray
    duration: float
    start: float = 0.0

    def __post_init__(self):
        m = np.asarray(self.magnitudes, dtype=float)
        if m.ndim != 2 or m.shape[0] < 1 or m.shape[1] < 1:
            raise ConfigError(f"magnitudes: expected an (N >= 1, J >= 1) array, got shape {m.shape}")
        if not np.all(np.isfinite(m)):
            raise ConfigError("magnitudes: expected finite values")
        if not self.duration > 0:
            raise ConfigError(f"duration: expected d > 0 s, got {self.duration}")
        if not self.start >= 0:
            raise ConfigError(f"start: expected >= 0 s, got {self.start}")
        object.__setattr__(self, "magnitudes", m)

    @staticmethod
    def sample(
        n: int,
        vmin: Sequence[float],
        vmax: Sequence[float],
        duration: float,
        rng: np.random.Generator,
        start: float = 0.0,
    ) -> ActuationPrimitives:
        """Magnitudes v_ji ~ U(vmin_j, vmax_j) (the paper's "biased uniform distributions")."""
        if int(n) != n or n < 1:
            raise ConfigError(f"n_primitives: expected an integer N >= 1, got {n}")
        vmin = np.asarray(vmin, dtype=float)
        vmax = np.asarray(vmax, dtype=float)
        if vmin.shape != vmax.shape or vmin.ndim != 1:
            raise ConfigError(f"vmin/vmax: expected two vectors of one length, got {vmin.shape} and {vmax.shape}")
        bad = np.flatnonzero(vmin > vmax)
        if bad.size:
            j = int(bad[0])
            raise ConfigError(f"vmin[{j}]: expected vmin <= vmax, got {vmin[j]} > {vmax[j]}")
        magnitudes = vmin + (vmax - vmin) * rng.random((int(n), len(vmin)))
        return ActuationPrimitives(magnitudes, float(duration), float(start))

    @property
    def N(self) -> int:
        return self.magnitudes.shape[0]

    @property
    def J(self) -> int:
        return self.magnitudes.shape[1]

    @property
    def start_times(self) -> np.ndarray:
        """t0_i, i = 0..N-1."""
        return self.start + self.duration * np.arange(self.N)

    @property
    def end_time(self) -> float:
        return self.start + self.duration * self.N

    @property
    def A(self) -> np.ndarray:
        """The actuation primitives matrix A (J x N), Eq. 6."""
        return self.magnitudes.T.copy()

    def phase(self, t: float) -> tuple[int, int]:
        """(i, sign): primitive index and +1 / -1 for its first / second half; (-1, 0) outside."""
        if t < self.start or t >= self.end_time:
            return -1, 0
        k = int(np.floor((t - self.start) / (self.duration / 2) + 1e-9))
        i = min(k // 2, self.N - 1)
        return i, (1 if k % 2 == 0 else -1)

    def command(self, t: float) -> np.ndarray:
        """v(t) of Eq. 1."""
        i, sign = self.phase(t)
        if i < 0:
            return np.zeros(self.J)
        return sign * self.magnitudes[i]
