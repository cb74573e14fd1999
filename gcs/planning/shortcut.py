"""Path shortcutting (OMPL's PathSimplifier idea) on the exact collision world.

A tree path from RRT* zig-zags; its length is mostly sampling noise. Two
passes pull it taut inside its homotopy class:

1. greedy vertex shortcutting: from each kept vertex jump to the farthest
   later vertex it sees;
2. partial shortcuts: join two random points *on* the path (not just its
   vertices) when the straight segment between them is free; this cuts the
   corners greedy shortcutting cannot, converging towards the locally
   shortest path.

Every accepted segment was checked with the exact swept-sphere query, so the
result is collision-free by construction (the planner re-verifies anyway).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np

from gcs.planning.collision_world import CollisionWorld
from protocol.geometry import greedy_shortcut as shared_greedy_shortcut
from protocol.geometry import polyline_length_m

Point = tuple[float, float, float]


def _dist(a: Sequence[float], b: Sequence[float]) -> float:
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


def greedy_shortcut(world: CollisionWorld, points: list[Point], radius_m: float | None = None) -> list[Point]:
    """Keep only the vertices needed: from each kept vertex jump to the farthest visible one."""
    return shared_greedy_shortcut(points, lambda a, b: world.segment_free(a, b, radius_m))


def partial_shortcut(
    world: CollisionWorld,
    points: list[Point],
    rng: np.random.Generator,
    *,
    trials: int,
    patience: int,
    radius_m: float | None = None,
    min_gain_m: float = 0.01,
) -> list[Point]:
    """Random point-to-point shortcuts along the path until ``patience`` trials in a row fail."""
    pts = list(points)
    fails = 0
    uniforms = rng.random((trials, 2)).tolist()
    cum = _cumulative(pts)  # arc length at each vertex; recomputed only when the path changes
    for u1, u2 in uniforms:
        if fails >= patience or len(pts) < 3:
            break
        total = cum[-1]
        s1, s2 = sorted((u1 * total, u2 * total))
        i1 = _segment_index(cum, s1)
        i2 = _segment_index(cum, s2)
        if i1 == i2:
            fails += 1
            continue
        p1 = _point_at(pts, cum, i1, s1)
        p2 = _point_at(pts, cum, i2, s2)
        if _dist(p1, p2) > (s2 - s1) - min_gain_m or not world.segment_free(p1, p2, radius_m):
            fails += 1
            continue
        # p1 lies on segment i1 (pts[i1] -> pts[i1 + 1]), p2 on segment i2.
        pts = [*pts[: i1 + 1], p1, p2, *pts[i2 + 1 :]]
        pts = _drop_duplicates(pts)
        cum = _cumulative(pts)
        fails = 0
    return pts


def _cumulative(pts: list[Point]) -> list[float]:
    cum = [0.0]
    for a, b in zip(pts, pts[1:], strict=False):
        cum.append(cum[-1] + _dist(a, b))
    return cum


def _axis_optimum(a: Point, b: Point, c: Point, k: int) -> float:
    """The value of b[k] minimising |ab| + |bc| with b's other coordinates fixed.

    With A, C the distances from b to a, c in the other two coordinates, the
    minimiser of sqrt(A^2 + (t - a_k)^2) + sqrt(C^2 + (t - c_k)^2) splits
    a_k -> c_k in the ratio A : C (the unrolled straight line).
    """
    o = [j for j in range(3) if j != k]
    ra = math.hypot(b[o[0]] - a[o[0]], b[o[1]] - a[o[1]])
    rc = math.hypot(b[o[0]] - c[o[0]], b[o[1]] - c[o[1]])
    if ra + rc < 1e-12:
        return b[k]
    return a[k] + (c[k] - a[k]) * ra / (ra + rc)


def slide_corners(
    world: CollisionWorld,
    points: list[Point],
    *,
    passes: int = 8,
    tol_m: float | None = None,
    min_gain_frac: float = 0.003,
    radius_m: float | None = None,
) -> list[Point]:
    """Pull each corner taut: drop it, move it along one axis, or slide it along its segments.

    For corner b between a and c, in order:

    - drop b when a -> c is free;
    - move one coordinate of b (z, then x, then y) towards the value that
      minimises |ab| + |bc| (halving the move until both segments are free):
      this slides a corner along a vertical or horizontal box edge, which no
      shortcut between points on the path can do;
    - slide b along b -> c to the farthest point b' (bisection to ``tol_m``) with a -> b'
      free (b' -> c is part of b -> c), then the same towards a.

    Every accepted move keeps the path free and shortens it. Passes repeat
    until one gains less than ``min_gain_frac`` of the length. Corners are
    placed to ``tol_m`` (default 0.4 x the clearance radius).
    """
    seg_free = world.segment_free
    if tol_m is None:  # corner precision in proportion to the clearance kept
        tol_m = 0.4 * (world.radius_m if radius_m is None else radius_m)
    pts = list(points)
    length = polyline_length_m(pts)
    for _ in range(passes):
        i = 1
        while i < len(pts) - 1:
            a, b, c = pts[i - 1], pts[i], pts[i + 1]
            if seg_free(a, c, radius_m):
                del pts[i]
                continue
            for k in (2, 0, 1):
                step = _axis_optimum(a, b, c, k) - b[k]
                if abs(step) < tol_m:
                    continue
                # Probe the smallest move first: a corner that is already taut
                # against an edge costs one or two queries, not six.
                for frac in (0.25, 1.0, 0.5):
                    q = list(b)
                    q[k] = b[k] + frac * step
                    qt = (q[0], q[1], q[2])
                    ok = seg_free(a, qt, radius_m) and seg_free(qt, c, radius_m)
                    if frac == 0.25:
                        if not ok:
                            break
                        small = qt
                    elif ok:
                        b = qt
                        break
                else:
                    b = small
            for forward in (True, False):
                x, y = (a, c) if forward else (c, a)
                seg = _dist(b, y)
                if seg <= tol_m:
                    continue
                lo, hi = tol_m / seg, 1.0
                probe = (b[0] + lo * (y[0] - b[0]), b[1] + lo * (y[1] - b[1]), b[2] + lo * (y[2] - b[2]))
                if not seg_free(x, probe, radius_m):
                    continue  # taut already: no slide of even tol_m is free
                for _ in range(12):
                    if (hi - lo) * seg <= tol_m:
                        break
                    t = 0.5 * (lo + hi)
                    q3 = (b[0] + t * (y[0] - b[0]), b[1] + t * (y[1] - b[1]), b[2] + t * (y[2] - b[2]))
                    if seg_free(x, q3, radius_m):
                        lo = t
                    else:
                        hi = t
                b = (b[0] + lo * (y[0] - b[0]), b[1] + lo * (y[1] - b[1]), b[2] + lo * (y[2] - b[2]))
            pts[i] = b
            i += 1
        new_length = polyline_length_m(pts)
        gain = length - new_length
        length = new_length
        if gain < min_gain_frac * length:
            break
    return pts


def simplify_path(
    world: CollisionWorld,
    points: Sequence[Sequence[float]],
    radius_m: float | None = None,
    *,
    corner_tol_m: float | None = None,
    passes: int = 8,
) -> list[Point]:
    """Greedy shortcuts, then corner sliding: a tree path pulled taut in its homotopy class.

    ``corner_tol_m`` and ``passes``: corner placement precision and most
    sliding passes (see :func:`slide_corners`); a rough first sliding is
    enough before :func:`polish_path`, which slides again."""
    pts = [tuple(map(float, p)) for p in points]
    pts = greedy_shortcut(world, pts, radius_m)
    return slide_corners(world, pts, radius_m=radius_m, tol_m=corner_tol_m, passes=passes)


def polish_path(
    world: CollisionWorld,
    points: Sequence[Sequence[float]],
    rng: np.random.Generator,
    *,
    trials: int = 300,
    patience: int = 40,
    radius_m: float | None = None,
    corner_tol_m: float | None = None,
) -> list[Point]:
    """Partial shortcuts, greedy again, corner sliding again, on a simplified path.

    Partial shortcuts add vertices (two per accepted shortcut), which is what
    lets a corner wrap a box edge with two vertices where one cannot lie
    taut; the final sliding pulls those taut.
    """
    pts = [tuple(map(float, p)) for p in points]
    if trials <= 0:
        return pts
    pts = partial_shortcut(world, pts, rng, trials=trials, patience=patience, radius_m=radius_m)
    pts = greedy_shortcut(world, pts, radius_m)
    return slide_corners(world, pts, radius_m=radius_m, tol_m=corner_tol_m)


def shortcut_path(
    world: CollisionWorld,
    points: Sequence[Sequence[float]],
    rng: np.random.Generator,
    *,
    trials: int = 300,
    patience: int = 40,
    radius_m: float | None = None,
) -> list[Point]:
    """The whole simplifier: :func:`simplify_path` then :func:`polish_path`."""
    pts = simplify_path(world, points, radius_m)
    return polish_path(world, pts, rng, trials=trials, patience=patience, radius_m=radius_m)


def _segment_index(cum: list[float], s: float) -> int:
    """Index i of the segment cum[i] <= s < cum[i + 1] (the last one for s == total)."""
    return min(max(bisect.bisect_right(cum, s) - 1, 0), len(cum) - 2)


def _point_at(pts: list[Point], cum: list[float], i: int, s: float) -> Point:
    seg = cum[i + 1] - cum[i]
    t = 0.0 if seg <= 0 else (s - cum[i]) / seg
    a, b = pts[i], pts[i + 1]
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]))


def _drop_duplicates(pts: list[Point], tol_m: float = 1e-6) -> list[Point]:
    out = [pts[0]]
    for p in pts[1:]:
        if _dist(p, out[-1]) > tol_m:
            out.append(p)
    if _dist(out[-1], pts[-1]) > 0:  # keep the exact goal
        out[-1] = pts[-1]
    return out
