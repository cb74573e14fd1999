"""SmartRTL: the breadcrumb trail of the flown track and the way home planned on it.

ArduCopter's SmartRTL records the flown path and returns along it, cutting
the loops it finds. Here the trail is recorded every ``spacing_m`` with loops
pruned as points arrive (:class:`LoopPruner`, O(1) per point), simplified
(Ramer-Douglas-Peucker) when a return starts, and then shortcut through the
free space the vehicle's own city map shows (:class:`ReturnMap`, exact
python-fcl capsule queries, a bounded number per return:
:func:`shortcut_return`). :func:`plan_return` turns the trail into the path
a return flies, ending above the launch point.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from protocol.geometry import greedy_shortcut, polyline_length_m
from protocol.obstacles import ObstacleSet, segment_free_in_box
from protocol.scenario import Bounds, Scenario


def simplify_polyline(points: np.ndarray, tolerance_m: float) -> np.ndarray:
    """Ramer-Douglas-Peucker: keep the points needed to stay within ``tolerance_m`` of the track."""
    pts = np.asarray(points, dtype=float)
    n = len(pts)
    if n <= 2:
        return pts
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = pts[i], pts[j]
        ab = b - a
        L2 = float(ab @ ab)
        seg = pts[i + 1:j]
        if L2 == 0.0:
            d = np.linalg.norm(seg - a, axis=1)
        else:
            s = np.clip((seg - a) @ ab / L2, 0.0, 1.0)
            d = np.linalg.norm(seg - (a + s[:, None] * ab), axis=1)
        k = int(np.argmax(d))
        if d[k] > tolerance_m:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return pts[keep]


class LoopPruner:
    """Cuts loops as points arrive (SmartRTL's loop pruning), O(1) per point.

    A new point within ``reach_m`` of an earlier kept point (not one of the last
    two) drops every point in between: the shortcut is at most ``reach_m`` long
    between two points that were both flown, so it stays in the free space the
    vehicle just crossed. Earlier points are found in a hash grid of
    ``reach_m`` cells, so a long trail costs no more per point than a short one
    (a scan of the whole trail per point made a 9 km trail take a second).
    Works on ``points`` in place.
    """

    def __init__(self, reach_m: float, points: list[np.ndarray]):
        self.reach_m = float(reach_m)
        self.points = points
        self._serials: list[int] = []
        self._cells: dict[tuple[int, int, int], list[tuple[int, int]]] = {}
        self._next_serial = 0
        kept = list(points)
        points.clear()
        for p in kept:
            self.add(p)

    def _cell(self, p) -> tuple[int, int, int]:
        r = self.reach_m
        return (math.floor(float(p[0]) / r), math.floor(float(p[1]) / r), math.floor(float(p[2]) / r))

    def loop_start(self, p) -> int | None:
        """Index of the nearest earlier point within reach (not the last two), or None."""
        m = len(self.points) - 2
        if m <= 0:
            return None
        px, py, pz = float(p[0]), float(p[1]), float(p[2])
        cx, cy, cz = self._cell(p)
        best, best_d2 = None, self.reach_m * self.reach_m
        serials, pts = self._serials, self.points
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for idx, serial in self._cells.get((cx + dx, cy + dy, cz + dz), ()):
                        if idx >= m or serials[idx] != serial:
                            continue  # one of the last two, or cut out by an earlier loop
                        q = pts[idx]
                        d2 = (float(q[0]) - px) ** 2 + (float(q[1]) - py) ** 2 + (float(q[2]) - pz) ** 2
                        if d2 < best_d2 or (d2 == best_d2 and (best is None or idx < best)):
                            best, best_d2 = idx, d2
        return best

    def add(self, p: np.ndarray) -> None:
        k = self.loop_start(p)
        if k is not None:
            del self.points[k + 1:]
            del self._serials[k + 1:]
        idx, serial = len(self.points), self._next_serial
        self._next_serial += 1
        self.points.append(p)
        self._serials.append(serial)
        self._cells.setdefault(self._cell(p), []).append((idx, serial))

    def clear(self) -> None:
        self.points.clear()
        self._serials.clear()
        self._cells.clear()


def prune_loops(points: np.ndarray, reach_m: float) -> np.ndarray:
    """Cut out loops: where the track comes back within ``reach_m`` of an earlier point, skip between.

    The shortcut is at most ``reach_m`` long between two points that were both
    flown, so it stays in the free space the vehicle just crossed (SmartRTL's
    loop pruning; :class:`LoopPruner`).
    """
    out: list[np.ndarray] = []
    pruner = LoopPruner(reach_m, out)
    for p in np.asarray(points, dtype=float):
        pruner.add(p)
    return np.asarray(out)


@dataclass
class BreadcrumbTrail:
    """The flown track, recorded every ``spacing_m`` (SmartRTL's SRTL_ACCURACY), loops pruned as it goes."""

    spacing_m: float = 2.0
    simplify_m: float = 0.1
    """Largest departure of the return path from the flown track (balconies are 0.8 m from walls)."""
    points: list[np.ndarray] = field(default_factory=list)
    _pruner: LoopPruner = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._pruner = LoopPruner(self.spacing_m * 0.75, self.points)

    def record(self, position_m: np.ndarray) -> None:
        if self.points:
            last = self.points[-1]
            dx, dy, dz = (float(position_m[0] - last[0]), float(position_m[1] - last[1]),
                          float(position_m[2] - last[2]))
            if dx * dx + dy * dy + dz * dz < self.spacing_m * self.spacing_m:
                return
        self._pruner.add(np.array(position_m, dtype=float))

    def clear(self) -> None:
        self._pruner.clear()

    def return_path(self, here_m: np.ndarray) -> np.ndarray:
        """From here back along the track to its first point (the launch point)."""
        here = np.array(here_m, dtype=float)
        k = self._pruner.loop_start(here)
        track = [*(self.points if k is None else self.points[:k + 1]), here]
        return simplify_polyline(np.asarray(track)[::-1], self.simplify_m)


@dataclass(frozen=True)
class ReturnMap:
    """What the vehicle knows of the city for its return (the scenario's obstacles and bounds).

    A straight segment is usable when a sphere of ``radius_m`` (vehicle radius
    + safety margin) swept along it touches no obstacle (one exact capsule
    query, :meth:`protocol.obstacles.ObstacleSet.segment_free`), stays inside
    the bounds under the ceiling and above the ground (z = 0). The free box
    left by bounds and ground is convex, so that part checks end points only.
    """

    obstacles: ObstacleSet
    bounds: Bounds
    radius_m: float
    max_queries: int = 256
    """Segment queries allowed per return (10-40 us each in Manhattan, 0.5 ms at worst)."""

    def __post_init__(self) -> None:
        if not (self.radius_m > 0 and math.isfinite(self.radius_m)):
            raise ValueError(f"ReturnMap.radius_m = {self.radius_m!r}: must be a positive number")
        if self.max_queries < 1:
            raise ValueError(f"ReturnMap.max_queries = {self.max_queries!r}: must be at least 1")

    @classmethod
    def from_scenario(cls, scenario: Scenario, max_queries: int = 256) -> ReturnMap:
        """The scenario's obstacles with the truck pad, bounds, and its vehicle radius + safety margin."""
        lim = scenario.limits
        return cls(ObstacleSet(scenario.all_obstacles), scenario.bounds,
                   lim.vehicle_radius_m + lim.safety_margin_m, max_queries)

    def segment_free(self, a: Sequence[float], b: Sequence[float]) -> bool:
        lo, hi = self.bounds.min_m, self.bounds.max_m
        lo = (lo[0], lo[1], max(lo[2], 0.0))  # the ground is z = 0
        return segment_free_in_box(self.obstacles, a, b, lo, hi, self.radius_m)


def shortcut_return(points: Sequence[Sequence[float]], segment_free: Callable[[tuple, tuple], bool],
                    max_queries: int, candidates: int = 8) -> tuple[np.ndarray, int, bool]:
    """Greedy shortcut of a polyline (:func:`protocol.geometry.greedy_shortcut`) on a query budget.

    ``points`` runs from here to home along the trail; the result keeps both
    ends and a subsequence of the points between, so where no shortcut is
    found the vehicle flies the trail segment it already flew. Per jump, while
    the budget left is at least twice the points left: the exact farthest free
    point, scanning back from the end; otherwise the end point, then
    ``candidates`` points spread over what is left (farthest first), then a
    binary search between the farthest free candidate and the next blocked one.
    A point whose own sphere is not free (a balcony approach, flown with a
    smaller margin) is left along the trail at the cost of one query. At most
    ``max_queries`` segment queries in all (the search runs inside the control
    loop when a return starts); when they run out, the rest of the trail is
    kept as it is.

    Returns the path, the number of queries made and whether the budget ran out.
    """
    pts = [tuple(float(v) for v in p) for p in points]
    n = len(pts)
    if n <= 2:
        return np.asarray(pts, dtype=float).reshape(-1, 3), 0, False
    queries = 0
    exhausted = False

    def free(i: int, j: int) -> bool:
        nonlocal queries
        queries += 1
        return segment_free(pts[i], pts[j])

    def farthest_free(i: int) -> int:
        nonlocal exhausted
        if i >= n - 2:
            return i + 1
        if queries >= max_queries:
            exhausted = True  # the rest of the trail is kept as it is
            return i + 1
        best = i + 1
        if not free(i, i):  # this point sits inside the margin: follow the trail out
            return best
        left = n - 2 - i  # points strictly between here and the end
        if left <= (max_queries - queries) // 2:
            # Budget to spare: the exact farthest free point, scanning back from the end.
            for j in range(n - 1, i + 1, -1):
                if queries >= max_queries:
                    break
                if free(i, j):
                    return j
            return best
        if queries < max_queries and free(i, n - 1):
            return n - 1
        # Farthest-first candidates; hi is the nearest blocked point beyond the best free one.
        step = max(1, (n - 1 - (i + 1)) // candidates)
        hi = n - 1
        for j in range(n - 1 - step, i + 1, -step):
            if queries >= max_queries:
                break
            if free(i, j):
                best = j
                break
            hi = j
        while hi - best > 1 and queries < max_queries:
            mid = (best + hi) // 2
            if free(i, mid):
                best = mid
            else:
                hi = mid
        return best

    path = greedy_shortcut(pts, None, farthest_free)
    return np.asarray(path, dtype=float), queries, exhausted


@dataclass(frozen=True)
class ReturnPlan:
    """The path a return flies, what the plain trail would have been, and what the search cost."""

    path_m: np.ndarray
    trail_m: np.ndarray
    queries: int
    budget_exhausted: bool

    @property
    def length_m(self) -> float:
        return polyline_length_m(self.path_m)

    @property
    def trail_length_m(self) -> float:
        return polyline_length_m(self.trail_m)


def plan_return(trail_path_m: np.ndarray, here_m: np.ndarray, truck_m: np.ndarray,
                ground_z_at: Callable[[np.ndarray], float], return_map: ReturnMap | None) -> ReturnPlan:
    """From here along the trail (``trail_path_m``, here first) to above the launch point.

    A trail that began at the truck ends over its centre; the end is at least
    2 m above the ground the autopilot knows there. With a map the trail is
    shortcut (:func:`shortcut_return`), without one it is flown as recorded.
    """
    here = np.array(here_m, dtype=float)
    path = np.asarray(trail_path_m, dtype=float).reshape(-1, 3)
    end = path[-1].copy()
    if float(np.linalg.norm(end[:2] - truck_m[:2])) < 5.0:
        end[:2] = truck_m[:2]
    end[2] = max(end[2], ground_z_at(end) + 2.0)
    trail = np.asarray([here, end] if len(path) == 1 else [*path[:-1], end], dtype=float)
    if return_map is None:
        return ReturnPlan(trail, trail, 0, False)
    short, queries, exhausted = shortcut_return(trail, return_map.segment_free, return_map.max_queries)
    return ReturnPlan(short, trail, queries, exhausted)


__all__ = ["BreadcrumbTrail", "LoopPruner", "ReturnMap", "ReturnPlan", "plan_return", "prune_loops",
           "shortcut_return", "simplify_polyline"]
