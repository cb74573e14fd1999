"""SmartRTL with a map: the breadcrumb return shortcut through free space (pure, point-mass)."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.commander import CommanderConfig, Mode
from autopilot.mission import MissionState
from autopilot.requests import ArmRequest, LoadMission, SetModeRequest
from autopilot.site import Site
from autopilot.smart_rtl import BreadcrumbTrail, ReturnMap, plan_return, shortcut_return
from protocol.geometry import polyline_length_m
from protocol.obstacles import ObstacleSet
from protocol.scenario import Box, Truck

from .kinematic import BOUNDS, ORIGIN, TRUCK, Flight, item

W = mavlink.MAV_CMD_NAV_WAYPOINT
RADIUS_M = 0.3 + 5.0
"""Vehicle radius + safety margin (the scenario defaults)."""
BUILDING = Box(min_m=(30.0, -40.0, 0.0), size_m=(40.0, 40.0, 40.0))
"""East of the truck (10, -20): the straight way home from the east runs through it."""
PAD = Truck(tuple(TRUCK), (3.0, 3.0)).pad
CRUISE_Z = 12.0
TOP_OF_CLIMB = np.array([TRUCK[0], TRUCK[1], CRUISE_Z])


def _map(*boxes: Box) -> ReturnMap:
    return ReturnMap(ObstacleSet([*boxes, PAD]), BOUNDS, RADIUS_M)


def _site(return_map: ReturnMap | None) -> Site:
    return Site(ORIGIN, TRUCK, (1.5, 1.5), BOUNDS, return_map)


def _record(corners) -> BreadcrumbTrail:
    """A trail recorded as the commander does (every 2 m) along straight lines between corners."""
    trail = BreadcrumbTrail()
    pts = [np.asarray(c, dtype=float) for c in corners]
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        n = max(1, int(np.linalg.norm(b - a) / 0.5))
        for s in np.linspace(0.0, 1.0, n + 1):
            trail.record(a + s * (b - a))
    return trail


def _plan(corners, return_map):
    trail = _record(corners[:-1])
    here = np.asarray(corners[-1], dtype=float)
    site = _site(return_map)
    return plan_return(trail.return_path(here), here, site.truck_m, site.ground_z_at, return_map)


def _min_clearance_m(obstacles: ObstacleSet, a, b, step_m: float = 0.1) -> float:
    """Densely sampled clearance along a segment: a check independent of the capsule query."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = max(1, int(np.linalg.norm(b - a) / step_m))
    return min(obstacles.clearance_m(a + s * (b - a)) for s in np.linspace(0.0, 1.0, n + 1))


def _assert_safe_and_ends_over_the_truck(path: np.ndarray, buildings: ObstacleSet) -> None:
    # It ends 2 m above the pad, the last segment the vertical descent of the takeoff.
    assert np.allclose(path[-1], [TRUCK[0], TRUCK[1], TRUCK[2] + 2.0])
    assert np.allclose(path[-2][:2], TRUCK[:2], atol=0.2)
    lo, hi = BOUNDS.min_m, BOUNDS.max_m
    for a, b in zip(path[:-2], path[1:-1], strict=True):
        assert _min_clearance_m(buildings, a, b) >= RADIUS_M - 1e-3, (a, b)
        for p in (a, b):  # above the ground, under the ceiling, inside the bounds, with the margin
            assert RADIUS_M < p[2] <= hi[2] - RADIUS_M
            assert lo[0] + RADIUS_M <= p[0] <= hi[0] - RADIUS_M
            assert lo[1] + RADIUS_M <= p[1] <= hi[1] - RADIUS_M


# The flight out: climb at the truck, north of the building, east of it, then a long loop far
# south-east and north that ends east of the building, 10 m from where it passed before (no
# loop pruning: the track does not come back within 1.5 m of itself).
AROUND_AND_LOOP = [
    (*TRUCK[:2], TRUCK[2]), tuple(TOP_OF_CLIMB), (10.0, 20.0, CRUISE_Z), (90.0, 20.0, CRUISE_Z),
    (90.0, -20.0, CRUISE_Z), (90.0, -150.0, CRUISE_Z), (180.0, -150.0, CRUISE_Z),
    (180.0, 150.0, 20.0), (100.0, 150.0, 20.0), (100.0, -20.0, CRUISE_Z),
]


def test_return_after_a_far_loop_takes_the_shortcut_around_the_building():
    plan = _plan(AROUND_AND_LOOP, _map(BUILDING))
    path = plan.path_m
    assert np.allclose(path[0], AROUND_AND_LOOP[-1])
    _assert_safe_and_ends_over_the_truck(path, ObstacleSet([BUILDING]))
    # Home straight west would cross the building: the shortcut goes round its north side.
    assert not ObstacleSet([BUILDING]).segment_free(path[0], TOP_OF_CLIMB, RADIUS_M)
    assert max(p[1] for p in path) > 10.0
    # Far shorter than the trail (which flies the whole loop again).
    assert plan.trail_length_m > 900.0
    assert plan.length_m < 0.25 * plan.trail_length_m
    assert plan.queries <= ReturnMap(ObstacleSet([]), BOUNDS, 1.0).max_queries and not plan.budget_exhausted


def test_without_a_map_the_return_retraces_the_trail():
    plan = _plan(AROUND_AND_LOOP, None)
    assert plan.queries == 0
    assert np.array_equal(plan.path_m, plan.trail_m)
    # Every corner of the trail, the far loop included, in reverse order (recorded every 2 m).
    corners = ((100.0, 150.0), (180.0, 150.0), (180.0, -150.0), (90.0, -150.0), (10.0, 20.0))
    near = [np.linalg.norm(plan.path_m[:, :2] - np.array(c), axis=1) for c in corners]
    assert all(float(np.min(d)) < 2.5 for d in near)
    assert [int(np.argmin(d)) for d in near] == sorted(int(np.argmin(d)) for d in near)
    assert plan.length_m == pytest.approx(plan.trail_length_m) and plan.length_m > 900.0


def test_return_path_always_ends_above_the_truck_and_never_crosses_a_building():
    # Random flights (fixed seed) through a small random city, all starting at the truck.
    rng = np.random.default_rng(7)
    for trial in range(12):
        boxes = [BUILDING]
        while len(boxes) < 5:
            lo = rng.uniform(-170.0, 140.0, size=2)
            b = Box(min_m=(lo[0], lo[1], 0.0), size_m=(*rng.uniform(10.0, 40.0, size=2), 50.0))
            if ObstacleSet([b]).clearance_m(TOP_OF_CLIMB) > 15.0:
                boxes.append(b)
        city = ObstacleSet(boxes)
        corners = [tuple(TRUCK), tuple(TOP_OF_CLIMB)]
        while len(corners) < 9:  # a random walk whose every leg is clear with the margin
            p = np.array([*rng.uniform(-180.0, 180.0, size=2), rng.uniform(8.0, 50.0)])
            if city.segment_free(corners[-1], p, RADIUS_M + 0.5):
                corners.append(tuple(p))
        plan = _plan(corners, _map(*boxes))
        assert np.allclose(plan.path_m[0], corners[-1]), trial
        _assert_safe_and_ends_over_the_truck(plan.path_m, city)
        assert plan.length_m <= plan.trail_length_m + 1e-6, trial
        # Every kept point is a point of the trail, in the trail's order.
        idx = [int(np.argmin(np.linalg.norm(plan.trail_m - p, axis=1))) for p in plan.path_m]
        assert idx == sorted(idx) and all(np.allclose(plan.trail_m[i], p) for i, p in zip(idx, plan.path_m,
                                                                                            strict=True))


def test_shortcut_search_keeps_to_its_query_budget():
    # A city where nothing is free but the trail's own segments: the budget runs out, the rest
    # of the trail is kept, and no more queries than allowed are made.
    pts = [(float(i), 0.0, 10.0) for i in range(200)]
    calls = []

    def never_free(a, b):
        calls.append((a, b))
        return a == b

    path, queries, exhausted = shortcut_return(pts, never_free, max_queries=40)
    assert exhausted and queries == len(calls) == 40
    assert np.array_equal(path, np.asarray(pts))
    # All free: one query for the sphere here, one for the straight line home.
    path, queries, exhausted = shortcut_return(pts, lambda a, b: True, max_queries=40)
    assert queries == 2 and not exhausted and np.array_equal(path, np.asarray([pts[0], pts[-1]]))


def test_a_point_inside_the_margin_is_left_along_the_trail():
    # Here is 1 m from a wall (a balcony): no segment from here is free with the margin, so the
    # return first backs out along the flown approach, then shortcuts.
    wall = Box(min_m=(100.0, -60.0, 0.0), size_m=(10.0, 120.0, 50.0))
    corners = [tuple(TRUCK), tuple(TOP_OF_CLIMB), (10.0, 40.0, CRUISE_Z), (60.0, 40.0, CRUISE_Z),
               (90.0, 10.0, CRUISE_Z), (99.0, 10.0, CRUISE_Z)]
    plan = _plan(corners, _map(wall))
    assert np.allclose(plan.path_m[0], corners[-1])
    assert np.allclose(plan.path_m[1], corners[-2], atol=1.0)  # back out along the approach
    assert np.allclose(plan.path_m[2], TOP_OF_CLIMB)  # then straight to above the truck
    assert plan.length_m < plan.trail_length_m - 20.0


# --------------------------------------------------------------------------
# A battery return late in a long multi-leg flight (commander + executor + point mass)


def _long_multi_leg_mission():
    """Truck -> round the building -> three far corners (holds as deliveries) -> back east of it."""
    legs = [(10, 20), (90, 20), (100, -20), (100, -150, 1.0), (180, -150), (180, 150, 1.0),
            (-150, 150), (-150, -150, 1.0), (-20, -150), (100, -60)]
    items = [item(0, W, (0, 0)), item(1, mavlink.MAV_CMD_NAV_TAKEOFF, None, CRUISE_Z)]
    for leg in legs:
        items.append(item(len(items), W, leg[:2], CRUISE_Z, p1=leg[2] if len(leg) > 2 else 0.0))
    items.append(item(len(items), W, (10, 20), CRUISE_Z))
    items.append(item(len(items), mavlink.MAV_CMD_NAV_LAND, tuple(TRUCK[:2])))
    return items


@pytest.mark.timeout(60)
def test_battery_rtl_late_in_a_long_flight_returns_by_a_much_shorter_path():
    f = Flight(CommanderConfig(battery_reserve_pct=5.0), site=_site(_map(BUILDING)))
    assert f.c.mission_status.cruise_speed_mps == 10.0
    mission = _long_multi_leg_mission()
    f.c.request(LoadMission(mission))
    assert f.c.request(ArmRequest(True, estimate=f.v.estimate(), battery_pct=100.0)).ok
    assert f.c.request(SetModeRequest(Mode.AUTO)).ok
    last_leg = len(mission) - 3  # the waypoint at (100, -60)

    def drain(f):
        f.battery = 100.0 - 0.25 * f.v.t  # 15 %/min
        return f.c.mission_status.seq == last_leg and np.linalg.norm(f.v.p[:2] - (100, -60)) < 20.0

    assert f.run(600, until=drain)
    trail_m = polyline_length_m(f.track)
    n_out = len(f.track)
    # The reserve is reached here (a reserve just above what is left; the drain goes on).
    f.c.configure(replace(f.c.cfg, battery_reserve_pct=f.battery - 0.01))
    assert f.run(1.0, until=lambda f: drain(f) is not None and f.c.mode == Mode.RTL)
    assert f.c.failsafe == "battery"
    plan = f.c.last_return
    assert plan is not None and not plan.budget_exhausted
    # The return path's own figures are what the ground station is told.
    texts = f.texts()
    assert f"SmartRTL: {plan.length_m:.0f} m home, trail {plan.trail_length_m:.0f} m" in texts
    est_line = next(t for t in texts if t.startswith("Return ~"))
    m = re.fullmatch(r"Return ~([0-9.]+) min, ~([0-9.]+)% of ([0-9.]+)%", est_line)
    assert m is not None, est_line
    minutes, pct = float(m.group(1)), float(m.group(2))
    cruise_s = plan.length_m / 10.0
    assert cruise_s / 60 < minutes < (cruise_s + 30.0) / 60 + 0.05
    assert pct == pytest.approx(0.25 * minutes * 60, rel=0.1)
    assert f"of {f.battery:.1f}%" in est_line

    def landed(f):
        return not f.c.armed and f.c.landed

    assert f.run(300, until=landed)
    back = np.asarray(f.track[n_out:])
    flown_back_m = polyline_length_m(back)
    assert trail_m > 1500.0
    assert flown_back_m < 0.2 * trail_m and plan.length_m < 0.2 * plan.trail_length_m
    assert np.linalg.norm(f.v.p[:2] - TRUCK[:2]) < 0.5 and abs(f.v.p[2] - TRUCK[2]) < 0.05
    assert f.c.mission_status.state != MissionState.ACTIVE
    # The flown return kept the margin (less the point mass's small tracking error) from the building.
    city = ObstacleSet([BUILDING])
    assert min(city.clearance_m(p) for p in back[::5]) > RADIUS_M - 1.0
    print(f"trail {trail_m:.0f} m, return plan {plan.length_m:.0f} m, flown back {flown_back_m:.0f} m, "
          f"{plan.queries} queries; {est_line}")
