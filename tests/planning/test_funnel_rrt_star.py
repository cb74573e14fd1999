"""Funnel RRT*: valid paths, the cube and widening, bounded failure, determinism, bad input."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from gcs.planning.collision_world import CollisionWorld
from gcs.planning.funnel_rrt_star import (
    FunnelRRTStar,
    PlannerConfig,
    PlanningError,
    UnreachableError,
    plan_leg,
)
from gcs.planning.shortcut import shortcut_path
from protocol.geometry import polyline_length_m
from protocol.scenario import Bounds, Box, load_scenario
from tests.planning.worlds import closed_room

ROOT = Path(__file__).resolve().parents[2]
R = 1.5


def _independent_world(world: CollisionWorld) -> CollisionWorld:
    """A fresh world on the same obstacles: the re-check shares no FCL state with the planner."""
    return CollisionWorld(world.obstacle_set.obstacles, world.bounds, world.radius_m)


def _assert_valid(world: CollisionWorld, plan, start, goal) -> None:
    wp = plan.waypoints
    assert wp.shape[1] == 3 and len(wp) >= 2
    assert np.allclose(wp[0], start) and np.allclose(wp[-1], goal)
    check = _independent_world(world)
    for i in range(len(wp) - 1):
        assert check.segment_free(tuple(wp[i]), tuple(wp[i + 1])), f"segment {i} collides"
    assert plan.stats.path_length_m == pytest.approx(polyline_length_m(wp.tolist()))
    assert plan.stats.path_length_m >= plan.stats.straight_length_m - 1e-9
    assert plan.stats.min_clearance_m >= world.radius_m - 1e-3
    if plan.stats.iterations:
        assert 1 <= plan.stats.candidates <= 3


def _wall_world(half_width_m: float = 60.0, height_m: float = 100.0) -> CollisionWorld:
    """A wall 10 m in front of the start, square to the start -> goal line."""
    wall = Box((10.0, -half_width_m, 0.0), (2.0, 2 * half_width_m, height_m))
    return CollisionWorld([wall], Bounds((-200.0, -200.0, 0.0), (300.0, 200.0, 300.0)), R)


START, GOAL = (0.0, 0.0, 50.0), (100.0, 0.0, 50.0)


@pytest.mark.timeout(30)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_manhattan_legs_are_collision_free_with_the_margin(seed):
    scenario = load_scenario(ROOT / "missions" / "manhattan.toml")
    world = CollisionWorld.from_scenario(scenario, include_truck_pad=False)
    points = [scenario.truck.position_m, *(t.position_m for t in scenario.targets)]
    planner = FunnelRRTStar(world)
    for a, b in zip(points[:-1], points[1:], strict=True):
        plan = planner.plan(a, b, seed=seed)
        _assert_valid(world, plan, a, b)


@pytest.mark.timeout(20)
def test_straight_segment_is_tried_first():
    world = _wall_world()
    plan = plan_leg(world, (0.0, 0.0, 150.0), (100.0, 0.0, 150.0))  # above the wall
    assert len(plan.waypoints) == 2
    assert plan.stats.iterations == 0 and plan.stats.attempts == 0


@pytest.mark.timeout(20)
def test_goal_behind_a_wall_the_funnel_faces_is_reached_through_the_cube():
    # The funnel (apex 45 deg, reach <= 1.2 L = 120 m) never gets wider than
    # 120 tan(22.5 deg) = 50 m, short of the wall's end at 60 m; the cube
    # around the start (half-edge up to 120 m) is what finds the way round.
    world = _wall_world()
    cfg = PlannerConfig(max_attempts=1)
    plan = FunnelRRTStar(world, cfg).plan(START, GOAL, seed=3)
    _assert_valid(world, plan, START, GOAL)
    assert plan.stats.attempts == 1 and plan.stats.method == "funnel"  # the one funnel + cube attempt
    # Without the cube the one funnel attempt finds nothing: only the search's later phases,
    # past the funnel, get there.
    no_cube = PlannerConfig(max_attempts=1, cube_probability=0.0)
    rescued = FunnelRRTStar(world, no_cube).plan(START, GOAL, seed=3)
    _assert_valid(world, rescued, START, GOAL)
    assert rescued.stats.method in ("widened", "visibility", "city")


@pytest.mark.timeout(20)
def test_goal_behind_a_wall_is_reached_by_widening_the_funnel():
    world = _wall_world()
    cfg = PlannerConfig(cube_probability=0.0, max_iterations=200, max_attempts=4)
    plan = FunnelRRTStar(world, cfg).plan(START, GOAL, seed=3)
    _assert_valid(world, plan, START, GOAL)
    assert plan.stats.attempts >= 2  # the first, narrow funnel cannot get round


@pytest.mark.timeout(30)
def test_enclosed_goal_fails_cleanly_within_bounded_time():
    walls = closed_room()  # 40 m, 1 m walls, round the goal
    world = CollisionWorld(walls, Bounds((-200.0, -200.0, 0.0), (300.0, 200.0, 300.0)), R)
    goal = (100.0, 0.0, 50.0)
    assert world.point_free(goal)
    t0 = time.perf_counter()
    shut_in = r"the goal \(100\.00, 0\.00, 50\.00\) is shut in at a 1\.50 m"
    with pytest.raises(UnreachableError, match=shut_in) as e:
        FunnelRRTStar(world).plan(START, goal, seed=0)
    assert time.perf_counter() - t0 < 20.0
    assert e.value.which == "goal" and sorted(e.value.pocket.walls) == list(range(6))
    assert "shut in by obstacles box #0 (min (80.0, -20.0, 30.0)" in str(e.value)


@pytest.mark.timeout(20)
def test_same_seed_same_path_and_stats():
    world = _wall_world()
    a = FunnelRRTStar(world).plan(START, GOAL, seed=11)
    b = FunnelRRTStar(world).plan(START, GOAL, seed=11)
    assert np.array_equal(a.waypoints, b.waypoints)
    assert (a.stats.iterations, a.stats.tree_nodes) == (b.stats.iterations, b.stats.tree_nodes)
    gen = FunnelRRTStar(world).plan(START, GOAL, seed=np.random.default_rng(11))
    assert np.array_equal(a.waypoints, gen.waypoints)


@pytest.mark.timeout(20)
def test_uniform_sampler_reaches_the_goal_too():
    world = _wall_world()
    plan = FunnelRRTStar(world, PlannerConfig(sampler="uniform")).plan(START, GOAL, seed=5)
    _assert_valid(world, plan, START, GOAL)


@pytest.mark.timeout(10)
@pytest.mark.parametrize(
    ("start", "goal", "match"),
    [
        ((11.0, 0.0, 50.0), GOAL, r"start \(11\.00, 0\.00, 50\.00\): inside an obstacle"),
        (START, (11.0, 0.0, 50.0), r"goal \(11\.00, 0\.00, 50\.00\): inside an obstacle"),
        ((9.0, 0.0, 50.0), GOAL, r"start \(9\.00, 0\.00, 50\.00\): only 1\.00 m from an obstacle"),
        ((0.0, 0.0, 1.0), GOAL, r"start \(0\.00, 0\.00, 1\.00\): outside the city bounds"),
        (START, (500.0, 0.0, 50.0), r"goal \(500\.00, 0\.00, 50\.00\): outside the city bounds"),
        (START, (100.0, 0.0, math.nan), r"goal .*: not three finite numbers"),
    ],
)
def test_bad_start_or_goal_names_the_point(start, goal, match):
    with pytest.raises(PlanningError, match=match):
        FunnelRRTStar(_wall_world()).plan(start, goal)


@pytest.mark.timeout(10)
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sampler": "gaussian"}, "sampler"),
        ({"theta_rad": 0.0}, "theta_rad"),
        ({"goal_bias": 1.5}, "goal_bias"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"reach_min_frac": 2.0}, "reach_min_frac"),
    ],
)
def test_bad_config_names_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PlannerConfig(**kwargs)


@pytest.mark.timeout(10)
def test_shortcutting_keeps_the_path_free_and_never_longer():
    world = _wall_world()
    zigzag = [START, (0.0, 80.0, 60.0), (5.0, 70.0, 40.0), (30.0, 75.0, 70.0), (60.0, 65.0, 45.0), GOAL]
    assert world.path_free(zigzag)
    out = shortcut_path(world, zigzag, np.random.default_rng(0))
    assert world.path_free(out)
    assert out[0] == START and out[-1] == GOAL
    assert polyline_length_m(out) < polyline_length_m(zigzag)
    # Round the wall's end (y = 60 + R): the taut path is within 4 % of the optimum.
    corner = (11.0, 60.0 + R, 50.0)
    assert polyline_length_m(out) < 1.04 * (math.dist(START, corner) + math.dist(corner, GOAL))
