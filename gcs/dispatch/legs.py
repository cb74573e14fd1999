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

Only the legs that can be used are planned (:func:`useful_pairs`): two
balconies whose parcels together exceed the payload limit never follow each
other in a sortie, nor two whose sortie stop -> a -> b -> stop cannot fit the
usable pack even along straight lines at the flight model's least energy per
metre (:func:`pair_energy_bound_wh`, a true lower bound of any planned path);
above ``LegSettings.neighbours_above`` balconies, only each balcony's
``neighbours`` nearest (and its delivery-order neighbours, which the in-order
baseline flies). A leg not planned is no arc of the routing model
(``gcs.dispatch.solver``): never guessed, never flown. Per leg, no further
candidate once one path is within ``straight_ratio`` of the straight line.
The legs are planned in a process pool (one worker per core, the python-fcl
world built once per worker); results do not depend on the worker count.

Cached in memory and on disk (one JSON file per key: the scenario's city,
balconies, parcels, limits, pack, wind and the planner settings; truck stops
are entries within it, so a new stop plans only its own legs).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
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
    straight_ratio: float = 1.05
    """No further candidates once one path is at most this times the straight line between its
    ends (another seed can then save at most that much length)."""
    neighbours: int | None = 10
    """With more than ``neighbours_above`` balconies, balcony pairs are planned only between each
    balcony's k nearest (:func:`useful_pairs`); None: every pair that can be flown. Not part of
    the cache key (it chooses legs, not their costs)."""
    neighbours_above: int = 30
    """Up to this many balconies every pair that can be flown is planned (20 balconies: 384 legs,
    k = 10 would cost 0.6 % of the one-drone makespan there, docs/DISPATCH.md)."""

    def __post_init__(self) -> None:
        if self.candidates < 1:
            raise ValueError(f"LegSettings.candidates = {self.candidates}: need at least one")
        if not self.straight_ratio >= 1.0:
            raise ValueError(f"LegSettings.straight_ratio = {self.straight_ratio}: must be at least 1")
        if self.neighbours is not None and self.neighbours < 1:
            raise ValueError(f"LegSettings.neighbours = {self.neighbours}: need at least one (or None: all)")
        if self.neighbours_above < 0:
            raise ValueError(f"LegSettings.neighbours_above = {self.neighbours_above}: must not be negative")

    def neighbours_for(self, balconies: int) -> int | None:
        """The k of :func:`useful_pairs` for a scenario with this many balconies (None: all pairs)."""
        return self.neighbours if balconies > self.neighbours_above else None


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
        "settings": repr(dataclasses.replace(settings, neighbours=None, neighbours_above=0)),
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
        """False for a leg not planned (:func:`useful_pairs`): a dispatch never flies it."""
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
                    memory: dict | None = None, log: Callable[[str], None] | None = None,
                    workers: int | None = None) -> LegTable:
    """Every leg between the truck stops ``stops_m`` and the balconies, and between the balconies
    of every useful pair (:func:`useful_pairs`).

    ``cache_dir`` None: no disk cache; ``memory`` a dict kept by the caller (key -> legs);
    ``workers``: processes planning legs (None: one per core, 1: this process only)."""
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
    need = _needed(scenario, stops_m, settings.neighbours_for(len(scenario.targets)), model)
    missing = [n for n in need if n not in table.legs]
    table.cached = len(need) - len(missing)
    if missing:
        t0 = time.perf_counter()
        _fill(table, scenario, stops_m, missing, settings, workers)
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


@functools.lru_cache(maxsize=32)
def min_path_energy_per_m_wh(model: FlightModel, cruise_speed_mps: float, payload_limit_kg: float) -> float:
    """A lower bound of the energy per metre of any "path" segment the flight model predicts.

    A segment of length ``L`` in direction ``u`` is flown at the speed ``s(u) <= cruise`` the
    vertical limits allow, so it costs ``P(s u) L / s``; the least of ``P(s u) / s`` over
    directions on a 3-degree grid of the sphere plus the two elevations where a vertical limit
    starts to slow the segment (the least is at the descent one: a shallow glide at cruise
    speed), for the vehicle empty and with the payload limit, times :data:`LOWER_BOUND_MARGIN`
    (on that grid the least is within 0.01 % of a 0.25-degree grid's). Corners and
    accelerations only add."""
    best = math.inf
    lim = FlightModel.path_segment_time_s
    kinks = [-math.asin(min(1.0, model.descent_speed_mps / cruise_speed_mps)),
             math.asin(min(1.0, model.climb_speed_mps / cruise_speed_mps))]
    for az in np.radians(np.arange(0.0, 360.0, 3.0)):
        for el in [*np.radians(np.arange(-90.0, 90.1, 3.0)), *kinks]:
            u = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
            speed = 1.0 / lim(model, (0.0, 0.0, 0.0), u, cruise_speed_mps)
            for m in (0.0, payload_limit_kg):
                best = min(best, model.power_w(model.empty_mass_kg + m, speed * u) / speed)
    return LOWER_BOUND_MARGIN * best / 3600.0


LOWER_BOUND_MARGIN = 0.95
"""Below the grid minimum of :func:`min_path_energy_per_m_wh` (documented in docs/DISPATCH.md)."""


def pair_energy_bound_wh(scenario: Scenario, model: FlightModel, stop_m: Sequence[float], a: Point, b: Point,
                         per_m_wh: float) -> float:
    """A lower bound of the energy of the sortie stop -> a -> b -> stop, whatever paths it flies.

    The takeoff and the landing (vertical, predicted empty: power grows with the mass), two
    balcony holds at the empty hover power, and :func:`min_path_energy_per_m_wh` times the
    straight-line lengths takeoff point -> a -> b -> takeoff point (any path is at least that
    long; a sortie through more balconies only adds by the triangle inequality)."""
    lim = scenario.limits
    stop = tuple(float(v) for v in stop_m)
    top = np.asarray(stop) + np.array([0.0, 0.0, lim.takeoff_altitude_m])
    a_, b_ = np.asarray(a, float), np.asarray(b, float)
    length = float(np.linalg.norm(a_ - top) + np.linalg.norm(b_ - a_) + np.linalg.norm(top - b_))
    return _fixed_sortie_wh(model, stop, lim.takeoff_altitude_m, lim.cruise_speed_mps) + per_m_wh * length


@functools.lru_cache(maxsize=256)
def _fixed_sortie_wh(model: FlightModel, stop: Point, takeoff_altitude_m: float,
                     cruise_speed_mps: float) -> float:
    """The takeoff, the landing and two balcony holds of :func:`pair_energy_bound_wh` (per stop)."""
    truck = np.asarray(stop, float)
    top = truck + np.array([0.0, 0.0, takeoff_altitude_m])
    _, e_up = model.predict(np.vstack([truck, top]), ["takeoff"], cruise_speed_mps)
    _, e_down = model.predict(np.vstack([top, truck]), ["land"], cruise_speed_mps)
    hold_wh = 2.0 * (MissionConfig().hold_s + model.stop_overhead_s) * model.hover_power_w() / 3600.0
    return e_up + e_down + hold_wh


def useful_pairs(scenario: Scenario, stops_m, neighbours: int | None = None,
                 model: FlightModel | None = None) -> set[tuple[str, str]]:
    """Unordered balcony pairs (name order as in the scenario) worth a leg (module docstring).

    Provably useless, never planned: the two parcels exceed the payload limit, or the lower
    bound :func:`pair_energy_bound_wh` of stop -> a -> b -> stop exceeds the usable pack (its
    reserve off) from every stop. Of the rest, with ``neighbours`` = k: a pair is kept when
    either balcony is among the other's k nearest (straight line), or the two follow each
    other in the delivery order (the in-order baseline flies those)."""
    from gcs.mission.builder import usable_energy_wh

    model = model or FlightModel.for_scenario(scenario)
    targets = list(scenario.targets)
    usable = usable_energy_wh(scenario)
    per_m = min_path_energy_per_m_wh(model, scenario.limits.cruise_speed_mps, scenario.payload_limit_kg)
    ok: set[tuple[int, int]] = set()
    for i, a in enumerate(targets):
        for j in range(i + 1, len(targets)):
            b = targets[j]
            if not pair_matters(scenario, a, b):
                continue
            if all(pair_energy_bound_wh(scenario, model, s, a.position_m, b.position_m, per_m) > usable
                   for s in stops_m):
                continue
            ok.add((i, j))
    if neighbours is not None:
        pos = np.array([t.position_m for t in targets], float)
        keep = {(i, i + 1) for i in range(len(targets) - 1)} & ok
        for i in range(len(targets)):
            cands = sorted((float(np.linalg.norm(pos[i] - pos[j])), j) for j in range(len(targets))
                           if j != i and (min(i, j), max(i, j)) in ok)
            keep |= {(min(i, j), max(i, j)) for _, j in cands[:neighbours]}
        ok = keep
    return {(targets[i].name, targets[j].name) for i, j in ok}


def _needed(scenario: Scenario, stops_m, neighbours: int | None = None,
            model: FlightModel | None = None) -> list[tuple[str, str]]:
    """The legs that matter: every stop <-> balcony, both directions of every useful pair."""
    names = [t.name for t in scenario.targets]
    pairs = useful_pairs(scenario, stops_m, neighbours, model)
    out = [(a, b) for a in names for b in names if (a, b) in pairs or (b, a) in pairs]
    for s in stops_m:
        k = stop_key(s)
        out += [(k, n) for n in names] + [(n, k) for n in names]
    return out


def path_detour_ratio(wp: np.ndarray) -> float:
    """Polyline length over the straight line between its ends."""
    straight = float(np.linalg.norm(wp[-1] - wp[0]))
    length = float(np.linalg.norm(np.diff(wp, axis=0), axis=1).sum())
    return length / straight if straight > 1e-9 else 1.0


class _LegPlanner:
    """Plans and costs one leg task (a balcony pair, or a stop and a balcony): the python-fcl
    world and the planner built once per process (per truck stop), reused for every task."""

    def __init__(self, scenario: Scenario, settings: LegSettings, model: FlightModel,
                 approach: dict[str, Point]) -> None:
        self.scenario, self.settings, self.model, self.approach = scenario, settings, model, approach
        self.config = PlannerConfig(time_limit_s=settings.time_limit_s)
        self.index = {t.name: i for i, t in enumerate(scenario.targets)}
        self.pos = {t.name: tuple(map(float, t.position_m)) for t in scenario.targets}
        self._planners: dict[str | None, FunnelRRTStar] = {}

    def planner(self, stop: Point | None) -> FunnelRRTStar:
        key = None if stop is None else stop_key(stop)
        if key not in self._planners:
            sc = self.scenario if stop is None else truck_at(self.scenario, stop)
            self._planners[key] = FunnelRRTStar(CollisionWorld.from_scenario(sc), self.config)
        return self._planners[key]

    def paths(self, pl: FunnelRRTStar, a: Point, b: Point, seed_key: list[int], what: str):
        """Up to ``settings.candidates`` paths a -> b (seeded by the leg), each (waypoints, planning s);
        no more once one is within ``settings.straight_ratio`` of the straight line."""
        out = []
        for c in range(self.settings.candidates):
            rng = np.random.default_rng([self.settings.seed, c, *seed_key])
            t0 = time.perf_counter()
            try:
                p = pl.plan(a, b, seed=rng)
            except (UnreachableError, PlanningError) as e:
                raise PlanningError(f"leg {what}: {e}") from None
            wp = np.asarray(p.waypoints, float)
            out.append((wp, time.perf_counter() - t0))
            if path_detour_ratio(wp) <= self.settings.straight_ratio:
                break
        return out

    def run(self, task: tuple) -> list[tuple[tuple[str, str], Leg]]:
        def best(legs: list[Leg]) -> Leg:
            return min(legs, key=lambda g: (g.energy_full_wh, g.time_s))

        sc, model, pos = self.scenario, self.model, self.pos
        if task[0] == "pair":
            _, a, b = task
            paths = self.paths(self.planner(None), self.approach[a], self.approach[b],
                               [self.index[a], self.index[b]], f"{a}->{b}")
            there, back = [], []
            for mid, dt in paths:
                wp = np.vstack([pos[a], mid, pos[b]])
                there.append(_make_leg(model, sc, wp, "between", None, dt))
                back.append(_make_leg(model, sc, wp[::-1].copy(), "between", None, dt))
            return [((a, b), best(there)), ((b, a), best(back))]
        _, truck, n = task
        lim = sc.limits
        at = truck_at(sc, truck)
        k = stop_key(truck)
        takeoff = (truck[0], truck[1], truck[2] + lim.takeoff_altitude_m)
        sk = [int(round(v * 1000)) % (2**31) for v in truck]
        paths = self.paths(self.planner(truck), takeoff, self.approach[n], [*sk, self.index[n]],
                           f"truck stop {list(truck)} -> {n}")
        out, back = [], []
        for mid, dt in paths:
            wp = np.vstack([mid, pos[n]])
            out.append(_make_leg(model, at, wp, "out", truck, dt))
            back.append(_make_leg(model, at, wp[::-1].copy(), "back", truck, dt))
        return [((k, n), best(out)), ((n, k), best(back))]


_worker: list[_LegPlanner] = []
"""The one leg planner of a pool worker process (set by its initializer; empty in the parent)."""


def _init_worker(planner: _LegPlanner) -> None:
    _worker.append(planner)
    planner.planner(None)  # the collision world built once, before the first task


def _run_task(task: tuple) -> list[tuple[tuple[str, str], Leg]]:
    return _worker[0].run(task)


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


PARALLEL_MIN_TASKS = 24
"""Fewer leg tasks than this are planned in this process (a pool costs more than it saves)."""


def _fill(table: LegTable, scenario: Scenario, stops_m, missing, settings: LegSettings,
          workers: int | None = None) -> None:
    lim = scenario.limits
    balcony_r = lim.vehicle_radius_m + lim.balcony_margin_m
    world = CollisionWorld.from_scenario(scenario)
    names = [t.name for t in scenario.targets]
    approach = {}
    for t in scenario.targets:
        try:
            approach[t.name] = find_approach_point(world, t.position_m, lim.approach_distance_m, balcony_r)
        except PlanningError as e:
            raise PlanningError(f"target {t.name}: {e}") from None
    todo = set(missing)
    tasks: list[tuple] = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if (a, b) in todo or (b, a) in todo:  # not cached, and useful
                tasks.append(("pair", a, b))
    for s in stops_m:
        truck = tuple(float(v) for v in s)
        k = stop_key(s)
        tasks += [("stop", truck, n) for n in names if (k, n) in todo or (n, k) in todo]
    leg_planner = _LegPlanner(scenario, settings, table.model, approach)
    w = min(default_workers() if workers is None else max(1, workers), len(tasks))
    if w <= 1 or len(tasks) < PARALLEL_MIN_TASKS:
        results = [leg_planner.run(t) for t in tasks]
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # fork: a worker starts with this process's python-fcl objects and imports, no pickling
        # of the scenario; "spawn" would re-import numpy, fcl and the planner per worker
        ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods()
                                          else "spawn")
        with ProcessPoolExecutor(w, mp_context=ctx, initializer=_init_worker,
                                 initargs=(leg_planner,)) as pool:
            # small chunks: the tasks take 1-100 ms, a big last chunk would keep one worker alone
            results = list(pool.map(_run_task, tasks, chunksize=max(1, len(tasks) // (32 * w))))
    for legs in results:
        for key, leg in legs:
            table.legs[key] = leg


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


__all__ = ["Leg", "LegSettings", "LegTable", "build_leg_table", "default_cache_dir", "default_workers",
           "min_path_energy_per_m_wh", "pair_energy_bound_wh", "path_detour_ratio", "stop_key", "table_key",
           "truck_at", "useful_pairs"]
