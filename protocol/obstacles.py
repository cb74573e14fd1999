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
from protocol.mesh_solid import is_closed_surface, points_inside
from protocol.obstacle_types import Box, BuildingMesh, MeshObstacle, Obstacle, OrientedBox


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


def fcl_geometry(o: Obstacle) -> tuple[fcl.CollisionGeometry, fcl.Transform]:
    """One obstacle -> its FCL geometry and placement in ENU metres."""
    if isinstance(o, Box):
        size = np.asarray(o.size_m)
        centre = np.asarray(o.min_m) + size / 2
        return fcl.Box(*size), fcl.Transform(centre)
    if isinstance(o, OrientedBox):
        return fcl.Box(*o.size_m), fcl.Transform(rpy_deg_to_matrix(o.rpy_deg), np.asarray(o.center_m))
    if isinstance(o, MeshObstacle | BuildingMesh):
        verts, tris = load_mesh_triangles(o) if isinstance(o, MeshObstacle) else (
            np.asarray(o.vertices_m, float), np.asarray(o.triangles, np.int32))
        model = fcl.BVHModel()
        model.beginModel(len(verts), len(tris))
        model.addSubModel(verts, tris)
        model.endModel()
        return model, fcl.Transform()
    raise TypeError(f"unknown obstacle type {type(o).__name__}")


def _bvh(verts: np.ndarray, tris: np.ndarray) -> fcl.BVHModel:
    model = fcl.BVHModel()
    model.beginModel(len(verts), len(tris))
    model.addSubModel(verts, tris)
    model.endModel()
    return model


def to_fcl(o: Obstacle) -> fcl.CollisionObject:
    """One obstacle -> an FCL collision object in ENU metres."""
    return fcl.CollisionObject(*fcl_geometry(o))


class _FirstHit:
    """Broad-phase callback state: stop at the first contact.

    python-fcl's default callback keeps testing every overlapping pair when
    contacts are not requested, and a fresh ``fcl.CollisionData`` per query
    costs more than a short query; for a yes/no answer one reusable holder
    and the first hit are enough.
    """

    __slots__ = ("request", "mesh_request", "result", "hit")

    def __init__(self) -> None:
        # The independent GJK solver is a little faster than libccd for capsules vs boxes; against
        # a triangle mesh libccd takes half the time (a real city's 13 787 planner queries: 0.31 s
        # against 0.57 s, the same answer to every one).
        self.request = fcl.CollisionRequest(gjk_solver_type=fcl.GJKSolverType.GST_INDEP)
        self.mesh_request = fcl.CollisionRequest(gjk_solver_type=fcl.GJKSolverType.GST_LIBCCD)
        self.result = fcl.CollisionResult()
        self.hit = False


_OT_BVH = fcl.OBJECT_TYPE.OT_BVH


def _first_hit(o1: fcl.CollisionObject, o2: fcl.CollisionObject, h: _FirstHit) -> bool:
    mesh = o1.getObjectType() == _OT_BVH or o2.getObjectType() == _OT_BVH
    if fcl.collide(o1, o2, h.mesh_request if mesh else h.request, h.result):  # the number of contacts
        h.hit = True
        h.result.contacts.clear()  # python-fcl appends to it; keep it from growing
        return True  # the manager stops here
    return False


class ObstacleSet:
    """Exact clearance, sphere-contact and swept-sphere queries against a set of obstacles."""

    def __init__(self, obstacles: Iterable[Obstacle], mesh_triangles=load_mesh_triangles,
                 merged_bvhs: dict | None = None):
        """``mesh_triangles`` reads an OBJ/STL obstacle and ``merged_bvhs`` holds merged BVHs of
        the same meshes (:class:`ObstacleCache` passes both, so the sets with and without the
        truck pad build the city's BVH once)."""
        self.obstacles = tuple(obstacles)
        # Mesh triangles read once (an OBJ file is parsed here, not again for the merged BVH).
        tri_data = {i: (mesh_triangles(o) if isinstance(o, MeshObstacle) else
                        (np.asarray(o.vertices_m, float), np.asarray(o.triangles, np.int32)))
                    for i, o in enumerate(self.obstacles) if isinstance(o, MeshObstacle | BuildingMesh)}
        # Every mesh in one BVH for the queries: a long capsule overlaps the boxes of dozens of
        # buildings, and each overlap is a Python callback through the broad phase; inside one
        # BVH the whole descent is FCL's C++. Triangle -> obstacle for naming. The meshes' own
        # FCL objects are then built only when asked for (:meth:`object_at`).
        meshes = sorted(tri_data)
        merge = len(meshes) >= 2
        self._tri_data = tri_data
        placed = [None if (merge and i in tri_data) else
                  ((_bvh(*tri_data[i]), fcl.Transform()) if i in tri_data else fcl_geometry(o))
                  for i, o in enumerate(self.obstacles)]
        self.objects: list[fcl.CollisionObject | None] = [
            None if pg is None else fcl.CollisionObject(*pg) for pg in placed]
        """One FCL object per obstacle (None until :meth:`object_at` for merged meshes)."""
        # python-fcl's distance result names the nearest geometry: map it back to the obstacle.
        self._geometries = [pg[0] for pg in placed if pg is not None]  # alive while their ids are keys
        self._index_of_geometry = {id(pg[0]): i for i, pg in enumerate(placed) if pg is not None}
        # Solids for the inside test: an imported city's closed buildings, and every OBJ/STL mesh
        # (``[[city.meshes]]``), whose closedness is decided when a point first falls in its box.
        self._buildings = [(i, o) for i, o in enumerate(self.obstacles)
                           if isinstance(o, BuildingMesh) and o.closed]
        self._buildings += [(i, BuildingMesh(o.path.name, *tri_data[i], closed=False))
                            for i, o in enumerate(self.obstacles) if isinstance(o, MeshObstacle)]
        self._mesh_closed: dict[int, bool] = {}
        self._building_boxes = (np.array([o.vertices_m.min(axis=0) for _, o in self._buildings]),
                                np.array([o.vertices_m.max(axis=0) for _, o in self._buildings])
                                ) if self._buildings else None
        self._merged = None
        managed = [ob for ob in self.objects if ob is not None]
        if merge:
            # Keyed by the meshes' identities and places, checked on the way out (an id can be reused
            # once its object is gone; the stored tuple keeps these alive, so a match is them).
            key = tuple((i, id(self.obstacles[i])) for i in meshes)
            shared = merged_bvhs.get(key) if merged_bvhs is not None else None
            mine = tuple(self.obstacles[i] for i in meshes)
            if shared is not None and all(a is b for a, b in zip(shared[0], mine, strict=True)):
                _, model, self._triangle_owner = shared
            else:
                verts = np.concatenate([tri_data[i][0] for i in meshes]).astype(float)
                offs = np.cumsum([0] + [len(tri_data[i][0]) for i in meshes])
                tris = np.concatenate([tri_data[i][1] + o for i, o in zip(meshes, offs, strict=False)])
                self._triangle_owner = np.repeat(np.array(meshes), [len(tri_data[i][1]) for i in meshes])
                model = _bvh(verts, tris.astype(np.int32))
                if merged_bvhs is not None:
                    merged_bvhs[key] = (mine, model, self._triangle_owner)
            self._merged = model
            managed.append(fcl.CollisionObject(model, fcl.Transform()))
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        if managed:
            self.manager.registerObjects(managed)
        self.manager.setup()
        self._probe = fcl.CollisionObject(fcl.Sphere(1e-6), fcl.Transform())
        self._capsules: dict[float, tuple[fcl.Capsule, fcl.CollisionObject]] = {}
        self._hit = _FirstHit()

    def object_at(self, index: int) -> fcl.CollisionObject:
        """The FCL object of obstacle ``index`` alone (built on first use for a merged mesh)."""
        ob = self.objects[index]
        if ob is None:
            ob = self.objects[index] = fcl.CollisionObject(_bvh(*self._tri_data[index]), fcl.Transform())
        return ob

    def clearance_m(self, point) -> float:
        """Distance from a point to the nearest obstacle; 0 when inside or touching."""
        if not self.objects:
            return math.inf
        self._probe.setTranslation(np.asarray(point, dtype=float))
        data = fcl.DistanceData()
        self.manager.distance(self._probe, data, fcl.defaultDistanceCallback)
        d = data.result.min_distance
        return max(0.0, float(d))

    def nearest(self, point) -> tuple[int, float]:
        """Index of the obstacle whose surface is nearest ``point`` and that distance ((-1, inf) if none).

        One broad-phase distance query (not one per obstacle): for naming an obstacle in an error.
        """
        if not self.objects:
            return -1, math.inf
        self._probe.setTranslation(np.asarray(point, dtype=float))
        data = fcl.DistanceData()
        self.manager.distance(self._probe, data, fcl.defaultDistanceCallback)
        res = data.result
        if self._merged is not None and (res.o1 is self._merged or res.o2 is self._merged):
            k = int(self._triangle_owner[res.b1 if res.o1 is self._merged else res.b2])
        else:
            k = self._index_of_geometry.get(id(res.o1), self._index_of_geometry.get(id(res.o2), -1))
        return k, max(0.0, float(res.min_distance))

    def building_containing(self, point) -> int:
        """Index of the closed building mesh whose solid holds ``point``, or -1.

        FCL's distance is to a mesh's surface, so inside a building it is not 0;
        this is the solid test (:func:`protocol.mesh_solid.points_inside`),
        asked only of buildings whose bounding box holds the point.
        """
        if self._building_boxes is None:
            return -1
        p = np.asarray(point, dtype=float)
        lo, hi = self._building_boxes
        for j in np.nonzero(((lo <= p) & (p <= hi)).all(axis=1))[0]:
            i, b = self._buildings[j]
            if not b.closed and not self._closed_mesh_file(i, b):
                continue  # an open surface (a facade, a roof alone) has no inside
            if points_inside(b.vertices_m, b.triangles, p[None, :])[0]:
                return i
        return -1

    def _closed_mesh_file(self, i: int, b: BuildingMesh) -> bool:
        """Is mesh file obstacle ``i`` a closed solid? (trimesh's watertight test, else the
        ray-parity one of :func:`protocol.mesh_solid.is_closed_surface`; decided once.)"""
        if i not in self._mesh_closed:
            import trimesh

            mesh = trimesh.Trimesh(b.vertices_m, b.triangles, process=True)
            self._mesh_closed[i] = bool(mesh.is_watertight) or is_closed_surface(b.vertices_m, b.triangles)
        return self._mesh_closed[i]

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


class ObstacleCache:
    """Obstacle sets built once per process for the same obstacles (a scenario carries one).

    Building python-fcl objects (a BVH per mesh, the broad-phase tree) is the
    costly part of a planner run in a mesh city, and ``gcs plan`` runs the
    planner about 20 times on the same buildings (sortie groupings x route
    candidates). The key is the obstacle tuple itself (by identity, held
    here so it stays alive) plus any extra obstacles (the truck pad, by value),
    so a scenario copied with other obstacles never gets a stale set. An
    :class:`ObstacleSet` reuses its probe objects, so a shared set serves one
    thread at a time (``gcs plan`` plans on one thread; a caller planning on
    several gives each its own scenario from :func:`load_scenario`).
    """

    def __init__(self, max_entries: int = 4):
        self._entries: list[tuple[tuple, tuple, ObstacleSet]] = []
        self._max = max_entries
        self._mesh_files: dict[MeshObstacle, tuple[np.ndarray, np.ndarray]] = {}
        self._merged_bvhs: dict = {}

    def _triangles(self, m: MeshObstacle) -> tuple[np.ndarray, np.ndarray]:
        """An OBJ/STL obstacle read once (the sets with and without the truck pad share it)."""
        if m not in self._mesh_files:
            self._mesh_files[m] = load_mesh_triangles(m)
        return self._mesh_files[m]

    def get(self, obstacles: tuple, extra: tuple = ()) -> ObstacleSet:
        for base, ext, oset in self._entries:
            if base is obstacles and ext == extra:
                return oset
        oset = ObstacleSet((*obstacles, *extra), mesh_triangles=self._triangles,
                           merged_bvhs=self._merged_bvhs)
        self._entries = [(obstacles, extra, oset), *self._entries][: self._max]
        alive = {id(o) for base, ext, _ in self._entries for o in (*base, *ext)}
        self._merged_bvhs = {k: v for k, v in self._merged_bvhs.items() if all(i in alive for _, i in k)}
        return oset
