"""Readers for real city models: CityJSON (1.0, 1.1, 2.0 and CityJSONSeq), CityGML, OpenStreetMap.

Each reader turns a file into source-CRS geometry and nothing more: a
:class:`SourceCity` of buildings, each with its source id and either its
surfaces (CityJSON / CityGML: polygons with holes, 3-D, in the file's CRS) or
its footprint and height (OpenStreetMap: lon/lat rings, a height from
``height``, ``building:height`` or ``building:levels``). Projection and
triangulation are :mod:`gcs.city.projection` and :mod:`gcs.city.triangulation`.

Formats: CityJSON by its specification (plain JSON, ``transform`` applied,
``referenceSystem`` in either the 1.0 URN or the 1.1+ URL form); CityGML 1.0,
2.0 and 3.0 with lxml (``bldg:Building`` / ``BuildingPart`` with their
``gml:id``, geometry from ``lod2Solid`` / ``lod2MultiSurface`` / the
``boundedBy`` surfaces, else LoD1); OpenStreetMap ``.osm`` XML and ``.pbf``
with pyosmium (libosmium: locations of nodes, multipolygon areas).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from protocol.scenario_error import ScenarioError

Ring = np.ndarray
"""(n, 3) float: one closed ring, the first vertex not repeated at the end."""
Polygon = list[Ring]
"""An exterior ring then its holes."""

STOREY_HEIGHT_M = 3.0
"""Height of one storey where OpenStreetMap gives ``building:levels`` only (a common convention)."""
DEFAULT_LEVELS = 3
"""Storeys assumed for an OpenStreetMap building with neither height nor levels (counted, reported)."""


@dataclass
class SourceBuilding:
    source_id: str
    polygons: list[Polygon] = field(default_factory=list)
    """Surfaces in the source CRS (CityJSON / CityGML)."""
    footprint_lonlat: list[Polygon] = field(default_factory=list)
    """Footprint rings in degrees (x = lon, y = lat, z unused): OpenStreetMap."""
    height_m: float | None = None
    height_from: str = ""
    """Where the height came from: ``height``, ``levels`` or ``default`` (OpenStreetMap)."""


@dataclass
class SourceCity:
    crs: str
    """``EPSG:n`` of the coordinates (``EPSG:4326`` for OpenStreetMap)."""
    buildings: list[SourceBuilding]
    format: str
    skipped: dict[str, int] = field(default_factory=dict)
    """Objects not imported, by reason (reported by the command)."""


def read_city_model(path: str | Path, crs: str | None = None) -> SourceCity:
    """Read a city model, the format from the file name (and a look at the content)."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: no such file")
    name = path.name.lower()
    if name.endswith((".osm", ".pbf", ".osm.pbf")):
        return read_osm(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(f"{path}: cannot read: {e}") from None
    head = text.lstrip()[:1]
    if name.endswith((".gml", ".xml")) or head == "<":
        return read_citygml(text, str(path), crs)
    if name.endswith((".json", ".jsonl")) or head == "{":
        return read_cityjson(text, str(path), crs)
    raise ScenarioError(f"{path}: unknown city format (expected .city.json, .jsonl, .gml, .osm or .pbf)")


# --------------------------------------------------------------------------
# CityJSON


def epsg_of(ref: str) -> str:
    """``EPSG:n`` from a CityJSON / GML reference system (URN, URL or ``EPSG:n``)."""
    m = re.search(r"EPSG(?:/\d+/|::?|:)(\d+)\s*$", ref.strip(), re.IGNORECASE)
    if not m:
        m = re.search(r"(?:crs|epsg)[^0-9]*(\d{4,6})\s*$", ref.strip(), re.IGNORECASE)
    if not m:
        raise ScenarioError(f"reference system {ref!r}: not an EPSG code (give --crs EPSG:n)")
    return f"EPSG:{m.group(1)}"


def _lod_value(g: dict) -> float:
    try:
        return float(g.get("lod", 0))
    except (TypeError, ValueError):
        return 0.0


def read_cityjson(text: str, src: str = "<memory>", crs: str | None = None) -> SourceCity:
    """CityJSON 1.0 / 1.1 / 2.0 document, or CityJSONSeq (a header line then one feature a line)."""
    docs = []
    try:
        stripped = text.strip()
        if "\n" in stripped and stripped.startswith("{") and '"CityJSONFeature"' in stripped:
            docs = [json.loads(line) for line in stripped.splitlines() if line.strip()]
        else:
            docs = [json.loads(stripped)]
    except json.JSONDecodeError as e:
        raise ScenarioError(f"{src}: not valid JSON: {e}") from None
    head = docs[0]
    if not isinstance(head, dict) or head.get("type") != "CityJSON":
        kind = head.get("type") if isinstance(head, dict) else head
        raise ScenarioError(f"{src}: not a CityJSON file (type {kind!r})")
    version = str(head.get("version", ""))
    if not version.startswith(("1.0", "1.1", "2.0")):
        raise ScenarioError(f"{src}: CityJSON version {version!r} (expected 1.0, 1.1 or 2.0)")
    ref = (head.get("metadata") or {}).get("referenceSystem") or head.get("metadata", {}).get("crs", {})
    if isinstance(ref, dict):  # CityJSON 1.0 files sometimes give {"epsg": n}
        ref = f"EPSG:{ref['epsg']}" if "epsg" in ref else ""
    if crs is None:
        if not ref:
            raise ScenarioError(f"{src}: no metadata.referenceSystem: give the CRS with --crs EPSG:n")
        try:
            crs = epsg_of(str(ref))
        except ScenarioError as e:
            raise ScenarioError(f"{src}: {e}") from None
    transform = head.get("transform")
    city = SourceCity(crs, [], f"CityJSON {version}" + (" (CityJSONSeq)" if len(docs) > 1 else ""))
    if len(docs) == 1:
        _cityjson_objects(head, transform, city, src)
    for feat in docs[1:]:
        if feat.get("type") != "CityJSONFeature":
            continue
        _cityjson_objects(feat, transform, city, src)
    return city


def _cityjson_objects(doc: dict, transform: dict | None, city: SourceCity, src: str) -> None:
    verts = np.asarray(doc.get("vertices", []), dtype=float).reshape(-1, 3)
    if transform:
        verts = verts * np.asarray(transform["scale"], float) + np.asarray(transform["translate"], float)
    for oid, obj in (doc.get("CityObjects") or {}).items():
        kind = obj.get("type", "")
        if kind not in ("Building", "BuildingPart"):
            if obj.get("geometry"):
                city.skipped[f"not a building ({kind})"] = city.skipped.get(f"not a building ({kind})", 0) + 1
            continue
        geoms = [g for g in obj.get("geometry", []) if 1.0 <= _lod_value(g) < 3.0 and g.get("type") in
                 ("Solid", "MultiSolid", "CompositeSolid", "MultiSurface", "CompositeSurface")]
        if not geoms:
            if obj.get("geometry") and not obj.get("children"):
                city.skipped["no LoD1/LoD2 geometry"] = city.skipped.get("no LoD1/LoD2 geometry", 0) + 1
            continue  # a Building whose geometry sits in its parts
        g = max(geoms, key=_lod_value)
        polys = []
        try:
            for ring_lists in _cj_surfaces(g):
                polys.append([verts[np.asarray(r, dtype=int)] for r in ring_lists if len(r) >= 3])
        except IndexError:
            raise ScenarioError(f"{src}: CityObject {oid}: vertex index out of range") from None
        if polys and len(polys[0]):
            city.buildings.append(SourceBuilding(oid, [p for p in polys if p]))


def _cj_surfaces(g: dict):
    """Each surface (a list of rings of vertex indices) of a CityJSON geometry."""
    b = g["boundaries"]
    t = g["type"]
    if t in ("MultiSurface", "CompositeSurface"):
        yield from b
    elif t == "Solid":
        for shell in b[:1]:  # the exterior shell (inner shells are voids)
            yield from shell
    else:  # MultiSolid / CompositeSolid
        for solid in b:
            yield from solid[0]


# --------------------------------------------------------------------------
# CityGML


def read_citygml(text: str, src: str = "<memory>", crs: str | None = None) -> SourceCity:
    """CityGML buildings (LoD2 surfaces or solids, else LoD1) with their ``gml:id``."""
    from lxml import etree

    try:
        root = etree.fromstring(text.encode("utf-8"), etree.XMLParser(huge_tree=True, resolve_entities=False))
    except etree.XMLSyntaxError as e:
        raise ScenarioError(f"{src}: not valid XML: {e}") from None
    if crs is None:
        srs = root.xpath("//@srsName")
        if not srs:
            raise ScenarioError(f"{src}: no srsName in the file: give the CRS with --crs EPSG:n")
        try:
            crs = epsg_of(str(srs[0]))
        except ScenarioError as e:
            raise ScenarioError(f"{src}: {e}") from None
    version = next((ns for ns in root.nsmap.values()
                    if ns and "citygml/" in ns and ns.rstrip("/").split("/")[-1][:1].isdigit()), "")
    city = SourceCity(crs, [], f"CityGML {version.rstrip('/').split('/')[-1]}".strip())
    buildings = [e for e in root.iter()
                 if isinstance(e.tag, str) and _local(e.tag) in ("Building", "BuildingPart")]
    for b in buildings:
        has_parts = any(_local(c.tag) == "BuildingPart"
                        for c in b.iter() if c is not b and isinstance(c.tag, str))
        polys = _gml_building_polygons(b)
        bid = b.get("{http://www.opengis.net/gml}id") or b.get("{http://www.opengis.net/gml/3.2}id") or ""
        if not polys:
            if not has_parts:
                city.skipped["no LoD1/LoD2 geometry"] = city.skipped.get("no LoD1/LoD2 geometry", 0) + 1
            continue
        city.buildings.append(SourceBuilding(bid or f"building-{len(city.buildings) + 1}", polys))
    return city


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _gml_building_polygons(b) -> list[Polygon]:
    """The building's own polygons (not its parts'), highest LoD <= 2 that has any."""
    for lod in ("lod2", "lod1"):
        polys = []
        for e in _own_descendants(b):
            name = _local(e.tag)
            if name.startswith(lod) and name[len(lod):] in ("Solid", "MultiSurface", "CompositeSurface"):
                polys += [_gml_polygon(p) for p in e.iter()
                          if isinstance(p.tag, str) and _local(p.tag) == "Polygon"]
            elif name == "boundedBy" and lod == "lod2":  # thematic surfaces hold lod2MultiSurface
                continue
        polys = [p for p in polys if p]
        if polys:
            return polys
    return []


def _own_descendants(b):
    """Descendants of a building element, not entering its BuildingParts."""
    stack = list(b)
    while stack:
        e = stack.pop()
        if not isinstance(e.tag, str) or _local(e.tag) == "BuildingPart":
            continue
        yield e
        stack.extend(e)


def _gml_polygon(p) -> Polygon:
    rings = []
    for r in p.iter():
        if not isinstance(r.tag, str) or _local(r.tag) != "LinearRing":
            continue
        pos_list = [e for e in r if isinstance(e.tag, str) and _local(e.tag) == "posList"]
        if pos_list:
            dim = int(pos_list[0].get("srsDimension", "3"))
            vals = np.array(pos_list[0].text.split(), dtype=float)
        else:
            dim, vals = 3, np.array(" ".join(e.text for e in r if isinstance(e.tag, str)
                                              and _local(e.tag) == "pos").split(), dtype=float)
        if dim != 3 or len(vals) % 3:
            continue
        ring = vals.reshape(-1, 3)
        if len(ring) > 1 and np.allclose(ring[0], ring[-1]):
            ring = ring[:-1]
        if len(ring) >= 3:
            rings.append(ring)
    return rings


# --------------------------------------------------------------------------
# OpenStreetMap


def osm_height_m(tags: dict[str, str]) -> tuple[float, str]:
    """A building's height from its tags: ``height`` / ``building:height``, else levels x 3 m."""
    for key in ("height", "building:height"):
        v = tags.get(key)
        if v:
            m = re.match(r"^\s*([0-9]+(?:\.[0-9]+)?)\s*(m|ft|')?\s*$", v)
            if m:
                h = float(m.group(1)) * (0.3048 if m.group(2) in ("ft", "'") else 1.0)
                if h > 0:
                    return h, "height"
    v = tags.get("building:levels")
    if v:
        try:
            levels = float(v.split(";")[0])
            if levels > 0:
                rl = tags.get("roof:levels", "")
                roof = float(rl) if rl.replace(".", "", 1).isdigit() else 0.0
                return (levels + roof) * STOREY_HEIGHT_M, "levels"
        except ValueError:
            pass
    return DEFAULT_LEVELS * STOREY_HEIGHT_M, "default"


def read_osm(path: str | Path) -> SourceCity:
    """Buildings of an OpenStreetMap ``.osm`` / ``.pbf`` file (ways and multipolygon relations)."""
    import osmium

    path = Path(path)
    city = SourceCity("EPSG:4326", [], "OpenStreetMap")
    try:
        fp = osmium.FileProcessor(str(path)).with_areas().with_locations()
        for obj in fp:
            if not isinstance(obj, osmium.osm.Area) or "building" not in obj.tags:
                continue
            tags = {t.k: t.v for t in obj.tags}
            if tags.get("building") in ("no", "roof") or tags.get("location") == "underground":
                city.skipped[f"building={tags.get('building')}"] = city.skipped.get(
                    f"building={tags.get('building')}", 0) + 1
                continue
            polys = []
            for outer in obj.outer_rings():
                ring = [_lonlat(n) for n in outer]
                holes = [[_lonlat(n) for n in inner] for inner in obj.inner_rings(outer)]
                polys.append([np.array(ring[:-1])] + [np.array(h[:-1]) for h in holes if len(h) > 3])
            polys = [p for p in polys if len(p[0]) >= 3]
            if not polys:
                continue
            h, how = osm_height_m(tags)
            min_h = tags.get("min_height")
            oid = f"{'way' if obj.from_way() else 'relation'}/{obj.orig_id()}"
            b = SourceBuilding(oid, footprint_lonlat=polys, height_m=h, height_from=how)
            if min_h:
                city.skipped["min_height ignored (solid to the ground)"] = city.skipped.get(
                    "min_height ignored (solid to the ground)", 0) + 1
            city.buildings.append(b)
    except RuntimeError as e:
        raise ScenarioError(f"{path}: cannot read OpenStreetMap data: {e}") from None
    return city


def _lonlat(n) -> tuple[float, float, float]:
    return (n.lon, n.lat, 0.0)


__all__ = ["DEFAULT_LEVELS", "STOREY_HEIGHT_M", "SourceBuilding", "SourceCity", "epsg_of", "osm_height_m",
           "read_citygml", "read_city_model", "read_cityjson", "read_osm"]
