"""Proprioception: joint positions normalised by their limits (paper section II-A, Eq. 2)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_mmimit.errors import ConfigError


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

    Cheap and stateless: a direct-feedthrough output (readers sample it from their own
    periodic events).
    """

    def __init__(self, lower: Sequence[float], upper: Sequence[float]):
        super().__init__()
        self._lower = np.asarray(lower, float).copy()
        self._upper = np.asarray(upper, float).copy()
        if self._lower.shape != self._upper.shape or np.any(self._upper <= self._lower):
            raise ConfigError(f"upper: expected upper > lower for every joint, got {lower!r} and {upper!r}")
        self._span = self._upper - self._lower
        J = len(self._lower)
        self._q = self.DeclareVectorInputPort("position", J)
        self.DeclareVectorOutputPort("proprioception", J, self._calc)

    def _calc(self, context, output) -> None:
        out = output.get_mutable_value()
        np.subtract(self._q.Eval(context), self._lower, out=out)
        np.divide(out, self._span, out=out)
