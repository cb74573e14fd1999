"""Proof that a point is shut in: no path leaves its pocket of free space at a clearance.

A planner that fails has not shown the goal is unreachable; this module can.
The free space for a sphere of radius ``r`` is cut into voxels of at most ``r / 4``.
A voxel is *blocked* only when every point of it is within ``r`` of one box
(it lies wholly inside the box's sphere-swept shape: exact, see
:func:`_blocked`), or outside the flyable volume. Every other voxel is *possibly free*. A free path
passes only through possibly-free voxels, from face to face (free space is
open, so a path through a voxel edge or corner can be moved off it), so when
the 6-connected component of possibly-free voxels around a point is closed
(touches no open side of the examined window) and does not hold the other
end, no free path joins the two. The test is sound but not complete: a
pocket whose doors are only slightly narrower than ``2 r`` may be left
unproven; the planner then says it found no path, not that none exists.

Axis-aligned boxes block voxels exactly as above. Closed building meshes of
an imported city block them through their solid: the voxel centres inside a
building are found by vertical-ray parity (:mod:`protocol.mesh_solid`), and a
voxel is blocked when its centre is within ``r - h`` of such a centre (a
Euclidean distance transform; ``h`` is half the voxel's diagonal), so every
point of it is within ``r`` of a point of the solid: sound, a little less
complete than for boxes. Anything else (oriented boxes, OBJ/STL meshes, open
meshes) is treated as free, which keeps the proof sound; the window around
the point grows until the pocket is closed or ``max_voxels`` is reached.

``scipy.ndimage`` (labelling, distance transform) is imported where used: most
plans never need a proof, and it costs about 0.3 s to import.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from protocol.mesh_solid import voxel_centres_inside
from protocol.obstacle_types import describe_obstacle
from protocol.scenario import Box, BuildingMesh

Point = tuple[float, float, float]


@dataclass(frozen=True)
class Pocket:
    """A closed region of free space that holds ``point`` and not the other end."""

    point: Point
    volume_m3: float
    """Volume of the pocket's possibly-free voxels (an upper bound of its free volume)."""
    min_m: Point
    max_m: Point
    """Axis-aligned extent of the pocket."""
    walls: tuple[int, ...]
    """Indices (into the world's obstacles) of the boxes that bound the pocket."""

    def describe(self, obstacles: Sequence) -> str:
        """One line for an error message: how big the pocket is and what closes it."""
        names = [describe_obstacle(obstacles[i], i) for i in self.walls[:6]]
        more = f" and {len(self.walls) - 6} more" if len(self.walls) > 6 else ""
        return (
            f"its free space is a closed pocket of at most {self.volume_m3:.0f} m^3 "
            f"from {_fmt(self.min_m)} to {_fmt(self.max_m)}, shut in by obstacle"
            f"{'s' if len(self.walls) != 1 else ''} {', '.join(names)}{more}"
        )


def _fmt(p: Sequence[float]) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in p) + ")"


def find_pocket(
    world, a: Sequence[float], b: Sequence[float], radius_m: float, max_voxels: int = 6_000_000
) -> Pocket | None:
    """A closed pocket holding ``b`` (tried first) or ``a`` but not the other; None when unproven."""
    for p, other in ((b, a), (a, b)):
        pocket = _pocket_around(world, tuple(map(float, p)), tuple(map(float, other)), radius_m, max_voxels)
        if pocket is not None:
            return pocket
    return None


def _pocket_around(world, p: Point, other: Point, r: float, max_voxels: int) -> Pocket | None:
    v_max = 0.25 * r  # a door narrower than 2 r by at least v is sealed (see _blocked)
    lo_b = np.array(world.bounds.min_m, float)
    lo_b[2] = max(lo_b[2], 0.0)
    free_lo, free_hi = lo_b + r, np.array(world.bounds.max_m, float) - r
    if (free_hi <= free_lo).any():
        return None
    obstacles = world.obstacle_set.obstacles
    boxes = [(i, o) for i, o in enumerate(obstacles) if isinstance(o, Box)]
    meshes = [(i, o) for i, o in enumerate(obstacles) if isinstance(o, BuildingMesh) and o.closed]
    if not boxes and not meshes:
        return None
    mesh_lo = np.array([o.vertices_m.min(axis=0) for _, o in meshes]).reshape(-1, 3)
    mesh_hi = np.array([o.vertices_m.max(axis=0) for _, o in meshes]).reshape(-1, 3)
    half = 8.0 * r
    pa = np.array(p)
    while True:
        wlo = np.maximum(pa - half, free_lo)
        whi = np.minimum(pa + half, free_hi)
        # The voxels tile the window exactly (each edge <= v_max), so none sticks out past the
        # flyable volume, where a voxel half outside and half in a grown box would stay open.
        shape = np.maximum(1, np.ceil((whi - wlo) / v_max - 1e-9).astype(int))
        v = (whi - wlo) / shape
        if int(np.prod(shape)) > max_voxels:
            return None
        blocked = _blocked(boxes, wlo, v, shape, r)
        near = ((mesh_hi + r >= wlo) & (mesh_lo - r <= whi)).all(axis=1)
        if near.any():
            blocked |= _blocked_by_meshes([meshes[j] for j in np.nonzero(near)[0]], wlo, v, shape, r)
        from scipy import ndimage

        labels, _ = ndimage.label(~blocked)
        ip = tuple(np.clip(((pa - wlo) / v).astype(int), 0, shape - 1))
        lab = labels[ip]
        if lab == 0:
            return None  # cannot happen for a point clear by r; refuse to prove anything
        comp = labels == lab
        # Open sides: window faces inside the flyable volume (not the bounds themselves).
        open_lo = wlo > free_lo + 1e-9
        open_hi = whi < free_hi - 1e-9
        touches = False
        for axis in range(3):
            if open_lo[axis] and np.take(comp, 0, axis=axis).any():
                touches = True
            if open_hi[axis] and np.take(comp, -1, axis=axis).any():
                touches = True
        if not touches:
            oa = np.array(other)
            if ((oa >= wlo) & (oa <= whi)).all():
                io = tuple(np.clip(((oa - wlo) / v).astype(int), 0, shape - 1))
                if labels[io] == lab:
                    return None  # both ends in one component: nothing proven
            elif not (open_lo.any() or open_hi.any()):
                return None  # the other end is outside the flyable volume: nothing to compare
            return _describe(comp, wlo, v, r, boxes + meshes, p)
        if not (open_lo.any() or open_hi.any()):
            return None
        half *= 2.0


def _blocked(boxes, wlo: np.ndarray, v: np.ndarray, shape: np.ndarray, r: float) -> np.ndarray:
    """Voxels wholly within ``r`` of one box (every point of them is closer than r to it).

    A box grown by a ball is convex, so a voxel lies inside it exactly when its
    eight corners do; and the squared distance to an axis-aligned box is a sum
    of one term per axis, each largest at one end of the voxel's span, so the
    test is a sum of three per-axis maxima. Two boxes whose grown shapes overlap
    by at least a voxel leave no open voxel between them.
    """
    blocked = np.zeros(shape, dtype=bool)
    r2 = r * r
    for _, o in boxes:
        bmin, bmax = np.array(o.min_m, float), np.array(o.max_m, float)
        i0 = np.clip(np.floor((bmin - r - wlo) / v).astype(int), 0, shape)
        i1 = np.clip(np.ceil((bmax + r - wlo) / v).astype(int), 0, shape)
        if not (i1 > i0).all():
            continue
        worst = []
        for a in range(3):
            x = wlo[a] + np.arange(i0[a], i1[a] + 1) * v[a]  # voxel corner planes
            d2 = np.maximum(np.maximum(bmin[a] - x, x - bmax[a]), 0.0) ** 2
            worst.append(np.maximum(d2[:-1], d2[1:]))
        inside = worst[0][:, None, None] + worst[1][None, :, None] + worst[2][None, None, :] <= r2
        blocked[i0[0] : i1[0], i0[1] : i1[1], i0[2] : i1[2]] |= inside
    return blocked


def _blocked_by_meshes(meshes, wlo: np.ndarray, v: np.ndarray, shape: np.ndarray, r: float) -> np.ndarray:
    """Voxels every point of which is within ``r`` of a closed building's solid (module docstring)."""
    solid = np.zeros(tuple(int(s) for s in shape), dtype=bool)
    for _, o in meshes:
        solid |= voxel_centres_inside(o.vertices_m, o.triangles, wlo, v, shape)
    if not solid.any():
        return solid
    from scipy import ndimage

    d = ndimage.distance_transform_edt(~solid, sampling=v)
    return d <= r - 0.5 * float(np.linalg.norm(v))


def _describe(comp: np.ndarray, wlo: np.ndarray, v: np.ndarray, r: float, boxes, p: Point) -> Pocket:
    from scipy import ndimage

    idx = np.argwhere(comp)
    cmin = wlo + idx.min(axis=0) * v
    cmax = wlo + (idx.max(axis=0) + 1) * v
    walls = []
    grown = np.zeros_like(comp)
    grown[tuple(idx.T)] = True
    grown = ndimage.binary_dilation(grown, iterations=2)
    for i, o in boxes:  # a wall: its grown box overlaps the pocket's dilated voxels
        bmin = np.array(o.min_m, float) - r - v
        bmax = np.array(o.max_m, float) + r + v
        i0 = np.clip(np.floor((bmin - wlo) / v).astype(int), 0, comp.shape)
        i1 = np.clip(np.ceil((bmax - wlo) / v).astype(int), 0, comp.shape)
        if (i1 > i0).all() and grown[i0[0] : i1[0], i0[1] : i1[1], i0[2] : i1[2]].any():
            walls.append(i)
    return Pocket(
        point=p,
        volume_m3=float(len(idx) * np.prod(v)),
        min_m=tuple(float(x) for x in cmin),
        max_m=tuple(float(x) for x in cmax),
        walls=tuple(walls),
    )
