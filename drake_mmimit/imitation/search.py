"""Range search over what the robot learned, and the solve (paper section II-B). Pure numpy
and scipy, no pydrake.

Given the wanted displacement e on the active rows of the multimodal sensory matrix S, the
columns of S within a radius r of e are found with a kd-tree (built once), giving S~ and
the matching columns A~ of the actuation primitives matrix A; the weights are
w = pinv(S~) e (minimum-norm least squares by SVD) and the command is v* = A~ w, scaled
from the primitives' half-stroke d/2 to the control period. No neighbour within r is a
"void search": the command is zero and the result says so.

The paper's variant is ``SearchSettings()``: first half-strokes only, a radius, pinv.
Named options beside it (:mod:`drake_mmimit.settings`, by stage): which neighbours (the
return strokes as more columns, ``include_return``; the k nearest columns in place of a
radius, ``k_nearest``; weights on the rows, ``row_weights``; and ``near="posture"``: the
columns whose strokes were babbled nearest the current posture, from the start postures the
dataset records, in place of those whose change is nearest the wanted one), and which solve
(non-negative weights, ``solver="nnls"``; ``solver="jacobian"``: the neighbours' columns fit
a local linear model S~ = M A~, a sensorimotor Jacobian learned from the primitives, no
kinematic model, and the command is its minimum-norm joint velocity v* = M+ e, which moves
the joints no sense measures as little as it can; ``posture_gain`` then pulls the joints
back towards their start angles in the null space of M only).

Units: as the dataset's (the paper's normalised spaces). A note on the radius: in these
units a touch column's change is 0 or +-1 while the other rows change by about 0.1 or
less per primitive, so r selects first by the touch change; from about 0.3 up it takes
nearly every column of the wanted touch change, below it starts to select by vision and
proprioception too (measured in Table I: ``drake-mmimit experiment table1``).
"""

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgesdd, dgesv
from scipy.optimize import nnls
from scipy.spatial import cKDTree
from threadpoolctl import ThreadpoolController

from drake_mmimit.errors import ConfigError, DatasetError
from drake_mmimit.exploration.dataset import SensorimotorDataset
from drake_mmimit.imitation.neighbours import NearestColumns
from drake_mmimit.settings import SearchSettings


def _pinv(a: np.ndarray, rcond: float) -> np.ndarray:
    """``np.linalg.pinv(a, rcond)`` for a real matrix: the SVD by LAPACK's dgesdd (numpy's
    algorithm; scipy's call skips numpy's generic wrapping: 6 us against 10 on our 4 x 20),
    then pinv's operations in pinv's order (the same bits here, a test checks it)."""
    u, s, vt, info = dgesdd(a, full_matrices=0)
    if info != 0:  # did not converge: numpy's own SVD raises LinAlgError the same way
        u, s, vt = np.linalg.svd(a, full_matrices=False)
    large = s > rcond * s.max()
    s = np.divide(1, s, where=large, out=s)
    s[~large] = 0
    return np.matmul(vt.T, np.multiply(s[:, np.newaxis], u.T))


def _inv(a: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """``np.linalg.inv(a)`` for a real square matrix: LAPACK's dgesv with the identity
    ``eye`` on the right (numpy's algorithm; scipy's call skips numpy's generic wrapping, 2 us
    against 7 on our 7 x 7; the same bits, a test checks it)."""
    _, _, x, info = dgesv(a, eye)
    if info != 0:  # singular: numpy's own inverse raises LinAlgError the same way
        return np.linalg.inv(a)
    return x


#: The OpenMP threads of one k-nearest query by default: one. A query of one point is a
#: few microseconds of work; pykdtree's OpenMP team costs more than it saves, and under load
#: (two experiment workers on two cores, each with its own team) its threads wait for each
#: other: measured with another process busy, p90 24 ms against 17 us single-threaded.
QUERY_THREADS = 1


def limit_query_threads(threads: int = QUERY_THREADS) -> int:
    """Sets how many OpenMP threads the kd-tree's k-nearest queries (pykdtree) use in the
    calling thread (OpenMP's ``omp_set_num_threads``, through threadpoolctl), and returns how
    many OpenMP runtimes it set. pykdtree's own runtime when its wheel bundles one (other
    libraries' OpenMP is left alone), else every OpenMP runtime loaded. Call it from the thread
    that runs the simulation (``RangeSearchImitation`` does, when it is built)."""
    if int(threads) != threads or threads < 1:
        raise ConfigError(f"query_threads: expected a whole number >= 1, got {threads!r}")
    openmp = [c for c in ThreadpoolController().lib_controllers if c.user_api == "openmp"]
    own = [c for c in openmp if "pykdtree" in (c.filepath or "")]
    for runtime in own or openmp:
        runtime.set_num_threads(int(threads))
    return len(own or openmp)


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
    control period: (d/2) / T_control. ``query_threads``: the OpenMP threads of a k-nearest
    query (:func:`limit_query_threads`, set when this is built; default one).
    """

    def __init__(
        self,
        dataset: SensorimotorDataset,
        rows: ActiveRows | Mapping[str, Sequence[int] | None],
        settings: SearchSettings | None = None,
        scale: float = 1.0,
        query_threads: int = QUERY_THREADS,
    ):
        # Its own copy: what it builds from the settings (the ridge, the tree) is made once.
        self.settings = copy.deepcopy(settings) if settings is not None else SearchSettings()
        self.settings.validate()
        if not (np.isfinite(scale) and scale > 0):
            raise ConfigError(f"scale: expected a number > 0, got {scale!r}")
        rows = rows if isinstance(rows, ActiveRows) else ActiveRows(rows)
        self.rows = rows.resolve(dataset)
        near = self.settings.neighbours
        unknown = [m for m in near.row_weights if m not in self.rows]
        if unknown:
            raise ConfigError(f"row_weights: {unknown} are not active modalities {list(self.rows)}")
        self.row_names = [f"{m}[{r}]" for m, rs in self.rows.items() for r in rs]
        self._w = np.concatenate([np.full(len(r), near.row_weights.get(m, 1.0)) for m, r in self.rows.items()])
        self.joint_span = dataset.joint_upper - dataset.joint_lower
        self.by_posture = near.near == "posture"
        if self.by_posture and not dataset.has_starts:
            raise DatasetError(
                "start_blocks: neighbours near the posture need the dataset's start postures (babble again)"
            )
        if self.by_posture and "proprioception" not in dataset.blocks:
            raise DatasetError("proprioception: neighbours near the posture need the dataset's proprioception")
        # The searched columns (the valid primitives, then the valid returns) are written once,
        # weighted, into the (columns x rows) array the kd-tree is built on without a copy; A
        # gets the same columns. No other copy of S or A is made (the build's memory).
        valid = dataset.valid
        returns = dataset.return_valid if near.include_return and dataset.A_return.shape[1] else None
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
        # The k nearest by pykdtree, kept between ticks (imitation/neighbours.py: asked again
        # only when its answer can have changed), the radius by cKDTree (pykdtree has no ball
        # query).
        k_nearest = near.k_nearest > 0
        if k_nearest:
            limit_query_threads(query_threads)
        if self.by_posture:  # the tree is over where the columns' strokes started (all joints)
            P = dataset.blocks["proprioception"].shape[0]
            starts = np.empty((n, P))
            np.compress(valid, dataset.start_blocks["proprioception"], axis=1, out=starts[:n1].T)
            if returns is not None:
                np.compress(returns, dataset.return_start_blocks["proprioception"], axis=1, out=starts[n1:].T)
            self._nearest = NearestColumns(starts, int(near.k_nearest))
            self._query = np.empty((1, P))
        else:
            self._nearest = NearestColumns(SW_T, int(near.k_nearest)) if k_nearest else None
            self._ball = None if k_nearest else cKDTree(SW_T)
            self._query = np.empty((1, SW_T.shape[1]))  # the one query point, reused
        # The local map of the jacobian solver, kept while its neighbours stay the same.
        self._eye = np.eye(dataset.J)
        self._ridge = self.settings.solve.ridge * self._eye
        self._fitted_at = -1  # the neighbour list's changes when the map was fitted
        self._map = None
        self._SW = SW_T.T  # rows x columns, a view
        self._scale = float(scale) * self.settings.solve.gain

    @property
    def M(self) -> int:
        return self._SW.shape[0]

    @property
    def N(self) -> int:
        return self._SW.shape[1]

    @property
    def J(self) -> int:
        return self.A.shape[0]

    def neighbours(self, e: np.ndarray, posture: np.ndarray | None = None) -> np.ndarray:
        """Indices of the columns of S near the wanted displacement ``e`` (sorted), or with
        neighbours near the posture, of those babbled nearest ``posture`` (the normalised
        proprioception of every joint, (J,))."""
        return self._neighbour_indices(e, posture).copy()

    def _neighbour_indices(self, e: np.ndarray, posture: np.ndarray | None) -> np.ndarray:
        """:meth:`neighbours`, the k nearest in the neighbour list's own buffer."""
        near = self.settings.neighbours
        if self.by_posture:
            if posture is None:
                raise ConfigError("posture: expected the current posture (normalised, every joint) to search near")
            self._query[0] = posture
        else:
            np.multiply(self._w, e, out=self._query[0])
        if near.k_nearest > 0:
            return self._nearest(self._query[0])
        return np.array(sorted(self._ball.query_ball_point(self._query[0], near.radius)), dtype=int)

    @property
    def neighbour_list(self) -> NearestColumns | None:
        """The k nearest kept between ticks (None with a radius): its ``calls``, ``queries``
        and ``changes`` say how often the tree was asked and the neighbours changed."""
        return self._nearest

    @property
    def weights(self) -> np.ndarray:
        """The active rows' weights (M,): the search's space is ``weights * S``."""
        return self._w

    def _neighbours_with(self, e: np.ndarray, SW_extra: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The neighbours among the dataset's columns and among ``SW_extra`` (weighted, M x L,
        the columns learned while playing, searched by a scan): (base, extra) sorted."""
        near = self.settings.neighbours
        if self.by_posture:
            raise ConfigError("learning while playing: expected neighbours near the wanted change (not the posture)")
        q = self._w * e
        d_extra = np.linalg.norm(SW_extra - q[:, None], axis=0)
        if near.k_nearest <= 0:
            return self.neighbours(e), np.flatnonzero(d_extra <= near.radius)
        k = min(int(near.k_nearest), self.N + SW_extra.shape[1])
        d_base, i_base = self._nearest.query(q, k=min(k, self.N))
        d_all = np.concatenate([np.atleast_1d(d_base).reshape(-1), d_extra])
        keep = np.sort(np.argsort(d_all, kind="stable")[:k])
        n_base = min(k, self.N)
        base = np.sort(np.atleast_1d(i_base).reshape(-1)[keep[keep < n_base]].astype(np.intp))
        return base, keep[keep >= n_base] - n_base

    def command(
        self,
        e: Sequence[float],
        posture_error: Sequence[float] | None = None,
        extra: tuple[np.ndarray, np.ndarray] | None = None,
        posture: Sequence[float] | None = None,
    ) -> SearchResult:
        """v* for the wanted displacement ``e`` = reference - state on the active rows.

        ``posture_error``: start posture - current posture, in the dataset's normalised
        proprioception (J,), used by the jacobian solver's null-space pull. ``extra``:
        columns learned while playing, (weighted S columns M x L, A columns J x L), searched
        beside the dataset's (none: exactly the dataset's search). ``posture``: the current
        posture (normalised proprioception, (J,)), for neighbours near the posture."""
        e = np.asarray(e, float)
        if e.shape != (self.M,) or not np.isfinite(e).all():
            raise ConfigError(f"e: expected {self.M} finite values ({self.row_names}), got {e!r}")
        solve = self.settings.solve
        learned = extra is not None and extra[0].shape[1] > 0
        if learned:
            base, more = self._neighbours_with(e, extra[0])
            S_n = np.hstack([self._SW[:, base], extra[0][:, more]])
            A_n = np.hstack([self.A[:, base], extra[1][:, more]])
            idx = None
        else:
            idx = self._neighbour_indices(e, None if posture is None else np.asarray(posture, float))
            kept = solve.solver == "jacobian" and self._map is not None and self._fitted_at == self._changes()
            S_n, A_n = (None, None) if kept else (self._SW[:, idx], self.A[:, idx])
        n = len(idx) if idx is not None else S_n.shape[1]
        if n == 0:
            return SearchResult(np.zeros(self.J), 0, True, np.zeros(0))
        target = self._w * e
        if solve.solver == "jacobian":
            M, M_pinv, null = self._local_map(S_n, A_n, idx)
            w = M_pinv @ target
            v = self._scale * w
            if solve.posture_gain > 0 and posture_error is not None:
                pull = solve.posture_gain * np.asarray(posture_error, float) * self.joint_span
                v = v + null @ pull
            return SearchResult(v, n, False, w)
        if solve.solver == "nnls":
            w, _ = nnls(S_n, target)
        else:
            w = _pinv(S_n, solve.rcond) @ target
        return SearchResult(self._scale * (A_n @ w), n, False, w)

    def _local_map(self, S_n: np.ndarray | None, A_n: np.ndarray | None, idx: np.ndarray | None):
        """The local sensorimotor Jacobian of the neighbours S~ = M A~ (least squares), its
        pseudo-inverse and null-space projector I - M+ M, kept with the neighbours ``idx`` it
        was fitted on (None: columns learned while playing among them, not kept). ``S_n`` None:
        the neighbours are the kept map's (:meth:`command` checked), so it is returned."""
        if S_n is None:  # the neighbours of the map kept
            return self._map
        M = S_n @ A_n.T @ _inv(A_n @ A_n.T + self._ridge, self._eye)
        M_pinv = _pinv(M, self.settings.solve.rcond)
        fit = (M, M_pinv, self._eye - M_pinv @ M)
        kept = idx is not None and self._nearest is not None
        self._map, self._fitted_at = (fit, self._changes()) if kept else (None, -1)
        return fit

    def _changes(self) -> int:
        """How many times the k nearest changed (-2 without a neighbour list: never kept)."""
        return self._nearest.changes if self._nearest is not None else -2
