"""The planner's collision world: exact swept-sphere segment queries on python-fcl.

The vehicle is a sphere of ``radius_m`` (vehicle radius + safety margin). A
straight segment is free when that sphere swept from one end to the other
touches nothing; the swept sphere is exactly an FCL capsule, so one capsule
query against the broad-phase manager answers it
(:meth:`protocol.obstacles.ObstacleSet.segment_free`, shared with the
autopilot's return path). Nothing is sampled along the segment, so a thin wall cannot be
stepped over.

The ground (z = 0) and the city bounds and ceiling are obstacles too. The free
region they leave is a box, which is convex, so a segment is inside it exactly
when both ends are: that part of the query is a comparison of end points.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import fcl
import numpy as np

from protocol.geometry import capsule_pose, in_free_box
from protocol.obstacles import ObstacleSet, segment_free_in_box
from protocol.scenario import Bounds, Obstacle, Scenario


class CollisionWorld:
    """Answers "is this point / straight motion valid" for a sphere of ``radius_m``.

    ``radius_m`` is the default (vehicle radius + safety margin); every query
    takes an optional ``radius_m`` for the balcony approach, which flies with
    the bare vehicle radius plus the small balcony margin.
    """

    def __init__(
        self,
        obstacles: Iterable[Obstacle] | ObstacleSet,
        bounds: Bounds,
        radius_m: float,
    ):
        if not (radius_m > 0 and math.isfinite(radius_m)):
            raise ValueError(f"radius_m = {radius_m!r}: must be a positive number")
        self.obstacle_set = obstacles if isinstance(obstacles, ObstacleSet) else ObstacleSet(obstacles)
        self.bounds = bounds
        lo, hi = bounds.min_m, bounds.max_m
        self._free_lo = (float(lo[0]), float(lo[1]), max(float(lo[2]), 0.0))  # the ground is z = 0
        self._free_hi = (float(hi[0]), float(hi[1]), float(hi[2]))
        self.radius_m = float(radius_m)
        self._spheres: dict[float, fcl.CollisionObject] = {}
        self.segment_queries = 0
        """Number of segment queries answered (for planner statistics)."""

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        safety_margin_m: float | None = None,
        *,
        include_truck_pad: bool = True,
    ) -> CollisionWorld:
        """The scenario's obstacles (with the truck pad unless told otherwise) and bounds.

        ``safety_margin_m`` defaults to ``scenario.limits.safety_margin_m``.
        """
        margin = scenario.limits.safety_margin_m if safety_margin_m is None else safety_margin_m
        if margin < 0:
            raise ValueError(f"safety_margin_m = {margin!r}: must not be negative")
        # The python-fcl set is the scenario's, built once per process (not per planner run).
        obstacles = scenario.obstacle_set(include_truck_pad)
        return cls(obstacles, scenario.bounds, scenario.limits.vehicle_radius_m + margin)

    # ------------------------------------------------------------------
    # Point queries

    def in_bounds(self, p: Sequence[float], radius_m: float | None = None) -> bool:
        """The sphere at ``p`` lies inside the bounds and strictly above the ground."""
        r = self.radius_m if radius_m is None else radius_m
        return in_free_box(p, self._free_lo, self._free_hi, r)

    def point_free(self, p: Sequence[float], radius_m: float | None = None) -> bool:
        """The sphere at ``p`` is inside the bounds and touches no obstacle."""
        r = self.radius_m if radius_m is None else radius_m
        if not self.in_bounds(p, r):
            return False
        if not self.obstacle_set.objects:
            return True
        probe = self._spheres.get(r)
        if probe is None:
            probe = self._spheres[r] = fcl.CollisionObject(fcl.Sphere(r), fcl.Transform())
        probe.setTranslation(np.asarray(p, dtype=float))
        return not self._collides(probe)

    def obstacle_clearance_m(self, p: Sequence[float]) -> float:
        """Distance from ``p`` to the nearest obstacle (not counting ground and bounds)."""
        d = self.obstacle_set.clearance_m(p)
        return d + 1e-6 if 0.0 < d < math.inf else d  # ObstacleSet's probe is a 1e-6 m sphere

    def obstacle_distance_m(self, index: int, p: Sequence[float]) -> float:
        """Distance from ``p`` to obstacle ``index`` alone (0 when inside it); for error messages."""
        probe = fcl.CollisionObject(fcl.Sphere(1e-6), fcl.Transform(np.asarray(p, dtype=float)))
        res = fcl.DistanceResult()
        d = fcl.distance(probe, self.obstacle_set.object_at(index), fcl.DistanceRequest(), res)
        return max(0.0, float(d) + 1e-6)

    def nearest_obstacle(self, p: Sequence[float]) -> tuple[int, float]:
        """Index of the obstacle nearest ``p`` and its distance ((-1, inf) without obstacles).

        One broad-phase distance query (:meth:`ObstacleSet.nearest`); 0 inside a box, the
        distance to the surface inside a mesh.
        """
        k, d = self.obstacle_set.nearest(p)
        return (k, d + 1e-6 if 0.0 < d < math.inf else d)

    def boundary_clearance_m(self, p: Sequence[float]) -> float:
        """Distance from ``p`` to the ground, the ceiling or a side of the bounds (<= 0 outside)."""
        lo, hi = self.bounds.min_m, self.bounds.max_m
        return min(
            p[0] - lo[0],
            hi[0] - p[0],
            p[1] - lo[1],
            hi[1] - p[1],
            p[2] - max(lo[2], 0.0),
            hi[2] - p[2],
        )

    def clearance_m(self, p: Sequence[float]) -> float:
        """Distance from ``p`` to the nearest obstacle, ground or bound; 0 when inside one."""
        return max(0.0, min(self.obstacle_clearance_m(p), self.boundary_clearance_m(p)))

    # ------------------------------------------------------------------
    # Segment queries

    def segment_free(self, a: Sequence[float], b: Sequence[float], radius_m: float | None = None) -> bool:
        """The sphere swept along a -> b stays in bounds and touches no obstacle (exact).

        This is the planner's inner loop, hence written flat: the bounds are
        plain float comparisons, the obstacles one shared capsule query.
        """
        r = self.radius_m if radius_m is None else radius_m
        self.segment_queries += 1
        return segment_free_in_box(self.obstacle_set, a, b, self._free_lo, self._free_hi, r)

    def _collides(self, obj: fcl.CollisionObject) -> bool:
        return self.obstacle_set.object_collides(obj)

    def path_free(self, waypoints: Sequence[Sequence[float]], radius_m: float | None = None) -> bool:
        """Every segment of a polyline is free (see :meth:`segment_free`)."""
        pts = [tuple(map(float, p)) for p in waypoints]
        return all(self.segment_free(a, b, radius_m) for a, b in zip(pts, pts[1:], strict=False))

    def segment_clearance_m(self, a: Sequence[float], b: Sequence[float]) -> float:
        """Smallest distance from the segment a -> b to any obstacle, the ground or a bound.

        Exact for the obstacles (FCL distance between the segment, a capsule of
        negligible radius, and the broad-phase); the ground and bounds are
        planes, so their nearest point is an end point.
        """
        boundary = min(self.boundary_clearance_m(a), self.boundary_clearance_m(b))
        if not self.obstacle_set.objects:
            return max(0.0, boundary)
        quat, mid, length = capsule_pose(a, b)
        geom = fcl.Capsule(1e-6, max(length, 1e-9))
        obj = fcl.CollisionObject(geom, fcl.Transform(quat, mid))
        data = fcl.DistanceData()
        self.obstacle_set.manager.distance(obj, data, fcl.defaultDistanceCallback)
        d = float(data.result.min_distance) + 1e-6
        return max(0.0, min(d, boundary))

    def path_clearance_m(self, waypoints: Sequence[Sequence[float]]) -> float:
        """Smallest clearance along a polyline (see :meth:`segment_clearance_m`)."""
        pts = [tuple(map(float, p)) for p in waypoints]
        if len(pts) == 1:
            return self.clearance_m(pts[0])
        return min(self.segment_clearance_m(a, b) for a, b in zip(pts, pts[1:], strict=False))
