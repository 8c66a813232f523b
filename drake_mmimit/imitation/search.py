"""Range search over what the robot learned, and the solve (paper section II-B). Pure numpy
and scipy, no pydrake.

Given the wanted displacement e on the active rows of the multimodal sensory matrix S, the
columns of S within a radius r of e are found with a kd-tree (built once), giving S~ and
the matching columns A~ of the actuation primitives matrix A; the weights are
w = pinv(S~) e (minimum-norm least squares by SVD) and the command is v* = A~ w, scaled
from the primitives' half-stroke d/2 to the control period. No neighbour within r is a
"void search": the command is zero and the result says so.

The paper's variant is ``SearchSettings()``: first half-strokes only, a radius, pinv.
Named options beside it: the return strokes as more columns (``include_return``), the k
nearest columns in place of a radius (``k_nearest``), weights on the rows of the search
and the solve (``row_weights``), non-negative weights (``solver="nnls"``), and
``solver="jacobian"``: the neighbours' columns fit a local linear model S~ = M A~ (a
sensorimotor Jacobian learned from the primitives, no kinematic model) and the command is
its minimum-norm joint velocity v* = M+ e, which moves the joints no sense measures as
little as it can; ``posture_gain`` then pulls the joints back towards their start angles
in the null space of M only (so the sensed rows do not feel it, to first order).

Units: as the dataset's (the paper's normalised spaces). A note on the radius: in these
units a touch column's change is 0 or +-1 while the other rows change by about 0.1 or
less per primitive, so r selects first by the touch change; from about 0.3 up it takes
nearly every column of the wanted touch change, below it starts to select by vision and
proprioception too (measured in Table I: ``drake-mmimit experiment table1``).
"""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls
from scipy.spatial import cKDTree

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.settings import SearchSettings


@dataclass(frozen=True)
class ActiveRows:
    """The rows of S the imitation uses: modality -> row indices within that modality's
    block (None: all of them), in order. E.g. the paper's task:
    ``{"proprioception": [2], "vision": None, "touch": None}`` (shoulder yaw, x, y, p~)."""

    rows: Mapping[str, Sequence[int] | None]

    def resolve(self, dataset: SensorimotorDataset) -> dict[str, list[int]]:
        out = {}
        for name, rows in self.rows.items():
            if name not in dataset.blocks:
                raise DatasetError(f"modalities: the dataset has no {name!r} (it has {dataset.modalities})")
            size = dataset.blocks[name].shape[0]
            chosen = list(range(size)) if rows is None else [int(r) for r in rows]
            bad = [r for r in chosen if not 0 <= r < size]
            if bad or not chosen:
                raise ConfigError(f"rows[{name!r}]: expected indices in [0, {size}), got {list(rows or [])}")
            out[name] = chosen
        if not out:
            raise ConfigError("rows: expected at least one active modality")
        return out


@dataclass(frozen=True)
class SearchResult:
    """One control tick: the command v* (J,), the neighbours used and whether it was void."""

    command: np.ndarray
    neighbours: int
    void: bool
    weights: np.ndarray


class RangeSearchImitation:
    """The pure core of the imitation controller over one dataset (section II-B).

    ``scale`` converts a primitive's velocity to the command that makes its effect in one
    control period: (d/2) / T_control.
    """

    def __init__(
        self,
        dataset: SensorimotorDataset,
        rows: ActiveRows | Mapping[str, Sequence[int] | None],
        settings: SearchSettings | None = None,
        scale: float = 1.0,
    ):
        self.settings = settings or SearchSettings()
        self.settings.validate()
        if not (np.isfinite(scale) and scale > 0):
            raise ConfigError(f"scale: expected a number > 0, got {scale!r}")
        rows = rows if isinstance(rows, ActiveRows) else ActiveRows(rows)
        self.rows = rows.resolve(dataset)
        unknown = [m for m in self.settings.row_weights if m not in self.rows]
        if unknown:
            raise ConfigError(f"row_weights: {unknown} are not active modalities {list(self.rows)}")
        self.row_names = [f"{m}[{r}]" for m, rs in self.rows.items() for r in rs]
        self._w = np.concatenate([np.full(len(r), self.settings.row_weights.get(m, 1.0)) for m, r in self.rows.items()])
        self.joint_span = dataset.joint_upper - dataset.joint_lower
        # The searched columns (the valid primitives, then the valid returns) are written once,
        # weighted, into the (columns x rows) array the kd-tree is built on without a copy; A
        # gets the same columns. No other copy of S or A is made (#15: the build's memory).
        valid = dataset.valid
        returns = dataset.return_valid if self.settings.include_return and dataset.A_return.shape[1] else None
        n1 = int(np.count_nonzero(valid))
        n = n1 + (int(np.count_nonzero(returns)) if returns is not None else 0)
        if n == 0:
            raise DatasetError("dataset: no valid columns to search")
        SW_T = np.empty((n, len(self._w)))
        k = 0
        for m, rs in self.rows.items():
            for r in rs:
                np.multiply(np.compress(valid, dataset.blocks[m][r]), self._w[k], out=SW_T[:n1, k])
                if returns is not None:
                    np.multiply(np.compress(returns, dataset.return_blocks[m][r]), self._w[k], out=SW_T[n1:, k])
                k += 1
        self.A = np.empty((dataset.J, n))
        np.compress(valid, dataset.A, axis=1, out=self.A[:, :n1])
        if returns is not None:
            np.compress(returns, dataset.A_return, axis=1, out=self.A[:, n1:])
        self._tree = cKDTree(SW_T)
        self._SW = SW_T.T  # rows x columns, a view
        self._scale = float(scale) * self.settings.gain

    @property
    def M(self) -> int:
        return self._SW.shape[0]

    @property
    def N(self) -> int:
        return self._SW.shape[1]

    @property
    def J(self) -> int:
        return self.A.shape[0]

    def neighbours(self, e: np.ndarray) -> np.ndarray:
        """Indices of the columns of S near the wanted displacement ``e`` (sorted)."""
        q = self._w * e
        if self.settings.k_nearest > 0:
            k = min(int(self.settings.k_nearest), self.N)
            _, idx = self._tree.query(q, k=k)
            return np.sort(np.atleast_1d(idx))
        return np.array(sorted(self._tree.query_ball_point(q, self.settings.radius)), dtype=int)

    def command(self, e: Sequence[float], posture_error: Sequence[float] | None = None) -> SearchResult:
        """v* for the wanted displacement ``e`` = reference - state on the active rows.

        ``posture_error``: start posture - current posture, in the dataset's normalised
        proprioception (J,), used by the jacobian solver's null-space pull."""
        e = np.asarray(e, float)
        if e.shape != (self.M,) or not np.all(np.isfinite(e)):
            raise ConfigError(f"e: expected {self.M} finite values ({self.row_names}), got {e!r}")
        idx = self.neighbours(e)
        if len(idx) == 0:
            return SearchResult(np.zeros(self.J), 0, True, np.zeros(0))
        S_n = self._SW[:, idx]
        target = self._w * e
        if self.settings.solver == "jacobian":
            A_n = self.A[:, idx]
            # The local sensorimotor Jacobian of the neighbours: S~ = M A~ (least squares).
            M = S_n @ A_n.T @ np.linalg.inv(A_n @ A_n.T + self.settings.ridge * np.eye(self.J))
            M_pinv = np.linalg.pinv(M, rcond=self.settings.rcond)
            v = self._scale * (M_pinv @ target)
            if self.settings.posture_gain > 0 and posture_error is not None:
                pull = self.settings.posture_gain * np.asarray(posture_error, float) * self.joint_span
                v = v + (np.eye(self.J) - M_pinv @ M) @ pull
            return SearchResult(v, len(idx), False, M_pinv @ target)
        if self.settings.solver == "nnls":
            w, _ = nnls(S_n, target)
        else:
            w = np.linalg.pinv(S_n, rcond=self.settings.rcond) @ target
        return SearchResult(self._scale * (self.A[:, idx] @ w), len(idx), False, w)
