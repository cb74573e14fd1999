"""``gcs city``: import a real city model into a scenario; propose balconies on its facades.

``gcs city import FILE --out DIR`` reads CityJSON / CityJSONSeq, CityGML or
OpenStreetMap (``.osm``, ``.pbf``), projects it from its EPSG system into
local ENU metres, cuts an area (``--bbox`` or ``--centre`` + ``--radius``),
triangulates every building and writes ``DIR/city.npz`` (every building's
mesh and source id, :mod:`protocol.city_file`) and ``DIR/scenario.toml``
pointing to it, with a truck on open ground and balconies proposed on
facades. ``gcs city balconies SCENARIO`` proposes balconies again (other
storeys, another count) and with ``--write`` puts them in the scenario.
Every choice is printed with its reason.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from protocol.scenario_error import ScenarioError

STOREYS_DEFAULT = "2,3,4"


def _floats(n: int, what: str):
    def parse(text: str) -> tuple[float, ...]:
        try:
            v = tuple(float(x) for x in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected {what}") from None
        if len(v) != n or not all(math.isfinite(x) for x in v):
            raise argparse.ArgumentTypeError(f"{text!r}: expected {what}")
        return v
    return parse


def _storeys(text: str) -> list[int]:
    try:
        v = [int(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected storeys as integers, e.g. 2,4") from None
    if not v or min(v) < 0 or max(v) > 200:
        raise argparse.ArgumentTypeError(f"{text!r}: storeys are 0 (ground floor) to 200")
    return v


def _count(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 1 <= v <= 50:
        raise argparse.ArgumentTypeError(f"{text!r}: must be 1..50")
    return v


def register(subparsers) -> None:
    """Add ``gcs city import`` and ``gcs city balconies``."""
    sp = subparsers.add_parser("city", help="import a real city model (CityJSON, CityGML, OpenStreetMap) "
                               "into a scenario; propose balconies")
    sub = sp.add_subparsers(dest="city", metavar="ACTION")
    sp.set_defaults(func=lambda a: (sp.print_help(), 0)[1])

    ip = sub.add_parser("import", help="city model -> DIR/city.npz + DIR/scenario.toml")
    ip.add_argument("file", metavar="FILE", help=".city.json / .jsonl (CityJSON 1.0-2.0, CityJSONSeq), "
                    ".gml (CityGML LoD1/LoD2), .osm / .pbf (OpenStreetMap buildings)")
    ip.add_argument("--out", required=True, metavar="DIR", help="directory for city.npz and scenario.toml")
    ip.add_argument("--crs", metavar="EPSG:N", help="the file's coordinate system when it does not say")
    ip.add_argument("--bbox", type=_floats(4, "W,S,E,N in degrees"), metavar="W,S,E,N",
                    help="keep buildings whose centre is in this lon/lat box (degrees)")
    ip.add_argument("--centre", type=_floats(2, "LAT,LON in degrees"), metavar="LAT,LON",
                    help="keep buildings within --radius of this point (also the scenario's home)")
    ip.add_argument("--radius", type=float, metavar="M", help="radius of the cut around --centre, metres")
    ip.add_argument("--truck", default="auto", metavar="auto|X,Y",
                    help="truck pad: auto (open ground nearest the centre, printed with why) or X,Y ENU m")
    ip.add_argument("--storeys", type=_storeys, default=_storeys(STOREYS_DEFAULT), metavar="K,K",
                    help=f"storeys for the proposed balconies, 0 = ground floor (default {STOREYS_DEFAULT})")
    ip.add_argument("--balconies", type=_count, default=5, metavar="N",
                    help="balconies to propose (default 5)")
    ip.add_argument("--name", help="scenario name (default from the file name)")
    ip.set_defaults(func=cmd_import)

    bp = sub.add_parser("balconies", help="propose balconies on facades of an imported city's scenario")
    bp.add_argument("scenario", metavar="SCENARIO", help="a scenario with [city] buildings (gcs city import)")
    bp.add_argument("--storeys", type=_storeys, default=_storeys(STOREYS_DEFAULT), metavar="K,K")
    bp.add_argument("--count", type=_count, default=5, metavar="N")
    bp.add_argument("--within", type=float, default=math.inf, metavar="M",
                    help="only buildings within M metres of the truck")
    bp.add_argument("--write", action="store_true", help="replace the scenario's targets by the proposals")
    bp.set_defaults(func=cmd_balconies)


def _say(text: str) -> None:
    print(text, file=sys.stderr)


def cmd_import(args) -> int:
    import numpy as np
    import tomli_w

    from gcs.city.importer import Cut, import_city
    from gcs.city.placement import propose_balconies, propose_truck
    from gcs.city.sources import read_city_model
    from protocol.city_file import write_city
    from protocol.obstacles import ObstacleSet
    from protocol.scenario import FlightLimits, load_scenario

    t0 = time.perf_counter()
    centre = args.centre
    cut = Cut(bbox_deg=args.bbox, centre_deg=centre, radius_m=args.radius)
    src = read_city_model(args.file, args.crs)
    city = import_city(src, cut)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    lo = np.min([b.vertices_m.min(axis=0) for b in city.buildings], axis=0)
    hi = np.max([b.vertices_m.max(axis=0) for b in city.buildings], axis=0)
    _say(f"{args.file}: {src.format}, {src.crs}: {len(src.buildings)} buildings in the file, "
         f"{len(city.buildings)} imported ({city.triangles} triangles, {city.open_meshes} not watertight: "
         f"kept as surfaces without an inside), extent {hi[0] - lo[0]:.0f} x {hi[1] - lo[1]:.0f} m, "
         f"tallest {hi[2]:.1f} m; home {city.origin.lat_deg:.6f} N, {city.origin.lon_deg:.6f} E")
    if city.skipped:
        _say("  not imported: " + ", ".join(f"{k}: {v}" for k, v in sorted(city.skipped.items())))
    if city.heights_from:
        how = ", ".join(f"{k}: {v}" for k, v in sorted(city.heights_from.items()))
        _say(f"  OpenStreetMap heights from: {how}"
             + " (levels x 3 m; default 3 storeys)")
    _say("  terrain flattened: every building stands on z = 0 with its own height kept")
    limits = FlightLimits()
    if args.truck == "auto":
        try:
            truck = propose_truck(city.buildings, limits)
        except ValueError as e:
            raise ScenarioError(str(e)) from None
        truck_m = truck.position_m
        _say(f"truck at ({truck_m[0]:.1f}, {truck_m[1]:.1f}, {truck_m[2]:.1f}): {truck.why}")
    else:
        x, y = _floats(2, "auto or X,Y metres")(args.truck)
        truck_m = (x, y, 2.0)
        _say(f"truck at ({x:.1f}, {y:.1f}, 2.0): given")
    world = ObstacleSet(city.buildings)
    balconies, rejected = propose_balconies(city.buildings, world, args.storeys, args.balconies, limits,
                                            near_m=truck_m[:2])
    for b in balconies:
        _say(f"{b.name} at ({b.position_m[0]:.1f}, {b.position_m[1]:.1f}, {b.position_m[2]:.1f}): {b.why}")
    if rejected:
        _say("  facades not used: " + "; ".join(f"{k}: {v}" for k, v in sorted(rejected.items())))
    if not balconies:
        raise ScenarioError(f"no facade at storeys {args.storeys} has room for a balcony under the "
                            "clearance rule; try other --storeys")
    meta = {"source_file": Path(args.file).name, "source_format": src.format, "crs": src.crs,
            "origin_lat_deg": city.origin.lat_deg, "origin_lon_deg": city.origin.lon_deg,
            "buildings": len(city.buildings), "triangles": city.triangles,
            "cut": {"bbox_deg": args.bbox, "centre_deg": centre, "radius_m": args.radius}}
    write_city(out / "city.npz", city.buildings, meta)
    name = args.name or Path(args.file).name.split(".")[0]
    scenario = {
        "name": name,
        "home": {"lat_deg": city.origin.lat_deg, "lon_deg": city.origin.lon_deg, "alt_amsl_m": 0.0},
        "truck": {"position_m": list(truck_m)},
        "city": {"bounds_min_m": [float(lo[0] - 30), float(lo[1] - 30), 0.0],
                 "bounds_max_m": [float(hi[0] + 30), float(hi[1] + 30), float(hi[2] + 60)],
                 "buildings": "city.npz"},
        "gps": {"city_shading": True},
        "targets": [{"name": b.name, "position_m": [round(v, 3) for v in b.position_m]} for b in balconies],
    }
    path = out / "scenario.toml"
    path.write_text(f"# Imported by gcs city import from {Path(args.file).name} ({src.format}, {src.crs})\n"
                    + tomli_w.dumps(scenario), encoding="utf-8")
    load_scenario(path)  # what we wrote must load (every target and the truck checked)
    print(f"wrote {out / 'city.npz'} and {path} ({time.perf_counter() - t0:.1f} s)")
    return 0


def cmd_balconies(args) -> int:
    import tomllib

    import tomli_w

    from gcs.city.placement import propose_balconies
    from protocol.obstacle_types import BuildingMesh
    from protocol.scenario import load_scenario

    sc = load_scenario(args.scenario)
    buildings = [o for o in sc.obstacles if isinstance(o, BuildingMesh)]
    if not buildings:
        raise ScenarioError(f"{args.scenario}: no [city] buildings (import a city with gcs city import)")
    world = sc.obstacle_set(include_truck_pad=True)
    balconies, rejected = propose_balconies(buildings, world, args.storeys, args.count, sc.limits,
                                            near_m=sc.truck.position_m[:2], max_distance_m=args.within)
    for b in balconies:
        print(f"{b.name} at ({b.position_m[0]:.1f}, {b.position_m[1]:.1f}, {b.position_m[2]:.1f}): {b.why}")
    if rejected:
        print("facades not used: " + "; ".join(f"{k}: {v}" for k, v in sorted(rejected.items())))
    if not balconies:
        raise ScenarioError(
            f"no facade at storeys {args.storeys} has room for a balcony under the clearance rule")
    if args.write:
        path = Path(args.scenario)
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        data["targets"] = [{"name": b.name, "position_m": [round(v, 3) for v in b.position_m]}
                           for b in balconies]
        path.write_text(tomli_w.dumps(data), encoding="utf-8")
        load_scenario(path)
        print(f"wrote {len(balconies)} targets to {path}")
    return 0
