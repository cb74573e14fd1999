"""Obstacles as python-fcl collision objects in one broad-phase manager.

This is the geometry both processes share: the scenario loader checks target
clearance with it, the GCS collision world (``gcs/planning``) adds ground and
bounds to its swept-segment query, the autopilot shortcuts its return path
with the same query, and the SITL world detects crashes with it. All
queries are exact FCL narrow-phase queries; the dynamic AABB tree keeps
far-away obstacles from costing anything.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import fcl
import numpy as np

from protocol.geometry import capsule_pose, in_free_box, rpy_deg_to_matrix
from protocol.obstacle_types import Box, MeshObstacle, Obstacle, OrientedBox


def load_mesh_triangles(m: MeshObstacle) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n x 3, metres) and triangles (k x 3 indices) of a mesh file, via trimesh."""
    import trimesh

    try:
        mesh = trimesh.load(m.path, force="mesh")
    except Exception as e:  # trimesh raises many types for a bad file
        raise ValueError(f"{m.path}: cannot read mesh: {e}") from None
    if len(mesh.faces) == 0:
        raise ValueError(f"{m.path}: mesh has no triangles")
    verts = np.asarray(mesh.vertices, dtype=float) * m.scale + np.asarray(m.offset_m)
    return verts, np.asarray(mesh.faces, dtype=np.int32)


def to_fcl(o: Obstacle) -> fcl.CollisionObject:
    """One obstacle -> an FCL collision object in ENU metres."""
    if isinstance(o, Box):
        size = np.asarray(o.size_m)
        centre = np.asarray(o.min_m) + size / 2
        return fcl.CollisionObject(fcl.Box(*size), fcl.Transform(centre))
    if isinstance(o, OrientedBox):
        return fcl.CollisionObject(
            fcl.Box(*o.size_m), fcl.Transform(rpy_deg_to_matrix(o.rpy_deg), np.asarray(o.center_m))
        )
    if isinstance(o, MeshObstacle):
        verts, tris = load_mesh_triangles(o)
        model = fcl.BVHModel()
        model.beginModel(len(verts), len(tris))
        model.addSubModel(verts, tris)
        model.endModel()
        return fcl.CollisionObject(model, fcl.Transform())
    raise TypeError(f"unknown obstacle type {type(o).__name__}")


class _FirstHit:
    """Broad-phase callback state: stop at the first contact.

    python-fcl's default callback keeps testing every overlapping pair when
    contacts are not requested, and a fresh ``fcl.CollisionData`` per query
    costs more than a short query; for a yes/no answer one reusable holder
    and the first hit are enough.
    """

    __slots__ = ("request", "result", "hit")

    def __init__(self) -> None:
        # The independent GJK solver is a little faster than libccd for capsules vs boxes.
        self.request = fcl.CollisionRequest(gjk_solver_type=fcl.GJKSolverType.GST_INDEP)
        self.result = fcl.CollisionResult()
        self.hit = False


def _first_hit(o1: fcl.CollisionObject, o2: fcl.CollisionObject, h: _FirstHit) -> bool:
    if fcl.collide(o1, o2, h.request, h.result):  # returns the number of contacts
        h.hit = True
        h.result.contacts.clear()  # python-fcl appends to it; keep it from growing
        return True  # the manager stops here
    return False


class ObstacleSet:
    """Exact clearance, sphere-contact and swept-sphere queries against a set of obstacles."""

    def __init__(self, obstacles: Iterable[Obstacle]):
        self.obstacles = tuple(obstacles)
        self.objects = [to_fcl(o) for o in self.obstacles]
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        if self.objects:
            self.manager.registerObjects(self.objects)
        self.manager.setup()
        self._probe = fcl.CollisionObject(fcl.Sphere(1e-6), fcl.Transform())
        self._capsules: dict[float, tuple[fcl.Capsule, fcl.CollisionObject]] = {}
        self._hit = _FirstHit()

    def clearance_m(self, point) -> float:
        """Distance from a point to the nearest obstacle; 0 when inside or touching."""
        if not self.objects:
            return math.inf
        self._probe.setTranslation(np.asarray(point, dtype=float))
        data = fcl.DistanceData()
        self.manager.distance(self._probe, data, fcl.defaultDistanceCallback)
        d = data.result.min_distance
        return max(0.0, float(d))

    def sphere_collides(self, point, radius_m: float) -> bool:
        """True when a sphere of ``radius_m`` at ``point`` touches an obstacle."""
        if not self.objects:
            return False
        probe = fcl.CollisionObject(fcl.Sphere(radius_m), fcl.Transform(np.asarray(point, dtype=float)))
        data = fcl.CollisionData()
        self.manager.collide(probe, data, fcl.defaultCollisionCallback)
        return bool(data.result.is_collision)

    def segment_free(self, a: Sequence[float], b: Sequence[float], radius_m: float) -> bool:
        """True when a sphere of ``radius_m`` swept along a -> b touches no obstacle.

        The swept sphere is exactly an FCL capsule, so this is one exact
        narrow-phase query through the broad-phase manager; nothing is sampled,
        so a thin wall cannot be stepped over. A zero-length segment is the
        sphere at ``a``. Obstacles only: ground and bounds are the caller's
        (the planner's ``CollisionWorld`` and the autopilot's return path add
        them). Written flat because it is the planner's inner loop: one capsule
        per radius is reused, and plain float arithmetic avoids numpy's
        per-call overhead.
        """
        if not self.objects:
            return True
        cap = self._capsules.get(radius_m)
        if cap is None:
            if not (radius_m > 0 and math.isfinite(radius_m)):
                raise ValueError(f"radius_m = {radius_m!r}: must be a positive number")
            geom = fcl.Capsule(radius_m, 1.0)
            cap = self._capsules[radius_m] = (geom, fcl.CollisionObject(geom, fcl.Transform()))
        geom, obj = cap
        quat, mid, length = capsule_pose(a, b)
        # Set the length, refresh the local AABB, then place it: setQuatRotation
        # and setTranslation each recompute the world AABB and together cost a
        # third of building an fcl.Transform.
        geom.lz = length
        geom.computeLocalAABB()
        obj.setQuatRotation(quat)
        obj.setTranslation(np.array(mid))
        return not self.object_collides(obj)

    def object_collides(self, obj: fcl.CollisionObject) -> bool:
        """True when an FCL object touches an obstacle (stops at the first contact)."""
        h = self._hit
        h.hit = False
        self.manager.collide(obj, h, _first_hit)
        return h.hit


def segment_free_in_box(obstacles: ObstacleSet, a: Sequence[float], b: Sequence[float], lo: Sequence[float],
                        hi: Sequence[float], radius_m: float) -> bool:
    """A sphere of ``radius_m`` swept along a -> b stays inside the flyable box [lo, hi] (lo[2] the
    ground) and touches no obstacle: the planner's and SmartRTL's one "segment free" check.

    The box is convex, so both ends inside means the segment is; the obstacles are one exact
    capsule query (:meth:`ObstacleSet.segment_free`).
    """
    return (in_free_box(a, lo, hi, radius_m) and in_free_box(b, lo, hi, radius_m)
            and obstacles.segment_free(a, b, radius_m))

