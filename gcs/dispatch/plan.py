"""A dispatch: per drone its sorties in flying order, their parcels, predicted times and energies.

Two ways to choose the sorties, both from the same leg table
(:mod:`gcs.dispatch.legs`), both built into real missions by the mission
builder and predicted exactly (the parcels on board per leg):

* ``in-order`` (the baseline): the delivery order cut greedily into sorties
  (:func:`gcs.mission.sorties.plan_sorties`, the payload and the usable pack
  with its reserve), each free drone taking the next sortie in line;
* ``optimised``: the capacitated multi-trip routing problem of
  :mod:`gcs.dispatch.solver`, started from the baseline; should its exact
  prediction come out worse than the baseline's, the baseline is kept (and
  the dispatch says so).

The schedule: a drone is ready at 0 and again ``pack_swap_s`` after each
landing; a sortie takes off when its drone is ready, later only to meet a
window's earliest release (waiting on the truck). The makespan runs to the
last landing's pack swap done (as ``gcs.fleet.planner.FleetPlan``). The
fleet plan on top (column, holding points, deconfliction) may add waits.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from gcs.dispatch.legs import LegTable, stop_key, truck_at
from gcs.dispatch.solver import RoutingProblem, SolverSettings, solve, solve_trips
from gcs.fleet.assignment import assign_sorties
from gcs.mission.builder import build_mission, usable_energy_wh
from gcs.mission.sorties import Sortie, SortieError, plan_sorties
from gcs.planning.route import RoutePlan
from protocol.scenario import Scenario, Target

DISPATCHES = ("optimised", "in-order")


@dataclass(frozen=True)
class ScheduledSortie:
    drone: int
    """0-based."""
    sortie: Sortie
    takeoff_s: float
    landed_s: float
    releases_s: tuple[float, ...]
    """Absolute predicted release time per parcel, in the sortie's order."""


@dataclass(frozen=True)
class Dispatch:
    mode: str
    stop_m: tuple[float, float, float]
    n_drones: int
    flights: tuple[ScheduledSortie, ...]
    pack_swap_s: float
    solve_s: float = 0.0
    note: str = ""

    @property
    def makespan_s(self) -> float:
        if not self.flights:
            return 0.0
        return max(f.landed_s for f in self.flights) + self.pack_swap_s

    @property
    def sum_delivery_s(self) -> float:
        return sum(sum(f.releases_s) for f in self.flights)

    @property
    def sorties(self) -> list[Sortie]:
        return [f.sortie for f in sorted(self.flights, key=lambda f: f.sortie.index)]

    def queues(self) -> list[list[Sortie]]:
        """Per drone its sorties in flying order (``gcs.fleet.planner``'s assignment contract)."""
        return [[f.sortie for f in self.flights if f.drone == d] for d in range(self.n_drones)]

    def window_misses(self, scenario: Scenario) -> list[str]:
        by_name = {t.name: t for t in scenario.targets}
        out = []
        for f in self.flights:
            for t, r in zip(f.sortie.targets, f.releases_s, strict=True):
                w = by_name[t.name].window_s
                if w is not None and not (w[0] - 1e-6 <= r <= w[1] + 1e-6):
                    out.append(f"{t.name} released at {r:.0f} s, window [{w[0]:g}, {w[1]:g}] s")
        return out


def sortie_from_table(scenario: Scenario, table: LegTable, stop_m, targets: Sequence[Target],
                      index: int) -> Sortie:
    """The sortie stop -> targets -> stop, its legs from the table, built and predicted exactly."""
    at = truck_at(scenario, stop_m)
    k = stop_key(stop_m)
    names = [k, *(t.name for t in targets), k]
    legs = tuple(table.planned_leg(a, b, f"{'S' if a == k else a}->{'S' if b == k else b}")
                 for a, b in zip(names[:-1], names[1:], strict=True))
    lim = at.limits
    truck = tuple(float(v) for v in stop_m)
    route = RoutePlan(legs, (truck[0], truck[1], truck[2] + lim.takeoff_altitude_m), truck,
                      lim.safety_margin_m, lim.vehicle_radius_m, lim.vehicle_radius_m + lim.balcony_margin_m)
    sub = dataclasses.replace(at, targets=tuple(targets))
    mission, preds = build_mission(sub, route, check_budget=False)
    return Sortie(index, tuple(targets), route, mission, tuple(preds), 0)


def schedule(scenario: Scenario, mode: str, stop_m, n_drones: int, per_drone: Sequence[Sequence[Sortie]],
             solve_s: float = 0.0, note: str = "") -> Dispatch:
    """Times of each drone's sorties flown in order (module docstring)."""
    swap = scenario.truck.pack_swap_s
    by_name = {t.name: t for t in scenario.targets}
    flights = []
    for d, queue in enumerate(per_drone):
        ready = 0.0
        for s in queue:
            offs = np.cumsum([p.time_s for p in s.predictions])[:len(s.targets)]
            start = ready
            for t, off in zip(s.targets, offs, strict=True):
                w = by_name[t.name].window_s
                if w is not None:
                    start = max(start, w[0] - float(off))
            flights.append(ScheduledSortie(d, s, start, start + s.time_s,
                                           tuple(start + float(o) for o in offs)))
            ready = start + s.time_s + swap
    flights.sort(key=lambda f: (f.takeoff_s, f.drone))
    return Dispatch(mode, tuple(float(v) for v in stop_m), n_drones, tuple(flights), swap, solve_s, note)


def in_order(scenario: Scenario, table: LegTable, stop_m, n_drones: int) -> Dispatch:
    """The baseline: delivery order cut greedily into sorties, the next sortie to the drone free first."""
    t0 = time.perf_counter()

    def plan(sub, _round):
        s = sortie_from_table(scenario, table, stop_m, sub.targets, 0)
        return s.route, s.mission, list(s.predictions), 0

    try:
        cut = plan_sorties(truck_at(scenario, stop_m), plan)
    except SortieError as e:
        raise SortieError(f"truck stop {list(stop_m)}: {e}") from None
    sorties = [sortie_from_table(scenario, table, stop_m, s.targets, s.index) for s in cut]
    ready = [0.0] * n_drones
    queues: list[list[Sortie]] = [[] for _ in range(n_drones)]
    for s in sorties:
        d = min(range(n_drones), key=lambda i: (ready[i], i))
        queues[d].append(s)
        ready[d] += s.time_s + scenario.truck.pack_swap_s
    # windows may delay a takeoff: the real schedule decides
    return schedule(scenario, "in-order", stop_m, n_drones, queues, time.perf_counter() - t0)


def routing_problem(scenario: Scenario, table: LegTable, stop_m, n_drones: int) -> RoutingProblem:
    k = stop_key(stop_m)
    names = [k, *(t.name for t in scenario.targets)]
    n = len(names)
    # a pair left out of the table (gcs.dispatch.legs.useful_pairs) is never flown: a time of
    # FORBIDDEN_S or more removes the arc from the routing model (gcs.dispatch.solver)
    big = (1e6, 1e6, 1e6)

    def cost(a, b):
        if a == b:
            return (0.0, 0.0, 0.0)
        if not table.has(a, b):
            return big
        leg = table.leg(a, b)
        return (leg.time_s, leg.energy_empty_wh, leg.energy_full_wh)

    c = [[cost(a, b) for b in names] for a in names]
    time_s = [[x[0] for x in row] for row in c]
    e0 = [[x[1] for x in row] for row in c]
    e1 = [[x[2] for x in row] for row in c]
    assert len(time_s) == n
    return RoutingProblem(time_s, e0, e1, [t.parcel_kg for t in scenario.targets], scenario.payload_limit_kg,
                          usable_energy_wh(scenario), scenario.truck.pack_swap_s, n_drones,
                          [t.window_s for t in scenario.targets])


def optimised(scenario: Scenario, table: LegTable, stop_m, n_drones: int,
              settings: SolverSettings | None = None, baseline: Dispatch | None = None) -> Dispatch:
    """The routing solver's dispatch (module docstring); never worse than the baseline.

    Makespan without time windows: the trips of least total work
    (:func:`gcs.dispatch.solver.solve_trips`, half the time limit) shared out to
    the drones by the fleet's balancing rule (:func:`gcs.fleet.assignment.assign_sorties`),
    then the multi-trip makespan model started from that (the other half). With windows
    or the sum objective: the multi-trip model started from the baseline."""
    settings = settings or SolverSettings()
    base = baseline or in_order(scenario, table, stop_m, n_drones)
    problem = routing_problem(scenario, table, stop_m, n_drones)
    index = {t.name: i + 1 for i, t in enumerate(scenario.targets)}
    windows = any(t.window_s is not None for t in scenario.targets)
    t0 = time.perf_counter()
    tried = [base]
    initial = [[[index[t.name] for t in s.targets] for s in q] for q in base.queues()]
    if settings.objective == "makespan" and not windows:
        half = dataclasses.replace(settings, time_limit_s=settings.time_limit_s / 2)
        flat = [trip for q in initial for trip in q]
        trips = solve_trips(problem, half, flat)
        sorties = [s for trip in trips for s in _fitted(scenario, table, stop_m,
                                                           [scenario.targets[j - 1] for j in trip])]
        sorties = [dataclasses.replace(s, index=i) for i, s in enumerate(sorties, start=1)]
        queues = assign_sorties(sorties, n_drones, list(range(n_drones)), scenario.truck.pack_swap_s)
        shared = schedule(scenario, "optimised", stop_m, n_drones, queues)
        tried.append(shared)
        initial = [[[index[t.name] for t in s.targets] for s in q] for q in queues]
        settings = half
    routes = solve(problem, settings, initial)
    queues = []
    for drone in routes:
        q = []
        for trip in drone:
            q += _fitted(scenario, table, stop_m, [scenario.targets[j - 1] for j in trip])
        queues.append(q)
    tried.append(schedule(scenario, "optimised", stop_m, n_drones, queues))
    solve_s = time.perf_counter() - t0
    usable = usable_energy_wh(scenario)

    def score(x: Dispatch):
        bad = any(f.sortie.energy_wh > usable + 1e-9 for f in x.flights) or bool(x.window_misses(scenario))
        main = x.makespan_s if settings.objective == "makespan" else x.sum_delivery_s
        return (bad, main, x.sum_delivery_s)

    best = min(tried, key=score)
    if best is base:
        return dataclasses.replace(base, mode="optimised", solve_s=solve_s,
                                   note="the solver found nothing better: the in-order dispatch kept")
    return dataclasses.replace(_renumbered(scenario, best), solve_s=solve_s)


def _fitted(scenario: Scenario, table: LegTable, stop_m, targets: list[Target]) -> list[Sortie]:
    """The trip as one sortie, or (its exact prediction over the usable pack: the solver's
    energy is an estimate) its balconies cut again in the trip's order as the baseline cuts."""
    s = sortie_from_table(scenario, table, stop_m, targets, 0)
    if s.energy_wh <= usable_energy_wh(scenario):
        return [s]

    def plan(sub, _round):
        t = sortie_from_table(scenario, table, stop_m, sub.targets, 0)
        return t.route, t.mission, list(t.predictions), 0

    sub = dataclasses.replace(truck_at(scenario, stop_m), targets=tuple(targets))
    return [sortie_from_table(scenario, table, stop_m, c.targets, 0) for c in plan_sorties(sub, plan)]


def _renumbered(scenario: Scenario, d: Dispatch) -> Dispatch:
    flights = []
    for i, f in enumerate(d.flights, start=1):  # flights are sorted by takeoff
        flights.append(dataclasses.replace(f, sortie=dataclasses.replace(f.sortie, index=i)))
    return dataclasses.replace(d, flights=tuple(flights))


def dispatch(scenario: Scenario, table: LegTable, stop_m, n_drones: int, mode: str,
             settings: SolverSettings | None = None) -> Dispatch:
    if mode not in DISPATCHES:
        raise ValueError(f"dispatch {mode!r}: expected one of {', '.join(DISPATCHES)}")
    base = in_order(scenario, table, stop_m, n_drones)
    return base if mode == "in-order" else optimised(scenario, table, stop_m, n_drones, settings, base)


def dispatch_table(scenario: Scenario, d: Dispatch) -> tuple[str, dict]:
    """Per drone: its sorties, parcels, predicted times and energies; the stop and the totals."""
    usable = usable_energy_wh(scenario)
    head = (f"{'drone':>5} {'pad':>3} {'sortie':>6} {'parcels':<22} {'kg':>5} {'takeoff s':>9} "
            f"{'landed s':>9} {'flight s':>8} {'Wh':>6} {'of usable':>9}")
    lines = [f"dispatch {d.mode}: {len(d.flights)} sorties on {d.n_drones} drone(s), truck stop "
             f"{_fmt(d.stop_m)}" + (f" ({d.note})" if d.note else ""), head, "-" * len(head)]
    rows = []
    for drone in range(d.n_drones):
        for f in [f for f in d.flights if f.drone == drone]:
            s = f.sortie
            names = " ".join(t.name for t in s.targets)
            lines.append(f"{drone + 1:>5} {drone:>3} {s.index:>6} {names:<22} {s.payload_kg:5.2f} "
                         f"{f.takeoff_s:9.0f} {f.landed_s:9.0f} {s.time_s:8.0f} {s.energy_wh:6.2f} "
                         f"{100 * s.energy_wh / usable:8.0f}%")
            rows.append({"drone": drone + 1, "sortie": s.index, "pad": drone,
                         "targets": [t.name for t in s.targets], "payload_kg": s.payload_kg,
                         "takeoff_s": f.takeoff_s, "landed_s": f.landed_s, "predicted_time_s": s.time_s,
                         "predicted_energy_wh": s.energy_wh, "releases_s": list(f.releases_s)})
    lines.append("-" * len(head))
    lines.append(f"makespan {d.makespan_s:.0f} s (last landing + {d.pack_swap_s:g} s pack swap), "
                 f"sum of delivery times {d.sum_delivery_s:.0f} s, usable pack {usable:.1f} Wh "
                 f"({scenario.limits.battery_reserve_pct:g} % reserve), solve {d.solve_s:.2f} s")
    misses = d.window_misses(scenario)
    if misses:
        lines.append("time windows missed: " + "; ".join(misses))
    data = {"dispatch": d.mode, "stop_m": list(d.stop_m), "n_drones": d.n_drones, "sorties": rows,
            "makespan_s": d.makespan_s, "sum_delivery_s": d.sum_delivery_s, "solve_s": d.solve_s,
            "usable_energy_wh": usable, "window_misses": misses, "note": d.note}
    return "\n".join(lines), data


def _fmt(p) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in p) + ")"


Log = Callable[[str], None]

__all__ = ["DISPATCHES", "Dispatch", "ScheduledSortie", "dispatch", "dispatch_table", "in_order", "optimised",
           "routing_problem", "schedule", "sortie_from_table"]
