"""The import use case: a city model file -> ``DIR/city.npz`` + ``DIR/scenario.toml``.

Read (:mod:`gcs.city.sources`), project and cut (:mod:`gcs.city.importer`),
propose the truck and balconies (:mod:`gcs.city.placement`), write the city
file (:mod:`protocol.city_file`) and a scenario that points to it, and load
that scenario back (what was written must load, every point checked). Every
choice is reported through ``say`` (the command prints it).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tomli_w

from gcs.city.importer import Cut, ImportedCity, import_city
from gcs.city.placement import BalconyProposal, propose_balconies, propose_truck
from gcs.city.sources import read_city_model
from protocol.city_file import write_city
from protocol.obstacles import ObstacleSet
from protocol.scenario import FlightLimits, load_scenario
from protocol.scenario_error import ScenarioError


@dataclass(frozen=True)
class ImportResult:
    city_file: Path
    scenario_file: Path
    city: ImportedCity
    truck_m: tuple[float, float, float]
    balconies: tuple[BalconyProposal, ...]
    time_s: float


def balcony_lines(balconies, rejected: dict[str, int]) -> list[str]:
    """One line per proposed balcony (with why), then the facades not used by reason."""
    lines = [f"{b.name} at ({b.position_m[0]:.1f}, {b.position_m[1]:.1f}, {b.position_m[2]:.1f}): {b.why}"
             for b in balconies]
    if rejected:
        lines.append("  facades not used: " + "; ".join(f"{k}: {v}" for k, v in sorted(rejected.items())))
    return lines


def import_to_directory(
    file: str | Path,
    out: str | Path,
    *,
    crs: str | None = None,
    cut: Cut | None = None,
    truck_xy_m: tuple[float, float] | None = None,
    storeys: list[int] = (2, 3, 4),
    balconies: int = 5,
    name: str | None = None,
    say: Callable[[str], None] = print,
) -> ImportResult:
    """Import ``file`` into ``out`` (module docstring); ``truck_xy_m`` None: propose one."""
    t0 = time.perf_counter()
    file, out = Path(file), Path(out)
    src = read_city_model(file, crs)
    city = import_city(src, cut)
    out.mkdir(parents=True, exist_ok=True)
    lo = np.min([b.vertices_m.min(axis=0) for b in city.buildings], axis=0)
    hi = np.max([b.vertices_m.max(axis=0) for b in city.buildings], axis=0)
    say(f"{file}: {src.format}, {src.crs}: {len(src.buildings)} buildings in the file, "
        f"{len(city.buildings)} imported ({city.triangles} triangles, {city.open_meshes} not closed: "
        f"kept as surfaces without an inside), extent {hi[0] - lo[0]:.0f} x {hi[1] - lo[1]:.0f} m, "
        f"tallest {hi[2]:.1f} m; home {city.origin.lat_deg:.6f} N, {city.origin.lon_deg:.6f} E")
    if city.skipped:
        say("  not imported: " + ", ".join(f"{k}: {v}" for k, v in sorted(city.skipped.items())))
    if city.heights_from:
        how = ", ".join(f"{k}: {v}" for k, v in sorted(city.heights_from.items()))
        say(f"  OpenStreetMap heights from: {how} (levels x 3 m; default 3 storeys)")
    say("  terrain flattened: every building stands on z = 0 with its own height kept")
    limits = FlightLimits()
    if truck_xy_m is None:
        try:
            truck = propose_truck(city.buildings, limits)
        except ValueError as e:
            raise ScenarioError(str(e)) from None
        truck_m = truck.position_m
        say(f"truck at ({truck_m[0]:.1f}, {truck_m[1]:.1f}, {truck_m[2]:.1f}): {truck.why}")
    else:
        truck_m = (float(truck_xy_m[0]), float(truck_xy_m[1]), 2.0)
        say(f"truck at ({truck_m[0]:.1f}, {truck_m[1]:.1f}, 2.0): given")
    world = ObstacleSet(city.buildings)
    chosen, rejected = propose_balconies(city.buildings, world, list(storeys), balconies, limits,
                                         near_m=truck_m[:2])
    for line in balcony_lines(chosen, rejected):
        say(line)
    if not chosen:
        raise ScenarioError(f"no facade at storeys {list(storeys)} has room for a balcony under the "
                            "clearance rule; try other --storeys")
    c = cut or Cut()
    meta = {"source_file": file.name, "source_format": src.format, "crs": src.crs,
            "origin_lat_deg": city.origin.lat_deg, "origin_lon_deg": city.origin.lon_deg,
            "buildings": len(city.buildings), "triangles": city.triangles,
            "cut": {"bbox_deg": c.bbox_deg, "centre_deg": c.centre_deg, "radius_m": c.radius_m}}
    city_file = write_city(out / "city.npz", city.buildings, meta)
    scenario = {
        "name": name or file.name.split(".")[0],
        "home": {"lat_deg": city.origin.lat_deg, "lon_deg": city.origin.lon_deg, "alt_amsl_m": 0.0},
        "truck": {"position_m": list(truck_m)},
        "city": {"bounds_min_m": [float(lo[0] - 30), float(lo[1] - 30), 0.0],
                 "bounds_max_m": [float(hi[0] + 30), float(hi[1] + 30), float(hi[2] + 60)],
                 "buildings": "city.npz"},
        "gps": {"city_shading": True},
        "targets": [{"name": b.name, "position_m": [round(v, 3) for v in b.position_m]} for b in chosen],
    }
    path = out / "scenario.toml"
    path.write_text(f"# Imported by gcs city import from {file.name} ({src.format}, {src.crs})\n"
                    + tomli_w.dumps(scenario), encoding="utf-8")
    load_scenario(path)  # what we wrote must load (every target and the truck checked)
    return ImportResult(city_file, path, city, truck_m, tuple(chosen), time.perf_counter() - t0)


__all__ = ["ImportResult", "balcony_lines", "import_to_directory"]
