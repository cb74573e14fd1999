"""Legs already planned in one delivery, replayed exactly instead of planned again.

``gcs plan`` plans the same first legs many times: the sorties are cut
greedily (truck -> B1 -> truck, then truck -> B1 -> B2 -> truck, ...) and
every grouping is planned with the same candidate seeds, so truck -> B1 with
seed s is planned once per grouping it starts. A leg's plan is a pure
function of the collision world, the planner's constants, its two ends and
the random generator's state when it starts; the memo keys on exactly those
and stores the plan with the generator's state after it, so a replayed leg
leaves the generator where planning it would have, and every later leg (and
the route) is the same bit for bit. A leg the time limit cut short depends
on the clock, not only on those inputs, so it is never stored; nor is a
failure. Balcony approach points (a deterministic search of the world) are
remembered the same way. A replayed leg keeps the statistics of its planning
(``planning_time_s`` is what planning it took then, not the replay).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from gcs.planning.funnel_rrt_star import FunnelRRTStar
from gcs.planning.leg_plan import LegPlan

Point = tuple[float, float, float]


def _frozen(v):
    """A generator state (nested dicts of ints and strings) as a hashable value."""
    if isinstance(v, dict):
        return tuple(sorted((k, _frozen(x)) for k, x in v.items()))
    if isinstance(v, list | tuple):
        return tuple(_frozen(x) for x in v)
    if isinstance(v, np.ndarray):
        return (v.dtype.str, v.tobytes())
    return v


class LegMemo:
    """Planned legs by (world, planner constants, ends, generator state); see the module docstring.

    One memo serves the plans of one delivery (:func:`gcs.mission.delivery_plan.plan_delivery`);
    it holds the worlds' obstacle sets alive, so an identity key is never reused.
    """

    def __init__(self) -> None:
        self._legs: dict[tuple, tuple[LegPlan, dict]] = {}
        self._approaches: dict[tuple, Point] = {}
        self.hits = 0
        """Legs replayed from the memo (for statistics)."""

    def plan(self, planner: FunnelRRTStar, start: Sequence[float], goal: Sequence[float],
             rng: np.random.Generator) -> LegPlan:
        """``planner.plan(start, goal, seed=rng)``, or its stored plan with ``rng`` advanced the same."""
        w = planner.world
        key = (w.obstacle_set, tuple(w.bounds.min_m), tuple(w.bounds.max_m), w.radius_m, planner.config,
               tuple(map(float, start)), tuple(map(float, goal)), _frozen(rng.bit_generator.state))
        hit = self._legs.get(key)
        if hit is not None:
            self.hits += 1
            rng.bit_generator.state = hit[1]
            return hit[0]
        plan = planner.plan(start, goal, seed=rng)
        if not plan.stats.timed_out:
            self._legs[key] = (plan, rng.bit_generator.state)
        return plan

    def approach_point(self, world, balcony_m: Sequence[float], distance_m: float, balcony_radius_m: float,
                       find: Callable[..., Point]) -> Point:
        """``find(world, balcony_m, distance_m, balcony_radius_m)``, searched once per world and balcony."""
        key = (world.obstacle_set, tuple(world.bounds.min_m), tuple(world.bounds.max_m), world.radius_m,
               tuple(map(float, balcony_m)), float(distance_m), float(balcony_radius_m))
        p = self._approaches.get(key)
        if p is None:
            p = self._approaches[key] = find(world, balcony_m, distance_m, balcony_radius_m)
        return p
