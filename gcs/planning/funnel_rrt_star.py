"""Funnel RRT*: the study's sampler on a textbook RRT*, then shortcutting.

Sampling (the study's equations; :class:`PlannerConfig` names every constant):

- eq. (8), the funnel: a sample lies in the cone with its apex at the start,
  its axis towards the goal and apex (full opening) angle ``theta`` (the
  angle between sample - start and goal - start is at most theta / 2), no
  farther from the start than the reach ``l = L * i / i_lim`` clamped to
  ``[l_min, l_max]`` (``L`` the start-goal distance, ``i`` the iteration,
  ``i_lim`` the attempt's iteration budget). Samples fill the cone's volume
  uniformly; samples outside the city bounds are redrawn.
- eq. (9), the cube: with probability ``cube_probability`` the sample is
  drawn instead from the axis-aligned cube centred on the start with
  half-edge ``l`` (clipped to the bounds), so the tree can get round a wall
  the funnel faces.
- goal bias: with probability ``goal_bias`` the sample is the goal.
- on failure ``theta`` is multiplied by ``theta_growth`` (up to 2 pi: every
  direction), ``i_lim`` by ``budget_growth`` and the goal-connection radius
  by 2, and the same tree keeps growing, at most ``max_attempts`` times in
  all; then :class:`PlanningError`. The work is bounded by the sum of the
  budgets, so an unreachable goal fails in bounded time.

``sampler="uniform"`` samples the whole city volume instead (the ablation).

The defaults are measured on the reference route, not copied (the study's
constants other than theta are not in the repository): ``l_min = L``
because a reach growing from 0.2 L made the route 15-20 times slower; the
goal connection only from nodes within 500 m, because connecting from
anywhere commits early to a way in over the roofs; up to three candidate
trees while the path is longer than 1.2 x the straight line, because the
first tree often goes round the wrong side of a building (G1->G2: north
1.10 x the best known path, south 1.05 x; the first tree goes north 60 % of
the time, so the second tries the other side).

RRT*: a sample depends on the iteration but never on the tree, so an
attempt's samples are drawn at once and the nearest node of every sample is
kept up to date as nodes are added (one vectorised update per new node); the
near set comes from a KD-tree rebuilt as the tree doubles plus a numpy buffer
of the newest nodes. The steered edge from the nearest node must be free;
choose-parent over the near set, cheapest first (the first free edge wins);
rewiring with radius ``min(gamma * (log n / n)^(1/3), step)`` and cost
changes propagated to every descendant. Deterministic for a given seed: all
randomness comes from one ``numpy.random.Generator`` and no decision depends
on the clock.

Per leg: the straight segment is tried first. Otherwise a tree is grown and
its path shortcut (:mod:`gcs.planning.shortcut`); while the best path is
longer than ``candidate_detour_ratio`` x the straight line, up to
``candidates`` trees are grown and the shortest shortcut path wins (a long
detour means the tree may have gone round the wrong side of a building).
When the first path went round one side of the start-goal line, the second
tree samples only the other side (``other_side``) and no third is grown.
Every final segment is re-verified with the exact radius.

Fewer FCL queries, same answers: in a dense city most steered edges collide,
most of those end inside a building or cross one, and segment queries repeat.
So a segment that ends inside a box or whose midpoint or quarter point lies
inside one (an exact look-up in a grid of cells wholly inside box obstacles)
is "not free" without FCL, and every answer of a leg is remembered. These are
pre-rejections only: whatever might be free is FCL's to answer, and the final
path is re-verified on the collision world itself.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
from scipy.spatial import cKDTree

from gcs.planning.collision_world import CollisionWorld
from gcs.planning.enclosure import Pocket, find_pocket
from gcs.planning.shortcut import polish_path, simplify_path
from protocol.geometry import polyline_length_m
from protocol.obstacle_types import describe_obstacle
from protocol.scenario import Box

Point = tuple[float, float, float]


CLEARANCE_PAD_M = 1e-3
"""The planner keeps this much more than the requested clearance internally.

Taut paths graze obstacles by construction; without the pad a segment that
FCL's GJK placed 1e-7 m outside an obstacle during planning could land 1e-7 m
inside it on re-verification. The final check uses the exact radius."""


class PlanningError(ValueError):
    """No path: bad start/goal (the message names the point) or none found within the budget."""


class UnreachableError(PlanningError):
    """No path exists: ``which`` end ("start" or "goal") is shut in a closed pocket of free space."""

    def __init__(self, message: str, *, which: str, pocket):
        super().__init__(message)
        self.which = which
        self.pocket = pocket
        """The :class:`gcs.planning.enclosure.Pocket` that holds it."""


@dataclass(frozen=True)
class PlannerConfig:
    """Every constant of the planner (lengths in metres, angles in radians)."""

    sampler: str = "funnel"
    """"funnel" (the study's eqs. (8), (9)) or "uniform" over the city volume (ablation)."""
    theta_rad: float = 0.25 * math.pi
    """Funnel apex angle of eq. (8) (full opening angle) on the first attempt."""
    reach_min_frac: float = 1.0
    """l_min of eq. (8) as a fraction of the start-goal distance L."""
    reach_max_frac: float = 1.2
    """l_max of eq. (8) as a fraction of L."""
    cube_probability: float = 0.2
    """Share of samples drawn from the eq. (9) cube around the start."""
    cube_half_edge_m: float | None = None
    """Half-edge of the eq. (9) cube; None: the reach l of eq. (8)."""
    goal_bias: float = 0.1
    """Share of samples that are the goal itself."""
    step_m: float = 250.0
    """Longest edge added per iteration (RRT steer distance); also caps the rewire radius.
    Metres: the default suits a city of 100-400 m blocks."""
    max_iterations: int = 500
    """Iteration budget i_lim of the first attempt."""
    max_attempts: int = 4
    """Attempts in all; each widens theta and grows the budget."""
    theta_growth: float = 2.0
    budget_growth: float = 2.0
    rewire_gamma_m: float | None = None
    """gamma of the rewire radius; None: the RRT* bound 2 (1 + 1/3)^(1/3) (V / unit ball)^(1/3)
    for the city volume V."""
    goal_connect_radius_m: float = 500.0
    """Try the edge to the goal from every new node this close to it (inf: always; metres).
    Connecting only from nearby nodes makes the tree explore the goal's
    surroundings before committing to a way in; doubled on every retry."""
    refine_iterations: int = 0
    """RRT* iterations to keep improving the tree after the goal is first reached."""
    shortcut_trials: int = 300
    """Random partial-shortcut trials after the solution (0: greedy shortcutting only)."""
    shortcut_patience: int = 40
    """Stop shortcutting after this many failed trials in a row."""
    corner_tol_frac: float = 0.4
    """Corner sliding places corners to this fraction of the clearance radius."""
    rough_corner_tol_frac: float = 1.0
    """The same for the first, rough sliding of a tree path (before the partial shortcuts;
    the final sliding refines it): measured on Manhattan, 1.0 with 2 passes costs 9 % fewer
    queries than 0.4 with 8 for the same path lengths."""
    rough_corner_passes: int = 2
    """Most passes of the first, rough corner sliding."""
    try_straight_first: bool = True
    """Return the straight segment when it is free (no tree at all)."""
    keep_tree: bool = True
    """Keep growing the same tree on a retry (False: start every attempt from scratch)."""
    candidates: int = 3
    """Most independent trees per leg; the shortest after shortcutting wins."""
    candidate_attempts: int = 2
    """Most attempts of a candidate tree after the first (it only improves a path already
    found). The reference route's candidates never need a third attempt (20 seeds); in the
    city zoo a third and fourth attempt of an extra candidate cost up to 9 s per leg."""
    candidate_detour_ratio: float = 1.2
    """Grow a further candidate only while the best path is longer than this times the
    straight line (0: always grow all ``candidates``)."""
    alternate_direction: bool = False
    """Grow every second candidate's tree from the goal (measured: no better on Manhattan)."""
    other_side: bool = True
    """The second candidate tries the other way round the obstacle the first path went round.

    When the first path passes clearly to one side of the start-goal line
    (its mean horizontal offset exceeds ``other_side_offset_frac`` x the
    straight-line length: a detour round a building, not over it), the
    second tree's funnel and cube samples on that side are mirrored across
    the vertical plane through the line. With both ways round tried, no
    further candidate is grown: a third independent tree would most likely
    repeat one of them. Measured on Manhattan G1->G2 (two ways round one
    tower, 1.05 and 1.10 x the best known path): two trees, one per side,
    find the shorter way about as often as three independent ones."""
    other_side_offset_frac: float = 0.2
    """Mean horizontal offset of the first path, as a fraction of the leg's straight line,
    above which it counts as going round one side."""
    funnel_density: str = "volume"
    """How eq. (8) fills the funnel: "volume" (uniform in the cone's volume) or "study"
    (eq. (8) as written: the distance along the axis l, the distance from the axis r and
    the angle about it alpha each drawn uniformly, which crowds samples near the axis and
    the apex; past a half-space, theta >= pi, the polar angle is drawn uniformly instead)."""
    cube_half_edge_max_m: float | None = None
    """Bound of the eq. (9) cube's half-edge (None: unbounded, the reach l itself)."""
    shortcut: bool = True
    """Pull the tree path taut (:mod:`gcs.planning.shortcut`); False flies the tree path as it is."""
    complete: bool = True
    """Keep searching after the ``max_attempts`` funnel attempts fail: reach grown to the
    whole flyable volume, then (boxes only) the visibility graph over box edges, then
    whole-city sampling; a failure is then explained (a proven closed pocket, or the limit
    that stopped the search)."""
    graph_after_attempts: int = 2
    """Ask the visibility graph over box edges after this many failed funnel attempts
    (``complete``, box cities; more than ``max_attempts``: after the widened attempt).
    Measured on a dead-end street: the funnel's attempts 3 and 4 and the widened attempt
    (11500 iterations) cost 8 s and found nothing; the graph found the way in 0.3 s. The
    reference route never needs a third attempt (20 seeds), so it is never asked there."""
    graph_detour_ratio: float = 2.0
    """After the candidate trees, a path longer than this times the straight line is
    compared with the visibility graph's (``complete``, box cities) and the shorter kept.
    Measured in the city zoo: a dead-end street entered from its far side made a leg 1.5 x
    the graph's; the reference route's longest detour is 1.49 x, so it never asks."""
    whole_city_iterations: int = 64_000
    """Iteration budget of the whole-city sampling that ends the search (``complete``)."""
    time_limit_s: float | None = 30.0
    """Wall-time limit per leg, OMPL-style: checked between iterations and phases; at the
    limit the best path so far is returned, or PlanningError when there is none. None: no
    limit (the iteration budgets alone bound the work)."""

    def __post_init__(self) -> None:
        if self.sampler not in ("funnel", "uniform"):
            raise ValueError(f"PlannerConfig.sampler = {self.sampler!r}: must be 'funnel' or 'uniform'")
        if self.funnel_density not in ("volume", "study"):
            raise ValueError(
                f"PlannerConfig.funnel_density = {self.funnel_density!r}: must be 'volume' or 'study'"
            )
        for name in ("time_limit_s", "cube_half_edge_max_m"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"PlannerConfig.{name} = {v!r}: must be a positive number or None")
        positive = (
            "theta_rad", "reach_max_frac", "step_m", "theta_growth", "budget_growth", "corner_tol_frac",
            "rough_corner_tol_frac", "graph_detour_ratio",
        )
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in positive and not (isinstance(v, int | float) and v > 0):
                raise ValueError(f"PlannerConfig.{f.name} = {v!r}: must be positive")
        for name in ("cube_probability", "goal_bias", "other_side_offset_frac"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"PlannerConfig.{name} = {v!r}: must be within [0, 1]")
        if self.cube_probability + self.goal_bias > 1.0:
            raise ValueError("PlannerConfig.cube_probability + goal_bias must not exceed 1")
        if not 0.0 <= self.reach_min_frac <= self.reach_max_frac:
            raise ValueError(
                f"PlannerConfig.reach_min_frac = {self.reach_min_frac!r}: must be within "
                f"[0, reach_max_frac = {self.reach_max_frac!r}]"
            )
        positive_ints = (
            "max_iterations", "max_attempts", "candidates", "rough_corner_passes", "graph_after_attempts",
            "candidate_attempts",
        )
        for name in positive_ints:
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"PlannerConfig.{name} = {v!r}: must be an integer >= 1")
        for name in ("refine_iterations", "shortcut_trials", "shortcut_patience", "whole_city_iterations"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 0):
                raise ValueError(f"PlannerConfig.{name} = {v!r}: must be an integer >= 0")


@dataclass(frozen=True)
class LegStats:
    """What planning one leg cost and produced."""

    iterations: int
    """RRT* iterations over all attempts of all candidate trees (0: the straight segment was free)."""
    tree_nodes: int
    """Nodes (incl. start and goal) of all candidate trees grown for the leg."""
    planning_time_s: float
    """Wall time of planning incl. shortcutting and re-verification (not the clearance)."""
    path_length_m: float
    straight_length_m: float
    min_clearance_m: float
    """Smallest distance from the path to any obstacle, the ground or a bound."""
    attempts: int
    """Most attempts (funnel widenings + 1) any candidate tree needed (0: straight segment)."""
    candidates: int = 0
    """Candidate trees grown (0 when the straight segment was free)."""
    segment_queries: int = 0
    """Exact swept-sphere queries made."""
    planning_cpu_s: float = 0.0
    """CPU time of this process for the same span (less sensitive to a busy machine)."""
    tree_path_length_m: float = 0.0
    """Length of the winning tree's path before shortcutting."""
    method: str = "tree"
    """What found the path: "straight" (the segment was free), "funnel" (the funnel
    attempts), "widened" (reach grown to the whole volume), "visibility" (the graph over
    box edges) or "city" (whole-city sampling)."""
    timed_out: bool = False
    """The time limit stopped the search (the path is the best found by then)."""


@dataclass(frozen=True)
class LegPlan:
    waypoints: np.ndarray
    """k x 3 ENU metres, start first, goal last."""
    stats: LegStats


def _fmt(p: Sequence[float]) -> str:
    return "(" + ", ".join(f"{v:.2f}" for v in p) + ")"


def check_endpoint(world: CollisionWorld, name: str, p: Sequence[float], radius_m: float) -> Point:
    """A finite point in bounds and clear of obstacles by ``radius_m``, else PlanningError."""
    try:
        q = tuple(float(v) for v in p)
    except (TypeError, ValueError):
        raise PlanningError(f"{name} {p!r}: not three numbers") from None
    if len(q) != 3 or not all(math.isfinite(v) for v in q):
        raise PlanningError(f"{name} {p!r}: not three finite numbers")
    if not world.in_bounds(q, radius_m):
        lo, hi = world.bounds.min_m, world.bounds.max_m
        raise PlanningError(
            f"{name} {_fmt(q)}: outside the city bounds {_fmt(lo)}..{_fmt(hi)} "
            f"(or within {radius_m:.2f} m of them / of the ground)"
        )
    inside = world.obstacle_set.building_containing(q)  # a mesh's solid, which FCL does not see
    if inside >= 0 or not world.point_free(q, radius_m):
        k, c = (inside, 0.0) if inside >= 0 else world.nearest_obstacle(q)
        what = describe_obstacle(world.obstacle_set.obstacles[k], k) if k >= 0 else "an obstacle"
        where = f"inside an obstacle ({what})" if c <= 0 else f"only {c:.2f} m from an obstacle ({what})"
        raise PlanningError(f"{name} {_fmt(q)}: {where} (needs {radius_m:.2f} m)")
    return q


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
    """The collision world with every segment answer of one leg remembered.

    The tree steers from the same nearest node towards the goal again and
    again, and corner sliding re-checks the corners it did not move on every
    pass: about 7 % of a leg's queries repeat one already answered. Segment
    queries are symmetric, so a -> b and b -> a share an answer. A segment
    that the interior grid sees entering a building is answered "not free"
    without FCL (see :meth:`InteriorGrid.segment_enters`). Everything else
    is the world's.
    """

    def __init__(self, world: CollisionWorld, interior: InteriorGrid | None = None):
        self._world = world
        self._enters = interior.segment_enters if interior is not None and interior.any else None
        self._answers: dict[tuple, bool] = {}
        self.radius_m = world.radius_m

    def segment_free(self, a: Sequence[float], b: Sequence[float], radius_m: float | None = None) -> bool:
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

    def __getattr__(self, name: str):
        return getattr(self._world, name)


class _NodeIndex:
    """Nearest and radius queries: a KD-tree over old nodes plus a brute-force numpy buffer.

    The KD-tree is rebuilt each time the tree doubles, so rebuilding costs
    O(n log n) amortised and a query never scans more than half the nodes in
    numpy (and none in Python).
    """

    def __init__(self, capacity: int):
        self.pos = np.empty((max(capacity, 4), 3))
        self.n = 0
        self._kd: cKDTree | None = None
        self._kd_n = 0

    def add(self, p: Sequence[float]) -> int:
        if self.n == len(self.pos):
            self.pos = np.concatenate([self.pos, np.empty_like(self.pos)])
        self.pos[self.n] = p
        self.n += 1
        if self.n - self._kd_n > max(256, self._kd_n):
            self._kd = cKDTree(self.pos[: self.n])
            self._kd_n = self.n
        return self.n - 1

    def nearest(self, q: Sequence[float]) -> tuple[int, float]:
        """Index of and distance to the node nearest ``q``."""
        best_i, best_d2 = -1, math.inf
        if self._kd is not None:
            d, i = self._kd.query(q)
            best_i, best_d2 = int(i), float(d) * float(d)
        if self.n > self._kd_n:
            buf = self.pos[self._kd_n : self.n] - q
            d2 = (buf * buf).sum(1)
            j = int(d2.argmin())
            if d2[j] < best_d2:
                best_i, best_d2 = self._kd_n + j, float(d2[j])
        return best_i, math.sqrt(best_d2)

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


class _Tree:
    """RRT* tree: parent, cost-to-come and children, with cost propagation."""

    def __init__(self, root: Point, capacity: int):
        self.index = _NodeIndex(capacity)
        self.points: list[Point] = []
        self.parent: list[int] = []
        self.cost = np.empty(max(capacity, 4))
        self.children: list[list[int]] = []
        self.add(root, -1, 0.0)

    def add(self, p: Point, parent: int, cost: float) -> int:
        i = self.index.add(p)
        if i == len(self.cost):
            self.cost = np.concatenate([self.cost, np.empty_like(self.cost)])
        self.points.append(p)
        self.parent.append(parent)
        self.cost[i] = cost
        self.children.append([])
        if parent >= 0:
            self.children[parent].append(i)
        return i

    def reparent(self, i: int, new_parent: int, new_cost: float) -> None:
        old = self.parent[i]
        if old >= 0:
            self.children[old].remove(i)
        self.parent[i] = new_parent
        self.children[new_parent].append(i)
        delta = new_cost - self.cost[i]
        subtree, stack = [], [i]
        while stack:  # every descendant's cost-to-come changes by the same amount
            k = stack.pop()
            subtree.append(k)
            stack.extend(self.children[k])
        self.cost[subtree] += delta

    def path_to(self, i: int) -> list[Point]:
        out = []
        while i >= 0:
            out.append(self.points[i])
            i = self.parent[i]
        return out[::-1]


def side_normal(path: Sequence[Point] | None, s: Point, g: Point, offset_m: float) -> np.ndarray | None:
    """Horizontal unit normal of the start-goal line pointing to the side ``path`` passes on.

    None when there is no path, the line is vertical, or the path's mean
    horizontal offset (vertices weighted by their adjacent segment lengths)
    is within ``offset_m`` of the line (it goes over or under, not round).
    """
    if path is None:
        return None
    axis = np.subtract(g, s, dtype=float)
    h = np.array([-axis[1], axis[0], 0.0])  # axis x up: horizontal, perpendicular to the line
    if np.linalg.norm(h) < 1e-9 * max(1.0, float(np.linalg.norm(axis))):
        return None
    h /= np.linalg.norm(h)
    pts = np.asarray(path, dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    weight = np.zeros(len(pts))
    weight[:-1] += seg
    weight[1:] += seg
    if weight.sum() <= 0:
        return None
    offset = float(((pts - np.asarray(s)) @ h) @ weight / weight.sum())
    if abs(offset) <= offset_m:
        return None
    return h if offset > 0 else -h


def _dist(a: Sequence[float], b: Sequence[float]) -> float:
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


class FunnelRRTStar:
    """Plans one straight-line-connected path between two points in a :class:`CollisionWorld`."""

    def __init__(self, world: CollisionWorld, config: PlannerConfig | None = None):
        self.world = world
        self.config = config or PlannerConfig()
        self._interior = InteriorGrid(world)
        self._graphs: dict[float, object] = {}
        self._pocket: Pocket | None = None

    def plan(
        self,
        start: Sequence[float],
        goal: Sequence[float],
        seed: int | np.random.Generator = 0,
        radius_m: float | None = None,
    ) -> LegPlan:
        """Shortest path found from ``start`` to ``goal``; raises PlanningError when there is none."""
        t0, c0 = time.perf_counter(), time.process_time()
        world, cfg = self.world, self.config
        r = world.radius_m if radius_m is None else radius_m
        q0 = world.segment_queries
        s = check_endpoint(world, "start", start, r)
        g = check_endpoint(world, "goal", goal, r)
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        straight = _dist(s, g)
        r_exact, r = r, r + CLEARANCE_PAD_M
        deadline = None if cfg.time_limit_s is None else t0 + cfg.time_limit_s
        self._pocket = None

        iterations, attempts, nodes, grown = 0, 0, 2, 0
        method, timed_out = "straight", False
        memo = SegmentMemo(world, self._interior)  # the final re-verification below asks the world itself
        if cfg.try_straight_first and memo.segment_free(s, g, r):
            path = [s, g]
            tree_len = straight
        else:
            best: list[Point] | None = None
            nodes = 0
            for c in range(cfg.candidates):
                if best is not None and polyline_length_m(best) <= cfg.candidate_detour_ratio * straight:
                    break  # close enough to the straight line: another tree cannot gain much
                if best is not None and deadline is not None and time.perf_counter() > deadline:
                    timed_out = True
                    break
                # Odd candidates grow their tree from the goal: the two ends of a
                # leg are often in different surroundings (a canyon, a roof).
                reverse = cfg.alternate_direction and c % 2 == 1
                mirror = None  # the second tree: the other way round, if the first went round
                if cfg.other_side and c == 1:
                    mirror = side_normal(best, s, g, cfg.other_side_offset_frac * straight)
                informed = polyline_length_m(best) if best is not None else None
                a, b = (g, s) if reverse else (s, g)
                search = TreeSearch(memo, cfg, a, b, r, rng, self._interior, mirror, deadline, informed)
                rescue = c == 0 and cfg.complete
                limit = cfg.max_attempts if c == 0 else min(cfg.max_attempts, cfg.candidate_attempts)
                found, att, found_method = self._solve(
                    search, memo if rescue else None, s, g, r, reverse, limit
                )
                attempts = max(attempts, att)
                stuck = found is None and best is None and not search.timed_out and self._pocket is None
                if stuck and cfg.complete:
                    found, found_method = self._rescue(memo, search, s, g, r, reverse)
                    reverse = False  # the rescue returns start -> goal
                iterations += search.iterations_total
                nodes += search.tree.index.n
                if found is None:
                    timed_out = timed_out or search.timed_out
                    if best is None:
                        raise self._failure(
                            s, g, r_exact, iterations, search.timed_out, cfg.complete, attempts
                        )
                    break
                grown += 1
                if reverse:
                    found = found[::-1]
                raw_len = polyline_length_m(found)
                found = self._taut(memo, found, r, rng)
                if best is None or polyline_length_m(found) < polyline_length_m(best):
                    best, tree_len, method = found, raw_len, found_method
                if mirror is not None or found_method != "funnel":
                    break  # both ways round tried / the search already went to its last resort
            assert best is not None
            if (
                cfg.complete
                and method == "funnel"
                and polyline_length_m(best) > cfg.graph_detour_ratio * straight
                and not (deadline is not None and time.perf_counter() > deadline)
            ):
                # A long detour: the trees may all have gone round the long way (a dead end
                # entered from its far side); a box city's graph knows the shortest way round.
                probe = TreeSearch(memo, cfg, s, g, r, rng, self._interior, None, deadline)
                vis = self._graph_path(memo, probe, s, g, r)
                if vis is not None:
                    vis = self._taut(memo, vis, r, rng)
                    if polyline_length_m(vis) < polyline_length_m(best) - 1e-6:
                        best, tree_len, method = vis, polyline_length_m(vis), "visibility"
            path = best
        if not world.path_free(path, r_exact):  # shortcutting only accepts free segments; belt and braces
            raise PlanningError(f"internal error: path {_fmt(s)} -> {_fmt(g)} failed re-verification")
        elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
        queries = world.segment_queries - q0
        wp = np.array(path, dtype=float)
        stats = LegStats(
            iterations=iterations,
            tree_nodes=nodes,
            planning_time_s=elapsed,
            planning_cpu_s=cpu,
            path_length_m=polyline_length_m(path),
            straight_length_m=straight,
            min_clearance_m=world.path_clearance_m(path),
            attempts=attempts,
            segment_queries=queries,
            tree_path_length_m=tree_len,
            candidates=grown,
            method=method,
            timed_out=timed_out,
        )
        return LegPlan(wp, stats)

    def _taut(
        self, memo: SegmentMemo, found: list[Point], r: float, rng: np.random.Generator
    ) -> list[Point]:
        """The tree path pulled taut (rough corner sliding, then partial shortcuts), or as it is."""
        cfg = self.config
        if not cfg.shortcut:
            return found
        found = simplify_path(
            memo, found, r, corner_tol_m=cfg.rough_corner_tol_frac * r, passes=cfg.rough_corner_passes
        )
        return polish_path(
            memo,
            found,
            rng,
            trials=cfg.shortcut_trials,
            patience=cfg.shortcut_patience,
            radius_m=r,
            corner_tol_m=cfg.corner_tol_frac * r,
        )

    def _solve(
        self,
        search: TreeSearch,
        memo: SegmentMemo | None,
        s: Point,
        g: Point,
        r: float,
        reverse: bool,
        max_attempts: int,
    ) -> tuple[list[Point] | None, int, str]:
        """Grow one tree, widening the funnel on failure: (path or None, attempts, method).

        With ``memo`` (the first tree of a complete search) a box city's
        visibility graph is asked after ``graph_after_attempts`` failed attempts.
        """
        cfg = self.config
        theta, budget, connect = cfg.theta_rad, cfg.max_iterations, cfg.goal_connect_radius_m
        for attempts in range(1, max_attempts + 1):
            if not cfg.keep_tree:
                search.restart()
            path = search.run(min(theta, 2.0 * math.pi), budget, connect)
            if path is not None or search.timed_out:
                return path, attempts, "funnel"
            if memo is not None and attempts == cfg.graph_after_attempts:
                path = self._graph_path(memo, search, s, g, r)
                if path is not None:
                    return (path[::-1] if reverse else path), attempts, "visibility"
                if search.timed_out:
                    return None, attempts, "visibility"
                if self._graph(r) is not None:  # no way on the graph: a shut-in end is cheap to prove
                    self._pocket = find_pocket(self.world, s, g, r)
                    if self._pocket is not None:
                        return None, attempts, "visibility"
            theta *= cfg.theta_growth
            budget = int(math.ceil(budget * cfg.budget_growth))
            connect *= 2.0
        search.next_budget, search.next_connect_m = budget, connect
        return None, max_attempts, "funnel"

    def _graph_path(self, memo: SegmentMemo, search: TreeSearch, s: Point, g: Point, r: float):
        """The visibility graph's path s -> g, verified on the exact world (None: no box city / none)."""
        graph = self._graph(r)
        if graph is None:
            return None
        vis = graph.shortest_path(s, g, search.deadline, exact=lambda a, b: memo.segment_free(a, b, r))
        if search.deadline is not None and time.perf_counter() > search.deadline:
            search.timed_out = True
        if vis is not None and all(
            memo.segment_free(a, b, r) for a, b in zip(vis.waypoints, vis.waypoints[1:], strict=False)
        ):
            return list(vis.waypoints)
        return None

    def _rescue(
        self, memo: SegmentMemo, search: TreeSearch, s: Point, g: Point, r: float, reverse: bool
    ) -> tuple[list[Point] | None, str]:
        """After the funnel attempts: the study's widening carried to its limit, then beyond.

        1. "widened": the same tree, every direction, the reach growing to the
           diagonal of the flyable volume;
        2. "city": the same tree again, samples from the whole city, budgets
           doubling up to ``whole_city_iterations``, unless a closed pocket
           is proven first (:mod:`gcs.planning.enclosure`).
        The visibility graph (box cities) was asked during the funnel attempts
        (:meth:`_solve`); each phase stops at the time limit.
        """
        cfg = self.config
        lo, hi = np.array(search.lo), np.array(search.hi)
        search.reach_max_frac = max(cfg.reach_max_frac, float(np.linalg.norm(hi - lo)) / search.length)
        budget, connect = min(search.next_budget, 4000), math.inf  # see the chunk note below
        path = search.run(2.0 * math.pi, budget, connect)
        if path is not None:
            return (path[::-1] if reverse else path), "widened"
        if search.timed_out:
            return None, "widened"
        if cfg.graph_after_attempts > cfg.max_attempts:  # not asked yet
            path = self._graph_path(memo, search, s, g, r)
            if path is not None or search.timed_out:
                return path, "visibility"
        self._pocket = find_pocket(self.world, s, g, r)
        if self._pocket is not None:
            return None, "visibility"  # proven shut in: sampling cannot help
        search.whole_city = True
        spent = 0
        while spent < cfg.whole_city_iterations:
            # Chunks of at most 4000: keeping every pending sample's nearest node costs
            # O(chunk) per added node.
            budget = min(int(math.ceil(budget * cfg.budget_growth)), 4000, cfg.whole_city_iterations - spent)
            path = search.run(2.0 * math.pi, budget, connect)
            spent += search.iterations
            if path is not None:
                return (path[::-1] if reverse else path), "city"
            if search.timed_out:
                break
        return None, "city"

    def _graph(self, r: float):
        """The visibility graph over box edges for clearance ``r`` (built once; None: not a box city)."""
        if r not in self._graphs:
            from gcs.planning.visibility_graph import graph_for_world

            self._graphs[r] = graph_for_world(self.world, r)
        return self._graphs[r]

    def _failure(
        self, s: Point, g: Point, r: float, iterations: int, timed_out: bool, complete: bool, attempts: int
    ) -> PlanningError:
        """Why no path: a proven closed pocket, or what stopped the search."""
        pocket = self._pocket if self._pocket is not None else find_pocket(self.world, s, g, r)
        if pocket is not None:
            which = "goal" if pocket.point == g else "start"
            return UnreachableError(
                f"no path from {_fmt(s)} to {_fmt(g)}: the {which} {_fmt(pocket.point)} is shut in "
                f"at a {r:.2f} m clearance: {pocket.describe(self.world.obstacle_set.obstacles)}",
                which=which,
                pocket=pocket,
            )
        cfg = self.config
        if timed_out:
            why = f"the {cfg.time_limit_s:g} s time limit stopped the search"
        elif complete:
            why = (
                "the funnel, the reach widened to the whole flyable volume, the visibility graph over "
                "box edges and whole-city sampling found none"
            )
        else:
            why = f"the funnel found none after {attempts} attempts"
        return PlanningError(
            f"no path from {_fmt(s)} to {_fmt(g)} with a {r:.2f} m clearance after {iterations} "
            f"iterations: {why}; no closed pocket around either end was proven, so a path may exist "
            f"(try a longer --time-limit or a smaller safety margin)"
        )


class TreeSearch:
    """One RRT* tree between two points, grown attempt by attempt (see the module docstring)."""

    def __init__(
        self,
        world: CollisionWorld | SegmentMemo,
        config: PlannerConfig,
        s: Point,
        g: Point,
        r: float,
        rng: np.random.Generator,
        interior: InteriorGrid | None = None,
        mirror: np.ndarray | None = None,
        deadline: float | None = None,
        informed_cost_m: float | None = None,
    ):
        self.mirror = mirror
        """Unit normal: samples with (q - s) . mirror > 0 are mirrored to the other side."""
        self.deadline = deadline
        """``time.perf_counter()`` value at which :meth:`run` stops (None: never)."""
        self.timed_out = False
        self.informed_cost_m = informed_cost_m
        """Length of a path already known: whole-city samples come from the ellipsoid of
        points that could shorten it (informed sampling); None: the whole city."""
        self.reach_max_frac = config.reach_max_frac
        """l_max of eq. (8) for this tree (the rescue grows it to the whole volume)."""
        self.whole_city = False
        """Sample the whole city whatever the sampler (the rescue's last phase)."""
        self.iterations_total = 0
        self.next_budget, self.next_connect_m = config.max_iterations, config.goal_connect_radius_m
        self.world, self.cfg, self.rng = world, config, rng
        self.interior = interior if interior is not None and interior.any else None
        self.s, self.g, self.r = s, g, r
        lo = np.array(self.world.bounds.min_m, dtype=float) + r
        hi = np.array(self.world.bounds.max_m, dtype=float) - r
        lo[2] = max(lo[2], 0.0) + r + 1e-6
        self.lo, self.hi = [float(v) for v in lo], [float(v) for v in hi]
        sa, ga = np.array(s), np.array(g)
        self.length = float(np.linalg.norm(ga - sa))
        axis = (ga - sa) / self.length
        # Two unit vectors perpendicular to the funnel axis.
        helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        n1 = np.cross(axis, helper)
        n1 /= np.linalg.norm(n1)
        n2 = np.cross(axis, n1)
        self.frame = [[float(v) for v in axis], [float(v) for v in n1], [float(v) for v in n2]]
        if self.cfg.rewire_gamma_m is not None:
            self.gamma = self.cfg.rewire_gamma_m
        else:  # RRT* bound gamma > 2 (1 + 1/d)^(1/d) (vol / unit-ball vol)^(1/d), d = 3
            vol = float(np.prod(hi - lo))
            self.gamma = 2.0 * (4.0 / 3.0) ** (1 / 3) * (vol / (4.0 / 3.0 * math.pi)) ** (1 / 3)
        self.restart()

    def restart(self) -> None:
        """Drop the tree (a retry from scratch when ``keep_tree`` is off)."""
        self.tree = _Tree(self.s, self.cfg.max_iterations + 2)
        self.goal_i = -1
        self.iterations = 0

    def _whole_city(self, u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Uniform samples of the city, or of the informed ellipsoid once a path is known.

        The informed set (Gammell et al.): points q with |q - s| + |q - g| < c,
        a prolate spheroid with foci s and g; samples outside the bounds are
        redrawn (up to 16 times, then taken from the whole city).
        """
        c = self.informed_cost_m
        if c is None or c <= self.length * (1 + 1e-9):
            return lo + u * (hi - lo)
        sa, ga = np.array(self.s), np.array(self.g)
        centre = 0.5 * (sa + ga)
        radii = np.array([0.5 * c] + [0.5 * math.sqrt(c * c - self.length**2)] * 2)
        frame = np.array(self.frame)  # rows: axis, n1, n2

        def ball(n: int) -> np.ndarray:
            x = self.rng.normal(size=(n, 3))
            x /= np.linalg.norm(x, axis=1)[:, None]
            return x * np.cbrt(self.rng.random(n))[:, None]

        q = np.empty_like(u)
        todo = np.arange(len(u))
        for _ in range(16):
            q[todo] = centre + (ball(len(todo)) * radii) @ frame
            out = ((q[todo] < lo) | (q[todo] > hi)).any(axis=1)
            todo = todo[out]
            if not len(todo):
                return q
        q[todo] = lo + u[todo] * (hi - lo)
        return q

    def samples(self, budget: int, theta: float) -> np.ndarray:
        """All ``budget`` samples of one attempt (row i for iteration i + 1), drawn at once.

        Each sample is the goal, a point of the funnel of eq. (8), of the cube
        of eq. (9) or of the whole volume. A sample depends on the iteration
        number (the reach l grows with it) but never on the tree, so the
        attempt's samples are drawn in one vectorised pass. The zones are
        clipped to the city: the cube exactly (it stays a box), funnel samples
        outside the bounds are redrawn (up to 16 times, then clamped), so
        samples do not pile up on the ground or the ceiling.
        """
        cfg, rng = self.cfg, self.rng
        lo, hi = np.array(self.lo), np.array(self.hi)
        u = rng.random((budget, 4))
        u0 = u[:, 0]
        if cfg.sampler == "uniform" or self.whole_city:
            q = self._whole_city(u[:, 1:], lo, hi)
        else:
            it = np.arange(1, budget + 1, dtype=float)
            reach = np.clip(
                self.length * it / budget, cfg.reach_min_frac * self.length, self.reach_max_frac * self.length
            )
            q = np.empty((budget, 3))
            cube = u0 < cfg.goal_bias + cfg.cube_probability
            if cube.any():  # the cube clipped to the bounds is a box: sample it directly
                h = reach[cube] if cfg.cube_half_edge_m is None else np.full(cube.sum(), cfg.cube_half_edge_m)
                if cfg.cube_half_edge_max_m is not None:
                    h = np.minimum(h, cfg.cube_half_edge_max_m)
                sa = np.array(self.s)
                c0 = np.maximum(sa - h[:, None], lo)
                c1 = np.minimum(sa + h[:, None], hi)
                q[cube] = c0 + u[cube, 1:] * (c1 - c0)
            funnel = np.flatnonzero(~cube)
            uf = u[funnel, 1:]
            for _ in range(16):
                q[funnel] = self._funnel_points(reach[funnel], theta, uf)
                out = ((q[funnel] < lo) | (q[funnel] > hi)).any(axis=1)
                if not out.any():
                    break
                funnel = funnel[out]
                uf = rng.random((len(funnel), 3))
        if self.mirror is not None:  # keep to the other side of the start-goal line
            w = self.mirror
            off = (q - np.array(self.s)) @ w
            q -= np.maximum(off, 0.0)[:, None] * 2.0 * w
        q = np.clip(q, lo, hi)
        q[u0 < cfg.goal_bias] = self.g
        return q

    def _funnel_points(self, reach: np.ndarray, theta: float, u: np.ndarray) -> np.ndarray:
        """Points of the cone of eq. (8): apex the start, axis to the goal (``funnel_density``)."""
        half = 0.5 * theta
        psi = 2.0 * math.pi * u[:, 1]
        if self.cfg.funnel_density == "study" and half < 0.5 * math.pi - 1e-9:
            along = reach * u[:, 2]  # l, r and alpha each uniform
            rad = along * math.tan(half) * u[:, 0]
            local = np.stack([along, rad * np.cos(psi), rad * np.sin(psi)], axis=1)
            return np.array(self.s) + local @ np.array(self.frame)
        if self.cfg.funnel_density == "study":
            cos_phi = np.cos(half * u[:, 0])  # past a half-space: polar angle and distance uniform
            dist = reach * u[:, 2]
        else:
            cos_phi = 1.0 - u[:, 0] * (1.0 - math.cos(half))  # uniform in the cone's volume
            dist = reach * np.cbrt(u[:, 2])
        sin_phi = np.sqrt(np.maximum(0.0, 1.0 - cos_phi * cos_phi))
        local = np.stack([dist * cos_phi, dist * sin_phi * np.cos(psi), dist * sin_phi * np.sin(psi)], axis=1)
        return np.array(self.s) + local @ np.array(self.frame)

    def run(self, theta: float, budget: int, connect_m: float) -> list[Point] | None:
        """Grow up to ``budget`` iterations with apex angle ``theta``; the tree path to the goal or None.

        Most iterations add no node (most steered edges in a city collide), so
        the per-iteration work is kept small: the attempt's samples are drawn
        at once, the nearest node of every pending sample is kept up to date
        as nodes are added (one vectorised update over the pending samples per
        new node) instead of one nearest-neighbour query per iteration, and
        samples inside a building are flagged at once (a steered edge that
        reaches its sample there collides).
        """
        cfg, tree, g, r = self.cfg, self.tree, self.g, self.r
        seg_free = self.world.segment_free
        interior = self.interior
        step, gamma = cfg.step_m, self.gamma
        qs = self.samples(budget, theta)  # theta is the full apex angle
        samples = qs.tolist()
        blocked = interior.inside_many(qs).tolist() if interior is not None else [False] * budget
        # Nearest tree node of every sample (the tree is not empty on a retry).
        pos = tree.index.pos
        n0 = tree.index.n
        if n0 <= 64:
            diff = qs[:, None, :] - pos[None, :n0, :]
            d2all = (diff * diff).sum(axis=2)
            near_i = d2all.argmin(axis=1)
            near_d2 = d2all[np.arange(budget), near_i]
        else:
            dk, near_i = cKDTree(pos[:n0]).query(qs)
            near_d2 = dk * dk
        near_i = near_i.astype(np.intp)

        def added(k: int, it: int) -> None:
            """Node k was added in iteration ``it``: it may be the nearest of later samples."""
            rest = qs[it:] - tree.index.pos[k]
            d2 = (rest * rest).sum(axis=1)
            closer = np.flatnonzero(d2 < near_d2[it:])
            near_d2[closer + it] = d2[closer]
            near_i[closer + it] = k

        refine_left = cfg.refine_iterations
        self.iterations = 0
        deadline = self.deadline
        for it in range(1, budget + 1):
            self.iterations = it
            if deadline is not None and not it & 63 and time.perf_counter() > deadline:
                self.timed_out = True  # OMPL-style termination: checked every 64 iterations
                break
            # --- steer from the nearest node
            d2 = float(near_d2[it - 1])
            if d2 < 1e-12:
                continue
            d = math.sqrt(d2)
            if d <= step:
                if blocked[it - 1]:
                    continue  # the steered edge ends at its sample, inside a building: it collides
                xp: Point = tuple(samples[it - 1])
                i_near = int(near_i[it - 1])
                pts = tree.points
            else:
                i_near = int(near_i[it - 1])
                pts = tree.points
                qx, qy, qz = samples[it - 1]
                px, py, pz = pts[i_near]
                f = step / d
                xp = (px + f * (qx - px), py + f * (qy - py), pz + f * (qz - pz))
                if interior is not None and interior.inside(xp):
                    continue  # the steered edge ends inside a building: it collides (no query needed)
            if not seg_free(pts[i_near], xp, r):  # textbook RRT*: the steered edge must be free
                continue
            # --- choose parent among the near set: cheaper candidates first, nearest as fallback
            n = tree.index.n
            radius = min(gamma * (math.log(n + 1) / (n + 1)) ** (1 / 3), step)
            idx, dist = tree.index.near(xp, radius)
            costs = tree.cost
            parent, new_cost = i_near, float(costs[i_near]) + min(step, d)
            via = costs[idx] + dist
            better = np.flatnonzero(via < new_cost - 1e-9)
            if len(better):
                for b in better[np.argsort(via[better])].tolist():
                    j = int(idx[b])
                    if seg_free(pts[j], xp, r):
                        parent, new_cost = j, float(via[b])
                        break
            k = tree.add(xp, parent, new_cost)
            added(k, it)
            costs = tree.cost
            # --- rewire the near set through the new node
            through = new_cost + dist
            for b in np.flatnonzero(through < costs[idx] - 1e-9).tolist():
                j = int(idx[b])
                if j != parent and j != 0 and seg_free(xp, pts[j], r):
                    tree.reparent(j, k, float(through[b]))
            # --- connect to the goal
            dg = _dist(xp, g)
            if dg <= connect_m:
                c = new_cost + dg
                if (self.goal_i < 0 or c < costs[self.goal_i] - 1e-9) and seg_free(xp, g, r):
                    if self.goal_i < 0:
                        self.goal_i = tree.add(g, k, c)
                        added(self.goal_i, it)
                    else:
                        tree.reparent(self.goal_i, k, c)
            if self.goal_i >= 0:
                if refine_left <= 0:
                    break
                refine_left -= 1
        self.iterations_total += self.iterations
        return None if self.goal_i < 0 else tree.path_to(self.goal_i)


def plan_leg(
    world: CollisionWorld,
    start: Sequence[float],
    goal: Sequence[float],
    config: PlannerConfig | None = None,
    seed: int | np.random.Generator = 0,
    radius_m: float | None = None,
) -> LegPlan:
    """Convenience: ``FunnelRRTStar(world, config).plan(start, goal, seed, radius_m)``."""
    return FunnelRRTStar(world, config).plan(start, goal, seed, radius_m)
