"""Sorties as a capacitated, multi-trip vehicle-routing problem, solved by OR-Tools' routing library.

Why OR-Tools (``ortools.constraint_solver``) and not PyVRP: the dispatch needs a
makespan objective over drones that each fly several trips in a row with a
pack swap between them, an energy budget per trip, and time windows; OR-Tools
states each of these directly (a global span cost, dimensions per trip,
side constraints between trips, cumul ranges), PyVRP has no makespan
objective. Both are well kept; OR-Tools is the one that says the problem as it is.

The model (pure logic: numbers in, routes out):

* node 0 is the truck stop, nodes 1..n the balconies;
* every drone has ``trips`` trip-vehicles flown one after the other: trip
  ``k + 1`` of a drone starts no earlier than trip ``k`` lands plus the pack
  swap (only when trip ``k + 1`` is flown; an unused trip costs nothing);
* payload dimension per trip (grams, at most the payload limit);
* energy dimension per trip (mWh, at most the usable pack: capacity minus the
  reserve). A leg's energy depends on the parcels still on board, which a
  routing dimension cannot know (it depends on the rest of the trip), so a leg
  into balcony ``j`` from ``i`` is costed with parcel ``j`` plus half of what
  else could still be aboard (the payload limit minus parcels ``i`` and ``j``),
  a leg back to the truck empty. That is an estimate, not a bound: the
  dispatch predicts every kept sortie exactly and cuts one that misses the
  pack again (``gcs.dispatch.plan``), so no flown sortie exceeds it;
* time dimension (0.1 s): a leg's time ends with the balcony's hold and stop,
  i.e. when the parcel is released; no waiting in the air (a drone waits for
  a window on the truck, by taking off later); a window bounds the release;
* objective: the makespan (the global span of the time dimension, flight
  time as a tie-break) or the sum of release times.

The search starts from ``initial`` routes when given (the in-order baseline),
so the answer is never worse than it in the solver's own terms.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

from ortools.constraint_solver import pywrapcp, routing_enums_pb2

OBJECTIVES = ("makespan", "sum")
TIME_UNIT_S = 0.1
FORBIDDEN_S = 1e5
"""A leg this long or longer is one never to fly (a pair left out of the leg table)."""
ENERGY_UNIT_WH = 0.001


class DispatchSolveError(ValueError):
    """The routing problem has no solution as posed; the message says why."""


@dataclass(frozen=True)
class RoutingProblem:
    """One truck stop, ``n`` balconies (index 1..n; 0 is the stop)."""

    time_s: Sequence[Sequence[float]]
    """(n+1) x (n+1) leg times, releases included."""
    energy_empty_wh: Sequence[Sequence[float]]
    energy_full_wh: Sequence[Sequence[float]]
    """(n+1) x (n+1) leg energies empty and with the payload limit on board."""
    parcel_kg: Sequence[float]
    """n parcels (balcony 1 first)."""
    payload_limit_kg: float
    usable_wh: float
    pack_swap_s: float
    n_drones: int
    windows_s: Sequence[tuple[float, float] | None] = ()
    """Per balcony (or empty: none)."""

    @property
    def n(self) -> int:
        return len(self.parcel_kg)


@dataclass(frozen=True)
class SolverSettings:
    objective: str = "makespan"
    time_limit_s: float = 5.0
    """Wall time of the guided local search, at most."""
    stall_s: float | None = 0.5
    """Stop the search once its best solution has not improved for this long: seconds of this
    process's CPU time (the search is single-threaded), so a loaded machine does not cut it
    short; None: always search for ``time_limit_s``."""
    trips_per_drone: int | None = None
    """None: enough for one parcel per trip shared evenly, plus two."""

    def __post_init__(self) -> None:
        if self.objective not in (*OBJECTIVES, "work"):
            raise ValueError(f"objective {self.objective!r}: expected one of {', '.join(OBJECTIVES)}")
        if not self.time_limit_s > 0:
            raise ValueError(f"time_limit_s = {self.time_limit_s}: must be positive")
        if self.stall_s is not None and not self.stall_s > 0:
            raise ValueError(f"stall_s = {self.stall_s}: must be positive (or None)")


def leg_energy_estimate_wh(p: RoutingProblem, i: int, j: int) -> float:
    """What leg i -> j is costed with in the energy dimension (see the module docstring)."""
    if j == 0:
        return p.energy_empty_wh[i][j]
    mi = p.parcel_kg[i - 1] if i > 0 else 0.0
    mj = p.parcel_kg[j - 1]
    on_board = mj + 0.5 * max(0.0, p.payload_limit_kg - mi - mj)
    f = on_board / p.payload_limit_kg if p.payload_limit_kg > 0 else 0.0
    return p.energy_empty_wh[i][j] + f * (p.energy_full_wh[i][j] - p.energy_empty_wh[i][j])


def solve_trips(p: RoutingProblem, settings: SolverSettings | None = None,
                initial: Sequence[Sequence[int]] | None = None) -> list[list[int]]:
    """The trips (balconies 1..n in visiting order) of least total work: flight time plus a pack
    swap per trip, windows ignored: what N drones share out afterwards (the makespan's lower
    bound is the total work over N)."""
    one = RoutingProblem(p.time_s, p.energy_empty_wh, p.energy_full_wh, p.parcel_kg, p.payload_limit_kg,
                         p.usable_wh, p.pack_swap_s, 1, ())
    s = settings or SolverSettings()
    routes = solve(one, dataclasses.replace(s, objective="work", trips_per_drone=p.n),
                   [list(initial)] if initial is not None else None)
    return routes[0]


def solve(p: RoutingProblem, settings: SolverSettings | None = None,
          initial: Sequence[Sequence[Sequence[int]]] | None = None) -> list[list[list[int]]]:
    """Per drone its trips in flying order, each the balconies (1..n) in visiting order.

    ``initial``: per drone its trips, a starting solution (ignored when the model refuses it).
    Objective "work" (internal, :func:`solve_trips`): independent trips, flight time + swaps."""
    s = settings or SolverSettings()
    n, nd = p.n, p.n_drones
    if nd < 1:
        raise DispatchSolveError(f"{nd} drones: need at least one")
    trips = s.trips_per_drone or min(n, math.ceil(n / nd) + 2)
    if initial is not None:
        trips = max(trips, max(len(d) for d in initial))
    work = s.objective == "work"
    nv = nd * trips
    manager = pywrapcp.RoutingIndexManager(n + 1, nv, 0)
    routing = pywrapcp.RoutingModel(manager)
    tu = [[int(round(p.time_s[i][j] / TIME_UNIT_S)) for j in range(n + 1)] for i in range(n + 1)]
    eu = [[int(math.ceil(leg_energy_estimate_wh(p, i, j) / ENERGY_UNIT_WH)) if i != j else 0
           for j in range(n + 1)] for i in range(n + 1)]
    grams = [0] + [int(math.ceil(m * 1000.0 - 1e-6)) for m in p.parcel_kg]

    def t_cb(a, b):
        return tu[manager.IndexToNode(a)][manager.IndexToNode(b)]

    def e_cb(a, b):
        return eu[manager.IndexToNode(a)][manager.IndexToNode(b)]

    def m_cb(a):
        return grams[manager.IndexToNode(a)]

    t_i = routing.RegisterTransitCallback(t_cb)
    e_i = routing.RegisterTransitCallback(e_cb)
    m_i = routing.RegisterUnaryTransitCallback(m_cb)
    routing.AddDimension(m_i, 0, int(math.floor(p.payload_limit_kg * 1000.0 + 1e-6)), True, "payload")
    routing.AddDimension(e_i, 0, int(math.floor(p.usable_wh / ENERGY_UNIT_WH)), True, "energy")
    swap = int(round(p.pack_swap_s / TIME_UNIT_S))
    longest = max(v for r in tu for v in r if v < FORBIDDEN_S / TIME_UNIT_S)
    horizon = (n + 1) * (2 * longest + swap) + int(max((w[1] for w in p.windows_s if w), default=0)
                                                   / TIME_UNIT_S) + 1
    routing.AddDimension(t_i, horizon, horizon, False, "time")
    time_dim = routing.GetDimensionOrDie("time")
    for node in range(1, n + 1):
        idx = manager.NodeToIndex(node)
        time_dim.SlackVar(idx).SetValue(0)  # no waiting in the air
        w = p.windows_s[node - 1] if p.windows_s else None
        if w is not None:
            lo, hi = int(math.ceil(w[0] / TIME_UNIT_S)), int(math.floor(w[1] / TIME_UNIT_S))
            time_dim.CumulVar(idx).SetRange(lo, hi)
    solver = routing.solver()
    for i in range(1, n + 1):  # a leg not in the table (FORBIDDEN_S) is no arc at all
        for j in range(1, n + 1):
            if i != j and p.time_s[i][j] >= FORBIDDEN_S:
                routing.NextVar(manager.NodeToIndex(i)).RemoveValue(manager.NodeToIndex(j))
    for d in range(0 if work else nd):
        for k in range(1, trips):
            prev, cur = d * trips + k - 1, d * trips + k
            solver.Add(time_dim.CumulVar(routing.Start(cur))
                       >= time_dim.CumulVar(routing.End(prev)) + swap * routing.ActiveVehicleVar(cur))
    time_dim.CumulVar(routing.Start(0)).SetValue(0)
    routing.SetArcCostEvaluatorOfAllVehicles(t_i)
    if work:
        routing.SetFixedCostOfAllVehicles(swap)
    elif s.objective == "makespan":
        time_dim.SetGlobalSpanCostCoefficient(100)
    else:
        for node in range(1, n + 1):
            time_dim.SetCumulVarSoftUpperBound(manager.NodeToIndex(node), 0, 10)
    for v in range(nv):
        routing.AddVariableMinimizedByFinalizer(time_dim.CumulVar(routing.Start(v)))
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromMilliseconds(int(s.time_limit_s * 1000))
    start = None
    if initial is not None:
        routes = []
        for d in range(nd):
            dt = list(initial[d]) if d < len(initial) else []
            routes += [list(dt[k]) if k < len(dt) else [] for k in range(trips)]
        routing.CloseModelWithParameters(params)
        start = routing.ReadAssignmentFromRoutes(routes, True)
    if s.stall_s is not None:
        _stop_when_stalled(routing, s.stall_s, started=start is not None)
    sol = routing.SolveFromAssignmentWithParameters(start, params) if start is not None \
        else routing.SolveWithParameters(params)
    if sol is None:
        raise DispatchSolveError(
            f"no dispatch of {n} balconies on {nd} drone(s) within {trips} trips each fits the payload "
            f"{p.payload_limit_kg:.3f} kg, the usable pack {p.usable_wh:.1f} Wh and the time windows "
            f"(OR-Tools found none in {s.time_limit_s:g} s)")
    out: list[list[list[int]]] = []
    for d in range(nd):
        drone = []
        for k in range(trips):
            v = d * trips + k
            idx = routing.Start(v)
            seq = []
            idx = sol.Value(routing.NextVar(idx))
            while not routing.IsEnd(idx):
                seq.append(manager.IndexToNode(idx))
                idx = sol.Value(routing.NextVar(idx))
            if seq:
                drone.append(seq)
        out.append(drone)
    return out


def _stop_when_stalled(routing: pywrapcp.RoutingModel, stall_s: float, started: bool) -> None:
    """A search limit: stop once the best objective has not improved for ``stall_s`` seconds of
    this process's CPU time, counted from the search's start when it starts from a solution
    (``started``), else from its first solution (never before one: no answer at all)."""
    best = [math.inf, time.process_time()]

    def at_solution() -> None:
        v = routing.CostVar().Max()
        if v < best[0]:
            best[0], best[1] = v, time.process_time()

    def stalled() -> bool:
        return (started or best[0] < math.inf) and time.process_time() - best[1] > stall_s

    routing.AddAtSolutionCallback(at_solution)
    routing.AddSearchMonitor(routing.solver().CustomLimit(stalled))


__all__ = ["OBJECTIVES", "DispatchSolveError", "RoutingProblem", "SolverSettings", "leg_energy_estimate_wh",
           "solve", "solve_trips"]
