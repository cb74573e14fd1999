"""Delivery scenarios: the city, home origin, truck, targets and flight limits.

A scenario is a TOML file (format in ``missions/README.md``). Everything is
local ENU metres about the home origin (see :mod:`protocol.geodesy`). Loading
validates every field and raises :class:`ScenarioError` naming the file, the
field and the value; a scenario that loads is safe to plan and fly.

Both processes read scenarios (the GCS plans in the city, the SITL flies in
it), which is why this lives in the shared ``protocol`` package. The obstacle
shapes are :mod:`protocol.obstacle_types`, their collision queries
:mod:`protocol.obstacles`.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from protocol.airframe import (
    DEFAULT_PARCEL_KG,
    MAX_TAKEOFF_MASS_KG,
    STOCK_PACK,
    BatteryPack,
    payload_limit_kg,
    vehicle_mass_kg,
)
from protocol.city_csv import load_boxes_csv
from protocol.city_file import read_city
from protocol.geodesy import GeoOrigin
from protocol.obstacle_types import (
    Box,
    BuildingMesh,
    MeshObstacle,
    Obstacle,
    OrientedBox,
    describe_obstacle,
    extend_to_ground,
)
from protocol.obstacles import ObstacleCache, ObstacleSet
from protocol.scenario_error import ScenarioError


@dataclass(frozen=True)
class Target:
    """A delivery point (a balcony), in ENU metres, and the parcel for it."""

    name: str
    position_m: tuple[float, float, float]
    parcel_kg: float = DEFAULT_PARCEL_KG
    window_s: tuple[float, float] | None = None
    """Delivery time window [earliest, latest] in seconds after the delivery's first release
    (None: any time); the dispatch (``gcs.dispatch``) times its arrival at the balcony within it."""


@dataclass(frozen=True)
class Wind:
    """Steady wind plus turbulence: the forecast the GCS plans with and the air the sitl flies in.

    ``from_deg`` is where the wind blows from, clockwise from north (as METAR
    and forecasts give it). Turbulence is a seeded random gust field (``sitl.wind``)
    with standard deviation ``turbulence_mps`` per horizontal axis (0.7 of it
    vertically) and correlation length ``turbulence_length_m``.
    """

    speed_mps: float = 0.0
    from_deg: float = 0.0
    turbulence_mps: float = 0.0
    turbulence_length_m: float = 200.0
    seed: int = 0

    def __post_init__(self):
        for name in ("speed_mps", "turbulence_mps"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0 <= v <= 30):
                raise ValueError(f"wind.{name} = {v!r}: must be within [0, 30] m/s")
        if not math.isfinite(self.from_deg):
            raise ValueError(f"wind.from_deg = {self.from_deg!r}: must be finite")
        if not (math.isfinite(self.turbulence_length_m) and self.turbulence_length_m > 0):
            raise ValueError(f"wind.turbulence_length_m = {self.turbulence_length_m!r}: must be positive")
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ValueError(f"wind.seed = {self.seed!r}: must be an integer >= 0")

    @property
    def velocity_mps(self) -> np.ndarray:
        """The steady wind as an ENU velocity (the air moves away from ``from_deg``)."""
        a = math.radians(self.from_deg)
        return np.array([-self.speed_mps * math.sin(a), -self.speed_mps * math.cos(a), 0.0])

    def describe(self) -> str:
        if self.speed_mps == 0 and self.turbulence_mps == 0:
            return "still air"
        text = f"{self.speed_mps:.1f} m/s from {self.from_deg % 360:03.0f} deg"
        if self.turbulence_mps > 0:
            text += f", turbulence {self.turbulence_mps:.1f} m/s rms"
        return text


PACK_SWAP_S = 60.0
"""Default time on the pad per landing: the crew swaps the pack and loads the next parcels."""
COLUMN_RADIUS_M = 4.0
"""Default horizontal radius of the column above a pad that takeoffs and landings fly in."""


HOLD_GAP_M = 15.0
"""Least horizontal distance of a holding point from a pad's column edge and from another holding point:
the 10 m minimum separation between drones plus 5 m for their position error while holding."""


@dataclass(frozen=True)
class GpsConfig:
    """The simulated receiver: ``city_shading`` lets the buildings hide satellites (sitl/gnss.py).

    Default on for an imported city (``[city] buildings``), off otherwise.
    """

    city_shading: bool = False


@dataclass(frozen=True)
class Truck:
    """The truck: its pads, the column above them and the holding points of its fleet.

    ``position_m`` is the truck point: the top centre of its bed and of the first pad
    (with the default single pad). ``pads_m`` are the pads' centres as [east, north]
    offsets from it (the pads are on the bed's top, at ``position_m``'s height);
    the bed is solid from the ground up over the pads' footprints (``pad_size_m``
    each), so a vehicle rests on it and the planner avoids it. A drone takes off
    from and lands on its own pad, straight up and down in that pad's column
    (``column_radius_m`` about the pad centre, up to ``takeoff_altitude_m``); a
    returning drone that finds the column busy waits at one of the ``holding_m``
    points ([east, north, up] offsets from the truck point). Every landing is
    followed by ``pack_swap_s`` on the pad (a fresh pack, the next parcels).
    """

    position_m: tuple[float, float, float]
    pad_size_m: tuple[float, float] = (3.0, 3.0)
    pads_m: tuple[tuple[float, float], ...] = ((0.0, 0.0),)
    holding_m: tuple[tuple[float, float, float], ...] = ()
    column_radius_m: float = COLUMN_RADIUS_M
    pack_swap_s: float = PACK_SWAP_S
    candidates_m: tuple[tuple[float, float, float], ...] = ()
    """Other stops the truck could make on open ground (``[[truck.candidates]]``), truck points
    in ENU metres: the dispatch (``gcs.dispatch.truck_stop``) may choose one instead."""

    @property
    def pad(self) -> Box:
        """The bed: solid from the ground to the pads' top, covering every pad's footprint."""
        x, y, z = self.position_m
        sx, sy = self.pad_size_m
        xs = [x + dx for dx, _ in self.pads_m]
        ys = [y + dy for _, dy in self.pads_m]
        lo = (min(xs) - sx / 2, min(ys) - sy / 2, 0.0)
        return Box(lo, (max(xs) - min(xs) + sx, max(ys) - min(ys) + sy, max(z, 1e-3)))

    def pad_position_m(self, index: int) -> tuple[float, float, float]:
        """Top centre of pad ``index`` (0-based), ENU metres."""
        dx, dy = self.pads_m[index]
        x, y, z = self.position_m
        return (x + dx, y + dy, z)

    @property
    def holding_points_m(self) -> tuple[tuple[float, float, float], ...]:
        """The holding points in ENU metres (absolute)."""
        x, y, z = self.position_m
        return tuple((x + dx, y + dy, z + dz) for dx, dy, dz in self.holding_m)

    def for_pad(self, index: int) -> Truck:
        """The same truck seen from pad ``index``: its truck point is that pad (the bed unchanged).

        A vehicle flying from pad ``index`` takes this truck as its launch and
        landing point (its MAVLink home, its RTL target).
        """
        px, py, pz = self.pad_position_m(index)
        x, y, z = self.position_m
        pads = tuple((x + dx - px, y + dy - py) for dx, dy in self.pads_m)
        pads = (pads[index],) + pads[:index] + pads[index + 1:]
        holding = tuple((x + dx - px, y + dy - py, dz) for dx, dy, dz in self.holding_m)
        return Truck((px, py, pz), self.pad_size_m, pads, holding, self.column_radius_m,
                     self.pack_swap_s)


@dataclass(frozen=True)
class Bounds:
    """The flyable volume (geofence): city bounds and ceiling, ENU metres."""

    min_m: tuple[float, float, float]
    max_m: tuple[float, float, float]

    def contains(self, p) -> bool:
        # Checked at 50 Hz by the commander's geofence: plain comparisons, no generator.
        lo, hi = self.min_m, self.max_m
        return (lo[0] <= p[0] <= hi[0]) and (lo[1] <= p[1] <= hi[1]) and (lo[2] <= p[2] <= hi[2])


@dataclass(frozen=True)
class FlightLimits:
    """Mission-level parameters the GCS plans with and the vehicle enforces."""

    safety_margin_m: float = 5.0
    """Clearance kept from every obstacle on top of the vehicle radius."""
    vehicle_radius_m: float = 0.3
    """Hummingbird rotor tip radius (arm 0.175 m + propeller)."""
    balcony_margin_m: float = 0.5
    """Clearance on the final straight approach to a balcony (next to a wall)."""
    approach_distance_m: float = 8.0
    """Length of the straight final approach to a balcony."""
    cruise_speed_mps: float = 10.0
    takeoff_altitude_m: float = 10.0
    """Climb above the truck before the first planned leg."""
    battery_reserve_pct: float = 20.0
    """Charge every flight lands with (the vehicle returns when it reaches it)."""


@dataclass(frozen=True)
class Scenario:
    name: str
    home: GeoOrigin
    truck: Truck
    targets: tuple[Target, ...]
    obstacles: tuple[Obstacle, ...]
    bounds: Bounds
    limits: FlightLimits = field(default_factory=FlightLimits)
    source: str = "<memory>"
    battery: BatteryPack = STOCK_PACK
    """The pack each flight starts with (swapped for a full one between sorties)."""
    wind: Wind = field(default_factory=Wind)
    gps: GpsConfig = field(default_factory=GpsConfig)
    collision_cache: ObstacleCache = field(default_factory=ObstacleCache, compare=False, repr=False)
    """python-fcl sets of these obstacles, built once and shared by every copy of the scenario."""

    def obstacle_set(self, include_truck_pad: bool = True) -> ObstacleSet:
        """The obstacles (and the truck pad) as one python-fcl set, built once per process."""
        return self.collision_cache.get(self.obstacles, (self.truck.pad,) if include_truck_pad else ())

    @property
    def empty_mass_kg(self) -> float:
        """The vehicle with its pack and no parcel."""
        return vehicle_mass_kg(self.battery)

    @property
    def payload_limit_kg(self) -> float:
        return payload_limit_kg(self.battery)

    @property
    def all_obstacles(self) -> tuple[Obstacle, ...]:
        """City obstacles plus the truck's pad."""
        return (*self.obstacles, self.truck.pad)


# --------------------------------------------------------------------------
# Loading and validation


def _fail(src: str, field_name: str, value: Any, problem: str) -> ScenarioError:
    return ScenarioError(f"{src}: {field_name} = {value!r}: {problem}")


class _Reader:
    """Pulls typed, finite values out of a parsed TOML table, naming fields in errors."""

    def __init__(self, src: str):
        self.src = src

    def table(self, data: dict, key: str, prefix: str, required: bool = True) -> dict:
        name = f"{prefix}{key}"
        if key not in data:
            if required:
                raise ScenarioError(f"{self.src}: {name}: missing")
            return {}
        v = data[key]
        if not isinstance(v, dict):
            raise _fail(self.src, name, v, "must be a table")
        return v

    def no_unknown(self, data: dict, allowed: set[str], prefix: str) -> None:
        for k in data:
            if k not in allowed:
                raise ScenarioError(
                    f"{self.src}: {prefix}{k}: unknown field (expected one of {sorted(allowed)})"
                )

    def number(self, data: dict, key: str, prefix: str, default: float | None = None) -> float:
        name = f"{prefix}{key}"
        if key not in data:
            if default is None:
                raise ScenarioError(f"{self.src}: {name}: missing")
            return default
        v = data[key]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise _fail(self.src, name, v, "must be a number")
        if not math.isfinite(v):
            raise _fail(self.src, name, v, "must be finite")
        return float(v)

    def vector(self, data: dict, key: str, prefix: str, n: int = 3, default=None) -> tuple:
        name = f"{prefix}{key}"
        if key not in data:
            if default is None:
                raise ScenarioError(f"{self.src}: {name}: missing")
            return default
        v = data[key]
        if not isinstance(v, list) or len(v) != n:
            raise _fail(self.src, name, v, f"must be a list of {n} numbers")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, int | float):
                raise _fail(self.src, f"{name}[{i}]", x, "must be a number")
            if not math.isfinite(x):
                raise _fail(self.src, f"{name}[{i}]", x, "must be finite")
            out.append(float(x))
        return tuple(out)

    def string(self, data: dict, key: str, prefix: str, default: str | None = None) -> str:
        name = f"{prefix}{key}"
        if key not in data:
            if default is None:
                raise ScenarioError(f"{self.src}: {name}: missing")
            return default
        v = data[key]
        if not isinstance(v, str) or not v:
            raise _fail(self.src, name, v, "must be a non-empty string")
        return v

    def boolean(self, data: dict, key: str, prefix: str, default: bool) -> bool:
        if key not in data:
            return default
        v = data[key]
        if not isinstance(v, bool):
            raise _fail(self.src, f"{prefix}{key}", v, "must be true or false")
        return v


_LIMIT_FIELDS = {f for f in FlightLimits.__dataclass_fields__}
_BATTERY_FIELDS = {"name", "cells", "capacity_mah", "mass_kg", "internal_resistance_ohm"}
_WIND_FIELDS = {"speed_mps", "from_deg", "turbulence_mps", "turbulence_length_m", "seed"}


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    path = Path(path)
    src = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{src}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(f"{src}: cannot read: {e}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{src}: not valid TOML: {e}") from None
    return scenario_from_dict(data, src=src, base_dir=path.parent)


def scenario_from_dict(data: dict, src: str = "<memory>", base_dir: Path | None = None) -> Scenario:
    """Build and validate a scenario from parsed TOML (see :func:`load_scenario`)."""
    r = _Reader(src)
    base_dir = base_dir or Path(".")
    r.no_unknown(data, {"name", "home", "truck", "targets", "city", "limits", "battery", "parcels",
                        "wind", "gps"}, "")
    name = r.string(data, "name", "")

    home_t = r.table(data, "home", "")
    r.no_unknown(home_t, {"lat_deg", "lon_deg", "alt_amsl_m"}, "home.")
    lat = r.number(home_t, "lat_deg", "home.")
    lon = r.number(home_t, "lon_deg", "home.")
    if not -90.0 <= lat <= 90.0:
        raise _fail(src, "home.lat_deg", lat, "must be within [-90, 90]")
    if not -180.0 <= lon <= 180.0:
        raise _fail(src, "home.lon_deg", lon, "must be within [-180, 180]")
    home_alt_amsl_m = r.number(home_t, "alt_amsl_m", "home.", 0.0)

    truck_t = r.table(data, "truck", "")
    truck = _truck(r, truck_t, data)
    # The vehicle's MAVLink home is the truck pad, where it arms (ArduPilot's rule).
    home = GeoOrigin(lat, lon, home_alt_amsl_m, home_enu_m=truck.position_m)

    city_t = r.table(data, "city", "")
    r.no_unknown(
        city_t, {"bounds_min_m", "bounds_max_m", "extend_to_ground", "boxes", "oriented_boxes",
                 "meshes", "boxes_csv", "boxes_csv_scale", "buildings"}, "city.")
    bounds = Bounds(r.vector(city_t, "bounds_min_m", "city."), r.vector(city_t, "bounds_max_m", "city."))
    for i in range(3):
        if bounds.min_m[i] >= bounds.max_m[i]:
            raise _fail(src, f"city.bounds_max_m[{i}]", bounds.max_m[i],
                        f"must exceed city.bounds_min_m[{i}] = {bounds.min_m[i]}")
    extend = r.boolean(city_t, "extend_to_ground", "city.", True)

    obstacles: list[Obstacle] = []
    for i, b in enumerate(_array_of_tables(r, city_t, "boxes", "city.")):
        p = f"city.boxes[{i}]."
        r.no_unknown(b, {"min_m", "size_m"}, p)
        box = Box(r.vector(b, "min_m", p), r.vector(b, "size_m", p))
        if min(box.size_m) <= 0:
            raise _fail(src, f"{p}size_m", list(box.size_m), "every side must be positive")
        obstacles.append(box)
    if "boxes_csv" in city_t:
        csv_name = r.string(city_t, "boxes_csv", "city.")
        scale = r.number(city_t, "boxes_csv_scale", "city.", 1.0)
        if scale <= 0:
            raise _fail(src, "city.boxes_csv_scale", scale, "must be positive")
        obstacles.extend(load_boxes_csv(base_dir / csv_name, scale=scale))
    for i, b in enumerate(_array_of_tables(r, city_t, "oriented_boxes", "city.")):
        p = f"city.oriented_boxes[{i}]."
        r.no_unknown(b, {"center_m", "size_m", "rpy_deg"}, p)
        ob = OrientedBox(r.vector(b, "center_m", p), r.vector(b, "size_m", p),
                         r.vector(b, "rpy_deg", p, default=(0.0, 0.0, 0.0)))
        if min(ob.size_m) <= 0:
            raise _fail(src, f"{p}size_m", list(ob.size_m), "every side must be positive")
        obstacles.append(ob)
    for i, m in enumerate(_array_of_tables(r, city_t, "meshes", "city.")):
        p = f"city.meshes[{i}]."
        r.no_unknown(m, {"file", "scale", "offset_m"}, p)
        mpath = base_dir / r.string(m, "file", p)
        if not mpath.is_file():
            raise _fail(src, f"{p}file", str(mpath), "no such file")
        scale = r.number(m, "scale", p, 1.0)
        if scale <= 0:
            raise _fail(src, f"{p}scale", scale, "must be positive")
        obstacles.append(MeshObstacle(mpath, scale, r.vector(m, "offset_m", p, default=(0.0, 0.0, 0.0))))
    if extend:
        obstacles = [extend_to_ground(o) for o in obstacles]
    if "buildings" in city_t:  # an imported city (gcs city import): one file of building meshes
        bpath = base_dir / r.string(city_t, "buildings", "city.")
        if not bpath.is_file():
            raise _fail(src, "city.buildings", str(bpath), "no such file")
        obstacles.extend(read_city(bpath))

    limits_t = dict(r.table(data, "limits", "", required=False))
    battery = _battery(r, data, limits_t)
    wind = _wind(r, data)
    r.no_unknown(limits_t, _LIMIT_FIELDS, "limits.")
    defaults = FlightLimits()
    limits = FlightLimits(**{
        k: r.number(limits_t, k, "limits.", getattr(defaults, k)) for k in _LIMIT_FIELDS
    })
    for k in _LIMIT_FIELDS:
        v = getattr(limits, k)
        if k == "battery_reserve_pct":
            if not 0 <= v < 100:
                raise _fail(src, f"limits.{k}", v, "must be within [0, 100)")
        elif k == "safety_margin_m" or k == "balcony_margin_m":
            if v < 0:
                raise _fail(src, f"limits.{k}", v, "must not be negative")
        elif v <= 0:
            raise _fail(src, f"limits.{k}", v, "must be positive")

    parcels_t = r.table(data, "parcels", "", required=False)
    r.no_unknown(parcels_t, {"default_kg"}, "parcels.")
    default_parcel = r.number(parcels_t, "default_kg", "parcels.", DEFAULT_PARCEL_KG)
    payload_max = payload_limit_kg(battery)
    if not default_parcel > 0:
        raise _fail(src, "parcels.default_kg", default_parcel, "must be positive")
    if "targets" not in data:
        raise ScenarioError(f"{src}: targets: missing")
    raw_targets = data["targets"]
    if not isinstance(raw_targets, list) or not raw_targets:
        raise _fail(src, "targets", raw_targets, "must be a non-empty array of tables")
    targets = []
    for i, t in enumerate(raw_targets):
        p = f"targets[{i}]."
        if not isinstance(t, dict):
            raise _fail(src, f"targets[{i}]", t, "must be a table")
        r.no_unknown(t, {"name", "position_m", "parcel_kg", "window_s"}, p)
        parcel = r.number(t, "parcel_kg", p, default_parcel)
        if parcel <= 0:
            raise _fail(src, f"{p}parcel_kg", parcel, "must be positive")
        if parcel > payload_max:
            raise _fail(src, f"{p}parcel_kg" if "parcel_kg" in t else "parcels.default_kg", parcel,
                        f"over the payload limit {payload_max:.3f} kg (maximum take-off mass "
                        f"{MAX_TAKEOFF_MASS_KG:.2f} kg, vehicle with its pack "
                        f"{vehicle_mass_kg(battery):.3f} kg)")
        window = None
        if "window_s" in t:
            w = t["window_s"]
            if (not isinstance(w, list) or len(w) != 2
                    or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in w)):
                raise _fail(src, f"{p}window_s", w, "must be [earliest, latest], two numbers (s)")
            window = (float(w[0]), float(w[1]))
            if not all(math.isfinite(v) for v in window) or window[0] < 0:
                raise _fail(src, f"{p}window_s", w, "must be finite seconds, earliest >= 0")
            if window[1] <= window[0]:
                raise _fail(src, f"{p}window_s", w, "latest must be after earliest")
        targets.append(Target(r.string(t, "name", p, f"G{i + 1}"), r.vector(t, "position_m", p), parcel,
                              window))

    gps_t = r.table(data, "gps", "", required=False)
    r.no_unknown(gps_t, {"city_shading"}, "gps.")
    gps = GpsConfig(r.boolean(gps_t, "city_shading", "gps.", "buildings" in city_t))
    scenario = Scenario(name, home, truck, tuple(targets), tuple(obstacles), bounds, limits, src,
                        battery=battery, wind=wind, gps=gps)
    check_points(scenario)
    return scenario


_TRUCK_FIELDS = {"position_m", "pad_size_m", "pads_m", "holding_m", "column_radius_m", "pack_swap_s",
                 "candidates"}


def _truck(r: _Reader, truck_t: dict, data: dict) -> Truck:
    """The ``[truck]`` table: truck point, pads, column, holding points, pack swap."""
    src = r.src
    r.no_unknown(truck_t, _TRUCK_FIELDS, "truck.")
    position = r.vector(truck_t, "position_m", "truck.")
    pad_size = r.vector(truck_t, "pad_size_m", "truck.", n=2, default=(3.0, 3.0))
    if position[2] < 0:
        raise _fail(src, "truck.position_m[2]", position[2], "below ground")
    if min(pad_size) <= 0:
        raise _fail(src, "truck.pad_size_m", list(pad_size), "must be positive")
    pads = tuple(_vectors(r, truck_t, "pads_m", 2, ((0.0, 0.0),)))
    if not pads:
        raise _fail(src, "truck.pads_m", [], "must name at least one pad")
    for i, a in enumerate(pads):
        for j in range(i):
            b = pads[j]
            if abs(a[0] - b[0]) < pad_size[0] and abs(a[1] - b[1]) < pad_size[1]:
                raise _fail(src, f"truck.pads_m[{i}]", list(a),
                            f"overlaps pad {j} at {list(b)} (pads are {pad_size[0]:g} x {pad_size[1]:g} m)")
    column = r.number(truck_t, "column_radius_m", "truck.", COLUMN_RADIUS_M)
    if column <= 0:
        raise _fail(src, "truck.column_radius_m", column, "must be positive")
    swap = r.number(truck_t, "pack_swap_s", "truck.", PACK_SWAP_S)
    if swap < 0:
        raise _fail(src, "truck.pack_swap_s", swap, "must not be negative")
    limits_t = data.get("limits") if isinstance(data.get("limits"), dict) else {}
    takeoff = limits_t.get("takeoff_altitude_m", FlightLimits.takeoff_altitude_m)
    takeoff = float(takeoff) if isinstance(takeoff, int | float) and not isinstance(takeoff, bool) else 10.0
    if len(pads) > 1 and "holding_m" not in truck_t:
        raise ScenarioError(f"{src}: truck.holding_m: missing (a truck with {len(pads)} pads needs a "
                            "holding point per pad, clear of the buildings)")
    holding = tuple(_vectors(r, truck_t, "holding_m", 3, ()))
    if len(pads) > 1 and len(holding) < len(pads):
        raise _fail(src, "truck.holding_m", [list(h) for h in holding],
                    f"needs one holding point per pad ({len(pads)} pads, {len(holding)} given)")
    for i, h in enumerate(holding):
        if h[2] <= takeoff:
            raise _fail(src, f"truck.holding_m[{i}]", list(h),
                        f"must be higher above the truck than the takeoff altitude {takeoff:g} m "
                        "(the column's top)")
        over = [k for k, (px, py) in enumerate(pads)
                if math.hypot(h[0] - px, h[1] - py) < column + HOLD_GAP_M]
        if over:
            raise _fail(src, f"truck.holding_m[{i}]", list(h),
                        f"within {column + HOLD_GAP_M:g} m of pad {over[0]}'s centre: "
                        "over the truck's column")
        for j in range(i):
            if math.dist(h, holding[j]) < HOLD_GAP_M:
                raise _fail(src, f"truck.holding_m[{i}]", list(h),
                            f"within {HOLD_GAP_M:g} m of holding point {j}: drones holding there would meet")
    candidates = []
    raw = truck_t.get("candidates", [])
    if not isinstance(raw, list):
        raise _fail(src, "truck.candidates", raw, "must be an array of tables ([[truck.candidates]])")
    for i, c in enumerate(raw):
        p = f"truck.candidates[{i}]."
        if not isinstance(c, dict):
            raise _fail(src, f"truck.candidates[{i}]", c, "must be a table with position_m")
        r.no_unknown(c, {"position_m"}, p)
        if "position_m" not in c:
            raise ScenarioError(f"{src}: {p}position_m: missing")
        v = r.vector(c, "position_m", p)
        if v[2] < 0:
            raise _fail(src, f"{p}position_m[2]", v[2], "below ground")
        candidates.append(v)
    return Truck(position, pad_size, pads, holding, column, swap, tuple(candidates))


def _vectors(r: _Reader, data: dict, key: str, n: int, default) -> list[tuple]:
    """An array of ``n``-number vectors (``key = [[...], ...]``), each named in errors (``key[i]``)."""
    if key not in data:
        return list(default)
    v = data[key]
    if not isinstance(v, list):
        raise _fail(r.src, f"truck.{key}", v, f"must be a list of [{n} numbers] lists")
    return [r.vector({f"{key}[{i}]": x}, f"{key}[{i}]", "truck.", n=n) for i, x in enumerate(v)]


def _battery(r: _Reader, data: dict, limits_t: dict) -> BatteryPack:
    """The ``[battery]`` pack (default the stock pack); ``limits.battery_capacity_wh`` is shorthand
    for a pack of the stock pack's chemistry and specific energy scaled to that capacity."""
    src = r.src
    bt = r.table(data, "battery", "", required=False)
    r.no_unknown(bt, _BATTERY_FIELDS, "battery.")
    legacy = limits_t.pop("battery_capacity_wh", None)
    if legacy is not None and bt:
        raise _fail(src, "limits.battery_capacity_wh", legacy, "give the pack in [battery] only")
    if legacy is not None:
        wh = r.number({"battery_capacity_wh": legacy}, "battery_capacity_wh", "limits.")
        if wh <= 0:
            raise _fail(src, "limits.battery_capacity_wh", wh, "must be positive")
        scale = wh / STOCK_PACK.capacity_wh
        pack = BatteryPack(name=f"3S LiPo {wh:g} Wh", capacity_mah=STOCK_PACK.capacity_mah * scale,
                           mass_kg=STOCK_PACK.mass_kg * scale,
                           internal_resistance_ohm=STOCK_PACK.internal_resistance_ohm / scale)
    else:
        s = STOCK_PACK
        cells = r.number(bt, "cells", "battery.", float(s.cells))
        if cells != int(cells) or not 1 <= cells <= 12:
            raise _fail(src, "battery.cells", cells, "must be an integer within [1, 12]")
        values = {k: r.number(bt, k, "battery.", getattr(s, k))
                  for k in ("capacity_mah", "mass_kg", "internal_resistance_ohm")}
        for k, v in values.items():
            if v < 0 or (v == 0 and k != "internal_resistance_ohm"):
                raise _fail(src, f"battery.{k}", v, "must be positive")
        pack = BatteryPack(name=r.string(bt, "name", "battery.", s.name if not bt else "pack"),
                           cells=int(cells), **values)
    if payload_limit_kg(pack) <= 0:
        field_name = "limits.battery_capacity_wh" if legacy is not None else "battery.mass_kg"
        raise _fail(src, field_name, legacy if legacy is not None else pack.mass_kg,
                    f"the vehicle with this {pack.mass_kg:.3f} kg pack weighs "
                    f"{vehicle_mass_kg(pack):.3f} kg, not under the maximum take-off mass "
                    f"{MAX_TAKEOFF_MASS_KG:.2f} kg: it cannot lift off with a parcel")
    return pack


def _wind(r: _Reader, data: dict) -> Wind:
    wt = r.table(data, "wind", "", required=False)
    r.no_unknown(wt, _WIND_FIELDS, "wind.")
    d = Wind()
    values = {k: r.number(wt, k, "wind.", float(getattr(d, k))) for k in _WIND_FIELDS}
    seed = values.pop("seed")
    if seed != int(seed) or seed < 0:
        raise _fail(r.src, "wind.seed", seed, "must be an integer >= 0")
    try:
        return Wind(seed=int(seed), **values)
    except ValueError as e:
        raise ScenarioError(f"{r.src}: {e}") from None


def _array_of_tables(r: _Reader, data: dict, key: str, prefix: str) -> list[dict]:
    v = data.get(key, [])
    if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
        raise _fail(r.src, f"{prefix}{key}", v, "must be an array of tables")
    return v


def check_points(s: Scenario) -> None:
    """Targets and truck must be in bounds, above ground, outside every building and clear of it.

    Inside a closed building mesh is tested on the solid (FCL's distance to a
    mesh is to its surface); errors name the building by its source id.
    """
    world = s.obstacle_set(include_truck_pad=False)
    need_m = s.limits.vehicle_radius_m + s.limits.balcony_margin_m
    tx, ty, tz = s.truck.position_m
    if not s.bounds.contains(s.truck.position_m):
        raise _fail(s.source, "truck.position_m", list(s.truck.position_m), "outside the city bounds")
    # The truck's pad top must be clear of buildings for the vehicle to land.
    above = (tx, ty, tz + s.limits.vehicle_radius_m)
    k = world.building_containing(above)
    if k >= 0:
        raise _fail(s.source, "truck.position_m", list(s.truck.position_m),
                    f"pad is inside an obstacle ({describe_obstacle(world.obstacles[k], k)})")
    k, c = world.nearest(above)
    if c < need_m:
        raise _fail(s.source, "truck.position_m", list(s.truck.position_m),
                    f"pad is inside or within {need_m} m of an obstacle "
                    f"({describe_obstacle(world.obstacles[k], k)})")
    for i, cand in enumerate(s.truck.candidates_m):
        if not s.bounds.contains(cand):
            raise _fail(s.source, f"truck.candidates[{i}].position_m", list(cand), "outside the city bounds")
        if world.clearance_m((cand[0], cand[1], cand[2] + s.limits.vehicle_radius_m)) < need_m:
            raise _fail(s.source, f"truck.candidates[{i}].position_m", list(cand),
                        f"pad is inside or within {need_m} m of an obstacle (a stop needs open ground)")
    for i, h in enumerate(s.truck.holding_points_m):
        if not s.bounds.contains(h):
            raise _fail(s.source, f"truck.holding_m[{i}]", list(s.truck.holding_m[i]),
                        "outside the city bounds")
        hold_need_m = s.limits.vehicle_radius_m + s.limits.safety_margin_m
        k, c = world.nearest(h)
        if world.building_containing(h) >= 0 or c < hold_need_m:
            raise _fail(s.source, f"truck.holding_m[{i}]", list(s.truck.holding_m[i]),
                        f"only {max(c, 0.0):.2f} m from an obstacle "
                        f"({describe_obstacle(world.obstacles[k], k)}) (a drone holds there: "
                        f"needs {hold_need_m:.2f} m)")
    for i, t in enumerate(s.targets):
        name = f"targets[{i}].position_m"
        p = t.position_m
        if p[2] <= 0:
            raise _fail(s.source, name, list(p), "below ground (z must be > 0)")
        if not s.bounds.contains(p):
            raise _fail(s.source, name, list(p), "outside the city bounds")
        k = world.building_containing(p)
        if k >= 0:
            raise _fail(s.source, name, list(p),
                        f"inside an obstacle ({describe_obstacle(world.obstacles[k], k)})")
        k, c = world.nearest(p)
        if c <= 0:
            raise _fail(s.source, name, list(p),
                        f"inside an obstacle ({describe_obstacle(world.obstacles[k], k)})")
        if c < need_m:
            raise _fail(s.source, name, list(p),
                        f"only {c:.2f} m from an obstacle ({describe_obstacle(world.obstacles[k], k)}) "
                        f"(needs {need_m:.2f} m)")


def as_array(p) -> np.ndarray:
    return np.asarray(p, dtype=float)


__all__ = ["COLUMN_RADIUS_M", "HOLD_GAP_M", "PACK_SWAP_S", "Bounds", "Box", "BuildingMesh", "FlightLimits",
           "GpsConfig", "MeshObstacle", "Obstacle", "OrientedBox", "Scenario", "ScenarioError", "Target",
           "Truck", "as_array", "check_points", "extend_to_ground", "load_scenario", "scenario_from_dict"]
