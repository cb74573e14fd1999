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
from matplotlib.collections import PathCollection
from matplotlib.figure import Figure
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
    return ([_closed_path(_hull_2d(c[:, :2]))], [_closed_path(_hull_2d(c[:, [0, 2]]))])


def _closed_path(ring: np.ndarray) -> MplPath:
    """A ring (first point not repeated) as a closed path: ``closed=True`` ignores the last vertex,
    so the first is appended for it (without it a box's hull was drawn as a triangle)."""
    return MplPath(np.concatenate([ring, ring[:1]]) if len(ring) else ring, closed=True)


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


def _mesh_hulls(meshes: Sequence[BuildingMesh], axes: tuple[int, int]) -> list[MplPath | None]:
    """Every building's convex hull projected on two axes, in one vectorised shapely call.

    The same outline :func:`_hull_2d` draws (a city of hundreds costs a Python hull each);
    a building whose projection is not a polygon (a line or a point) gets None here and is
    left to :func:`_hull_2d`."""
    if not meshes:
        return []
    xy = np.concatenate([np.asarray(m.vertices_m, dtype=float)[:, list(axes)] for m in meshes])
    owner = np.repeat(np.arange(len(meshes)), [len(m.vertices_m) for m in meshes])
    hulls = shapely.convex_hull(shapely.multipoints(xy, indices=owner))
    out: list[MplPath | None] = []
    for h in hulls:
        if h.geom_type == "Polygon" and not h.is_empty:
            out.append(MplPath(np.asarray(h.exterior.coords), closed=True))
        else:
            out.append(None)
    return out


def _all_outlines(obstacles: Sequence[Obstacle]) -> list[tuple[list[MplPath], list[MplPath]]]:
    """:func:`_outlines` of every obstacle (building meshes' hulls computed together)."""
    meshes = [o for o in obstacles if isinstance(o, BuildingMesh)]
    top, side = iter(_mesh_hulls(meshes, (0, 1))), iter(_mesh_hulls(meshes, (0, 2)))
    out = []
    for o in obstacles:
        if isinstance(o, BuildingMesh):
            t, s = next(top), next(side)
            if t is not None and s is not None:
                out.append(([t], [s]))
                continue
        ol = _outlines(o)
        if ol is not None:
            out.append(ol)
    return out


def _draw_obstacles(ax_top, ax_side, obstacles: Sequence[Obstacle]) -> None:
    # One collection of bare paths per view: a patch per building makes a city of hundreds
    # render for seconds, and even a Patch object per building costs a tenth of a second.
    outlines = _all_outlines(obstacles)
    if not outlines:
        return
    style = dict(facecolors="0.82", edgecolors="0.45", linewidths=0.5, zorder=1)
    ax_top.add_collection(PathCollection([p for t, _ in outlines for p in t], sizes=None, **style))
    ax_side.add_collection(PathCollection([p for _, s in outlines for p in s], sizes=None, alpha=0.5,
                                          **style))


def plot_map(path: str | Path, obstacles: Sequence[Obstacle], *, truck_m=None, targets=(),
             planned_m: np.ndarray | None = None, flown_m: np.ndarray | None = None,
             title: str = "", bounds=None, tracks: Sequence[tuple[str, np.ndarray]] = ()) -> Path:
    """Write the two-view PNG; ``targets`` is a sequence of (name, position_m); ``tracks`` more flown
    tracks as (label, positions), each in its own colour (a fleet: one per vehicle)."""
    return CityMap(obstacles).save(path, truck_m=truck_m, targets=targets, planned_m=planned_m,
                                   flown_m=flown_m, title=title, bounds=bounds, tracks=tracks)


class CityMap:
    """The map picture in two steps: the city (the costly part) first, then the route and the file.

    So a caller can draw the city while it plans the route (:mod:`gcs.logs.map_process`);
    :func:`plot_map` does both at once.
    """

    def __init__(self, obstacles: Sequence[Obstacle]):
        # A bare Figure (no pyplot): no global state, so a map can be drawn on a worker thread.
        self.fig = Figure(figsize=(15, 7.5))
        self.axes = self.fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.15]})
        _draw_obstacles(*self.axes, obstacles)

    def save(self, path: str | Path, *, truck_m=None, targets=(), planned_m: np.ndarray | None = None,
             flown_m: np.ndarray | None = None, title: str = "", bounds=None,
             tracks: Sequence[tuple[str, np.ndarray]] = ()) -> Path:
        """Add the route, the truck and the balconies and write the PNG (once per map)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        _finish(self.fig, *self.axes, truck_m, targets, planned_m, flown_m, title, bounds, tracks)
        # zlib level 1: a map of hundreds of buildings is about as small as at the default 6 and
        # encodes in a third of the time.
        self.fig.savefig(path, dpi=110, pil_kwargs={"compress_level": 1})
        return path


def _finish(fig, ax_top, ax_side, truck_m, targets, planned_m, flown_m, title: str, bounds, tracks) -> None:
    """Everything but the city: the route, the tracks, truck, balconies, limits, labels, margins."""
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
    # Fixed margins, not tight_layout (which lays every tick label out once more: about a third of
    # the drawing); these are what it chooses for the reference cities, with room for longer labels.
    fig.subplots_adjust(left=0.062, right=0.975, bottom=0.078, top=0.909, wspace=0.15)
