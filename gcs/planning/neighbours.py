"""Nearest-node and near-set queries over a growing RRT* tree (scipy's KD-tree).

:class:`NodeIndex` answers the near set of a new node (choose-parent and
rewiring): a KD-tree over the older nodes, rebuilt each time the tree
doubles, plus a brute-force numpy buffer of the newest, so rebuilding costs
O(n log n) amortised and a query never scans more than half the nodes in
numpy (and none in Python).

:class:`PendingNearest` answers "which node is nearest this sample" for the
samples of one search call, drawn before the call starts: one KD-tree query
for all of them at the start, then one vectorised update over the samples
still to come per node added, instead of one nearest-neighbour query per
iteration (most iterations add no node: in a city most steered edges collide).
The KD-tree is imported when a tree first outgrows brute force (``scipy.spatial``
costs about 0.3 s to import; many a city's legs never need it).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class NodeIndex:
    """Positions of the tree's nodes (index = node number) with radius queries."""

    def __init__(self, capacity: int):
        self.pos = np.empty((max(capacity, 4), 3))
        """Node positions; rows ``[0, n)`` are in use."""
        self.n = 0
        self._kd = None  # a scipy cKDTree over rows [0, _kd_n)
        self._kd_n = 0

    def add(self, p: Sequence[float]) -> int:
        """Index a new node; its number."""
        if self.n == len(self.pos):
            self.pos = np.concatenate([self.pos, np.empty_like(self.pos)])
        self.pos[self.n] = p
        self.n += 1
        if self.n - self._kd_n > max(256, self._kd_n):
            from scipy.spatial import cKDTree

            self._kd = cKDTree(self.pos[: self.n])
            self._kd_n = self.n
        return self.n - 1

    def near(self, q: Sequence[float], r: float) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the nodes within ``r`` of ``q`` and their distances."""
        buf_idx = buf_d2 = None
        if self.n > self._kd_n:
            buf = self.pos[self._kd_n : self.n] - q
            d2 = (buf * buf).sum(1)
            sel = np.flatnonzero(d2 <= r * r)
            buf_idx, buf_d2 = sel + self._kd_n, d2[sel]
        if self._kd is None:
            return buf_idx, np.sqrt(buf_d2)
        idx = np.asarray(self._kd.query_ball_point(q, r), dtype=np.intp)
        diff = self.pos[idx] - q
        d2 = (diff * diff).sum(1)
        if buf_idx is not None:
            idx, d2 = np.concatenate([idx, buf_idx]), np.concatenate([d2, buf_d2])
        return idx, np.sqrt(d2)


class PendingNearest:
    """The nearest node of every sample of a search call, kept up to date as nodes are added.

    ``node[i]`` and ``d2[i]`` (squared distance) belong to sample i (iteration i + 1).
    """

    def __init__(self, index: NodeIndex, samples: np.ndarray):
        self._index, self._samples = index, samples
        pos, n0 = index.pos, index.n
        if n0 <= 64:
            diff = samples[:, None, :] - pos[None, :n0, :]
            d2all = (diff * diff).sum(axis=2)
            node = d2all.argmin(axis=1)
            d2 = d2all[np.arange(len(samples)), node]
        else:
            from scipy.spatial import cKDTree

            dk, node = cKDTree(pos[:n0]).query(samples)
            d2 = dk * dk
        self.node = node.astype(np.intp)
        self.d2 = d2

    def added(self, k: int, first: int) -> None:
        """Node ``k`` was added before sample ``first``: it may be the nearest of that one and later ones."""
        rest = self._samples[first:] - self._index.pos[k]
        d2 = (rest * rest).sum(axis=1)
        closer = np.flatnonzero(d2 < self.d2[first:])
        self.d2[closer + first] = d2[closer]
        self.node[closer + first] = k
