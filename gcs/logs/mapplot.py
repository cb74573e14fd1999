"""Map picture (PNG): top view and side view of the city, the planned path and the flown track.

Matplotlib with the Agg backend (no display needed). Buildings are drawn as
their footprints (top view) and their east-up outlines (side view, looking
north): boxes exactly, oriented boxes by their corners' hull (a box's projection
is convex), meshes by the union of their triangles' projections (shapely), so a
courtyard or a U-shaped block stays open.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import shapely
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath
from shapely.geometry.polygon import orient

from protocol.geometry import rpy_deg_to_matrix
from protocol.obstacles import load_mesh_triangles
from protocol.scenario import Box, BuildingMesh, MeshObstacle, Obstacle, OrientedBox


def _corners(o: Obstacle) -> np.ndarray:
    """Corner points (n x 3) of an obstacle, for its projections."""
    if isinstance(o, Box):
        lo, hi = np.asarray(o.min_m), np.asarray(o.max_m)
        return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    if isinstance(o, OrientedBox):
        h = np.asarray(o.size_m) / 2
        local = np.array([[sx * h[0], sy * h[1], sz * h[2]] for sx in (-1, 1) for sy in (-1, 1)
                          for sz in (-1, 1)])
        return local @ rpy_deg_to_matrix(o.rpy_deg).T + np.asarray(o.center_m)
    if isinstance(o, MeshObstacle):
        verts, _ = load_mesh_triangles(o)
        return verts
    if isinstance(o, BuildingMesh):
        return np.asarray(o.vertices_m)
    return np.zeros((0, 3))


def _hull_2d(pts: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points (monotone chain), counter-clockwise."""
    p = sorted(set(map(tuple, np.round(pts, 6))))
    if len(p) < 3:
        return np.array(p)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for q in p:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    for q in reversed(p):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    return np.array(lower[:-1] + upper[:-1])


def _projected_union(verts: np.ndarray, tris: np.ndarray, axes: tuple[int, int]) -> list:
    """The union of a mesh's triangles projected on two axes: polygons with their holes.

    Triangles seen edge-on (zero area in the projection) are left out: the faces
    around them cover the same ground."""
    p = verts[:, list(axes)][tris]  # k x 3 x 2
    area2 = np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                   - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    p = p[area2 > 1e-9]
    if not len(p):
        return []
    u = shapely.union_all(shapely.polygons(p))
    parts = getattr(u, "geoms", [u])
    return [orient(g) for g in parts if g.geom_type == "Polygon" and not g.is_empty]


def _ring_path(poly) -> MplPath:
    """A polygon (shell counter-clockwise, holes clockwise) as one path: matplotlib leaves holes open."""
    verts, codes = [], []
    for ring in (poly.exterior, *poly.interiors):
        xy = np.asarray(ring.coords)
        verts.extend(xy)
        codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 2) + [MplPath.CLOSEPOLY]
    return MplPath(np.asarray(verts), codes)


def _outlines(o: Obstacle) -> tuple[list[MplPath], list[MplPath]] | None:
    """The obstacle's top-view footprint and side-view (east-up) outline, as paths."""
    if isinstance(o, Box):
        (x0, y0, z0), (x1, y1, z1) = o.min_m, o.max_m
        return ([MplPath(np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]), closed=True)],
                [MplPath(np.array([(x0, z0), (x1, z0), (x1, z1), (x0, z1), (x0, z0)]), closed=True)])
    if isinstance(o, MeshObstacle):
        verts, tris = load_mesh_triangles(o)
        return ([_ring_path(g) for g in _projected_union(verts, tris, (0, 1))],
                [_ring_path(g) for g in _projected_union(verts, tris, (0, 2))])
    c = _corners(o)
    if len(c) < 3:
        return None
    return ([MplPath(_hull_2d(c[:, :2]), closed=True)], [MplPath(_hull_2d(c[:, [0, 2]]), closed=True)])


def footprints(obstacles: Sequence[Obstacle]) -> list:
    """Every obstacle's top-view footprint as shapely polygons (what the map draws; tests read it)."""
    out = []
    for o in obstacles:
        if isinstance(o, MeshObstacle):
            verts, tris = load_mesh_triangles(o)
            out += _projected_union(verts, tris, (0, 1))
        else:
            ol = _outlines(o)
            if ol is not None:
                out += [shapely.Polygon(p.vertices) for p in ol[0]]
    return out


def _draw_obstacles(ax_top, ax_side, obstacles: Sequence[Obstacle]) -> None:
    # One collection per view: a patch per building makes a city of hundreds render for seconds.
    outlines = [ol for ol in map(_outlines, obstacles) if ol is not None]
    if not outlines:
        return
    style = dict(facecolors="0.82", edgecolors="0.45", linewidths=0.5, zorder=1)
    ax_top.add_collection(PatchCollection([PathPatch(p) for t, _ in outlines for p in t], **style))
    ax_side.add_collection(PatchCollection([PathPatch(p) for _, s in outlines for p in s], alpha=0.5,
                                           **style))


def plot_map(path: str | Path, obstacles: Sequence[Obstacle], *, truck_m=None, targets=(),
             planned_m: np.ndarray | None = None, flown_m: np.ndarray | None = None,
             title: str = "", bounds=None, tracks: Sequence[tuple[str, np.ndarray]] = ()) -> Path:
    """Write the two-view PNG; ``targets`` is a sequence of (name, position_m); ``tracks`` more flown
    tracks as (label, positions), each in its own colour (a fleet: one per vehicle)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # A bare Figure (no pyplot): no global state, so a map can be drawn on a worker thread.
    fig = Figure(figsize=(15, 7.5))
    ax_top, ax_side = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.15]})
    _draw_obstacles(ax_top, ax_side, obstacles)
    if planned_m is not None and len(planned_m):
        p = np.asarray(planned_m)
        for ax, (i, j) in ((ax_top, (0, 1)), (ax_side, (0, 2))):
            # wide and pale underneath, so the flown track on top stays visible where they agree
            ax.plot(p[:, i], p[:, j], "-", color="tab:blue", lw=4.0, alpha=0.35, label="planned", zorder=3)
            ax.plot(p[:, i], p[:, j], ".", color="tab:blue", ms=4, zorder=3)
    if flown_m is not None and len(flown_m):
        f = np.asarray(flown_m)
        for ax, (i, j) in ((ax_top, (0, 1)), (ax_side, (0, 2))):
            ax.plot(f[:, i], f[:, j], "-", color="tab:red", lw=0.9, label="flown", zorder=4)
    colours = ("tab:red", "tab:purple", "tab:cyan", "tab:brown", "tab:pink", "tab:olive", "tab:gray")
    for k, (label, pts) in enumerate(tracks):
        f = np.asarray(pts)
        if not len(f):
            continue
        for ax, (i, j) in ((ax_top, (0, 1)), (ax_side, (0, 2))):
            ax.plot(f[:, i], f[:, j], "-", color=colours[k % len(colours)], lw=0.9, label=label, zorder=4)
    if truck_m is not None:
        t = np.asarray(truck_m)
        for ax, (i, j) in ((ax_top, (0, 1)), (ax_side, (0, 2))):
            ax.plot(t[i], t[j], "s", color="tab:green", ms=9, label="truck", zorder=5)
    for k, (name, pos) in enumerate(targets):
        q = np.asarray(pos)
        for ax, (i, j) in ((ax_top, (0, 1)), (ax_side, (0, 2))):
            ax.plot(q[i], q[j], "*", color="tab:orange", ms=13, zorder=6,
                    label="balcony" if k == 0 else None)
            ax.annotate(name, (q[i], q[j]), textcoords="offset points", xytext=(6, 6), fontsize=9,
                        zorder=7)
    if bounds is not None:
        lo, hi = np.asarray(bounds.min_m), np.asarray(bounds.max_m)
        ax_top.set_xlim(lo[0], hi[0])
        ax_top.set_ylim(lo[1], hi[1])
        ax_side.set_xlim(lo[0], hi[0])
    ax_side.set_ylim(bottom=0.0)
    ax_top.set_aspect("equal")
    ax_top.set_xlabel("east (m)")
    ax_top.set_ylabel("north (m)")
    ax_top.set_title("top view")
    ax_side.set_xlabel("east (m)")
    ax_side.set_ylabel("up (m)")
    ax_side.set_title("side view (looking north)")
    ax_top.legend(loc="lower right", fontsize=8)
    for ax in (ax_top, ax_side):
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.autoscale_view()
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
