"""The k columns nearest a query point, kept between queries: the range search of paper
section II-B asked again only when its answer can have changed. Pure numpy and pykdtree.

A control tick asks for the k columns nearest a point that has moved little since the last
tick (the posture, or the wanted change). The kd-tree is asked for the K = ``candidates`` x k
nearest columns of a point q0 and for the distance D of the next one, as molecular dynamics
keeps a neighbour list with a skin (Verlet, 1967). At a later point q, at delta = |q - q0|,
no column outside the K candidates is nearer than D - delta (the triangle inequality), so when
the k nearest of the candidates all lie nearer than that, they are the k nearest of all and
the tree is not asked. The answer is the tree's (up to columns at exactly the same
distance); its cost is a scan of K points while the query stays within the skin.
"""

from __future__ import annotations

import numpy as np
from pykdtree.kdtree import KDTree

from drake_mmimit.errors import ConfigError

#: How many candidates a tree query keeps, per neighbour asked for.
CANDIDATES_PER_NEIGHBOUR = 3


class NearestColumns:
    """The ``k`` nearest of ``points`` ((N, P), one row per column) to a query point, sorted
    by index, answered from the last query's candidates whenever they provably hold it.

    Where columns lie at exactly the same distance, which of them make the k may depend on
    the queries before (any of them is a k nearest); the answer is otherwise a function of
    the query alone. ``queries`` counts the kd-tree's queries, ``calls`` every answer (their ratio is what
    the skin saves) and ``changes`` the answers that differed from the one before (what is
    made from the neighbours, such as a local map, need be made again only then). The
    returned array is the object's own buffer: copy it to keep it past the next call.
    """

    def __init__(self, points: np.ndarray, k: int, candidates: int = CANDIDATES_PER_NEIGHBOUR):
        points = np.ascontiguousarray(points, dtype=float)
        if points.ndim != 2 or points.shape[0] == 0 or not np.isfinite(points).all():
            raise ConfigError(f"points: expected a finite (N >= 1, P) array, got shape {points.shape}")
        if int(k) != k or k < 1:
            raise ConfigError(f"k: expected a whole number >= 1, got {k!r}")
        if int(candidates) != candidates or candidates < 1:
            raise ConfigError(f"candidates: expected a whole number >= 1, got {candidates!r}")
        self.N, self.P = points.shape
        self.k = min(int(k), self.N)
        self.K = min(self.N, int(candidates) * self.k)
        self._points = points
        self._tree = KDTree(points)
        self._query = np.empty((1, self.P))
        self._q0 = np.empty(self.P)
        self._step = np.empty(self.P)
        self._candidates = np.empty(self.K, dtype=np.intp)
        self._at = np.empty((self.K, self.P))
        self._diff = np.empty((self.K, self.P))
        self._d2 = np.empty(self.K)
        self._idx = np.empty(self.k, dtype=np.intp)
        self._chosen = np.arange(self.k)  # where the answer's columns sit among the candidates
        self._reach = -np.inf  # D: no column outside the candidates nearer q0 (none yet)
        self.queries = 0
        self.calls = 0
        self.changes = 0

    def __call__(self, q: np.ndarray) -> np.ndarray:
        """The indices of the k columns nearest ``q`` ((P,)), sorted."""
        self.calls += 1
        if self._reach > -np.inf and self._from_candidates(q):
            return self._idx
        self.queries += 1
        self._query[0] = q
        more = self.K + 1 if self.K < self.N else self.K
        d, i = self._tree.query(self._query, k=more)
        d, i = d.reshape(-1), i.reshape(-1)
        self._candidates[:] = i[: self.K]
        self._reach = float(d[self.K]) if self.K < self.N else np.inf
        np.take(self._points, self._candidates, axis=0, out=self._at)
        self._q0[:] = q
        self._chosen[:] = np.arange(self.k)  # the nearest k come first among the candidates
        self._renew(i[: self.k])
        return self._idx

    @property
    def points(self) -> np.ndarray:
        """The columns' points ((N, P), read only by convention)."""
        return self._points

    def query(self, q: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The kd-tree's own answer: the distances and indices of the ``k`` nearest of
        ``q`` ((P,)), nearest first, at most all N (no candidates kept)."""
        if int(k) != k or k < 1:
            raise ConfigError(f"k: expected a whole number >= 1, got {k!r}")
        self._query[0] = q
        d, i = self._tree.query(self._query, k=min(int(k), self.N))
        return np.atleast_1d(d).reshape(-1), np.atleast_1d(i).reshape(-1).astype(np.intp)

    def _from_candidates(self, q: np.ndarray) -> bool:
        """Whether the k nearest candidates of ``q`` are provably its k nearest columns (then
        in ``_idx``). The last answer's candidates are tried first: while no other candidate
        is as near as the farthest of them, they are still the k nearest candidates."""
        np.subtract(q, self._q0, out=self._step)
        delta = float(np.sqrt(self._step @ self._step))
        np.subtract(self._at, q, out=self._diff)
        np.einsum("ij,ij->i", self._diff, self._diff, out=self._d2)
        if self.k == self.K:  # every candidate is a neighbour
            return bool(np.sqrt(self._d2.max()) < self._reach - delta)
        farthest = self._d2.take(self._chosen).max()
        if np.count_nonzero(self._d2 <= farthest) == self.k:  # the same k: their indices, sorted, stand
            return bool(np.sqrt(farthest) < self._reach - delta)
        nearest = np.argpartition(self._d2, self.k - 1)[: self.k]
        if np.sqrt(self._d2[nearest].max()) >= self._reach - delta:
            return False
        self._chosen[:] = nearest
        self._renew(self._candidates.take(nearest))
        return True

    def _renew(self, idx: np.ndarray) -> None:
        """The answer ``idx`` (any order) sorted into ``_idx``, counted when it differs."""
        idx.sort()
        if self.changes == 0 or not np.array_equal(idx, self._idx):
            self.changes += 1
            self._idx[:] = idx
