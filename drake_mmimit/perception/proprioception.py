"""Proprioception: joint positions normalised by their limits (paper section II-A, Eq. 2)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mmimit.errors import ConfigError
from drake_mmimit.perception.noise import add_encoder_noise, tick_rng


def normalise_joints(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(q - lower) / (upper - lower): 0 at each lower limit, 1 at each upper limit."""
    return (np.asarray(q, float) - lower) / (upper - lower)


def denormalise_joints(s: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    return lower + np.asarray(s, float) * (upper - lower)


class Proprioception(LeafSystem):
    """Joint positions (rad) -> the paper's normalised proprioception in [0, 1]^J.

    .. pydrake_system::

        name: Proprioception
        input_ports:
        - position
        output_ports:
        - proprioception
        - position_sensed

    Cheap and stateless: direct-feedthrough outputs (readers sample them from their own
    periodic events). With ``noise_std`` > 0 (rad) the encoders are noisy: each
    reading adds N(0, noise_std^2) to each joint, drawn from (``seed``, the reading's
    time on a 1 ms grid), so every reader at one instant sees the same angles and a run
    repeats bit for bit. ``position_sensed`` is the joint angles so read (rad); with no
    noise it is the input.
    """

    #: the grid (s) on which a reading's noise is drawn
    RESOLUTION_S = 1e-3

    def __init__(self, lower: Sequence[float], upper: Sequence[float], noise_std: float = 0.0, seed: int = 0):
        super().__init__()
        self._lower = np.asarray(lower, float).copy()
        self._upper = np.asarray(upper, float).copy()
        if self._lower.shape != self._upper.shape or np.any(self._upper <= self._lower):
            raise ConfigError(f"upper: expected upper > lower for every joint, got {lower!r} and {upper!r}")
        if not (np.isfinite(noise_std) and noise_std >= 0):
            raise ConfigError(f"noise_std: expected >= 0 rad, got {noise_std!r}")
        self._span = self._upper - self._lower
        self._std, self._seed = float(noise_std), int(seed)
        J = len(self._lower)
        self._q = self.DeclareVectorInputPort("position", J)
        self.DeclareVectorOutputPort("proprioception", J, self._calc)
        self._sensed = self.DeclareVectorOutputPort("position_sensed", J, self._calc_sensed)

    def _calc_sensed(self, context, output) -> None:
        out = output.get_mutable_value()
        q = self._q.Eval(context)
        if self._std == 0:
            out[:] = q
            return
        add_encoder_noise(q, self._std, tick_rng(self._seed, context.get_time(), self.RESOLUTION_S), out)

    def _calc(self, context, output) -> None:
        out = output.get_mutable_value()
        q = self._q.Eval(context) if self._std == 0 else self._sensed.Eval(context)
        np.subtract(q, self._lower, out=out)
        np.divide(out, self._span, out=out)
