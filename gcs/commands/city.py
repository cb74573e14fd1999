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
from pathlib import Path

from gcs.commands.common import EXIT_FAILED, CliError, info
from protocol.arg_types import positive_int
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


def cmd_import(args) -> int:
    from gcs.city.importer import Cut
    from gcs.city.pipeline import import_to_directory

    truck = None
    if args.truck != "auto":
        try:
            truck = _floats(2, "auto or X,Y metres")(args.truck)
        except argparse.ArgumentTypeError as e:
            raise CliError(f"--truck {e}") from None
    r = import_to_directory(args.file, args.out, crs=args.crs,
                            cut=Cut(bbox_deg=args.bbox, centre_deg=args.centre, radius_m=args.radius),
                            truck_xy_m=truck, storeys=args.storeys, balconies=args.balconies,
                            name=args.name, say=info)
    print(f"wrote {r.city_file} and {r.scenario_file} ({r.time_s:.1f} s)")
    return 0


def cmd_balconies(args) -> int:
    import tomllib

    import tomli_w

    from gcs.city.pipeline import balcony_lines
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
    for line in balcony_lines(balconies, rejected):
        print(line)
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


def register_bench(bench_subparsers) -> None:
    """``gcs bench city-import`` (hooked in by :mod:`gcs.commands.bench`)."""
    from gcs.bench.city_import import DEFAULT_CITY, DEFAULT_SIZES

    bp = bench_subparsers.add_parser("city-import", help="import a real city and plan a five-balcony "
                                     "delivery at 500 / 2 000 / 5 000 buildings (time, memory)")
    bp.add_argument("file", nargs="?", default=str(DEFAULT_CITY), metavar="FILE",
                    help="city model (default: central Helsinki, OpenStreetMap, tests/city/data)")
    bp.add_argument("--sizes", default=",".join(DEFAULT_SIZES), metavar="N,N",
                    help="building counts: 'real' (the file's own city) or N (the real city tiled and "
                    "cut to N nearest the centre); default real,500,2000,5000")
    bp.add_argument("--repeat", type=positive_int, default=3, metavar="N",
                    help="gcs plan runs per size, the median reported (default 3)")
    bp.add_argument("--json", action="store_true", help="print JSON instead of the table")
    bp.set_defaults(func=cmd_bench_city_import)


def cmd_bench_city_import(args) -> int:
    import json

    from gcs.bench.city_import import format_table, run_bench

    try:
        sizes = [s if s == "real" else int(s) for s in args.sizes.split(",")]
    except ValueError:
        raise CliError(f"--sizes {args.sizes!r}: 'real' or building counts, comma-separated") from None
    if any(s != "real" and s < 1 for s in sizes):
        raise CliError(f"--sizes {args.sizes!r}: building counts must be positive")
    res = run_bench(args.file, sizes, say=info, repeat=args.repeat)
    print(json.dumps(res, indent=2) if args.json else format_table(res))
    return 0 if all(r["exit"] == 0 for r in res["rows"]) else EXIT_FAILED
