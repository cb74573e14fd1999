"""The planner's shortcuts to fewer FCL queries never change an answer FCL would give.

Interior grid (steered edges ending inside a box need no query), the per-leg
segment memo, the per-attempt sampler of eqs. (8)/(9), and the second
candidate that tries the other way round an obstacle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.planning.collision_world import CollisionWorld
from gcs.planning.funnel_rrt_star import (
    FunnelRRTStar,
    InteriorGrid,
    PlannerConfig,
    SegmentMemo,
    side_normal,
)
from gcs.planning.sampling import FunnelSampler, SampleSpace
from protocol.geometry import polyline_length_m
from protocol.scenario import Bounds, Box, OrientedBox

BOUNDS = Bounds((-200.0, -200.0, 0.0), (300.0, 200.0, 150.0))


@pytest.mark.timeout(20)
def test_interior_grid_flags_only_points_fcl_finds_inside_a_box():
    box = Box((23.0, -33.0, 0.0), (47.0, 61.0, 83.0))  # faces off the 10 m cells
    tilted = OrientedBox((-100.0, 0.0, 40.0), (60.0, 60.0, 60.0), (0.0, 0.0, 30.0))
    world = CollisionWorld([box, tilted], BOUNDS, 1.5)
    grid = InteriorGrid(world)
    rng = np.random.default_rng(4)
    lo, hi = np.array(box.min_m) - 15.0, np.array(box.max_m) + 15.0  # the box and around it
    pts = np.concatenate([lo + rng.random((3000, 3)) * (hi - lo), rng.uniform(-140, -60, (1000, 3))])
    pts[:, 2] = np.abs(pts[:, 2])
    flags = grid.inside_many(pts)
    assert flags.tolist() == [grid.inside(p) for p in pts.tolist()]
    assert flags.sum() > 500  # most of the box's interior is found ...
    for p in pts[flags].tolist():  # ... and every flagged point collides for FCL too
        assert not world.point_free(p, 1e-3)
        assert box.min_m[0] <= p[0] <= box.max_m[0] and box.min_m[1] <= p[1] <= box.max_m[1]
    # The rotated box is left to FCL entirely; points just inside the box's faces too.
    assert not grid.inside((-100.0, 0.0, 40.0))
    assert not grid.inside((23.5, 0.0, 40.0))  # inside, but its cell is not
    assert grid.inside((43.0, 0.0, 40.0))


@pytest.mark.timeout(20)
def test_segment_memo_gives_the_worlds_answers_once():
    world = CollisionWorld([Box((10.0, -60.0, 0.0), (2.0, 120.0, 100.0))], BOUNDS, 1.5)
    memo = SegmentMemo(world)
    segs = [((0.0, 0.0, 50.0), (100.0, 0.0, 50.0)), ((0.0, 0.0, 120.0), (100.0, 0.0, 120.0))]
    answers = [world.segment_free(a, b) for a, b in segs]
    assert answers == [False, True]
    for (a, b), free in zip(segs, answers, strict=True):
        q0 = world.segment_queries
        assert memo.segment_free(a, b) == free
        assert memo.segment_free(b, a) == free  # symmetric: one answer
        assert memo.segment_free(list(a), b, None) == free
        assert world.segment_queries - q0 == 1  # only the first call asked the world
    assert memo.radius_m == world.radius_m


def _sampler(cfg: PlannerConfig, theta: float, mirror=None) -> FunnelSampler:
    space = SampleSpace.between((0.0, 0.0, 50.0), (100.0, 20.0, 60.0), BOUNDS, 1.5 + 1e-3)
    return FunnelSampler.from_config(space, cfg, np.random.default_rng(2), theta, mirror=mirror)


@pytest.mark.timeout(20)
def test_funnel_samples_lie_in_the_cone_of_eq_8():
    cfg = PlannerConfig(cube_probability=0.0, goal_bias=0.0)
    theta, budget = 0.25 * math.pi, 400
    sp = (sampler := _sampler(cfg, theta)).space
    q = sampler.samples(budget)
    v = q - np.array(sp.start)
    axis = np.array(sp.goal) - np.array(sp.start)
    cos_angle = (v @ axis) / (np.linalg.norm(v, axis=1) * np.linalg.norm(axis))
    assert (cos_angle >= math.cos(0.5 * theta) - 1e-9).all()
    reach = np.clip(sp.length_m * np.arange(1, budget + 1) / budget, sp.length_m, 1.2 * sp.length_m)
    assert (np.linalg.norm(v, axis=1) <= reach + 1e-9).all()
    # The reach fills the cone's volume: about half the samples lie beyond 0.79 of it.
    assert 0.4 < np.mean(np.linalg.norm(v, axis=1) > 0.79 * reach) < 0.6


@pytest.mark.timeout(20)
def test_funnel_reach_grows_from_reach_min_frac():
    # eq. (8)'s l_min: with reach_min_frac = 0.2 the reach grows from 0.2 L to 1.2 L over the budget.
    cfg = PlannerConfig(cube_probability=0.0, goal_bias=0.0, reach_min_frac=0.2)
    theta, budget = 0.25 * math.pi, 4000
    sp = (sampler := _sampler(cfg, theta)).space
    q = sampler.samples(budget)
    v = q - np.array(sp.start)
    axis = (np.array(sp.goal) - np.array(sp.start)) / sp.length_m
    along = v @ axis
    radial = np.linalg.norm(v - along[:, None] * axis, axis=1)
    assert (radial <= along * math.tan(0.5 * theta) + 1e-9).all()
    it = np.arange(1, budget + 1)
    reach = np.clip(sp.length_m * it / budget, 0.2 * sp.length_m, 1.2 * sp.length_m)
    assert (np.linalg.norm(v, axis=1) <= reach + 1e-9).all()
    # The first fifth of the budget samples within 0.2 L of the start (l_min = L would reach L).
    first = slice(0, budget // 5)
    assert np.linalg.norm(v[first], axis=1).max() <= 0.2 * sp.length_m + 1e-9
    assert np.linalg.norm(v, axis=1).max() > 0.9 * sp.length_m  # and ends at L


@pytest.mark.timeout(20)
def test_goal_and_cube_samples_of_eq_9():
    sampler = _sampler(PlannerConfig(cube_probability=0.5, goal_bias=0.2), 0.25 * math.pi)
    sp = sampler.space
    q = sampler.samples(2000)
    goal = (q == np.array(sp.goal)).all(axis=1)
    assert 0.15 < goal.mean() < 0.25
    lo, hi = np.array(sp.lo), np.array(sp.hi)
    assert ((q >= lo - 1e-9) & (q <= hi + 1e-9)).all()
    # Cube samples reach behind the start, where the funnel never goes.
    assert ((q - np.array(sp.start)) @ (np.array(sp.goal) - np.array(sp.start)) < 0).mean() > 0.15


@pytest.mark.timeout(20)
def test_mirrored_samples_keep_to_the_other_side():
    w = np.array([-20.0, 100.0, 0.0]) / math.hypot(20.0, 100.0)  # horizontal, normal to s -> g
    sampler = _sampler(PlannerConfig(cube_probability=0.3), math.cos(0.5 * math.pi), mirror=w)
    q = sampler.samples(1000)
    assert ((q - np.array(sampler.space.start)) @ w <= 1e-9).all()


def test_side_normal_points_to_the_side_the_path_goes_round():
    s, g = (0.0, 0.0, 50.0), (200.0, 0.0, 50.0)
    north = [s, (100.0, 80.0, 50.0), g]
    south = [s, (100.0, -80.0, 55.0), g]
    assert np.allclose(side_normal(north, s, g, 20.0), (0.0, 1.0, 0.0))
    assert np.allclose(side_normal(south, s, g, 20.0), (0.0, -1.0, 0.0))
    assert side_normal([s, (100.0, 5.0, 140.0), g], s, g, 20.0) is None  # over the top
    assert side_normal(None, s, g, 20.0) is None
    assert side_normal(north, (0.0, 0.0, 10.0), (0.0, 0.0, 90.0), 20.0) is None  # vertical line


@pytest.mark.timeout(60)
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 9])  # 2, 3, 9: first tree north
def test_second_tree_takes_the_shorter_way_round_a_tower(seed):
    # A tower across the line, closer to its south end: south round it is
    # 2 x sqrt(100^2 + 46.5^2) = 221 m, north 2 x sqrt(100^2 + 86.5^2) = 264 m;
    # over the top is shut by the ceiling.
    tower = Box((90.0, -45.0, 0.0), (20.0, 130.0, 150.0))
    world = CollisionWorld([tower], BOUNDS, 1.5)
    start, goal = (0.0, 0.0, 50.0), (200.0, 0.0, 50.0)
    plan = FunnelRRTStar(world).plan(start, goal, seed=seed)
    assert world.path_free(plan.waypoints.tolist())
    assert plan.stats.candidates <= 2
    assert max(p[1] for p in plan.waypoints) < 1.0  # south of the line all the way
    assert polyline_length_m(plan.waypoints.tolist()) < 230.0


@pytest.mark.timeout(20)
def test_segments_seen_entering_a_box_are_ones_fcl_finds_colliding():
    box = Box((23.0, -33.0, 0.0), (47.0, 61.0, 83.0))
    world = CollisionWorld([box], BOUNDS, 1.5)
    grid = InteriorGrid(world)
    assert grid.segment_enters((0.0, 0.0, 40.0), (100.0, 0.0, 40.0))  # straight through
    assert not grid.segment_enters((0.0, 0.0, 90.0), (100.0, 0.0, 90.0))  # over the roof
    assert not grid.segment_enters((0.0, 0.0, 40.0), (21.0, 0.0, 40.0))  # short of the wall
    rng = np.random.default_rng(5)
    lo, hi = np.array(box.min_m) - 60.0, np.array(box.max_m) + 60.0
    seen = 0
    for _ in range(2000):
        a, b = (tuple(np.abs(lo + rng.random(3) * (hi - lo)).tolist()) for _ in range(2))
        if grid.segment_enters(a, b):
            seen += 1
            assert not world.obstacle_set.segment_free(a, b, 1e-3)
    assert seen > 100
    memo = SegmentMemo(world, grid)
    q0 = world.segment_queries
    assert not memo.segment_free((0.0, 0.0, 40.0), (100.0, 0.0, 40.0))
    assert world.segment_queries == q0  # answered without FCL
    assert memo.segment_free((0.0, 0.0, 90.0), (100.0, 0.0, 90.0))
    assert world.segment_queries == q0 + 1
