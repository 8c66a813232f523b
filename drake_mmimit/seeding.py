"""One seed per scenario: every random stream is derived from it by name."""

import zlib

import numpy as np


def derive_seed(random_seed: int, stream: str) -> int:
    """A 32-bit seed for the named stream, fixed by (random_seed, stream)."""
    return int(np.random.SeedSequence([int(random_seed), zlib.crc32(stream.encode())]).generate_state(1)[0])


def rng_for(random_seed: int, stream: str) -> np.random.Generator:
    return np.random.default_rng(derive_seed(random_seed, stream))
