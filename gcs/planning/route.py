"""A delivery route: takeoff point -> G1 -> ... -> Gn -> back above the truck.

Public API (stable; the mission builder and the reports build on it)::

    plan_route(scenario, config=PlannerConfig(), seed=0) -> RoutePlan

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
    check_endpoint,
)
from protocol.geometry import polyline_length_m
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


def _candidate_directions(n_horizontal: int = 16) -> list[Point]:
    """Horizontal directions first (a balcony is left sideways), then diagonal up, then up."""
    out: list[Point] = []
    for elev_deg in (0.0, 30.0, 60.0):
        c, s = math.cos(math.radians(elev_deg)), math.sin(math.radians(elev_deg))
        for k in range(n_horizontal):
            a = 2.0 * math.pi * k / n_horizontal
            out.append((c * math.cos(a), c * math.sin(a), s))
    out.append((0.0, 0.0, 1.0))
    return out


def find_approach_point(
    world: CollisionWorld, balcony_m: Sequence[float], distance_m: float, balcony_radius_m: float
) -> Point:
    """The free point ``distance_m`` from a balcony with the most clearance.

    Valid candidates have the full-margin clearance (``world.radius_m``) and a
    straight segment to the balcony that is free with ``balcony_radius_m``.
    Horizontal directions are preferred over climbing ones (the final approach
    then comes in level, away from the wall); among one elevation the
    candidate with the largest obstacle clearance wins.
    """
    b = tuple(float(v) for v in balcony_m)
    check_endpoint(world, "balcony", b, balcony_radius_m)
    dirs = _candidate_directions()
    best: tuple[float, Point] | None = None
    for i, d in enumerate(dirs):
        p = (b[0] + distance_m * d[0], b[1] + distance_m * d[1], b[2] + distance_m * d[2])
        if not world.point_free(p) or not world.segment_free(b, p, balcony_radius_m):
            continue
        c = world.clearance_m(p)
        if best is None or c > best[0] + 1e-9:
            best = (c, p)
        if i % 16 == 15 and best is not None:  # end of one elevation ring: take the best found
            return best[1]
    if best is not None:
        return best[1]
    raise PlanningError(
        f"balcony {tuple(round(v, 2) for v in b)}: no approach point {distance_m:.1f} m away "
        f"is clear by {world.radius_m:.2f} m with a free straight approach "
        f"(clearance {balcony_radius_m:.2f} m)"
    )


def plan_route(scenario: Scenario, config: PlannerConfig | None = None, seed: int = 0) -> RoutePlan:
    """Plan every leg of the scenario's delivery route (see the module docstring)."""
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
            approach[t.name] = find_approach_point(world, t.position_m, lim.approach_distance_m, balcony_r)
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
            plan = planner.plan(s, g, seed=rng)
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
