"""Cities the planner was never tuned on: dead ends, courtyards, slots, shut-in balconies, the zoo bench."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gcs.bench import cities as bench_cities
from gcs.bench.city_zoo import FAMILIES, make_city, zoo
from gcs.cli import main as gcs_main
from gcs.planning.collision_world import CollisionWorld
from gcs.planning.enclosure import find_pocket
from gcs.planning.funnel_rrt_star import FunnelRRTStar, PlannerConfig, PlanningError, UnreachableError
from gcs.planning.route import find_approach_point, plan_route
from gcs.planning.visibility_graph import graph_for_world
from protocol.scenario import Bounds, Box


def _room(door_m: float, r: float = 1.5) -> tuple[CollisionWorld, tuple]:
    """A 40 m hall (1 m walls, roofed) with a door of ``door_m`` in its east wall, from the ground up."""
    t, side, h = 1.0, 40.0, 40.0
    walls = [
        Box((0, 0, 0), (side, t, h)),
        Box((0, side - t, 0), (side, t, h)),
        Box((0, 0, 0), (t, side, h)),
        Box((0, 0, h), (side, side, t)),
        Box((side - t, 0, 0), (t, 20.0 - door_m / 2, h)),
        Box((side - t, 20.0 + door_m / 2, 0), (t, 20.0 - door_m / 2, h)),
    ]
    return CollisionWorld(walls, Bounds((-50, -50, 0), (100, 100, 80)), r), (20.0, 20.0, 20.0)


@pytest.mark.timeout(20)
def test_zoo_is_seeded_and_has_every_family():
    a, b = zoo(16, seed=3), zoo(16, seed=3)
    assert [c.scenario for c in a] == [c.scenario for c in b]
    assert {c.family for c in a} == set(FAMILIES)
    assert zoo(16, seed=4)[0].scenario != a[0].scenario
    for c in a:
        world = CollisionWorld.from_scenario(c.scenario)
        for t in c.scenario.targets:  # every balcony clear of every box by the balcony margin
            assert world.obstacle_clearance_m(t.position_m) >= 0.8
    assert all(c.enclosed for c in a if c.family == "enclosed")
    with pytest.raises(ValueError, match="unknown city family 'moon'"):
        make_city("moon", 0)


@pytest.mark.timeout(30)
def test_visibility_graph_goes_round_a_wall_on_its_grown_edge():
    r = 1.5
    world = CollisionWorld(
        [Box((10.0, -60.0, 0.0), (2.0, 120.0, 100.0))], Bounds((-200, -200, 0), (300, 200, 300)), r
    )
    s, g = (0.0, 0.0, 50.0), (100.0, 0.0, 50.0)
    vis = graph_for_world(world).shortest_path(s, g)
    assert world.path_free(vis.waypoints)  # exact python-fcl re-check
    # Round the grown wall's end (y = 60 + r) level with the ends, or over its top (z = 100 + r).
    side = math.dist(s, (10 - r, 60 + r, 50)) + 2 + r * 2 + math.dist((12 + r, 60 + r, 50), g)
    over = math.dist(s, (10 - r, 0, 100 + r)) + 2 + 2 * r + math.dist((12 + r, 0, 100 + r), g)
    assert vis.length_m == pytest.approx(min(side, over), rel=2e-3)


@pytest.mark.timeout(30)
def test_a_balcony_deep_in_a_dead_end_street_is_reached_not_called_unreachable():
    city = make_city("dead_end", 0)
    route = plan_route(city.scenario, PlannerConfig(), seed=1)
    world = CollisionWorld.from_scenario(city.scenario)
    first = route.legs[0]
    assert first.stats.method == "visibility"  # the funnel alone cannot get round
    assert first.length_m > 3 * first.stats.straight_length_m
    r = bench_cities.bench_city(city, PlannerConfig(), 1)
    assert r["solved"] and all(leg["collision_free"] for leg in r["legs"])
    assert all(leg["over_reference"] <= 1.1 for leg in r["legs"])
    assert world.radius_m == pytest.approx(5.3)


@pytest.mark.timeout(30)
def test_a_tiny_time_limit_ends_the_search_with_an_error_that_says_so():
    city = make_city("dead_end", 0)
    with pytest.raises(
        PlanningError, match=r"leg S->G1: .*the 0\.0001 s time limit stopped the search.*may exist"
    ):
        plan_route(city.scenario, PlannerConfig(time_limit_s=1e-4), seed=1)


@pytest.mark.timeout(30)
def test_a_shut_in_balcony_is_named_unreachable_and_an_open_door_is_not_proof():
    world, inside = _room(door_m=2.0)  # narrower than 2 r = 3 m
    pocket = find_pocket(world, (80.0, 20.0, 20.0), inside, world.radius_m)
    assert pocket is not None and pocket.point == inside
    assert pocket.volume_m3 < 40.0**3 and set(pocket.walls) == set(range(6))
    open_world, _ = _room(door_m=6.0)
    assert find_pocket(open_world, (80.0, 20.0, 20.0), inside, open_world.radius_m) is None
    plan = FunnelRRTStar(open_world).plan((80.0, 20.0, 20.0), inside, seed=0)
    assert open_world.path_free(plan.waypoints)
    city = make_city("enclosed", 0)
    with pytest.raises(
        UnreachableError, match=rf"target {city.enclosed[0]} \(.*\) is unreachable: .*shut in"
    ):
        plan_route(city.scenario, PlannerConfig(), seed=1)


@pytest.mark.timeout(30)
def test_balcony_in_a_courtyard_under_a_slab_gets_an_approach_below_or_diagonal():
    # A 40 x 40 m courtyard, the balcony 1 m from the west wall and 2 m under a 10 m deep slab.
    ring = [
        Box((-20, -20, 0), (100, 20, 60)),
        Box((-20, 40, 0), (100, 20, 60)),
        Box((-20, 0, 0), (20, 40, 60)),
        Box((40, 0, 0), (20, 40, 60)),
        Box((0, 10, 32), (10, 20, 0.5)),
    ]
    world = CollisionWorld(ring, Bounds((-80, -80, 0), (140, 140, 120)), 5.3)
    b = (1.0, 20.0, 30.0)
    p = find_approach_point(world, b, 8.0, 0.8)
    assert world.point_free(p) and world.segment_free(b, p, 0.8)
    assert p[2] < b[2] - 1.0  # nothing level is clear of the slab: it leaves downwards
    assert math.dist(p, b) == pytest.approx(8.0)
    city = make_city("courtyard", 0)  # and a whole route to a courtyard balcony under its slab
    r = bench_cities.bench_city(city, PlannerConfig(), 1)
    assert r["solved"]


@pytest.mark.timeout(30)
def test_balcony_in_a_slot_gets_a_shorter_approach():
    city = make_city("slot", 0)
    world = CollisionWorld.from_scenario(city.scenario)
    b = city.scenario.targets[0].position_m
    p = find_approach_point(world, b, 8.0, 0.8)
    assert world.point_free(p)
    assert 4.3 < math.dist(p, b) < 8.0  # no point 8 m away is clear by 5.3 m in the slot


@pytest.mark.timeout(10)
def test_no_approach_point_names_the_obstacle_in_the_way():
    niche = (
        Box((0.0, -40.0, 0.0), (10.0, 80.0, 60.0)),
        Box((10.0, -40.0, 0.0), (30.0, 38.0, 60.0)),
        Box((10.0, 2.0, 0.0), (30.0, 38.0, 60.0)),
        Box((10.0, -40.0, 0.0), (30.0, 80.0, 28.0)),
        Box((10.0, -40.0, 32.0), (30.0, 80.0, 28.0)),
    )
    world = CollisionWorld(niche, Bounds((-100, -100, 0), (200, 100, 100)), 5.3)
    with pytest.raises(
        PlanningError,
        match=r"no approach point 8\.0\.\.[0-9.]+ m away in any direction.*"
        r"in the way: obstacle box #\d \(min .*\), 1\.00 m from the balcony",
    ):
        find_approach_point(world, (11.0, 0.0, 30.0), 8.0, 0.8)


@pytest.mark.timeout(60)
def test_bench_cities_json_counts_solved_and_enclosed(capsys):
    args = ["--count", "2", "--family", "bridge", "--family", "enclosed", "--json"]
    assert gcs_main(["bench", "cities", *args]) == 0
    out = json.loads(capsys.readouterr().out)
    a = out["summary"]["all"]
    assert a["cities"] == 2 and a["solvable"] == 1 and a["solved"] == 1
    assert a["enclosed"] == 1 and a["enclosed_refused"] == 1
    legs = [leg for c in out["cities"] for leg in c.get("legs", [])]
    assert legs and all(leg["collision_free"] for leg in legs)
    assert all(leg["reference_m"] > 0 for leg in legs)
    assert np.isfinite(a["leg_time_s"]["median"])
    assert gcs_main(["bench", "cities", "--count", "0"]) == 2


@pytest.mark.timeout(20)
def test_bad_input_keeps_its_clear_errors():
    world, inside = _room(door_m=6.0)
    planner = FunnelRRTStar(world)
    with pytest.raises(PlanningError, match=r"goal .*: not three finite numbers"):
        planner.plan((80.0, 20.0, 20.0), (20.0, math.nan, 20.0))
    with pytest.raises(PlanningError, match=r"goal \(0\.50, 20\.00, 20\.00\): inside an obstacle"):
        planner.plan((80.0, 20.0, 20.0), (0.5, 20.0, 20.0))
    # No free volume: a ceiling lower than the clearance leaves nowhere to fly.
    flat = CollisionWorld([Box((0, 0, 0), (10, 10, 1))], Bounds((-50, -50, 0), (50, 50, 2.0)), 1.5)
    with pytest.raises(PlanningError, match=r"start .*: outside the city bounds .*within 1\.50 m"):
        FunnelRRTStar(flat).plan((20.0, 20.0, 1.0), (30.0, 30.0, 1.0))
    assert find_pocket(flat, (20.0, 20.0, 1.0), (30.0, 30.0, 1.0), 1.5) is None
    with pytest.raises(ValueError, match="time_limit_s"):
        PlannerConfig(time_limit_s=-1.0)
    with pytest.raises(ValueError, match="sampler = 'cone': must be 'funnel' or 'uniform'"):
        PlannerConfig(sampler="cone")
