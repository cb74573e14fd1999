"""Polygons (3-D rings with holes) and footprints -> one triangle mesh per building.

A planar polygon is triangulated in its own plane (the axis of the largest
normal component dropped) with earcut (mapbox-earcut, the library trimesh
itself uses), holes included; a footprint is extruded with
``trimesh.creation.extrude_polygon``. The building's vertices are merged; it
is closed (a solid with an inside) when trimesh finds it watertight or, for
LoD2 polygons that meet in T-junctions, when every vertical line crosses it
an even number of times (:func:`protocol.mesh_solid.is_closed_surface`).
"""

from __future__ import annotations

import numpy as np

from protocol.mesh_solid import is_closed_surface


def triangulate_polygon(rings: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and triangles (k, 3) of one planar polygon (exterior ring, then holes)."""
    import mapbox_earcut

    rings = [np.asarray(r, float) for r in rings if len(r) >= 3]
    if not rings:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32)
    ext = rings[0]
    # Newell's normal: robust for any simple planar ring.
    nxt = np.roll(ext, -1, axis=0)
    normal = np.array([
        np.sum((ext[:, 1] - nxt[:, 1]) * (ext[:, 2] + nxt[:, 2])),
        np.sum((ext[:, 2] - nxt[:, 2]) * (ext[:, 0] + nxt[:, 0])),
        np.sum((ext[:, 0] - nxt[:, 0]) * (ext[:, 1] + nxt[:, 1])),
    ])
    if not np.linalg.norm(normal) > 1e-12:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32)
    drop = int(np.argmax(np.abs(normal)))
    keep = [i for i in range(3) if i != drop]
    verts = np.concatenate(rings)
    ends = np.cumsum([len(r) for r in rings]).astype(np.uint32)
    flat = np.ascontiguousarray(verts[:, keep], dtype=np.float64)
    idx = np.asarray(mapbox_earcut.triangulate_float64(flat, ends), dtype=np.int32).reshape(-1, 3)
    return verts, idx


def mesh_from_polygons(polygons: list[list[np.ndarray]]) -> tuple[np.ndarray, np.ndarray, bool]:
    """Every polygon of a building triangulated into one mesh: vertices, triangles, watertight."""
    import trimesh

    vs, ts, n = [], [], 0
    for poly in polygons:
        v, t = triangulate_polygon(poly)
        if len(t):
            vs.append(v)
            ts.append(t + n)
            n += len(v)
    if not ts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32), False
    m = trimesh.Trimesh(np.concatenate(vs), np.concatenate(ts), process=False)
    m.merge_vertices(digits_vertex=4)  # 0.1 mm: rings of neighbouring surfaces share their corners
    m.update_faces(m.nondegenerate_faces())
    m.remove_unreferenced_vertices()
    v, f = np.asarray(m.vertices, float), np.asarray(m.faces, np.int32)
    return v, f, bool(m.is_watertight) or is_closed_surface(v, f)


def extrude_footprint(rings_en: list[np.ndarray], height_m: float) -> tuple[np.ndarray, np.ndarray, bool]:
    """A footprint (east, north rings: exterior then holes) extruded from z = 0 to ``height_m``."""
    import shapely
    import trimesh
    from shapely.geometry import Polygon

    poly = Polygon(rings_en[0][:, :2], [r[:, :2] for r in rings_en[1:]])
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
    parts = [g for g in getattr(poly, "geoms", [poly]) if g.geom_type == "Polygon" and g.area > 0.5]
    if not parts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32), False
    meshes = [trimesh.creation.extrude_polygon(p, height_m) for p in parts]
    m = trimesh.util.concatenate(meshes) if len(meshes) > 1 else meshes[0]
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int32), all(x.is_watertight for x in meshes)


__all__ = ["extrude_footprint", "mesh_from_polygons", "triangulate_polygon"]
