"""The leg table: time and energy of every leg a dispatch can fly, from the real planner.

A dispatch chooses among sorties it never plans one by one, so it needs the
cost of every leg it might fly: truck stop -> balcony, balcony -> balcony,
balcony -> truck stop. Each leg is planned once with the product planner
(funnel RRT* on the python-fcl world, ``gcs.planning``), from the stop's
takeoff point or a balcony's approach point to the next approach point, the
straight balcony approaches added as ``plan_route`` does. A balcony pair is
planned once and flown back along the reversed path (the planner's paths are
symmetric in a static city); each direction is costed on its own (wind,
climb and descent differ).

Costs are the mission builder's to the item (``gcs.mission.builder``): the
leg's polyline and segment kinds exactly as the built mission splits them
(the takeoff from the pad belongs to the first leg, the landing to the
last), the balcony's hold and ``stop_overhead_s`` at the end of a delivery
leg, :meth:`protocol.flight_model.FlightModel.predict` in the forecast wind.
Time does not depend on the mass; energy is predicted empty and with the
full payload limit on board, and :meth:`LegTable.energy_wh` interpolates
between the two (hover power grows like m^1.5, so the chord is above the
curve: conservative by < 0.2 % here). Sorties the dispatch keeps are built
into real missions and predicted exactly.

Only the legs that matter are planned: two balconies whose parcels together
exceed the payload limit never follow each other in a sortie, so their pair is
left out (about half the pairs with parcels of 0.05-0.15 kg and a 0.2 kg limit).

Cached in memory and on disk (one JSON file per key: the scenario's city,
balconies, parcels, limits, pack, wind and the planner settings; truck stops
are entries within it, so a new stop plans only its own legs).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gcs.mission.builder import MissionConfig
from gcs.planning.collision_world import CollisionWorld
from gcs.planning.funnel_rrt_star import FunnelRRTStar, PlannerConfig, PlanningError, UnreachableError
from gcs.planning.route import PlannedLeg, find_approach_point
from protocol.flight_model import FlightModel
from protocol.scenario import Scenario

Point = tuple[float, float, float]
CACHE_VERSION = 1


@dataclass(frozen=True)
class LegSettings:
    """How legs are planned (part of the cache key)."""

    seed: int = 1
    time_limit_s: float = 30.0
    """Planner wall-time limit per leg."""
    candidates: int = 3
    """Paths planned per leg (fresh seeds); the one of least predicted energy is kept, as
    ``gcs.mission.delivery_plan.plan_mission`` keeps its least-energy route (one seed's path
    may climb over a block where another goes round it: up to 2x the time)."""

    def __post_init__(self) -> None:
        if self.candidates < 1:
            raise ValueError(f"LegSettings.candidates = {self.candidates}: need at least one")


@dataclass(frozen=True)
class Leg:
    """One directed leg: its waypoints (start first) and what flying it costs."""

    waypoints_m: tuple[Point, ...]
    time_s: float
    energy_empty_wh: float
    energy_full_wh: float
    """With the payload limit on board."""
    planning_time_s: float = 0.0


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/gcs/legs`` (``~/.cache/gcs/legs``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "gcs" / "legs"


def stop_key(p: Sequence[float]) -> str:
    return "S@" + ",".join(f"{float(v):.3f}" for v in p)


def table_key(scenario: Scenario, settings: LegSettings, model: FlightModel) -> str:
    """Hash of everything a leg's geometry and cost depend on (the truck stops excluded)."""
    parts = {
        "v": CACHE_VERSION,
        "obstacles": repr(scenario.obstacles),
        "bounds": repr(scenario.bounds),
        "limits": repr(scenario.limits),
        "battery": repr(scenario.battery),
        "pad": repr((scenario.truck.pad_size_m, scenario.truck.pads_m)),
        "targets": [(t.name, t.position_m, t.parcel_kg) for t in scenario.targets],
        "wind": repr(scenario.wind),
        "model": repr(model),
        "settings": repr(settings),
        "hold_s": MissionConfig().hold_s,
    }
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:24]


@dataclass
class LegTable:
    """Directed legs between named stops: balconies by target name, truck stops by :func:`stop_key`."""

    scenario: Scenario
    model: FlightModel
    legs: dict[tuple[str, str], Leg] = field(default_factory=dict)
    fill_s: float = 0.0
    """Wall time spent planning and costing legs not found in the cache."""
    planned: int = 0
    """Legs planned (not from the cache) when the table was last extended."""
    cached: int = 0

    @property
    def payload_limit_kg(self) -> float:
        return self.scenario.payload_limit_kg

    def leg(self, a: str, b: str) -> Leg:
        return self.legs[(a, b)]

    def has(self, a: str, b: str) -> bool:
        """False for a balcony pair whose parcels never fit in one sortie (not planned)."""
        return (a, b) in self.legs

    def time_s(self, a: str, b: str) -> float:
        return self.legs[(a, b)].time_s

    def energy_wh(self, a: str, b: str, payload_kg: float) -> float:
        """Interpolated between empty and the payload limit (module docstring)."""
        leg = self.legs[(a, b)]
        f = payload_kg / self.payload_limit_kg if self.payload_limit_kg > 0 else 0.0
        return leg.energy_empty_wh + f * (leg.energy_full_wh - leg.energy_empty_wh)

    def planned_leg(self, a: str, b: str, name: str) -> PlannedLeg:
        """The leg as ``gcs.planning.route.PlannedLeg`` (for the mission builder)."""
        from gcs.planning.funnel_rrt_star import LegStats

        leg = self.legs[(a, b)]
        wp = np.asarray(leg.waypoints_m, float)
        length = float(np.linalg.norm(np.diff(wp, axis=0), axis=1).sum())
        stats = LegStats(iterations=0, tree_nodes=0, planning_time_s=leg.planning_time_s,
                         path_length_m=length, straight_length_m=float(np.linalg.norm(wp[-1] - wp[0])),
                         min_clearance_m=float("nan"), attempts=0, method="leg table")
        return PlannedLeg(name, tuple(wp[0]), tuple(wp[-1]), wp, stats)


def _leg_cost(model: FlightModel, scenario: Scenario, wp: np.ndarray, kind: str, truck: Point | None,
              payload_kg: float) -> tuple[float, float]:
    """(time_s, energy_wh) of one leg as the mission builder splits and predicts it."""
    lim = scenario.limits
    hold = MissionConfig().hold_s + model.stop_overhead_s
    if kind == "out":  # pad -> takeoff point -> ... -> balcony
        pts = np.vstack([np.asarray(truck, float), wp])
        kinds = ["takeoff"] + ["path"] * (len(wp) - 1)
    elif kind == "between":
        pts, kinds, = wp, ["path"] * (len(wp) - 1)
    else:  # balcony -> ... -> above the pad, land
        pts = np.vstack([wp, np.asarray(truck, float)])
        kinds = ["path"] * (len(wp) - 1) + ["land"]
        hold = 0.0
    return model.predict(pts, kinds, lim.cruise_speed_mps, hold, payload_kg)


def _make_leg(model, scenario, wp, kind, truck, planning_s) -> Leg:
    t, e0 = _leg_cost(model, scenario, wp, kind, truck, 0.0)
    _, e1 = _leg_cost(model, scenario, wp, kind, truck, scenario.payload_limit_kg)
    return Leg(tuple(tuple(float(v) for v in p) for p in wp), t, e0, e1, planning_s)


def truck_at(scenario: Scenario, stop_m: Sequence[float]) -> Scenario:
    """The scenario with the truck standing at ``stop_m`` (its pads, column, holding points along)."""
    truck = dataclasses.replace(scenario.truck, position_m=tuple(float(v) for v in stop_m))
    return dataclasses.replace(scenario, truck=truck)


def build_leg_table(scenario: Scenario, stops_m: Sequence[Sequence[float]],
                    settings: LegSettings | None = None, cache_dir: Path | None = None,
                    memory: dict | None = None, log: Callable[[str], None] | None = None) -> LegTable:
    """Every leg between the truck stops ``stops_m`` and the balconies, and between balconies.

    ``cache_dir`` None: no disk cache; ``memory`` a dict kept by the caller (key -> legs)."""
    settings = settings or LegSettings()
    model = FlightModel.for_scenario(scenario)
    key = table_key(scenario, settings, model)
    legs: dict[tuple[str, str], Leg] = {}
    if memory is not None and key in memory:
        legs = memory[key]
    path = Path(cache_dir) / f"legs-{key}.json" if cache_dir is not None else None
    if not legs and path is not None and path.is_file():
        try:
            legs = _read(path)
        except (OSError, ValueError, KeyError, TypeError):
            legs = {}  # a damaged cache file is planned again and rewritten
    table = LegTable(scenario, model, dict(legs))
    need = _needed(scenario, stops_m)
    missing = [n for n in need if n not in table.legs]
    table.cached = len(need) - len(missing)
    if missing:
        t0 = time.perf_counter()
        _fill(table, scenario, stops_m, missing, settings)
        table.fill_s = time.perf_counter() - t0
        table.planned = len(missing)
        if log is not None:
            log(f"leg table: planned {len(missing)} legs in {table.fill_s:.1f} s "
                f"({table.cached} from the cache)")
        if path is not None:
            _write(path, table.legs)
    if memory is not None:
        memory[key] = table.legs
    return table


def pair_matters(scenario: Scenario, a, b) -> bool:
    """Two balconies can follow each other in a sortie only when their parcels fit together."""
    return a.parcel_kg + b.parcel_kg <= scenario.payload_limit_kg + 1e-9


def _needed(scenario: Scenario, stops_m) -> list[tuple[str, str]]:
    """The legs that matter: every stop <-> balcony, and balcony pairs whose parcels fit together."""
    names = [t.name for t in scenario.targets]
    out = [(a.name, b.name) for a in scenario.targets for b in scenario.targets
           if a.name != b.name and pair_matters(scenario, a, b)]
    for s in stops_m:
        k = stop_key(s)
        out += [(k, n) for n in names] + [(n, k) for n in names]
    return out


def _fill(table: LegTable, scenario: Scenario, stops_m, missing, settings: LegSettings) -> None:
    lim = scenario.limits
    balcony_r = lim.vehicle_radius_m + lim.balcony_margin_m
    world = CollisionWorld.from_scenario(scenario)
    config = PlannerConfig(time_limit_s=settings.time_limit_s)
    planner = FunnelRRTStar(world, config)
    names = [t.name for t in scenario.targets]
    index = {n: i for i, n in enumerate(names)}
    pos = {t.name: tuple(map(float, t.position_m)) for t in scenario.targets}
    approach = {}
    for t in scenario.targets:
        try:
            approach[t.name] = find_approach_point(world, t.position_m, lim.approach_distance_m, balcony_r)
        except PlanningError as e:
            raise PlanningError(f"target {t.name}: {e}") from None
    todo = set(missing)
    model = table.model

    def plan(pl: FunnelRRTStar, a: Point, b: Point, seed_key: list[int], what: str):
        """``settings.candidates`` paths a -> b (seeded by the leg), each (waypoints, planning s)."""
        out = []
        for c in range(settings.candidates):
            rng = np.random.default_rng([settings.seed, c, *seed_key])
            t0 = time.perf_counter()
            try:
                p = pl.plan(a, b, seed=rng)
            except (UnreachableError, PlanningError) as e:
                raise PlanningError(f"leg {what}: {e}") from None
            out.append((np.asarray(p.waypoints, float), time.perf_counter() - t0))
        return out

    def best(legs: list[Leg]) -> Leg:
        return min(legs, key=lambda g: (g.energy_full_wh, g.time_s))

    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if (a, b) not in todo and (b, a) not in todo:  # cached, or the parcels never fit together
                continue
            paths = plan(planner, approach[a], approach[b], [index[a], index[b]], f"{a}->{b}")
            there, back = [], []
            for mid, dt in paths:
                wp = np.vstack([pos[a], mid, pos[b]])
                there.append(_make_leg(model, scenario, wp, "between", None, dt))
                back.append(_make_leg(model, scenario, wp[::-1].copy(), "between", None, dt))
            table.legs[(a, b)] = best(there)
            table.legs[(b, a)] = best(back)
    for s in stops_m:
        k = stop_key(s)
        if not any((k, n) in todo or (n, k) in todo for n in names):
            continue
        at = truck_at(scenario, s)
        pl = FunnelRRTStar(CollisionWorld.from_scenario(at), config)
        truck = tuple(float(v) for v in s)
        takeoff = (truck[0], truck[1], truck[2] + lim.takeoff_altitude_m)
        sk = [int(round(v * 1000)) % (2**31) for v in truck]
        for n in names:
            paths = plan(pl, takeoff, approach[n], [*sk, index[n]], f"truck stop {list(truck)} -> {n}")
            out, back = [], []
            for mid, dt in paths:
                wp = np.vstack([mid, pos[n]])
                out.append(_make_leg(model, at, wp, "out", truck, dt))
                back.append(_make_leg(model, at, wp[::-1].copy(), "back", truck, dt))
            table.legs[(k, n)] = best(out)
            table.legs[(n, k)] = best(back)


def _read(path: Path) -> dict[tuple[str, str], Leg]:
    data = json.loads(path.read_text())
    if data.get("version") != CACHE_VERSION:
        return {}
    return {(d["a"], d["b"]): Leg(tuple(tuple(p) for p in d["waypoints_m"]), d["time_s"],
                                  d["energy_empty_wh"], d["energy_full_wh"], d.get("planning_time_s", 0.0))
            for d in data["legs"]}


def _write(path: Path, legs: dict[tuple[str, str], Leg]) -> None:
    """Atomically (a reader never sees half a file)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = [{"a": a, "b": b, **dataclasses.asdict(leg)} for (a, b), leg in legs.items()]
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps({"version": CACHE_VERSION, "legs": rows}))
    tmp.replace(path)


__all__ = ["Leg", "LegSettings", "LegTable", "build_leg_table", "default_cache_dir", "stop_key",
           "table_key", "truck_at"]
