"""A source city model -> building meshes in local ENU metres, cut to an area.

Pure: takes a :class:`gcs.city.sources.SourceCity` and the cut, returns an
:class:`ImportedCity`. The origin (the scenario's home) is the cut's centre,
or the centre of the buildings when nothing is cut.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gcs.city.projection import lonlat_to_enu, to_lonlat
from gcs.city.sources import SourceCity
from gcs.city.triangulation import extrude_footprint, mesh_from_polygons
from protocol.geodesy import GeoOrigin
from protocol.obstacle_types import BuildingMesh
from protocol.scenario_error import ScenarioError


@dataclass(frozen=True)
class Cut:
    """The area to keep: a lon/lat box (W, S, E, N degrees) or a centre and a radius (metres)."""

    bbox_deg: tuple[float, float, float, float] | None = None
    centre_deg: tuple[float, float] | None = None
    """(lat, lon)."""
    radius_m: float | None = None

    def __post_init__(self):
        if self.bbox_deg is not None:
            w, s, e, n = self.bbox_deg
            if not (-180 <= w < e <= 180 and -90 <= s < n <= 90):
                raise ScenarioError(
                    f"--bbox {list(self.bbox_deg)}: must be W,S,E,N degrees with W < E, S < N")
        if (self.centre_deg is None) != (self.radius_m is None):
            raise ScenarioError("--centre and --radius go together")
        if self.centre_deg is not None:
            lat, lon = self.centre_deg
            if not (-90 <= lat <= 90 and -180 <= lon <= 180):
                raise ScenarioError(
                    f"--centre {lat},{lon}: latitude within [-90, 90], longitude within [-180, 180]")
            if not (self.radius_m and self.radius_m > 0 and math.isfinite(self.radius_m)):
                raise ScenarioError(f"--radius {self.radius_m!r}: must be a positive number of metres")
        if self.bbox_deg is not None and self.centre_deg is not None:
            raise ScenarioError("give --bbox or --centre/--radius, not both")


@dataclass
class ImportedCity:
    buildings: list[BuildingMesh]
    origin: GeoOrigin
    source_format: str
    crs: str
    skipped: dict[str, int] = field(default_factory=dict)
    open_meshes: int = 0
    """Buildings whose mesh is not watertight (kept as surfaces: no inside)."""
    heights_from: dict[str, int] = field(default_factory=dict)
    """OpenStreetMap: how many heights came from ``height``, ``levels`` or the default."""

    @property
    def triangles(self) -> int:
        return sum(len(b.triangles) for b in self.buildings)


def _anchor_xy(b) -> np.ndarray:
    rings = [r for poly in (b.polygons or b.footprint_lonlat) for r in poly[:1]]
    return np.concatenate(rings)[:, :2].mean(axis=0)


def import_city(src: SourceCity, cut: Cut | None = None) -> ImportedCity:
    """Project, cut and triangulate every building of a source city (see the module docstring)."""
    cut = cut or Cut()
    if not src.buildings:
        raise ScenarioError(f"no buildings in the file ({src.format}); skipped: {src.skipped or 'nothing'}")
    anchors = to_lonlat(np.array([_anchor_xy(b) for b in src.buildings]), src.crs)
    if cut.centre_deg is not None:
        lat0, lon0 = cut.centre_deg
    elif cut.bbox_deg is not None:
        w, s, e, n = cut.bbox_deg
        lat0, lon0 = (s + n) / 2, (w + e) / 2
    else:
        lon0, lat0 = (float(v) for v in anchors.mean(axis=0))
    origin = GeoOrigin(float(lat0), float(lon0))
    keep = np.ones(len(src.buildings), dtype=bool)
    if cut.bbox_deg is not None:
        w, s, e, n = cut.bbox_deg
        keep = (anchors[:, 0] >= w) & (anchors[:, 0] <= e) & (anchors[:, 1] >= s) & (anchors[:, 1] <= n)
    elif cut.radius_m is not None:
        keep = np.linalg.norm(lonlat_to_enu(anchors, origin), axis=1) <= cut.radius_m
    chosen = [b for b, k in zip(src.buildings, keep, strict=True) if k]
    if not chosen:
        raise ScenarioError(
            f"no building in the cut area ({len(src.buildings)} in the file, centred near "
            f"{float(anchors[:, 1].mean()):.5f} N, {float(anchors[:, 0].mean()):.5f} E)")
    out = ImportedCity([], origin, src.format, src.crs, dict(src.skipped))
    # One projection call for every vertex of every kept building (PROJ per call is the cost).
    rings = [r for b in chosen for poly in (b.polygons or b.footprint_lonlat) for r in poly]
    all_xy = np.concatenate([r[:, :2] for r in rings])
    lonlat = all_xy if src.crs == "EPSG:4326" and chosen[0].footprint_lonlat else to_lonlat(all_xy, src.crs)
    en = lonlat_to_enu(lonlat, origin)
    pos = 0
    for b in chosen:
        polys = []
        for poly in (b.polygons or b.footprint_lonlat):
            pr = []
            for r in poly:
                pr.append(np.column_stack([en[pos : pos + len(r)], r[:, 2]]))
                pos += len(r)
            polys.append(pr)
        if b.footprint_lonlat:
            parts = [extrude_footprint(p, float(b.height_m or 0.0)) for p in polys]
            out.heights_from[b.height_from] = out.heights_from.get(b.height_from, 0) + 1
            parts = [p for p in parts if len(p[1])]
            if not parts:
                out.skipped["degenerate footprint"] = out.skipped.get("degenerate footprint", 0) + 1
                continue
            offs = np.cumsum([0] + [len(p[0]) for p in parts])
            verts = np.concatenate([p[0] for p in parts])
            tris = np.concatenate([p[1] + o for p, o in zip(parts, offs, strict=False)])
            closed = all(p[2] for p in parts)
        else:
            verts, tris, closed = mesh_from_polygons(polys)
            if not len(tris):
                out.skipped["degenerate geometry"] = out.skipped.get("degenerate geometry", 0) + 1
                continue
            verts = verts.copy()
            verts[:, 2] -= verts[:, 2].min()  # flat ground: the building stands on z = 0
        if float(verts[:, 2].max()) < 0.5:
            out.skipped["lower than 0.5 m"] = out.skipped.get("lower than 0.5 m", 0) + 1
            continue
        out.open_meshes += not closed
        out.buildings.append(BuildingMesh(b.source_id, verts, tris.astype(np.int32), closed))
    if not out.buildings:
        raise ScenarioError("every building in the cut area was degenerate; nothing to import")
    return out


__all__ = ["Cut", "ImportedCity", "import_city"]
