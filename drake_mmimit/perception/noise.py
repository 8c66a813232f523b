"""Sensor noise of a trial, pure numpy: the eye's pixel noise and the encoders' noise.

Each draw is seeded by (seed, tick), so that a run repeats bit for bit whatever else asks
for the same reading, and another seed gives other noise. The systems that apply them are
:class:`~drake_mmimit.perception.hand_tracking.PixelNoise` and
:class:`~drake_mmimit.perception.proprioception.Proprioception`."""

from __future__ import annotations

import numpy as np


def tick_rng(seed: int, time_s: float, resolution_s: float) -> np.random.Generator:
    """The generator of the draw at ``time_s`` (on a grid of ``resolution_s``)."""
    return np.random.default_rng([int(seed), int(round(time_s / resolution_s))])


class PixelNoiseTable:
    """Gaussian pixel noise for frames of ``shape`` (H, W, 3), drawn once: a table of
    ``H*W*3 + spare`` int16 samples of N(0, std^2) (rounded) from ``seed``, of which each frame
    takes the window at an offset drawn from that frame's generator. A pixel's noise is then
    independent from frame to frame (unless two offsets coincide, 1 in ``spare``) and the
    cost is one add and one clip of the image (about 1 ms at 320x240 against 3.5 ms for
    drawing 230 400 normals a frame, measured in a babbling run's profile)."""

    def __init__(self, shape: tuple[int, int, int], std: float, seed: int, spare: int = 1 << 16):
        self.size = int(np.prod(shape))
        self.spare = int(spare)
        rng = np.random.default_rng([int(seed), 0x5EED])
        table = np.rint(rng.standard_normal(self.size + self.spare) * float(std))
        self.table = np.clip(table, -255, 255).astype(np.int16)
        self.shape = tuple(shape)
        self.scratch = np.zeros(self.shape, np.int16)  # reused by every frame

    def apply(self, rgba: np.ndarray, rng: np.random.Generator, out: np.ndarray) -> None:
        """``out`` = ``rgba`` with this frame's noise on its colour channels, clipped to
        [0, 255]; alpha is copied (nothing is allocated but the window's view)."""
        offset = int(rng.integers(self.spare))
        window = self.table[offset : offset + self.size].reshape(self.shape)
        np.add(rgba[..., :3], window, out=self.scratch)
        np.clip(self.scratch, 0, 255, out=self.scratch)
        out[..., :3] = self.scratch
        out[..., 3] = rgba[..., 3]


def add_encoder_noise(q: np.ndarray, std: float, rng: np.random.Generator, out: np.ndarray) -> None:
    """``out`` = ``q`` + N(0, std^2) on each joint (same units as ``q``)."""
    rng.standard_normal(dtype=np.float64, out=out)
    out *= std
    out += q
