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
from gcs.planning.shortcut import polish_path, simplify_path
from protocol.geometry import polyline_length_m
from protocol.scenario import Box

Point = tuple[float, float, float]


CLEARANCE_PAD_M = 1e-3
"""The planner keeps this much more than the requested clearance internally.

Taut paths graze obstacles by construction; without the pad a segment that
FCL's GJK placed 1e-7 m outside an obstacle during planning could land 1e-7 m
inside it on re-verification. The final check uses the exact radius."""


class PlanningError(ValueError):
    """No path: bad start/goal (the message names the point) or none found within the budget."""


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

    def __post_init__(self) -> None:
        if self.sampler not in ("funnel", "uniform"):
            raise ValueError(f"PlannerConfig.sampler = {self.sampler!r}: must be 'funnel' or 'uniform'")
        positive = (
            "theta_rad", "reach_max_frac", "step_m", "theta_growth", "budget_growth", "corner_tol_frac",
            "rough_corner_tol_frac",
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
        for name in ("max_iterations", "max_attempts", "candidates", "rough_corner_passes"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"PlannerConfig.{name} = {v!r}: must be an integer >= 1")
        for name in ("refine_iterations", "shortcut_trials", "shortcut_patience"):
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
    if not world.point_free(q, radius_m):
        c = world.obstacle_clearance_m(q)
        where = "inside an obstacle" if c <= 0 else f"only {c:.2f} m from an obstacle"
        raise PlanningError(f"{name} {_fmt(q)}: {where} (needs {radius_m:.2f} m)")
    return q


class _InteriorGrid:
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


class _SegmentMemo:
    """The collision world with every segment answer of one leg remembered.

    The tree steers from the same nearest node towards the goal again and
    again, and corner sliding re-checks the corners it did not move on every
    pass: about 7 % of a leg's queries repeat one already answered. Segment
    queries are symmetric, so a -> b and b -> a share an answer. A segment
    that the interior grid sees entering a building is answered "not free"
    without FCL (see :meth:`_InteriorGrid.segment_enters`). Everything else
    is the world's.
    """

    def __init__(self, world: CollisionWorld, interior: _InteriorGrid | None = None):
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


def _side_normal(path: Sequence[Point] | None, s: Point, g: Point, offset_m: float) -> np.ndarray | None:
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
        self._interior = _InteriorGrid(world)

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

        iterations, attempts, nodes, grown = 0, 0, 2, 0
        memo = _SegmentMemo(world, self._interior)  # the final re-verification below asks the world itself
        if cfg.try_straight_first and memo.segment_free(s, g, r):
            path = [s, g]
            tree_len = straight
        else:
            best: list[Point] | None = None
            nodes = 0
            for c in range(cfg.candidates):
                if best is not None and polyline_length_m(best) <= cfg.candidate_detour_ratio * straight:
                    break  # close enough to the straight line: another tree cannot gain much
                # Odd candidates grow their tree from the goal: the two ends of a
                # leg are often in different surroundings (a canyon, a roof).
                reverse = cfg.alternate_direction and c % 2 == 1
                mirror = None  # the second tree: the other way round, if the first went round
                if cfg.other_side and c == 1:
                    mirror = _side_normal(best, s, g, cfg.other_side_offset_frac * straight)
                try:
                    found, it, att, n = self._solve(
                        memo, g if reverse else s, s if reverse else g, r, rng, mirror
                    )
                except PlanningError:
                    if best is None:
                        raise  # the first tree already widened its funnel to the limit
                    break
                iterations += it
                attempts = max(attempts, att)
                nodes += n
                grown += 1
                if reverse:
                    found = found[::-1]
                raw_len = polyline_length_m(found)
                tol = cfg.corner_tol_frac * r
                found = simplify_path(
                    memo, found, r, corner_tol_m=cfg.rough_corner_tol_frac * r, passes=cfg.rough_corner_passes
                )
                found = polish_path(
                    memo,
                    found,
                    rng,
                    trials=cfg.shortcut_trials,
                    patience=cfg.shortcut_patience,
                    radius_m=r,
                    corner_tol_m=tol,
                )
                if best is None or polyline_length_m(found) < polyline_length_m(best):
                    best, tree_len = found, raw_len
                if mirror is not None:
                    break  # both ways round tried
            assert best is not None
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
        )
        return LegPlan(wp, stats)

    def _solve(
        self,
        world: CollisionWorld | _SegmentMemo,
        s: Point,
        g: Point,
        r: float,
        rng: np.random.Generator,
        mirror: np.ndarray | None = None,
    ) -> tuple[list[Point], int, int, int]:
        """Grow one tree, widening on failure: (tree path, iterations, attempts, nodes)."""
        cfg = self.config
        iterations = 0
        search = _Search(world, self.config, s, g, r, rng, self._interior, mirror)
        theta, budget, connect = cfg.theta_rad, cfg.max_iterations, cfg.goal_connect_radius_m
        for attempts in range(1, cfg.max_attempts + 1):
            if not cfg.keep_tree:
                search = _Search(world, self.config, s, g, r, rng, self._interior, mirror)
            path = search.run(min(theta, 2.0 * math.pi), budget, connect)
            iterations += search.iterations
            if path is not None:
                return path, iterations, attempts, search.tree.index.n
            theta *= cfg.theta_growth
            budget = int(math.ceil(budget * cfg.budget_growth))
            connect *= 2.0
        raise PlanningError(
            f"no path from {_fmt(s)} to {_fmt(g)} after {cfg.max_attempts} attempts "
            f"({iterations} iterations, funnel widened to "
            f"{min(theta / cfg.theta_growth, 2.0 * math.pi):.2f} rad): the goal looks "
            f"unreachable with a {r:.2f} m clearance"
        )


class _Search:
    """One RRT* tree between two points, grown attempt by attempt (see the module docstring)."""

    def __init__(
        self,
        world: CollisionWorld | _SegmentMemo,
        config: PlannerConfig,
        s: Point,
        g: Point,
        r: float,
        rng: np.random.Generator,
        interior: _InteriorGrid | None = None,
        mirror: np.ndarray | None = None,
    ):
        self.mirror = mirror
        """Unit normal: samples with (q - s) . mirror > 0 are mirrored to the other side."""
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
        self.tree = _Tree(s, self.cfg.max_iterations + 2)
        self.goal_i = -1
        self.iterations = 0

    def _samples(self, budget: int, cos_half: float) -> np.ndarray:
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
        if cfg.sampler == "uniform":
            q = lo + u[:, 1:] * (hi - lo)
        else:
            it = np.arange(1, budget + 1, dtype=float)
            reach = np.clip(
                self.length * it / budget, cfg.reach_min_frac * self.length, cfg.reach_max_frac * self.length
            )
            q = np.empty((budget, 3))
            cube = u0 < cfg.goal_bias + cfg.cube_probability
            if cube.any():  # the cube clipped to the bounds is a box: sample it directly
                h = reach[cube] if cfg.cube_half_edge_m is None else np.full(cube.sum(), cfg.cube_half_edge_m)
                sa = np.array(self.s)
                c0 = np.maximum(sa - h[:, None], lo)
                c1 = np.minimum(sa + h[:, None], hi)
                q[cube] = c0 + u[cube, 1:] * (c1 - c0)
            funnel = np.flatnonzero(~cube)
            uf = u[funnel, 1:]
            for _ in range(16):
                q[funnel] = self._funnel_points(reach[funnel], cos_half, uf)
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

    def _funnel_points(self, reach: np.ndarray, cos_half: float, u: np.ndarray) -> np.ndarray:
        """Points filling the cone of eq. (8) uniformly: apex the start, axis to the goal."""
        cos_phi = 1.0 - u[:, 0] * (1.0 - cos_half)
        sin_phi = np.sqrt(np.maximum(0.0, 1.0 - cos_phi * cos_phi))
        psi = 2.0 * math.pi * u[:, 1]
        rad = reach * np.cbrt(u[:, 2])
        local = np.stack([rad * cos_phi, rad * sin_phi * np.cos(psi), rad * sin_phi * np.sin(psi)], axis=1)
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
        cos_half = math.cos(0.5 * theta)  # theta is the full apex angle
        qs = self._samples(budget, cos_half)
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
        for it in range(1, budget + 1):
            self.iterations = it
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
