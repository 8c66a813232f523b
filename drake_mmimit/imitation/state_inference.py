"""The state of a missing sense, inferred from the senses left (paper section II-C), pure
numpy/scipy: no pydrake.

The paper: "if the state s_m1 from modality m1 is available, it is possible to infer the state
s_m2 given s_m1 by performing a nearest neighbours search on S_m1 to find the column vectors
that are closest to the state s_m1; the corresponding columns can then be extracted from S_m2
[...] s^_m2 = S~_m2 w". Here the columns searched are the *states* babbling visited
(:meth:`~drake_mmimit.exploration.dataset.SensorimotorDataset.states`: each stroke's start,
middle and end), not the changes the primitives made: a change-based inference (the
:class:`~drake_mmimit.imitation.inference.ModalityInferenceCore`, kept as the paper's variant)
integrates the change inferred from one tick's change of proprioception, and held still on a
key that change is zero, so a touch lost is never found again. A state is inferred afresh at
every tick. Two ways to choose w:

- ``"vote"`` (touch, binary): w = 1/k on the k babbled states nearest s_m1: the fraction of
  them that touched (the caller thresholds it at 0.5).
- ``"local_linear"`` (the fingertip's image point and depth from proprioception): an affine
  map fitted by least squares to the k babbled states nearest s_m1, evaluated at s_m1 (w is
  then the row of that fit's hat matrix at s_m1).
- ``"logistic"`` (touch, binary: a classifier over the babbled states): one plane fitted to
  all of them by logistic regression (a ridge of :data:`LOGISTIC_RIDGE` on the standardised
  rows), the probability of touch at s_m1 (``k`` unused). Over the fingertip's image point and
  depth the plane is the keys' tops as the eye sees them: a fingertip deeper than it touches.

Distances are in the dataset's normalised spaces, each source modality's rows scaled by its
weight (``weights``; e.g. the seven joints of a posture counted less than the image point).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset

STATE_INFERENCE_METHODS = ("vote", "local_linear", "logistic")
#: the logistic fit's ridge on its standardised rows (keeps separable babbling finite)
LOGISTIC_RIDGE = 1e-3


@dataclass(frozen=True)
class StateInferenceRecipe:
    """Which senses infer which (``source``: modality -> its weight in the distance;
    ``targets``: the modalities inferred), by which ``method`` over the ``k`` nearest."""

    source: Mapping[str, float]
    targets: tuple[str, ...]
    method: str
    k: int


#: Touch from the fingertip's image point and depth: the plane of the keys' tops as the eye
#: sees them, fitted to the babbled states by logistic regression: wrong on a quarter as many of
#: the III-C runs' ticks as the nearest babbled states' vote, a third as many as a local linear
#: classifier (docs/decisions.md). The fingertip held on its key lies 15-25 px from any state
#: babbling visited, and only a fit that extrapolates the keys' surface reaches it. The posture
#: is left out: 7 more rows to fit from some 18 touches.
TOUCH_FROM_SENSES = StateInferenceRecipe({"fingertip": 1.0, "fingertip_depth": 1.0}, ("touch",), "logistic", 1)
#: The fingertip's image point and depth from the posture: an affine map over the 30 babbled
#: states nearest it (seed 0, leave-one-out over its babbled states: the image point's median
#: error 0.6 px; on the imitation's postures, farther from them, 4.3 px, hence the
#: :class:`~drake_mmimit.imitation.inference.BlindEye`'s anchoring on the last frame seen).
IMAGE_FROM_POSTURE = StateInferenceRecipe({"proprioception": 1.0}, ("fingertip", "fingertip_depth"), "local_linear", 30)


class StateInferenceCore:
    """s^_m2 from s_m1 over babbled states (paper II-C), by ``method`` over the ``k`` nearest.

    ``source_states`` (n1 x K) and ``target_states`` (n2 x K): the same K babbled states, the
    sensed modalities' rows and the missing one's; ``weights`` (n1,): each source row's scale
    in the distance (1 by default). Units: the dataset's normalised spaces.
    """

    def __init__(
        self,
        source_states: np.ndarray,
        target_states: np.ndarray,
        *,
        method: str = "vote",
        k: int = 3,
        weights: Sequence[float] | None = None,
    ):
        S1 = np.asarray(source_states, float)
        S2 = np.asarray(target_states, float)
        if method not in STATE_INFERENCE_METHODS:
            raise ConfigError(f"method: expected one of {list(STATE_INFERENCE_METHODS)}, got {method!r}")
        if S1.ndim != 2 or S2.ndim != 2 or S1.shape[1] != S2.shape[1]:
            raise DatasetError(
                f"states: expected source (n1 x K) and target (n2 x K) of the same K, got {S1.shape} and {S2.shape}"
            )
        if not (np.all(np.isfinite(S1)) and np.all(np.isfinite(S2))):
            raise DatasetError("states: contains NaN or infinite values")
        least = S1.shape[0] + 2 if method == "local_linear" else 1
        if int(k) != k or k < least:
            raise ConfigError(f"k: expected a whole number >= {least} for {method!r}, got {k!r}")
        if S1.shape[1] < k:
            raise DatasetError(f"states: expected at least k = {k} babbled states, got {S1.shape[1]} (babble more)")
        w = np.ones(S1.shape[0]) if weights is None else np.asarray(weights, float)
        if w.shape != (S1.shape[0],) or not np.all(np.isfinite(w) & (w > 0)):
            raise ConfigError(f"weights: expected {S1.shape[0]} positive numbers, got {weights!r}")
        self.method, self.k = method, int(k)
        self.S1, self.S2, self.weights = S1, S2, w
        self._tree = cKDTree((S1 * w[:, None]).T)
        self._planes: dict[bytes, tuple] = {}
        if method == "logistic":
            if S2.shape[0] != 1 or not np.all((S2 == 0) | (S2 == 1)):
                raise DatasetError("states: expected one binary target row (0 or 1) for 'logistic'")
            self._plane(np.ones(S1.shape[0], bool))

    @staticmethod
    def from_dataset(
        dataset: SensorimotorDataset,
        source: Mapping[str, float],
        target: str,
        *,
        method: str = "vote",
        k: int = 3,
    ) -> StateInferenceCore:
        """The core over ``dataset``'s babbled states: ``source`` maps each sensed modality to
        its weight in the distance (all its rows), ``target`` is the missing one."""
        if not source:
            raise ConfigError("source: expected at least one sensed modality")
        if target in source:
            raise ConfigError(f"target: {target!r} cannot be inferred from itself")
        for name in (*source, target):
            if name not in dataset.blocks:
                raise DatasetError(f"modalities: the dataset has no {name!r} (it has {dataset.modalities})")
        names = list(source)
        states = dataset.states([*names, target])
        n1 = sum(dataset.blocks[m].shape[0] for m in names)
        weights = np.concatenate([np.full(dataset.blocks[m].shape[0], float(source[m])) for m in names])
        return StateInferenceCore(states[:n1], states[n1:], method=method, k=k, weights=weights)

    def infer(self, s_source: Sequence[float]) -> np.ndarray:
        """s^_m2, the missing modality's state, at the sensed state ``s_source`` (n1 values; a
        value that is not finite, a sense not sensed this tick, is left out of the distance)."""
        s = np.asarray(s_source, float)
        if s.shape != (self.S1.shape[0],):
            raise ConfigError(f"s_source: expected {self.S1.shape[0]} values, got shape {s.shape}")
        seen = np.isfinite(s)
        if not seen.any():
            raise ConfigError("s_source: expected at least one finite value (nothing is sensed)")
        if self.method == "logistic":
            mean, std, w = self._plane(seen)
            z = ((s[seen] - mean) / std) @ w[:-1] + w[-1]
            return np.array([1.0 / (1.0 + np.exp(-np.clip(z, -500, 500)))])
        if seen.all():
            _, idx = self._tree.query(s * self.weights, k=self.k)
            idx = np.atleast_1d(idx)
        else:  # a sense not sensed this tick (a hidden marker): the distance over the rest
            d = np.linalg.norm((self.S1[seen] - s[seen, None]) * self.weights[seen, None], axis=0)
            idx = np.argsort(d, kind="stable")[: self.k]
        if self.method == "vote":
            return self.S2[:, idx].mean(axis=1)
        # An affine fit around s: the intercept is the value at s (the sources centred on it).
        X = np.vstack([self.S1[seen][:, idx] - s[seen, None], np.ones(len(idx))]).T
        B, *_ = np.linalg.lstsq(X, self.S2[:, idx].T, rcond=None)
        return B[-1]

    def _plane(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The logistic plane over the source ``rows`` (a mask; fitted once per mask): the
        rows' mean and spread and the weights (the last one the offset), by Newton's method."""
        key = rows.tobytes()
        if key not in self._planes:
            X = self.S1[rows].T
            mean, std = X.mean(axis=0), X.std(axis=0)
            std[std == 0] = 1.0
            A = np.c_[(X - mean) / std, np.ones(len(X))]
            y = self.S2[0]
            w = np.zeros(A.shape[1])
            ridge = LOGISTIC_RIDGE * np.r_[np.ones(A.shape[1] - 1), 0.0]
            for _ in range(100):
                p = 1.0 / (1.0 + np.exp(-np.clip(A @ w, -500, 500)))
                H = (A * (p * (1 - p))[:, None]).T @ A + np.diag(ridge) + 1e-12 * np.eye(len(w))
                step = np.linalg.solve(H, A.T @ (p - y) + ridge * w)
                w -= step
                if np.max(np.abs(step)) < 1e-10:
                    break
            self._planes[key] = (mean, std, w)
        return self._planes[key]
