"""Funnel RRT*: one leg planned in phases, OMPL-style (the orchestrator of the planner).

A leg is planned by configuring searches and asking each to solve within a
:class:`~gcs.planning.termination.TerminationCondition` (the leg's deadline
plus that call's budgets); every phase steers through arguments: a new
search, or a call with another sampler and budget. The pieces:

- :mod:`gcs.planning.planner_config` (:class:`PlannerConfig`): every constant;
- :mod:`gcs.planning.sampling`: the study's funnel (eq. (8)) and cube
  (eq. (9)), or the whole city;
- :mod:`gcs.planning.neighbours`: the KD-tree node index;
- :mod:`gcs.planning.rrt_star` (:class:`TreeSearch`): the RRT* tree;
- :mod:`gcs.planning.prerejection`: fewer FCL queries, same answers;
- :mod:`gcs.planning.shortcut`: pulling a tree path taut;
- :mod:`gcs.planning.leg_plan`: the path and statistics returned, the errors raised.

Per leg: the straight segment is tried first. Otherwise a tree is grown and
its path shortcut; while the best path is longer than
``candidate_detour_ratio`` x the straight line, up to ``candidates`` trees
are grown and the shortest shortcut path wins (a long detour means the tree
may have gone round the wrong side of a building). When the first path went
round one side of the start-goal line, the second tree samples only the
other side and no third is grown; later candidates sample
the informed set of the best path when the sampler is uniform.

One tree's attempts: on failure ``theta`` is multiplied by ``theta_growth``
(up to 2 pi: every direction), ``i_lim`` by ``budget_growth`` and the
goal-connection radius by 2, and the same tree keeps growing, at most
``max_attempts`` times. The first tree does not stop there: a box city's
visibility graph after ``graph_after_attempts`` attempts, then the reach
widened to the whole flyable volume, then whole-city sampling, unless a closed pocket is proven
(:mod:`gcs.planning.enclosure`); the work is bounded by the sum of the
budgets and the time limit, so an unreachable goal fails in bounded time.
Every final segment is re-verified on the collision world with the exact
radius.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gcs.planning.collision_world import CollisionWorld
from gcs.planning.enclosure import Pocket, find_pocket
from gcs.planning.leg_plan import LegPlan, LegStats, PlanningError, UnreachableError, check_endpoint
from gcs.planning.leg_plan import fmt_point as _fmt
from gcs.planning.neighbours import NodeIndex
from gcs.planning.planner_config import PlannerConfig
from gcs.planning.prerejection import InteriorGrid, SegmentMemo
from gcs.planning.rrt_star import TreeSearch, rewire_gamma_m
from gcs.planning.sampling import FunnelSampler, Sampler, SampleSpace, UniformSampler, side_normal
from gcs.planning.shortcut import polish_path, simplify_path
from gcs.planning.termination import TerminationCondition
from protocol.geometry import polyline_length_m

__all__ = [
    "CLEARANCE_PAD_M",
    "FunnelRRTStar",
    "InteriorGrid",
    "LegPlan",
    "LegStats",
    "PlannerConfig",
    "PlanningError",
    "SegmentMemo",
    "TreeSearch",
    "UnreachableError",
    "check_endpoint",
    "plan_leg",
    "side_normal",
]
"""Names other modules import from here (several now live in the modules above)."""

Point = tuple[float, float, float]


CLEARANCE_PAD_M = 1e-3
"""The planner keeps this much more than the requested clearance internally.

Taut paths graze obstacles by construction; without the pad a segment that
FCL's GJK placed 1e-7 m outside an obstacle during planning could land 1e-7 m
inside it on re-verification. The final check uses the exact radius."""


@dataclass(frozen=True, eq=False)
class _Leg:
    """What every phase of one leg shares."""

    s: Point
    g: Point
    r: float
    """Clearance radius while planning (the requested one plus :data:`CLEARANCE_PAD_M`)."""
    rng: np.random.Generator
    memo: SegmentMemo
    until: TerminationCondition
    """The leg's deadline (no budgets: each search call gets its own)."""
    space: SampleSpace


@dataclass(frozen=True)
class _Outcome:
    """What one tree's phases found (path None: nothing) and what it cost."""

    path: list[Point] | None
    method: str
    attempts: int
    iterations: int
    timed_out: bool = False
    pocket: Pocket | None = None
    """A closed pocket proven on the way (then no sampling can help)."""
    next_budget: int = 0
    """Iteration budget the next funnel attempt would have had (where the rescue starts)."""


class FunnelRRTStar:
    """Plans one straight-line-connected path between two points in a :class:`CollisionWorld`."""

    def __init__(self, world: CollisionWorld, config: PlannerConfig | None = None):
        self.world = world
        self.config = config or PlannerConfig()
        self._interior = InteriorGrid(world)
        self._graphs: dict[float, object] = {}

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
        until = TerminationCondition(None if cfg.time_limit_s is None else t0 + cfg.time_limit_s)
        memo = SegmentMemo(world, self._interior)  # the final re-verification below asks the world itself

        iterations, attempts, nodes, grown = 0, 0, 2, 0
        method, timed_out = "straight", False
        if memo.segment_free(s, g, r):
            path = [s, g]
            tree_len = straight
        else:
            leg = _Leg(s, g, r, rng, memo, until, SampleSpace.between(s, g, world.bounds, r))
            best: list[Point] | None = None
            nodes = 0
            for c in range(cfg.candidates):
                if best is not None and polyline_length_m(best) <= cfg.candidate_detour_ratio * straight:
                    break  # close enough to the straight line: another tree cannot gain much
                if best is not None and until.time_up():
                    timed_out = True
                    break
                mirror = None  # the second tree: the other way round, if the first went round
                if c == 1:
                    mirror = side_normal(best, s, g, cfg.other_side_offset_frac * straight)
                informed = polyline_length_m(best) if best is not None else None
                search = self._new_search(leg)
                limit = cfg.max_attempts if c == 0 else min(cfg.max_attempts, cfg.candidate_attempts)
                out = self._funnel_attempts(leg, search, limit, mirror, informed, ask_graph=c == 0)
                attempts = max(attempts, out.attempts)
                stuck = out.path is None and best is None and not out.timed_out and out.pocket is None
                if stuck:
                    out = self._rescue(leg, search, out)
                iterations += out.iterations
                nodes += search.node_count
                if out.path is None:
                    timed_out = timed_out or out.timed_out
                    if best is None:
                        raise self._failure(leg, r_exact, iterations, out, attempts)
                    break
                grown += 1
                raw_len = polyline_length_m(out.path)
                found = self._taut(memo, out.path, r, rng)
                if best is None or polyline_length_m(found) < polyline_length_m(best):
                    best, tree_len, method = found, raw_len, out.method
                if mirror is not None or out.method != "funnel":
                    break  # both ways round tried / the search already went to its last resort
            assert best is not None
            if (
                method == "funnel"
                and polyline_length_m(best) > cfg.graph_detour_ratio * straight
                and not until.time_up()
            ):
                # A long detour: the trees may all have gone round the long way (a dead end
                # entered from its far side); a box city's graph knows the shortest way round.
                vis, _ = self._graph_path(leg)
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

    def _new_search(self, leg: _Leg) -> TreeSearch:
        """An empty tree at the leg's start."""
        cfg = self.config
        gamma = rewire_gamma_m(leg.space.volume_m3)  # for the flyable volume
        index = NodeIndex(cfg.max_iterations + 2)
        return TreeSearch(
            leg.memo, index, leg.s, leg.g, leg.r, step_m=cfg.step_m, gamma_m=gamma, interior=self._interior
        )

    def _sampler(
        self,
        leg: _Leg,
        theta_rad: float,
        mirror: np.ndarray | None,
        informed_cost_m: float | None,
        reach_max_frac: float | None = None,
    ) -> Sampler:
        """The configured sampler: the funnel at ``theta_rad`` (and ``reach_max_frac``), or uniform."""
        cfg = self.config
        if cfg.sampler == "uniform":
            return UniformSampler(leg.space, leg.rng, cfg.goal_bias, mirror, informed_cost_m)
        return FunnelSampler.from_config(leg.space, cfg, leg.rng, theta_rad, reach_max_frac, mirror)

    def _taut(
        self, memo: SegmentMemo, found: list[Point], r: float, rng: np.random.Generator
    ) -> list[Point]:
        """The tree path pulled taut (rough corner sliding, then partial shortcuts)."""
        cfg = self.config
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

    def _funnel_attempts(
        self,
        leg: _Leg,
        search: TreeSearch,
        max_attempts: int,
        mirror: np.ndarray | None,
        informed_cost_m: float | None,
        ask_graph: bool,
    ) -> _Outcome:
        """Grow one tree, widening the funnel on failure.

        With ``ask_graph`` (the first tree of a complete search) a box city's
        visibility graph is asked after ``graph_after_attempts`` failed attempts.
        """
        cfg = self.config
        theta, budget, connect = cfg.theta_rad, cfg.max_iterations, cfg.goal_connect_radius_m
        iterations = 0
        for attempts in range(1, max_attempts + 1):
            sampler = self._sampler(leg, min(theta, 2.0 * math.pi), mirror, informed_cost_m)
            res = search.grow(sampler, leg.until.with_budget(budget), connect)
            iterations += res.iterations
            if res.path is not None or res.timed_out:
                return _Outcome(res.path, "funnel", attempts, iterations, res.timed_out)
            if ask_graph and attempts == cfg.graph_after_attempts:
                path, timed_out = self._graph_path(leg)
                if path is not None or timed_out:
                    return _Outcome(path, "visibility", attempts, iterations, timed_out)
                if self._graph(leg.r) is not None:  # no way on the graph: a shut-in end is cheap to prove
                    pocket = find_pocket(self.world, leg.s, leg.g, leg.r)
                    if pocket is not None:
                        return _Outcome(None, "visibility", attempts, iterations, pocket=pocket)
            theta *= cfg.theta_growth
            budget = int(math.ceil(budget * cfg.budget_growth))
            connect *= 2.0
        return _Outcome(None, "funnel", max_attempts, iterations, next_budget=budget)

    def _graph_path(self, leg: _Leg) -> tuple[list[Point] | None, bool]:
        """The visibility graph's path s -> g verified on the exact world, and whether time is up.

        The path is None in a city that is not all boxes, or when the graph has none.
        """
        graph = self._graph(leg.r)
        if graph is None:
            return None, False
        memo, r = leg.memo, leg.r

        def exact(a: Point, b: Point) -> bool:
            return memo.segment_free(a, b, r)

        vis = graph.shortest_path(leg.s, leg.g, leg.until.deadline_s, exact=exact)
        timed_out = leg.until.time_up()
        if vis is not None and all(
            memo.segment_free(a, b, r) for a, b in zip(vis.waypoints, vis.waypoints[1:], strict=False)
        ):
            return list(vis.waypoints), timed_out
        return None, timed_out

    def _rescue(self, leg: _Leg, search: TreeSearch, funnel: _Outcome) -> _Outcome:
        """After the funnel attempts: the study's widening carried to its limit, then beyond.

        1. "widened": the same tree, every direction, the reach growing to the
           diagonal of the flyable volume;
        2. "city": the same tree again, samples from the whole city, budgets
           doubling up to ``whole_city_iterations``, unless a closed pocket
           is proven first (:mod:`gcs.planning.enclosure`).
        The visibility graph (box cities) was asked during the funnel attempts
        (:meth:`_funnel_attempts`); each phase stops at the time limit.
        """
        cfg = self.config
        iterations = funnel.iterations

        def outcome(path, method: str, timed_out: bool = False, pocket: Pocket | None = None) -> _Outcome:
            return _Outcome(path, method, funnel.attempts, iterations, timed_out, pocket)

        reach = max(cfg.reach_max_frac, leg.space.diagonal_m / leg.space.length_m)
        budget, connect = min(funnel.next_budget, 4000), math.inf  # see the chunk note below
        widened = self._sampler(leg, 2.0 * math.pi, None, None, reach_max_frac=reach)
        res = search.grow(widened, leg.until.with_budget(budget), connect)
        iterations += res.iterations
        if res.path is not None or res.timed_out:
            return outcome(res.path, "widened", res.timed_out)
        if cfg.graph_after_attempts > cfg.max_attempts:  # not asked yet
            path, timed_out = self._graph_path(leg)
            if path is not None or timed_out:
                return outcome(path, "visibility", timed_out)
        pocket = find_pocket(self.world, leg.s, leg.g, leg.r)
        if pocket is not None:
            return outcome(None, "visibility", pocket=pocket)  # proven shut in: sampling cannot help
        city = UniformSampler(leg.space, leg.rng, cfg.goal_bias)
        spent = 0
        while spent < cfg.whole_city_iterations:
            # Chunks of at most 4000: keeping every pending sample's nearest node costs
            # O(chunk) per added node.
            budget = min(int(math.ceil(budget * cfg.budget_growth)), 4000, cfg.whole_city_iterations - spent)
            res = search.grow(city, leg.until.with_budget(budget), connect)
            iterations += res.iterations
            spent += res.iterations
            if res.path is not None or res.timed_out:
                return outcome(res.path, "city", res.timed_out)
        return outcome(None, "city")

    def _graph(self, r: float):
        """The visibility graph over box edges for clearance ``r`` (built once; None: not a box city)."""
        if r not in self._graphs:
            from gcs.planning.visibility_graph import graph_for_world

            self._graphs[r] = graph_for_world(self.world, r)
        return self._graphs[r]

    def _failure(self, leg: _Leg, r: float, iterations: int, out: _Outcome, attempts: int) -> PlanningError:
        """Why no path: a proven closed pocket, or what stopped the search (``r``: the exact radius)."""
        s, g = leg.s, leg.g
        pocket = out.pocket if out.pocket is not None else find_pocket(self.world, s, g, r)
        if pocket is not None:
            which = "goal" if pocket.point == g else "start"
            return UnreachableError(
                f"no path from {_fmt(s)} to {_fmt(g)}: the {which} {_fmt(pocket.point)} is shut in "
                f"at a {r:.2f} m clearance: {pocket.describe(self.world.obstacle_set.obstacles)}",
                which=which,
                pocket=pocket,
            )
        cfg = self.config
        if out.timed_out:
            why = f"the {cfg.time_limit_s:g} s time limit stopped the search"
        else:
            why = (
                "the funnel, the reach widened to the whole flyable volume, the visibility graph over "
                "box edges and whole-city sampling found none"
            )
        return PlanningError(
            f"no path from {_fmt(s)} to {_fmt(g)} with a {r:.2f} m clearance after {iterations} "
            f"iterations: {why}; no closed pocket around either end was proven, so a path may exist "
            f"(try a longer --time-limit or a smaller safety margin)"
        )


def _dist(a: Sequence[float], b: Sequence[float]) -> float:
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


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
