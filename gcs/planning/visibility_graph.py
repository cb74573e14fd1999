"""Shortest paths among axis-aligned boxes: a visibility graph over inflated-box edges.

Why: in a city of boxes the shortest path for a sphere of radius ``r`` bends
only on the edges of the boxes grown by ``r`` (a taut string between convex
obstacles touches them on edges and faces, and a box's faces are flat). So
points on those edges, joined wherever the straight segment between them is
free, form a graph whose shortest path is close to the true shortest path.
That gives the planner two things a sampler cannot: an independent reference
length (``gcs bench cities``) and a deterministic fallback for legs the
sampler fails on (a balcony deep in a dead-end street, whose only way in is a
detour many times the straight line).

Method:

- every box is grown by ``r`` on each axis (a cube, not a ball: the grown box
  contains the true sphere-swept obstacle, so everything this graph calls
  free is free for the exact capsule query too) and points are put on its
  12 edges, ``pad_m`` outside it: the 8 corners, evenly spaced points along
  each edge (at most ``max_points_per_edge``), and on each edge the points
  level with the query's start and goal (paths are often level);
- points inside another grown box or outside the flyable volume are dropped;
- A* from the start with the straight-line heuristic; the neighbours of a
  popped point are the points its straight segment reaches free of every
  grown box, tested in a numba kernel only for points the pop could improve;
- the found polyline is then pulled taut: its bends slide along their edges
  to the positions of least total length (a convex problem: each bend is a
  point of a segment), vertices that see past each other are dropped, and the
  result is kept only where it stays free.

Boxes only: an :class:`~protocol.scenario.OrientedBox` and an imported
city's :class:`~protocol.scenario.BuildingMesh` are replaced by their
axis-aligned bounding boxes (conservative: the graph may miss a path between
rotated buildings, never call a colliding one free); an OBJ/STL mesh makes the graph
unavailable (:func:`box_obstacles` returns None). The planner re-verifies
every path on the exact python-fcl world.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numba
import numpy as np
from scipy.optimize import minimize

from protocol.geometry import rpy_deg_to_matrix
from protocol.scenario import Bounds, Box, BuildingMesh, OrientedBox

Point = tuple[float, float, float]


@dataclass(frozen=True)
class VisibilityConfig:
    """How densely edges are sampled (lengths in metres)."""

    edge_spacing_m: float = 25.0
    """Spacing of the evenly spaced points along an edge (before the cap below)."""
    max_points_per_edge: int = 6
    """Most evenly spaced points per edge (a 900 m tower edge gets this many)."""
    pad_m: float = 0.02
    """Points sit this far outside the grown boxes, so segments between them graze nothing."""


@dataclass(frozen=True)
class VisibilityPath:
    """A shortest path found on the graph."""

    waypoints: tuple[Point, ...]
    length_m: float
    graph_points: int
    """Edge points in the graph (besides start and goal)."""
    expansions: int
    """Points popped by A*."""
    segment_tests: int
    """Segments tested against the grown boxes."""
    time_s: float


def box_obstacles(obstacles: Sequence) -> tuple[np.ndarray, np.ndarray] | None:
    """(mins, maxs) as m x 3 arrays of the obstacles' axis-aligned boxes; None for an OBJ/STL mesh."""
    lo, hi = [], []
    for o in obstacles:
        if isinstance(o, Box):
            lo.append(o.min_m)
            hi.append(o.max_m)
        elif isinstance(o, OrientedBox):
            half = np.abs(rpy_deg_to_matrix(o.rpy_deg)) @ (np.asarray(o.size_m, float) / 2)
            lo.append(np.asarray(o.center_m) - half)
            hi.append(np.asarray(o.center_m) + half)
        elif isinstance(o, BuildingMesh):  # its bounding box contains it: conservative, as above
            lo.append(o.vertices_m.min(axis=0))
            hi.append(o.vertices_m.max(axis=0))
        else:
            return None
    return np.array(lo, float).reshape(-1, 3), np.array(hi, float).reshape(-1, 3)


@numba.njit(cache=True)
def _segment_hits(ax, ay, az, bx, by, bz, lo, hi):
    """True when the closed segment a -> b meets one of the closed boxes [lo_k, hi_k]."""
    dx, dy, dz = bx - ax, by - ay, bz - az
    for k in range(lo.shape[0]):
        t0, t1 = 0.0, 1.0
        miss = False
        for axis in range(3):
            if axis == 0:
                p, d = ax, dx
            elif axis == 1:
                p, d = ay, dy
            else:
                p, d = az, dz
            lo_a, hi_a = lo[k, axis], hi[k, axis]
            if abs(d) < 1e-12:
                if p < lo_a or p > hi_a:
                    miss = True
                    break
            else:
                ta, tb = (lo_a - p) / d, (hi_a - p) / d
                if ta > tb:
                    ta, tb = tb, ta
                if ta > t0:
                    t0 = ta
                if tb < t1:
                    t1 = tb
                if t0 > t1:
                    miss = True
                    break
        if not miss:
            return True
    return False


@numba.njit(cache=True)
def _visible(p, q, idx, lo, hi, out):
    """out[j] = the segment p -> q[idx[j]] meets none of the boxes."""
    for j in range(idx.shape[0]):
        i = idx[j]
        out[j] = not _segment_hits(p[0], p[1], p[2], q[i, 0], q[i, 1], q[i, 2], lo, hi)


class BoxVisibilityGraph:
    """Shortest paths for a sphere of ``radius_m`` among boxes, inside ``bounds`` above the ground."""

    def __init__(
        self,
        box_min_m: np.ndarray,
        box_max_m: np.ndarray,
        bounds: Bounds,
        radius_m: float,
        config: VisibilityConfig | None = None,
    ):
        if not (radius_m > 0 and math.isfinite(radius_m)):
            raise ValueError(f"radius_m = {radius_m!r}: must be a positive number")
        self.config = cfg = config or VisibilityConfig()
        self.radius_m = float(radius_m)
        self.lo = np.ascontiguousarray(np.asarray(box_min_m, float).reshape(-1, 3) - radius_m)
        self.hi = np.ascontiguousarray(np.asarray(box_max_m, float).reshape(-1, 3) + radius_m)
        b_lo = np.array(bounds.min_m, float)
        b_lo[2] = max(b_lo[2], 0.0)
        self.free_lo = b_lo + radius_m
        self.free_hi = np.array(bounds.max_m, float) - radius_m
        self._edges = self._box_edges(cfg.pad_m)
        pts, edge_of = self._edge_points(self._edges, cfg)
        self.points, self.edge_of = self._keep_free(pts, edge_of)

    # ------------------------------------------------------------------
    # Graph points

    def _box_edges(self, pad: float) -> np.ndarray:
        """The 12 edges of every grown box, ``pad`` outside it: e x 2 x 3 (end points)."""
        lo, hi = self.lo - pad, self.hi + pad
        out = []
        for axis in range(3):
            a, b = (axis + 1) % 3, (axis + 2) % 3
            for ua in (lo[:, a], hi[:, a]):
                for ub in (lo[:, b], hi[:, b]):
                    e0 = np.empty_like(lo)
                    e0[:, axis], e0[:, a], e0[:, b] = lo[:, axis], ua, ub
                    e1 = e0.copy()
                    e1[:, axis] = hi[:, axis]
                    out.append(np.stack([e0, e1], axis=1))
        return np.concatenate(out) if out else np.empty((0, 2, 3))

    @staticmethod
    def _edge_points(edges: np.ndarray, cfg: VisibilityConfig) -> tuple[np.ndarray, np.ndarray]:
        """Corners and evenly spaced points of every edge, with the edge each lies on."""
        if not len(edges):
            return np.empty((0, 3)), np.empty(0, dtype=np.intp)
        length = np.linalg.norm(edges[:, 1] - edges[:, 0], axis=1)
        n = np.clip(np.ceil(length / cfg.edge_spacing_m).astype(int), 1, cfg.max_points_per_edge + 1)
        pts, of = [], []
        for k in np.unique(n):
            sel = np.flatnonzero(n == k)
            t = np.linspace(0.0, 1.0, k + 1)  # both corners and k - 1 points between
            e0, e1 = edges[sel, 0], edges[sel, 1]
            pts.append((e0[:, None, :] + t[None, :, None] * (e1 - e0)[:, None, :]).reshape(-1, 3))
            of.append(np.repeat(sel, len(t)))
        return np.concatenate(pts), np.concatenate(of)

    def _keep_free(self, pts: np.ndarray, edge_of: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Drop points outside the flyable volume or inside a grown box; merge duplicates."""
        ok = ((pts >= self.free_lo) & (pts <= self.free_hi)).all(axis=1)
        pts, edge_of = pts[ok], edge_of[ok]
        inside = np.zeros(len(pts), dtype=bool)
        for start in range(0, len(self.lo), 64):  # bounded memory: points x 64 boxes at a time
            lo, hi = self.lo[start : start + 64], self.hi[start : start + 64]
            inside |= ((pts[:, None, :] > lo[None]) & (pts[:, None, :] < hi[None])).all(axis=2).any(axis=1)
        pts, edge_of = pts[~inside], edge_of[~inside]
        _, first = np.unique(np.round(pts, 6), axis=0, return_index=True)
        first.sort()
        return np.ascontiguousarray(pts[first]), edge_of[first]

    def _level_points(self, levels: Sequence[Point]) -> tuple[np.ndarray, np.ndarray]:
        """Points on every edge level with one of ``levels`` along the edge's own axis."""
        e = self._edges
        if not len(e):
            return np.empty((0, 3)), np.empty(0, dtype=np.intp)
        axis = np.argmax(np.abs(e[:, 1] - e[:, 0]), axis=1)
        pts, of = [], []
        for lv in levels:
            v = np.asarray(lv, float)[axis]
            a0, a1 = e[np.arange(len(e)), 0, axis], e[np.arange(len(e)), 1, axis]
            sel = np.flatnonzero((v > a0) & (v < a1))
            p = e[sel, 0].copy()
            p[np.arange(len(sel)), axis[sel]] = v[sel]
            pts.append(p)
            of.append(sel)
        return self._keep_free(np.concatenate(pts), np.concatenate(of))

    # ------------------------------------------------------------------
    # Queries

    def segment_free(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """The segment misses every grown box (and both ends are in the flyable volume)."""
        for p in (a, b):
            if not all(self.free_lo[i] <= p[i] <= self.free_hi[i] for i in range(3)):
                return False
        return not _segment_hits(*map(float, a), *map(float, b), self.lo, self.hi)

    def inside_grown(self, p: Sequence[float]) -> bool:
        """``p`` lies strictly inside a grown box (it can still be clear by ``radius_m`` near an edge)."""
        q = np.asarray(p, float)
        return bool(((q > self.lo) & (q < self.hi)).all(axis=1).any())

    def shortest_path(
        self,
        start: Sequence[float],
        goal: Sequence[float],
        deadline_s: float | None = None,
        exact: Callable[[Point, Point], bool] | None = None,
    ) -> VisibilityPath | None:
        """The shortest path found from start to goal, or None (no path in the graph / out of time).

        ``deadline_s`` is a ``time.perf_counter()`` value after which the search gives up.
        An end clear by the radius can still lie inside a grown box (the cube's
        corners reach farther than the sphere's): its segments are then asked of
        ``exact`` (the python-fcl world's swept-sphere query), when given.
        """
        t0 = time.perf_counter()
        s = tuple(float(v) for v in start)
        g = tuple(float(v) for v in goal)
        s_in = exact is not None and self.inside_grown(s)
        g_in = exact is not None and self.inside_grown(g)
        ends = {p for p, inside in ((s, s_in), (g, g_in)) if inside}

        def seg_ok(a: Point, b: Point) -> bool:
            if self.segment_free(a, b):
                return True
            return bool(ends) and (a in ends or b in ends) and exact(a, b)

        extra, extra_of = self._level_points([s, g])
        pts = np.ascontiguousarray(np.vstack([np.array([s, g]), self.points, extra]))
        edge_of = np.concatenate([[-1, -1], self.edge_of, extra_of]).astype(np.intp)
        n = len(pts)
        cost = np.full(n, np.inf)
        parent = np.full(n, -1, dtype=np.intp)
        closed = np.zeros(n, dtype=bool)
        h = np.linalg.norm(pts - pts[1], axis=1)
        cost[0] = 0.0
        heap = [(float(h[0]), 0)]
        tests = pops = 0
        free_buf = np.empty(n, dtype=np.bool_)
        while heap:
            f, i = heapq.heappop(heap)
            if closed[i]:
                continue
            closed[i] = True
            pops += 1
            if i == 1:
                break
            if deadline_s is not None and pops % 16 == 0 and time.perf_counter() > deadline_s:
                return None
            via = cost[i] + np.linalg.norm(pts - pts[i], axis=1)
            cand = np.flatnonzero(~closed & (via < cost - 1e-9) & (via + h < cost[1] - 1e-9))
            if not len(cand):
                continue
            out = free_buf[: len(cand)]
            _visible(pts[i], pts, cand, self.lo, self.hi, out)
            tests += len(cand)
            if (i == 0 and s_in) or g_in:  # the kernel is conservative at an end inside a grown box
                p = tuple(pts[i])
                for k in np.flatnonzero(~out).tolist():
                    if (i == 0 and s_in) or cand[k] == 1:
                        out[k] = exact(p, tuple(pts[cand[k]]))
            reach = cand[out]
            cost[reach] = via[reach]
            parent[reach] = i
            for j in reach.tolist():
                heapq.heappush(heap, (float(cost[j] + h[j]), j))
        if not closed[1]:
            return None
        chain = [1]
        while chain[-1] != 0:
            chain.append(int(parent[chain[-1]]))
        chain.reverse()
        path = self._taut([tuple(pts[k]) for k in chain], [int(edge_of[k]) for k in chain], seg_ok)
        return VisibilityPath(
            waypoints=tuple(path),
            length_m=_length(path),
            graph_points=n - 2,
            expansions=pops,
            segment_tests=tests,
            time_s=time.perf_counter() - t0,
        )

    # ------------------------------------------------------------------
    # Pulling the path taut

    def _taut(self, path: list[Point], edges: list[int], seg_ok) -> list[Point]:
        """Slide bends along their edges, drop bends that are seen past; keep only free results."""
        for _ in range(3):
            slid = self._slide(path, edges, seg_ok)
            if slid is not None:
                path = slid
            path, edges = self._drop_seen_past(path, edges, seg_ok)
        return path

    def _slide(self, path: list[Point], edges: list[int], seg_ok) -> list[Point] | None:
        """Bends at their least-length positions along their edges (None if that collides)."""
        inner = [k for k in range(1, len(path) - 1) if edges[k] >= 0]
        if not inner:
            return None
        e0 = np.array([self._edges[edges[k], 0] for k in inner])
        d = np.array([self._edges[edges[k], 1] for k in inner]) - e0
        pts0 = np.array(path, float)
        t0 = np.array(
            [
                float(np.clip(np.dot(pts0[k] - e0[j], d[j]) / max(np.dot(d[j], d[j]), 1e-12), 0.0, 1.0))
                for j, k in enumerate(inner)
            ]
        )

        def length_and_grad(t: np.ndarray) -> tuple[float, np.ndarray]:
            p = pts0.copy()
            p[inner] = e0 + t[:, None] * d
            seg = np.diff(p, axis=0)
            ln = np.linalg.norm(seg, axis=1)
            u = seg / np.maximum(ln, 1e-12)[:, None]
            dp = np.zeros_like(p)  # d length / d point
            dp[:-1] -= u
            dp[1:] += u
            return float(ln.sum()), (dp[inner] * d).sum(axis=1)

        res = minimize(length_and_grad, t0, jac=True, method="L-BFGS-B", bounds=[(0.0, 1.0)] * len(inner))
        p = pts0.copy()
        p[inner] = e0 + res.x[:, None] * d
        out = [tuple(float(v) for v in q) for q in p]
        if _length(out) >= _length(path) - 1e-9:
            return None
        if all(seg_ok(a, b) for a, b in zip(out, out[1:], strict=False)):
            return out
        return None

    def _drop_seen_past(self, path: list[Point], edges: list[int], seg_ok) -> tuple[list[Point], list[int]]:
        """Greedy: from each kept vertex jump to the farthest later vertex it sees."""
        keep = [0]
        i = 0
        while i < len(path) - 1:
            j = len(path) - 1
            while j > i + 1 and not seg_ok(path[i], path[j]):
                j -= 1
            keep.append(j)
            i = j
        return [path[k] for k in keep], [edges[k] for k in keep]


def _length(path: Sequence[Sequence[float]]) -> float:
    return float(sum(math.dist(a, b) for a, b in zip(path, path[1:], strict=False)))


def graph_for_world(
    world, radius_m: float | None = None, config: VisibilityConfig | None = None
) -> BoxVisibilityGraph | None:
    """The visibility graph of a :class:`~gcs.planning.collision_world.CollisionWorld`'s boxes.

    None when an obstacle is not a box (a mesh). ``radius_m`` defaults to the world's.
    """
    boxes = box_obstacles(world.obstacle_set.obstacles)
    if boxes is None:
        return None
    r = world.radius_m if radius_m is None else radius_m
    return BoxVisibilityGraph(boxes[0], boxes[1], world.bounds, r, config)
