"""Proposals in an imported city: a truck on open ground, balconies on facades at given storeys.

Pure functions over the buildings and their python-fcl set; each proposal
carries the reason it was chosen, which the command prints.

Rules (the numbers are :class:`protocol.scenario.FlightLimits` defaults and
:data:`STOREY_HEIGHT_M`):

- truck: the open-ground point nearest the city's centre whose distance to
  every building footprint is at least ``pad half-diagonal + vehicle radius +
  safety margin`` (the take-off climb then has the full margin), on a grid of
  ``grid_m``;
- balcony at storey ``k`` (0 = ground floor): ``k * STOREY_HEIGHT_M + 1 m``
  above the ground (the vehicle hovers about 1 m above the balcony floor),
  ``offset_m`` out from a vertical facade of a building at least that tall,
  clear of every building by ``vehicle radius + balcony margin``, with the
  straight approach ``approach_distance_m`` further out clear by ``vehicle
  radius + safety margin`` (otherwise the street is too narrow at that
  height under the clearance rule, see missions/README.md "Narrow streets").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gcs.city.sources import STOREY_HEIGHT_M
from protocol.mesh_solid import points_inside
from protocol.obstacle_types import BuildingMesh
from protocol.obstacles import ObstacleSet
from protocol.scenario import FlightLimits


@dataclass(frozen=True)
class TruckProposal:
    position_m: tuple[float, float, float]
    clearance_m: float
    why: str


@dataclass(frozen=True)
class BalconyProposal:
    name: str
    position_m: tuple[float, float, float]
    source_id: str
    storey: int
    facade_azimuth_deg: float
    front_clearance_m: float
    why: str


def _footprints(buildings: list[BuildingMesh]):
    import shapely

    return [shapely.convex_hull(shapely.MultiPoint(b.vertices_m[:, :2])) for b in buildings]


def propose_truck(
    buildings: list[BuildingMesh],
    limits: FlightLimits | None = None,
    pad_size_m: tuple[float, float] = (3.0, 3.0),
    pad_height_m: float = 2.0,
    grid_m: float = 4.0,
    centre_m: tuple[float, float] = (0.0, 0.0),
) -> TruckProposal:
    """The open-ground point nearest ``centre_m`` with the full margin to every footprint."""
    import shapely

    limits = limits or FlightLimits()
    need = math.hypot(*pad_size_m) / 2 + limits.vehicle_radius_m + limits.safety_margin_m
    hulls = _footprints(buildings)
    tree = shapely.STRtree(hulls)
    lo = np.min([b.vertices_m.min(axis=0) for b in buildings], axis=0) - (need + 2 * grid_m)
    hi = np.max([b.vertices_m.max(axis=0) for b in buildings], axis=0) + (need + 2 * grid_m)
    xs = np.arange(lo[0], hi[0] + grid_m, grid_m)
    ys = np.arange(lo[1], hi[1] + grid_m, grid_m)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = shapely.points(gx.ravel(), gy.ravel())
    idx = tree.nearest(pts)  # nearest footprint of each grid point (0 inside one)
    dist = shapely.distance(pts, np.asarray(hulls, dtype=object)[idx])
    ok = dist >= need
    if not ok.any():
        raise ValueError(f"no open ground {need:.1f} m from every building footprint in the city's "
                         f"extent (grid {grid_m:g} m): give the truck with --truck X,Y")
    d_centre = np.hypot(gx.ravel() - centre_m[0], gy.ravel() - centre_m[1])
    k = int(np.argmin(np.where(ok, d_centre, np.inf)))
    p = (float(gx.ravel()[k]), float(gy.ravel()[k]), pad_height_m)
    return TruckProposal(p, float(dist[k]), (
        f"the open-ground point nearest the centre ({d_centre[k]:.0f} m from it) that is "
        f"{dist[k]:.1f} m from the nearest footprint (needs {need:.1f} m: pad half-diagonal "
        f"{math.hypot(*pad_size_m) / 2:.1f} + vehicle {limits.vehicle_radius_m:g} + margin "
        f"{limits.safety_margin_m:g} m)"))


def storey_height_m(storey: int) -> float:
    """Hover height at a balcony of storey ``storey`` (0 = ground floor)."""
    return storey * STOREY_HEIGHT_M + 1.0


def _facades_at(b: BuildingMesh, z: float):
    """(midpoint (3,), outward horizontal normal (3,), width m) of each vertical wall cut at height z."""
    t = b.vertices_m[b.triangles]
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    norm = np.linalg.norm(n, axis=1)
    wall = (norm > 1e-9) & (np.abs(n[:, 2]) < 0.05 * np.maximum(norm, 1e-12))
    out = []
    for tri, nv in zip(t[wall], n[wall], strict=False):
        zs = tri[:, 2]
        if not (zs.min() < z < zs.max()):
            continue
        pts = []  # where the triangle's edges cross the plane at z
        for i in range(3):
            a, c = tri[i], tri[(i + 1) % 3]
            if (a[2] - z) * (c[2] - z) < 0:
                s = (z - a[2]) / (c[2] - a[2])
                pts.append(a + s * (c - a))
        if len(pts) != 2:
            continue
        width = float(np.linalg.norm(pts[1] - pts[0]))
        if width < 2.0:
            continue
        h = np.array([nv[0], nv[1], 0.0])
        h /= np.linalg.norm(h)
        mid = (pts[0] + pts[1]) / 2
        if points_inside(b.vertices_m, b.triangles, (mid + 0.3 * h)[None, :])[0]:
            h = -h  # the stored winding pointed inwards
        out.append((mid, h, width))
    return out


CANDIDATE_BUILDINGS_PER_BALCONY = 6
"""Buildings with a usable facade examined per balcony wanted (in spread-out order), not all."""


def _spread_order(buildings: list[BuildingMesh], near_m, max_distance_m: float) -> list[BuildingMesh]:
    """Buildings within reach, farthest-point first (the first farthest from ``near_m``): spread out."""
    centres = np.array([b.vertices_m.mean(axis=0)[:2] for b in buildings])
    d0 = np.hypot(centres[:, 0] - near_m[0], centres[:, 1] - near_m[1])
    idx = [int(i) for i in np.nonzero(d0 <= max_distance_m)[0]]
    if not idx:
        return []
    order = [max(idx, key=lambda i: (d0[i], -i))]
    dist = np.linalg.norm(centres[idx] - centres[order[0]], axis=1)
    left = dict(zip(idx, dist, strict=True))
    del left[order[0]]
    while left:
        k = max(left, key=lambda i: (left[i], -i))
        order.append(k)
        del left[k]
        dk = np.linalg.norm(centres[list(left)] - centres[k], axis=1) if left else []
        for i, d in zip(list(left), dk, strict=False):
            left[i] = min(left[i], float(d))
    return [buildings[i] for i in order]


def propose_balconies(
    buildings: list[BuildingMesh],
    world: ObstacleSet,
    storeys: list[int],
    count: int,
    limits: FlightLimits | None = None,
    offset_m: float = 1.2,
    near_m: tuple[float, float] = (0.0, 0.0),
    max_distance_m: float = math.inf,
) -> tuple[list[BalconyProposal], dict[str, int]]:
    """Up to ``count`` balconies on distinct buildings, spread out; and the rejections by reason.

    Buildings are examined in farthest-point order (spread over the city) until
    :data:`CANDIDATE_BUILDINGS_PER_BALCONY` x ``count`` have a usable facade;
    the balconies are then picked from those, farthest from each other.
    """
    limits = limits or FlightLimits()
    need_b = limits.vehicle_radius_m + limits.balcony_margin_m
    need_a = limits.vehicle_radius_m + limits.safety_margin_m
    rejected: dict[str, int] = {}
    cands: list[BalconyProposal] = []
    for b in _spread_order(buildings, near_m, max_distance_m):
        if len({c.source_id for c in cands}) >= CANDIDATE_BUILDINGS_PER_BALCONY * count:
            break  # enough spread-out candidates to choose from
        top = float(b.vertices_m[:, 2].max())
        for s in storeys:
            z = storey_height_m(s)
            if z + 1.0 > top:
                why = f"building lower than storey {s}"
                rejected[why] = rejected.get(why, 0) + 1
                continue
            best = None
            for mid, h, width in _facades_at(b, z):
                p = mid + offset_m * h
                if world.building_containing(p) >= 0:
                    rejected["balcony point inside another building"] = rejected.get(
                        "balcony point inside another building", 0) + 1
                    continue
                _, c = world.nearest(p)
                if c < need_b:
                    rejected[f"closer than {need_b:.1f} m to a wall"] = rejected.get(
                        f"closer than {need_b:.1f} m to a wall", 0) + 1
                    continue
                q = p + limits.approach_distance_m * h
                _, front = world.nearest(q)
                if world.building_containing(q) >= 0 or front < need_a:
                    rejected[f"street in front narrower than the rule ({need_a:.1f} m clear at the "
                             f"approach point)"] = rejected.get(
                        f"street in front narrower than the rule ({need_a:.1f} m clear at the "
                        f"approach point)", 0) + 1
                    continue
                if best is None or front * width > best[0]:
                    best = (front * width, p, h, front, width)
            if best is None:
                continue
            _, p, h, front, width = best
            az = math.degrees(math.atan2(h[0], h[1])) % 360
            cands.append(BalconyProposal(
                "", (float(p[0]), float(p[1]), float(p[2])), b.source_id, s, az, float(front),
                f"building {b.source_id} ({top:.1f} m tall), storey {s} at {z:.1f} m, on a "
                f"{width:.1f} m wide facade facing {az:03.0f} deg, {offset_m:g} m out; the approach point "
                f"{limits.approach_distance_m:g} m further out is {front:.1f} m from every building "
                f"(needs {need_a:.1f} m)"))
    # Spread out: greedily the candidate farthest from those already chosen, one per building.
    chosen: list[BalconyProposal] = []
    used: set[str] = set()
    while cands and len(chosen) < count:
        if not chosen:
            pick = max(cands, key=lambda c: (c.front_clearance_m, c.source_id))
        else:
            def spread(c):
                return min(math.dist(c.position_m, o.position_m) for o in chosen)
            pick = max(cands, key=spread)
        chosen.append(pick)
        used.add(pick.source_id)
        cands = [c for c in cands if c.source_id not in used]
    named = [BalconyProposal(f"B{i + 1}", c.position_m, c.source_id, c.storey, c.facade_azimuth_deg,
                             c.front_clearance_m, c.why) for i, c in enumerate(chosen)]
    return named, rejected


__all__ = ["BalconyProposal", "TruckProposal", "propose_balconies", "propose_truck", "storey_height_m"]
