"""A delivery route: takeoff point -> G1 -> ... -> Gn -> back above the truck.

Public API (stable; the mission builder and the reports build on it)::

    plan_route(scenario, config=PlannerConfig(), seed=0, memo=None) -> RoutePlan

    RoutePlan (frozen, plain data)
      legs: tuple[PlannedLeg, ...]   # "S->G1", "G1->G2", ..., "Gn->S"
      takeoff_m: (x, y, z)           # truck position + limits.takeoff_altitude_m straight up
      truck_m: (x, y, z)             # the pad top; the vehicle lands there vertically
      safety_margin_m, vehicle_radius_m, balcony_radius_m  # radii the legs were checked with
      total_length_m, total_planning_time_s, total_straight_length_m  (properties)

    PlannedLeg (frozen, plain data)
      name: str                      # "S->G1"
      start_m, goal_m: (x, y, z)     # leg end points (takeoff point or a balcony)
      waypoints_m: ndarray (k x 3)   # start_m first, goal_m last, every corner in between,
                                     # including the balcony approach points
      depart_approach_m: (x, y, z) | None  # the point the leg leaves a balcony to, if any
      arrive_approach_m: (x, y, z) | None  # the point the leg's final approach starts at, if any
      stats: LegStats                # the planned middle part's statistics (see funnel_rrt_star)
      length_m (property)            # length of waypoints_m

All coordinates are local ENU metres about the scenario's home origin.

Clearances: every segment keeps ``vehicle_radius_m + safety_margin_m`` from
every obstacle (the truck pad included), the ground and the bounds, except the
straight segment between a balcony and its approach point, which keeps
``vehicle_radius_m + balcony_margin_m`` (a balcony is next to a wall by
definition). The approach point lies ``limits.approach_distance_m`` from the
balcony in the free space next to it and is itself clear by the full margin.
Leaving a balcony goes back out along the same segment.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gcs.planning.collision_world import CollisionWorld
from gcs.planning.funnel_rrt_star import (
    FunnelRRTStar,
    LegStats,
    PlannerConfig,
    PlanningError,
    UnreachableError,
    check_endpoint,
)
from gcs.planning.leg_memo import LegMemo
from protocol.geometry import polyline_length_m
from protocol.obstacle_types import describe_obstacle
from protocol.scenario import Scenario

Point = tuple[float, float, float]


@dataclass(frozen=True)
class PlannedLeg:
    name: str
    start_m: Point
    goal_m: Point
    waypoints_m: np.ndarray
    stats: LegStats
    depart_approach_m: Point | None = None
    arrive_approach_m: Point | None = None

    @property
    def length_m(self) -> float:
        return polyline_length_m(self.waypoints_m.tolist())


@dataclass(frozen=True)
class RoutePlan:
    legs: tuple[PlannedLeg, ...]
    takeoff_m: Point
    truck_m: Point
    safety_margin_m: float
    vehicle_radius_m: float
    balcony_radius_m: float
    """Clearance kept on the straight balcony approach: vehicle radius + balcony margin."""

    @property
    def total_length_m(self) -> float:
        return sum(leg.length_m for leg in self.legs)

    @property
    def total_straight_length_m(self) -> float:
        return sum(math.dist(leg.start_m, leg.goal_m) for leg in self.legs)

    @property
    def total_planning_time_s(self) -> float:
        return sum(leg.stats.planning_time_s for leg in self.legs)


APPROACH_ELEVATIONS_DEG = ((0.0,), (30.0, -30.0), (60.0, -60.0), (90.0, -90.0))
"""Rings of approach directions in order of preference: level, then diagonal up and down,
steeper, then straight up or down (a balcony under a slab is left downwards)."""


def _ring(elevations_deg: Sequence[float], n_azimuth: int = 24) -> list[Point]:
    """Unit directions of one preference ring (the axis directions included)."""
    out: list[Point] = []
    for e in elevations_deg:
        c, s = math.cos(math.radians(e)), math.sin(math.radians(e))
        if abs(c) < 1e-9:
            out.append((0.0, 0.0, 1.0 if s > 0 else -1.0))
            continue
        for k in range(n_azimuth):
            a = 2.0 * math.pi * k / n_azimuth
            out.append((c * math.cos(a), c * math.sin(a), s))
    return out


def approach_distances_m(world: CollisionWorld, balcony_m: Sequence[float], distance_m: float) -> list[float]:
    """From ``distance_m`` down to the bare minimum a point clear by the full margin can be.

    A point ``d`` from the balcony has at most the balcony's clearance + ``d``,
    so nothing closer than ``world.radius_m`` - clearance can have the full margin.
    """
    c = min(world.obstacle_clearance_m(balcony_m), world.boundary_clearance_m(balcony_m))
    d_min = max(world.radius_m - c + 0.05, 0.1)
    if distance_m <= d_min:
        return [distance_m]
    return [float(d) for d in np.linspace(distance_m, d_min, 8)]


def find_approach_point(
    world: CollisionWorld, balcony_m: Sequence[float], distance_m: float, balcony_radius_m: float
) -> Point:
    """The free point nearest ``distance_m`` from a balcony, in the preferred direction.

    Valid candidates have the full-margin clearance (``world.radius_m``) and a
    straight segment to the balcony that is free with ``balcony_radius_m``.
    Searched in 3D: at ``distance_m`` first, then at shorter distances down to
    the bare minimum (:func:`approach_distances_m`: balconies in courtyards,
    slots and under slabs); at each distance level directions first, then
    diagonal up and down, then straight up or down
    (:data:`APPROACH_ELEVATIONS_DEG`); within the first ring that has a valid
    candidate, the one with the largest clearance wins. When none exists the
    error names the obstacles in the way.
    """
    b = tuple(float(v) for v in balcony_m)
    check_endpoint(world, "balcony", b, balcony_radius_m)
    distances = approach_distances_m(world, b, distance_m)
    rings = [_ring(e) for e in APPROACH_ELEVATIONS_DEG]
    rejected: list[Point] = []
    bounds_hits = 0
    for d in distances:
        for ring in rings:
            best: tuple[float, Point] | None = None
            for u in ring:
                p = (b[0] + d * u[0], b[1] + d * u[1], b[2] + d * u[2])
                if not world.in_bounds(p):
                    bounds_hits += 1
                    continue
                if not world.point_free(p) or not world.segment_free(b, p, balcony_radius_m):
                    rejected.append(p)  # named only if no candidate is found (one query each then)
                    continue
                c = world.clearance_m(p)
                if best is None or c > best[0] + 1e-9:
                    best = (c, p)
            if best is not None:
                return best[1]
    obstacles = world.obstacle_set.obstacles
    in_the_way: dict[int, int] = {}
    for p in rejected[:: max(1, len(rejected) // 64)]:  # a sample is enough to say what is in the way
        k = world.nearest_obstacle(p)[0]
        in_the_way[k] = in_the_way.get(k, 0) + 1
    blame = sorted(in_the_way, key=lambda k: -in_the_way[k])[:2]
    parts = []
    for k in blame:
        what = describe_obstacle(obstacles[k], k)
        parts.append(f"obstacle {what}, {world.obstacle_distance_m(k, b):.2f} m from the balcony")
    if bounds_hits:
        parts.append("the ground or the city bounds")
    way = "; in the way: " + ", ".join(parts) if parts else ""
    way += _street_width_note(world, b, distances[0])
    return _raise_no_approach(b, distances, world.radius_m, balcony_radius_m, way)


def _street_width_note(world: CollisionWorld, b: Point, reach_m: float) -> str:
    """How wide the free space is at the balcony's height, against the clearance rule (on failure only).

    The widest free circle centred within ``reach_m`` of the balcony, level with
    it, has radius c (the largest clearance found on a 0.25 m grid): the street
    there is about 2 c wide. The rule needs the full margin on both sides,
    2 x (vehicle radius + safety margin) (missions/README.md, "Narrow streets").
    """
    best = 0.0
    for x in np.arange(-reach_m, reach_m + 1e-9, 0.25):
        for y in np.arange(-reach_m, reach_m + 1e-9, 0.25):
            if x * x + y * y <= reach_m * reach_m:
                p = (b[0] + float(x), b[1] + float(y), b[2])
                if world.obstacle_set.building_containing(p) < 0:
                    best = max(best, min(world.obstacle_clearance_m(p), world.boundary_clearance_m(p)))
    r = world.radius_m
    if best >= r:
        return ""
    return (f"; the street here is about {2 * best:.1f} m wide at {b[2]:.1f} m (the widest free circle "
            f"within {reach_m:.0f} m of the balcony has radius {best:.1f} m), narrower than the "
            f"{2 * r:.1f} m the clearance rule needs (vehicle radius + safety margin on each side, "
            f"missions/README.md 'Narrow streets'): refused under that rule")


def _raise_no_approach(b: Point, distances: list[float], r: float, balcony_r: float, way: str) -> Point:
    span = f"{distances[0]:.1f} m" if len(distances) == 1 else f"{distances[0]:.1f}..{distances[-1]:.1f} m"
    raise PlanningError(
        f"balcony {_fmt1(b)}: no approach point {span} away in any direction (level, diagonal, "
        f"above or below) is clear by {r:.2f} m with a free straight approach (clearance "
        f"{balcony_r:.2f} m){way}"
    )


def _fmt1(p: Sequence[float]) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in p) + ")"


def plan_route(scenario: Scenario, config: PlannerConfig | None = None, seed: int = 0,
               memo: LegMemo | None = None) -> RoutePlan:
    """Plan every leg of the scenario's delivery route (see the module docstring).

    With a :class:`~gcs.planning.leg_memo.LegMemo` shared by the routes of one delivery, a leg
    (or approach point) planned before with the same inputs is replayed: the same route, sooner.
    """
    config = config or PlannerConfig()
    lim = scenario.limits
    if not scenario.targets:
        raise PlanningError(f"{scenario.source}: no targets to deliver to")
    world = CollisionWorld.from_scenario(scenario)
    balcony_r = lim.vehicle_radius_m + lim.balcony_margin_m
    truck = tuple(float(v) for v in scenario.truck.position_m)
    takeoff = (truck[0], truck[1], truck[2] + lim.takeoff_altitude_m)
    check_endpoint(world, "takeoff point (above the truck)", takeoff, world.radius_m)

    approach: dict[str, Point] = {}
    for t in scenario.targets:
        try:
            approach[t.name] = (
                find_approach_point(world, t.position_m, lim.approach_distance_m, balcony_r) if memo is None
                else memo.approach_point(world, t.position_m, lim.approach_distance_m, balcony_r,
                                         find_approach_point))
        except PlanningError as e:
            raise PlanningError(f"target {t.name}: {e}") from None

    planner = FunnelRRTStar(world, config)
    rng = np.random.default_rng(seed)
    stops: list[tuple[str, Point, Point | None]] = [("S", takeoff, None)]
    stops += [(t.name, tuple(map(float, t.position_m)), approach[t.name]) for t in scenario.targets]
    stops.append(("S", takeoff, None))

    legs = []
    for (a_name, a, a_app), (b_name, b, b_app) in zip(stops, stops[1:], strict=False):
        name = f"{a_name}->{b_name}"
        s = a_app if a_app is not None else a
        g = b_app if b_app is not None else b
        try:
            plan = planner.plan(s, g, seed=rng) if memo is None else memo.plan(planner, s, g, rng)
        except UnreachableError as e:
            end_name, end = (b_name, b) if e.which == "goal" else (a_name, a)
            what = f"target {end_name} {_fmt1(end)}"
            if end_name == "S":
                what = "the takeoff point above the truck"
            raise UnreachableError(
                f"leg {name}: {what} is unreachable: {e}", which=e.which, pocket=e.pocket
            ) from None
        except PlanningError as e:
            raise PlanningError(f"leg {name}: {e}") from None
        wp = plan.waypoints.tolist()
        if a_app is not None:
            wp = [list(a), *wp]
        if b_app is not None:
            wp = [*wp, list(b)]
        waypoints = np.array(wp, dtype=float)
        legs.append(PlannedLeg(name, a, b, waypoints, plan.stats, a_app, b_app))
    return RoutePlan(
        legs=tuple(legs),
        takeoff_m=takeoff,
        truck_m=truck,
        safety_margin_m=lim.safety_margin_m,
        vehicle_radius_m=lim.vehicle_radius_m,
        balcony_radius_m=balcony_r,
    )
