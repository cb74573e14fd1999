"""What planning one leg returns (a path and its statistics) or raises, and the check of its ends."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gcs.planning.collision_world import CollisionWorld
from protocol.obstacle_types import describe_obstacle

Point = tuple[float, float, float]


class PlanningError(ValueError):
    """No path: bad start/goal (the message names the point) or none found within the budget."""


class UnreachableError(PlanningError):
    """No path exists: ``which`` end ("start" or "goal") is shut in a closed pocket of free space."""

    def __init__(self, message: str, *, which: str, pocket):
        super().__init__(message)
        self.which = which
        self.pocket = pocket
        """The :class:`gcs.planning.enclosure.Pocket` that holds it."""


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
    method: str = "tree"
    """What found the path: "straight" (the segment was free), "funnel" (the funnel
    attempts), "widened" (reach grown to the whole volume), "visibility" (the graph over
    box edges) or "city" (whole-city sampling)."""
    timed_out: bool = False
    """The time limit stopped the search (the path is the best found by then)."""


@dataclass(frozen=True)
class LegPlan:
    waypoints: np.ndarray
    """k x 3 ENU metres, start first, goal last."""
    stats: LegStats


def fmt_point(p: Sequence[float]) -> str:
    """A point for a message: (x, y, z) in metres to the centimetre."""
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
            f"{name} {fmt_point(q)}: outside the city bounds {fmt_point(lo)}..{fmt_point(hi)} "
            f"(or within {radius_m:.2f} m of them / of the ground)"
        )
    inside = world.obstacle_set.building_containing(q)  # a mesh's solid, which FCL does not see
    if inside >= 0 or not world.point_free(q, radius_m):
        k, c = (inside, 0.0) if inside >= 0 else world.nearest_obstacle(q)
        what = describe_obstacle(world.obstacle_set.obstacles[k], k) if k >= 0 else "an obstacle"
        where = f"inside an obstacle ({what})" if c <= 0 else f"only {c:.2f} m from an obstacle ({what})"
        raise PlanningError(f"{name} {fmt_point(q)}: {where} (needs {radius_m:.2f} m)")
    return q
