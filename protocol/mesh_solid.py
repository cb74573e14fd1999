"""Inside a closed triangle mesh: vertical-ray parity, for points and for voxel grids.

FCL measures distance to a mesh's *surface*, so a point deep inside a
building looks "3 m from an obstacle"; the scenario loader and the enclosure
proof need the solid. A point is inside a closed (watertight) mesh exactly
when a ray from it crosses the surface an odd number of times. The ray here
is vertical (+z), so a crossing is a 2-D point-in-triangle test on the
triangle's footprint plus a height comparison, and a whole column of voxels
is answered at once: every crossing counts for the voxels below it (a prefix
sum). That column form is what the enclosure proof needs and what trimesh's
ray ``contains`` (one ray per point, needs rtree) does not offer.

Walls (vertical triangles) have no footprint and never count. A ray that
hits an edge or vertex exactly would count it twice or not at all; the
query's x, y are nudged by less than a micrometre to make that a
measure-zero event (coordinates of real data are not on that lattice).
"""

from __future__ import annotations

import numpy as np

_NUDGE = np.array([1.234567e-7, 2.345678e-7])
"""Sub-micrometre shift of every query's (x, y): see the module docstring."""


def _footprints(vertices: np.ndarray, triangles: np.ndarray):
    """Triangle corners (k, 3, 3) with a non-degenerate footprint, and their signed 2-D areas."""
    t = np.asarray(vertices, float)[np.asarray(triangles)]
    a, b, c = t[:, 0, :2], t[:, 1, :2], t[:, 2, :2]
    area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    keep = np.abs(area2) > 1e-12
    return t[keep], area2[keep]


def _crossings(tri: np.ndarray, area2: np.ndarray, xy: np.ndarray):
    """For columns ``xy`` (n, 2) x triangles: hit mask (n, k) and the surface height there (n, k)."""
    q = xy[:, None, :] + _NUDGE
    a, b, c = tri[None, :, 0], tri[None, :, 1], tri[None, :, 2]

    def edge(p0, p1):
        return (p1[..., 0] - p0[..., 0]) * (q[..., 1] - p0[..., 1]) - (p1[..., 1] - p0[..., 1]) * (
            q[..., 0] - p0[..., 0]
        )

    w0, w1, w2 = edge(b, c), edge(c, a), edge(a, b)  # barycentric weights times area2
    s = np.sign(area2)[None, :]
    hit = (w0 * s >= 0) & (w1 * s >= 0) & (w2 * s >= 0)
    z = (w0 * a[..., 2] + w1 * b[..., 2] + w2 * c[..., 2]) / area2[None, :]
    return hit, z


def points_inside(vertices: np.ndarray, triangles: np.ndarray, points) -> np.ndarray:
    """For each point (n, 3): True when it lies inside the closed mesh (vertical-ray parity)."""
    p = np.atleast_2d(np.asarray(points, float))
    tri, area2 = _footprints(vertices, triangles)
    if len(tri) == 0:
        return np.zeros(len(p), dtype=bool)
    hit, z = _crossings(tri, area2, p[:, :2])
    above = hit & (z > p[:, 2:3])
    return (above.sum(axis=1) % 2) == 1


def is_closed_surface(vertices: np.ndarray, triangles: np.ndarray, rays: int = 256, seed: int = 0) -> bool:
    """True when every sampled vertical line crosses the surface an even number of times.

    A closed surface is entered as often as it is left; a mesh with a missing
    face is not. This is the geometric closedness the parity test needs, and
    it holds for LoD2 models whose polygons meet in T-junctions (an edge of one
    surface split at another's corner), which are closed but not watertight in
    trimesh's topological sense. It is closedness as the vertical-ray test
    sees it: a missing wall, which no vertical line crosses, does not change
    which points are inside; a missing roof or floor does, and fails this.
    Columns are drawn (seeded) over the mesh's footprint box.
    """
    tri, area2 = _footprints(vertices, triangles)
    if len(tri) == 0:
        return False
    lo = tri.reshape(-1, 3).min(axis=0)
    hi = tri.reshape(-1, 3).max(axis=0)
    xy = np.random.default_rng(seed).uniform(lo[:2], hi[:2], size=(rays, 2))
    hit, _ = _crossings(tri, area2, xy)
    return bool((hit.sum(axis=1) % 2 == 0).all())


def voxel_centres_inside(
    vertices: np.ndarray, triangles: np.ndarray, lo: np.ndarray, v: np.ndarray, shape
) -> np.ndarray:
    """Boolean grid (``shape``): the voxel centres ``lo + (i + 0.5) v`` inside the closed mesh.

    One ray per voxel column: each crossing at height z adds one to every
    voxel centre below z (a difference array and a cumulative sum), and odd
    counts are inside.
    """
    nx, ny, nz = (int(s) for s in shape)
    out = np.zeros((nx, ny, nz), dtype=bool)
    tri, area2 = _footprints(vertices, triangles)
    if len(tri) == 0 or nz == 0:
        return out
    bmin, bmax = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
    i0 = np.clip(np.floor((bmin[:2] - lo[:2]) / v[:2] - 0.5).astype(int), 0, [nx, ny])
    i1 = np.clip(np.ceil((bmax[:2] - lo[:2]) / v[:2] + 0.5).astype(int), 0, [nx, ny])
    if not (i1 > i0).all():
        return out
    gx = lo[0] + (np.arange(i0[0], i1[0]) + 0.5) * v[0]
    gy = lo[1] + (np.arange(i0[1], i1[1]) + 0.5) * v[1]
    xy = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1).reshape(-1, 2)
    hit, z = _crossings(tri, area2, xy)
    col, t = np.nonzero(hit)
    # Voxel centres strictly below z: k < (z - lo_z) / v_z - 0.5.
    k_end = np.clip(np.ceil((z[col, t] - lo[2]) / v[2] - 0.5).astype(int), 0, nz)
    diff = np.zeros((len(xy), nz + 1), dtype=np.int32)
    np.add.at(diff, (col, np.zeros_like(col)), 1)
    np.add.at(diff, (col, k_end), -1)
    inside = (np.cumsum(diff[:, :nz], axis=1) % 2) == 1
    out[i0[0] : i1[0], i0[1] : i1[1], :] = inside.reshape(len(gx), len(gy), nz)
    return out


__all__ = ["is_closed_surface", "points_inside", "voxel_centres_inside"]
