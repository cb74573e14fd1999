"""Fewer FCL queries, same answers: pre-rejections and a per-leg answer cache.

In a dense city most steered edges collide, most of those end inside a
building or cross one, and segment queries repeat. So a segment that ends
inside a box or whose midpoint or quarter point lies inside one (an exact
look-up in a grid of cells wholly inside box obstacles) is "not free"
without FCL, and every answer of a leg is remembered. These are
pre-rejections only: whatever might be free is FCL's to answer, and the
planner re-verifies its final path on the collision world itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gcs.planning.collision_world import CollisionWorld
from protocol.scenario import Box


class InteriorGrid:
    """Cells of a regular grid that lie wholly inside an axis-aligned box obstacle.

    A pre-rejection for the tree's steered edges, never an acceptance: an edge
    ending at a point inside an obstacle collides, whatever its start, so it
    needs no FCL query (FCL would say the same). In a dense city most steered
    edges collide and most of those end inside a building; a grid look-up is
    a few arithmetic operations against a swept-sphere query. Only
    :class:`Box` obstacles are rasterised (a box is its own AABB, so "cell
    inside the box" is exact); every other obstacle, and every point near a
    surface, is left to FCL. Built once per planner.
    """

    def __init__(self, world: CollisionWorld, max_cells: int = 6_000_000, cell_min_m: float = 10.0):
        lo = np.array(world.bounds.min_m, dtype=float)
        hi = np.array(world.bounds.max_m, dtype=float)
        extent = np.maximum(hi - lo, 1e-9)
        self.cell_m = max(cell_min_m, float(np.prod(extent) / max_cells) ** (1 / 3))
        self.lo = [float(v) for v in lo]
        self.shape = [max(1, int(math.ceil(e / self.cell_m))) for e in extent]
        nx, ny, nz = self.shape
        self._strides = (ny * nz, nz)
        cells = np.zeros(self.shape, dtype=np.uint8)
        for o in world.obstacle_set.obstacles:
            if not isinstance(o, Box):
                continue
            # cell i spans [lo + i c, lo + (i + 1) c]: wholly inside [bmin, bmax] for i in [i0, i1)
            bmin = (np.array(o.min_m, dtype=float) - lo) / self.cell_m
            bmax = (np.array(o.max_m, dtype=float) - lo) / self.cell_m
            i0 = np.clip(np.ceil(bmin).astype(int), 0, self.shape)
            i1 = np.clip(np.floor(bmax).astype(int), 0, self.shape)
            if (i1 > i0).all():
                cells[i0[0] : i1[0], i0[1] : i1[1], i0[2] : i1[2]] = 1
        self._cells = cells.tobytes()
        self.any = bool(cells.any())
        self._consts = (self._cells, self.cell_m, *self.lo, nx, ny, nz, *self._strides)

    def inside_many(self, points: np.ndarray) -> np.ndarray:
        """:meth:`inside` for every row of an n x 3 array."""
        idx = np.floor((points - np.array(self.lo)) / self.cell_m).astype(np.intp)
        ok = ((idx >= 0) & (idx < np.array(self.shape))).all(axis=1)
        out = np.zeros(len(points), dtype=bool)
        flat = idx[ok] @ np.array([self._strides[0], self._strides[1], 1], dtype=np.intp)
        out[ok] = np.frombuffer(self._cells, dtype=np.uint8)[flat] == 1
        return out

    def segment_enters(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """The segment's midpoint or quarter points lie in a cell wholly inside a box obstacle.

        Then the segment certainly collides (a point of it is inside an
        obstacle), whatever the radius. Three probes catch about a third of
        a leg's colliding segments (a steered edge through a building, a
        shortcut across one) for a fraction of an FCL query; the rest, and
        every free segment, are FCL's to answer.
        """
        cells, c, x0, y0, z0, nx, ny, nz, sx, sy = self._consts
        ax, ay, az = a
        dx, dy, dz = b[0] - ax, b[1] - ay, b[2] - az
        for t in (0.5, 0.25, 0.75):
            i = int((ax + t * dx - x0) // c)
            j = int((ay + t * dy - y0) // c)
            k = int((az + t * dz - z0) // c)
            if 0 <= i < nx and 0 <= j < ny and 0 <= k < nz and cells[i * sx + j * sy + k]:
                return True
        return False

    def inside(self, p: Sequence[float]) -> bool:
        """``p`` lies in a cell wholly inside a box obstacle (so strictly inside the obstacle)."""
        c, (x0, y0, z0) = self.cell_m, self.lo
        i, j, k = int((p[0] - x0) // c), int((p[1] - y0) // c), int((p[2] - z0) // c)
        nx, ny, nz = self.shape
        if not (0 <= i < nx and 0 <= j < ny and 0 <= k < nz):
            return False
        return self._cells[i * self._strides[0] + j * self._strides[1] + k] == 1


class SegmentMemo:
    """Segment queries of one leg: remembered, pre-rejected by the interior grid, else the world's.

    The tree steers from the same nearest node towards the goal again and
    again, and corner sliding re-checks the corners it did not move on every
    pass: about 7 % of a leg's queries repeat one already answered. Segment
    queries are symmetric, so a -> b and b -> a share an answer. A segment
    that the interior grid sees entering a building is answered "not free"
    without FCL (see :meth:`InteriorGrid.segment_enters`). Everything else
    is the world's. It answers segment queries only: what the tree, the
    shortcutting and the visibility graph ask during a leg; the final
    re-verification and every other query go to the world itself.
    """

    def __init__(self, world: CollisionWorld, interior: InteriorGrid | None = None):
        self._world = world
        self._enters = interior.segment_enters if interior is not None and interior.any else None
        self._answers: dict[tuple, bool] = {}
        self.radius_m = world.radius_m
        """The world's default clearance (used when a query gives none)."""

    def segment_free(self, a: Sequence[float], b: Sequence[float], radius_m: float | None = None) -> bool:
        """Whether the swept sphere from ``a`` to ``b`` is free: the world's answer, or one it would give."""
        a, b = tuple(a), tuple(b)
        key = (a, b, radius_m) if a <= b else (b, a, radius_m)
        free = self._answers.get(key)
        if free is None:
            if self._enters is not None and self._enters(a, b):
                free = False
            else:
                free = self._world.segment_free(a, b, radius_m)
            self._answers[key] = free
        return free
