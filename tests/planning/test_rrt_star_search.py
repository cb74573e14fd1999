"""The RRT* search stops where its termination condition says, and keeps its tree between calls."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.planning.collision_world import CollisionWorld
from gcs.planning.neighbours import NodeIndex
from gcs.planning.planner_config import PlannerConfig
from gcs.planning.rrt_star import TreeSearch, rewire_gamma_m
from gcs.planning.sampling import FunnelSampler, SampleSpace, UniformSampler
from gcs.planning.termination import TerminationCondition
from protocol.geometry import polyline_length_m
from protocol.scenario import Bounds, Box
from tests.planning.worlds import closed_room

BOUNDS = Bounds((-200.0, -200.0, 0.0), (300.0, 200.0, 300.0))
R = 1.5
S, G = (0.0, 0.0, 50.0), (100.0, 0.0, 50.0)


def _search(world: CollisionWorld, seed: int = 0):
    space = SampleSpace.between(S, G, world.bounds, R)
    search = TreeSearch(
        world, NodeIndex(64), S, G, R, step_m=50.0, gamma_m=rewire_gamma_m(space.volume_m3)
    )
    sampler = FunnelSampler.from_config(space, PlannerConfig(), np.random.default_rng(seed), math.pi)
    return search, sampler


@pytest.mark.timeout(20)
def test_search_stops_at_the_goal_with_a_free_tree_path():
    wall = CollisionWorld([Box((10.0, -60.0, 0.0), (2.0, 120.0, 100.0))], BOUNDS, R)
    search, sampler = _search(wall)
    res = search.grow(sampler, TerminationCondition(max_iterations=4000), connect_m=math.inf)
    assert res.stopped_by == "goal" and not res.timed_out
    assert res.path[0] == S and res.path[-1] == G and res.iterations < 4000
    assert wall.path_free(res.path)
    assert polyline_length_m(res.path) >= math.dist(S, G)


@pytest.mark.timeout(20)
def test_search_spends_its_iteration_budget_and_the_next_call_grows_the_same_tree():
    world = CollisionWorld(closed_room(), BOUNDS, R)  # a closed room round G: no tree reaches it
    search, sampler = _search(world)
    res = search.grow(sampler, TerminationCondition(max_iterations=50), connect_m=math.inf)
    assert (res.path, res.iterations, res.stopped_by) == (None, 50, "iterations")
    nodes = search.node_count
    assert nodes > 1
    again = search.grow(sampler, TerminationCondition(max_iterations=50), connect_m=math.inf)
    assert again.stopped_by == "iterations" and search.node_count > nodes


@pytest.mark.timeout(20)
def test_search_stops_at_its_node_budget():
    world = CollisionWorld(closed_room(), BOUNDS, R)  # a closed room round G: no tree reaches it
    search, sampler = _search(world)
    res = search.grow(sampler, TerminationCondition(max_iterations=5000, max_nodes=12), connect_m=math.inf)
    assert res.stopped_by == "nodes" and search.node_count == 12 and res.iterations < 5000
    # Already at the budget: the next call adds nothing and draws no samples.
    state = sampler.rng.bit_generator.state
    res = search.grow(sampler, TerminationCondition(max_iterations=5000, max_nodes=12), connect_m=math.inf)
    assert (res.stopped_by, res.iterations, search.node_count) == ("nodes", 0, 12)
    assert sampler.rng.bit_generator.state == state


@pytest.mark.timeout(20)
def test_search_checks_the_deadline_every_64_iterations():
    world = CollisionWorld(closed_room(), BOUNDS, R)  # a closed room round G: no tree reaches it
    search, sampler = _search(world)
    reads = iter(range(10**6))
    clock = reads.__next__  # a clock that moves 1 s per reading: 0 at iteration 64, 1 at 128
    until = TerminationCondition(deadline_s=0.5, max_iterations=5000, clock=clock)
    res = search.grow(sampler, until, connect_m=math.inf)
    assert (res.path, res.iterations, res.stopped_by, res.timed_out) == (None, 128, "time", True)
    assert next(reads) == 2  # read twice: the deadline is not checked on every iteration


@pytest.mark.timeout(10)
def test_termination_condition_budgets_and_deadline():
    with pytest.raises(ValueError, match="max_iterations"):
        TerminationCondition(max_iterations=-1)
    with pytest.raises(ValueError, match="max_nodes"):
        TerminationCondition(max_nodes=2.5)
    leg = TerminationCondition(deadline_s=10.0, clock=lambda: 11.0)
    call = leg.with_budget(300, max_nodes=40)
    assert (call.deadline_s, call.max_iterations, call.max_nodes) == (10.0, 300, 40)
    assert leg.time_up() and call.time_up()
    assert not TerminationCondition(max_iterations=3).time_up()  # no deadline: never
    with pytest.raises(ValueError, match="iteration budget"):
        _search(CollisionWorld([], BOUNDS, R))[0].grow(None, leg, connect_m=1.0)


@pytest.mark.timeout(10)
def test_informed_samples_could_shorten_the_known_path():
    space = SampleSpace.between(S, G, BOUNDS, R)
    cost = 130.0  # a path of 130 m is known: only points with |q - S| + |q - G| < 130 can help
    sampler = UniformSampler(space, np.random.default_rng(7), goal_bias=0.1, informed_cost_m=cost)
    q = sampler.samples(3000)
    goal = (q == np.array(G)).all(axis=1)
    assert 0.07 < goal.mean() < 0.13
    rest = q[~goal]
    through = np.linalg.norm(rest - np.array(S), axis=1) + np.linalg.norm(rest - np.array(G), axis=1)
    assert (through <= cost + 1e-6).all()
    # Without a known path the whole flyable box is sampled.
    wide = UniformSampler(space, np.random.default_rng(7), goal_bias=0.0).samples(3000)
    assert np.ptp(wide[:, 1]) > 300.0
    assert (wide >= np.array(space.lo)).all() and (wide <= np.array(space.hi)).all()
