"""The fleet plan: which drone flies which sortie when, from which pad, along which volume.

Pure logic on simulated seconds from the first release. Each drone flies its
queue (:func:`gcs.fleet.assignment.assign_sorties`, replaceable) from its own
pad. A drone is ready at t = 0, and again ``truck.pack_swap_s`` after each
landing. The drone ready first files next: its sortie's candidates (the
planned path from its pad, the same at other altitudes, replanned routes) are
tried from the cheapest (:func:`gcs.fleet.deconfliction.resolve`); for each
release the takeoff needs the column from the release until the drone is out
of the column's protection zone, and the landing needs it from leaving the
holding point to touchdown, the drone holding at its holding point until the
column is free (:mod:`gcs.fleet.column`). The volume filed includes that hold,
and so does the sortie's energy (hovering empty at the flight model's hover
power): a release whose hold would take the pack below its reserve is not
filed, and a later one (waiting on the pad, where waiting costs nothing) is.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from gcs.fleet.assignment import assign_sorties
from gcs.fleet.column import Booking, ColumnSchedule, column_groups, in_protection_zone
from gcs.fleet.deconfliction import Candidate, Resolution, Volume, resolve, volume
from gcs.fleet.pad_mission import PadMissionError, holding_point_m, mission_at_altitude, mission_for_pad
from gcs.fleet.rules import SeparationRules
from gcs.fleet.track import Track, mission_track, mission_vertex_index
from gcs.mission.builder import Mission, usable_energy_wh
from gcs.planning.collision_world import CollisionWorld
from protocol.flight_model import FlightModel
from protocol.scenario import Scenario

ANCHOR_M = 2.0
"""A drone this close to its own holding point is holding there (the tracking error is ~1 m)."""


@dataclass(frozen=True)
class Option:
    """One way to fly a sortie from a pad, with what the column needs of it."""

    mission: Mission
    track: Track
    """From release (t = 0), without a hold."""
    hold_vertex: int | None
    """Track vertex of the holding point (None: no holding point)."""
    takeoff_s: float
    """Column time of the takeoff: until out of the protection zone."""
    energy_wh: float


@dataclass(frozen=True)
class FlightPlan:
    """One sortie as the fleet plan flies it."""

    vehicle: int
    """0-based drone index (its pad too)."""
    sortie: object
    """``gcs.mission.sorties.Sortie``."""
    mission: Mission
    """The mission the drone flies (from its pad, at the resolution's altitude or route)."""
    resolution: Resolution
    ready_s: float
    release_s: float
    hold_s: float
    """At the holding point, waiting for the column."""
    landed_s: float
    takeoff: Booking
    landing: Booking
    track: Track
    """Absolute times, the hold included."""
    energy_wh: float
    """Predicted for the mission, the hold at the holding point included."""
    option: Option | None = None
    """The way flown, without the hold (the audit's replay re-times it)."""

    @property
    def parcels(self) -> int:
        return len(self.sortie.targets)


@dataclass
class FleetPlan:
    n_drones: int
    flights: list[FlightPlan] = field(default_factory=list)
    pack_swap_s: float = 0.0
    column_groups: tuple[int, ...] = ()
    """Column group of each drone's pad (drone i on pad i; :func:`gcs.fleet.column.column_groups`)."""

    @property
    def parcels(self) -> int:
        return sum(f.parcels for f in self.flights)

    @property
    def makespan_s(self) -> float:
        """First release to the last landing's pack swap done (every landing's swap counted)."""
        if not self.flights:
            return 0.0
        end = max(f.landed_s for f in self.flights) + self.pack_swap_s
        return end - min(f.release_s for f in self.flights)

    @property
    def parcels_per_hour(self) -> float:
        return 3600.0 * self.parcels / self.makespan_s if self.makespan_s > 0 else 0.0

    def by_vehicle(self, vehicle: int) -> list[FlightPlan]:
        return [f for f in self.flights if f.vehicle == vehicle]


ReplanFn = Callable[[object, int], Mission | None]
"""(sortie, k) -> the sortie's mission planned again with the k-th fresh seed (None: none)."""


class FleetPlanner:
    """Builds a :class:`FleetPlan` (module docstring)."""

    def __init__(self, scenario: Scenario, rules: SeparationRules | None = None,
                 model: FlightModel | None = None, replan: ReplanFn | None = None, replans: int = 0,
                 assign: Callable = assign_sorties):
        self.scenario = scenario
        self.rules = rules or SeparationRules(cruise_speed_mps=scenario.limits.cruise_speed_mps)
        self.model = model or FlightModel.for_scenario(scenario)
        self.replan = replan
        self.replans = replans if replan is not None else 0
        self.assign = assign
        self.world = CollisionWorld.from_scenario(scenario)
        self.groups = column_groups(scenario.truck, self.rules.min_separation_m)
        self.column_top_m = scenario.truck.position_m[2] + scenario.limits.takeoff_altitude_m
        self._options: dict[tuple[int, int], list[tuple[Candidate, Option]]] = {}

    # -- options -----------------------------------------------------------
    def in_column(self, pad: int) -> Callable[[np.ndarray], bool]:
        pads = tuple(i for i, g in enumerate(self.groups) if g == self.groups[pad])
        return lambda p: in_protection_zone(self.scenario.truck, pads, p, self.column_top_m,
                                            self.rules.strategic_distance_m)

    def in_column_cylinder(self, pad: int) -> Callable[[np.ndarray], bool]:
        """Inside the column itself (not its protection zone): where separation is the booking's job."""
        pads = tuple(i for i, g in enumerate(self.groups) if g == self.groups[pad])
        return lambda p: in_protection_zone(self.scenario.truck, pads, p, self.column_top_m, 0.0)

    def anchored(self, pad: int) -> Callable[[np.ndarray], bool]:
        """In the column, or within ``ANCHOR_M`` of pad ``pad``'s holding point (deconfliction's waiver)."""
        column = self.in_column_cylinder(pad)
        hold = holding_point_m(self.scenario, pad)
        if hold is None:
            return column
        return lambda p: column(p) or float(np.linalg.norm(np.asarray(p, float) - hold)) <= ANCHOR_M

    def option(self, mission: Mission, pad: int) -> Option:
        cruise = self.scenario.limits.cruise_speed_mps
        track = mission_track(mission, self.model, cruise)
        hold = holding_point_m(self.scenario, pad)
        hv = mission_vertex_index(mission, hold) if hold is not None else None
        inside = self.in_column(pad)
        t, p = track.sampled(self.rules.sample_dt_s)
        out = next((k for k in range(len(t)) if not inside(p[k])), len(t) - 1)
        energy = sum(x.energy_wh for x in mission.predict(self.scenario.limits, self.model))
        return Option(mission, track, hv, float(t[out]), energy)

    def candidates(self, sortie, pad: int) -> list[tuple[Candidate, Option]]:
        """Planned path, other altitudes, replanned routes (those that fit the pack), cheapest first."""
        key = (sortie.index, pad)
        if key in self._options:
            return self._options[key]
        usable = usable_energy_wh(self.scenario)
        routes = [("planned", mission_for_pad(sortie.mission, self.scenario, pad, self.world))]
        for k in range(self.replans):
            m = self.replan(sortie, k)
            if m is None:
                continue
            try:
                routes.append((f"replanned (route {k + 1})",
                               mission_for_pad(m, self.scenario, pad, self.world)))
            except PadMissionError:
                continue
        options = [(label, self.option(m, pad)) for label, m in routes]
        options = [(label, o) for label, o in options if o.energy_wh <= usable or label == "planned"]
        # The fastest route is the plan; the others are alternatives for a conflict.
        best = min(range(len(options)), key=lambda i: options[i][1].track.duration_s)
        base = options[best][1]
        ordered = [options[best]] + options[:best] + options[best + 1:]
        out = []
        for i, (label, o) in enumerate(ordered):
            name = "planned" if i == 0 else (label if label != "planned" else "replanned (the first route)")
            out.append((Candidate(name, o.track.duration_s - base.track.duration_s,
                                  o.energy_wh - base.energy_wh), o))
            for dz in self.rules.altitude_offsets_m if i == 0 else ():
                m = mission_at_altitude(o.mission, self.scenario, dz, self.world)
                if m is None:
                    continue
                alt = self.option(m, pad)
                if alt.energy_wh <= usable:
                    out.append((Candidate(f"altitude +{dz:g} m", alt.track.duration_s - base.track.duration_s,
                                          alt.energy_wh - base.energy_wh), alt))
        self._options[key] = out
        return out

    # -- the plan -------------------------------------------------------------
    def plan(self, sorties: Sequence, n_drones: int, log: Callable[[str], None] | None = None) -> FleetPlan:
        truck = self.scenario.truck
        queues = self.assign(sorties, n_drones, truck.pads_m, truck.pack_swap_s)
        column = ColumnSchedule(self.groups)
        plan = FleetPlan(n_drones, pack_swap_s=truck.pack_swap_s, column_groups=self.groups)
        filed: list[Volume] = []
        ready = [0.0] * n_drones
        nxt = [0] * n_drones
        while True:
            waiting = [d for d in range(n_drones) if nxt[d] < len(queues[d])]
            if not waiting:
                break
            # Every waiting drone's next sortie is resolved; the one released first is filed
            # (ties: the drone ready first), so a drone that must wait does not hold up another.
            trials = [(self._release(d, queues[d][nxt[d]], ready[d], column, filed), d) for d in waiting]
            f, d = min(trials, key=lambda fd: (fd[0].release_s, fd[0].ready_s, fd[1]))
            sortie = f.sortie
            nxt[d] += 1
            self._file(f, column, filed)
            plan.flights.append(f)
            ready[d] = f.landed_s + truck.pack_swap_s
            if log is not None:
                log(f"drone {d + 1} {sortie.name}: release {f.release_s:.0f} s "
                    f"({f.resolution.strategy}), hold {f.hold_s:.0f} s, landed {f.landed_s:.0f} s")
        return plan

    def _release(self, d: int, sortie, ready_s: float, column: ColumnSchedule, filed: list[Volume]
                 ) -> FlightPlan:
        options = self.candidates(sortie, d)
        by_candidate = {id(c): o for c, o in options}
        made: dict[int, tuple[float, float, Track]] = {}
        inside = self.anchored(d)
        usable = usable_energy_wh(self.scenario)
        hover_wh_per_s = self.model.hover_power_w() / 3600.0

        def file_volume(c: Candidate, release_s: float) -> Volume | None:
            o = by_candidate[id(c)]
            start = column.earliest_s(d, release_s, o.takeoff_s)
            if start > release_s + 1e-9 or column.out_of_order(d, "takeoff", start, start):
                return None  # the column is busy then, or a landing waits: a later trial covers it
            hold, track = 0.0, o.track
            if o.hold_vertex is not None:
                at_hold = start + o.track.time_at_vertex(o.hold_vertex)
                landing_s = o.track.duration_s - o.track.time_at_vertex(o.hold_vertex)
                begin = column.earliest_s(d, at_hold, landing_s)
                if (not column.is_free(d, begin, landing_s) or _overlaps(start, o.takeoff_s, begin, landing_s)
                        or column.out_of_order(d, "landing", at_hold, begin)):
                    return None  # the live gate would not land it then (ColumnSchedule.out_of_order)
                hold = begin - at_hold
                if hold > 0.0 and o.energy_wh + hold * hover_wh_per_s > max(usable, o.energy_wh):
                    return None  # holding that long would eat the reserve: wait on the pad instead
                track = o.track.with_stop(o.hold_vertex, hold)
            books = [(start, start + o.takeoff_s)]
            if o.hold_vertex is not None:
                books.append((at_hold + hold, start + track.duration_s))
            v = volume(d, f"drone {d + 1} {sortie.name}", track, start, self.rules, inside, books,
                       group=self.groups[d])
            made[id(v)] = (start, hold, track.shifted(start))
            return v

        res = resolve([c for c, _ in options], ready_s, filed, file_volume, self.rules,
                      what=f"drone {d + 1} {sortie.name}")
        start, hold, track = made[id(res.volume)]
        o = by_candidate[id(res.candidate)]
        landed = float(track.times_s[-1])
        takeoff = Booking(start, start + o.takeoff_s, d, "takeoff")
        if o.hold_vertex is not None:
            at_hold = start + o.track.time_at_vertex(o.hold_vertex)
            landing = Booking(at_hold + hold, landed, d, "landing", at_hold)
        else:
            landing = Booking(landed, landed, d, "landing")
        return FlightPlan(d, sortie, o.mission, res, ready_s, start, hold, landed, takeoff, landing, track,
                          o.energy_wh + hold * hover_wh_per_s, o)

    @staticmethod
    def _file(f: FlightPlan, column: ColumnSchedule, filed: list[Volume]) -> None:
        """Book the flight's column times and file its volume."""
        for b in (f.takeoff, f.landing):
            if b.end_s > b.start_s:
                column.book(f.vehicle, b.start_s, b.end_s - b.start_s, f.vehicle, b.what, b.requested_s)
        filed.append(f.resolution.volume)


def _overlaps(a0: float, da: float, b0: float, db: float) -> bool:
    return a0 < b0 + db and b0 < a0 + da


@dataclass(frozen=True)
class SeparationAudit:
    """What the plan's nominal tracks give: least distance between drones and losses of separation."""

    min_separation_m: float
    """Least distance between two airborne drones outside the column (inf: never two airborne)."""
    losses_of_separation: int
    """Episodes (pair, contiguous time) closer than the minimum outside the column."""
    collisions: int
    """Episodes of two drones within two vehicle radii (anywhere)."""
    min_building_clearance_m: float
    """Least clearance of any planned path to the city (swept-sphere exact, python-fcl)."""


@dataclass(frozen=True)
class Replayed:
    """One flight as :func:`replay_column` flies it."""

    track: Track
    """Absolute times, from the takeoff (the wait on the pad left out) to touchdown."""
    takeoff: tuple[float, float]
    """When it held the column for its takeoff (start, end)."""
    landing: tuple[float, float]
    """When it held the column for its landing (from leaving its holding point to touchdown)."""
    hold_s: float
    """At its holding point, waiting for the column."""


def replay_column(plan: FleetPlan, timing_scale: Sequence[float] | None = None,
                  release_shift_s: Sequence[float] | None = None) -> list[Replayed]:
    """Every flight's track as the ground station would fly the plan if each sortie were released
    ``release_shift_s`` later and flown ``timing_scale`` slower, the column given live as in flight
    (:class:`gcs.fleet.column.ColumnGate`: a free column goes to the drone that reached its holding
    point first, else to the takeoff asked for first): a takeoff waits on the pad until the column is
    its, a returning drone holds at its holding point, and a drone's next sortie waits for its landing
    and pack swap. With neither given it is the plan's tracks (the plan books nothing the gate would
    order otherwise: :meth:`gcs.fleet.column.ColumnSchedule.out_of_order`)."""
    n = len(plan.flights)
    scale = np.ones(n) if timing_scale is None else np.asarray(timing_scale, float)
    shift = np.zeros(n) if release_shift_s is None else np.asarray(release_shift_s, float)
    groups = plan.column_groups or (0,) * plan.n_drones  # unknown: one column for all (the stricter)
    order = {v: [i for i, f in enumerate(plan.flights) if f.vehicle == v] for v in range(plan.n_drones)}
    asks: list[tuple[float, int, int, str]] = []  # (asked at, tie, flight, what), not yet in a line
    lines: dict[int, dict[str, list[tuple[float, int, int]]]] = {}  # group -> what -> waiting
    busy_until: dict[int, float] = {}
    tie = 0

    def ask(t: float, i: int, what: str) -> None:
        nonlocal tie
        heapq.heappush(asks, (t, tie, i, what))
        tie += 1

    for idx in order.values():
        if idx:
            ask(plan.flights[idx[0]].release_s + shift[idx[0]], idx[0], "takeoff")
    start = [0.0] * n
    takeoff: list[tuple[float, float]] = [(0.0, 0.0)] * n
    out: list[Replayed | None] = [None] * n

    def grant(g: int, t: float, i: int, what: str, asked: float) -> None:
        f = plan.flights[i]
        o = f.option
        base = o.track if o is not None else f.track.shifted(-f.release_s)
        if what == "takeoff":
            start[i] = t
            up_s = o.takeoff_s if o is not None else f.takeoff.end_s - f.release_s
            busy_until[g] = t + scale[i] * up_s
            takeoff[i] = (t, busy_until[g])
            if o is not None and o.hold_vertex is not None:
                ask(t + scale[i] * base.time_at_vertex(o.hold_vertex), i, "landing")
                return
            track = Track(t + scale[i] * base.times_s, base.points_m)
            landing = (float(track.times_s[-1]), float(track.times_s[-1]))
        else:  # held at the holding point from ``asked`` to ``t``, then down
            hv = o.hold_vertex
            busy_until[g] = t + scale[i] * (base.duration_s - base.time_at_vertex(hv))
            held = base.with_stop(hv, (t - asked) / scale[i]) if t > asked else base
            track = Track(start[i] + scale[i] * held.times_s, held.points_m)
            landing = (t, busy_until[g])
        out[i] = Replayed(track, takeoff[i], landing, t - asked if what == "landing" else 0.0)
        k = order[f.vehicle].index(i)
        if k + 1 < len(order[f.vehicle]):
            j = order[f.vehicle][k + 1]
            ask(max(plan.flights[j].release_s + shift[j], float(track.times_s[-1]) + plan.pack_swap_s),
                j, "takeoff")

    while True:
        # the next thing that happens: an ask, or a waiting line served when its column frees
        free = [(max(busy_until.get(g, -np.inf), min(w[0] for q in ln.values() for w in q)), g)
                for g, ln in lines.items() if any(ln.values())]
        t_free, g_free = min(free) if free else (np.inf, -1)
        if asks and asks[0][0] <= t_free:
            t, tk, i, what = heapq.heappop(asks)
            lines.setdefault(groups[plan.flights[i].vehicle], {"landing": [], "takeoff": []})[what].append(
                (t, tk, i))
            continue
        if not free:
            break
        ln = lines[g_free]
        what = "landing" if ln["landing"] else "takeoff"
        ln[what].sort()
        asked, _, i = ln[what].pop(0)
        grant(g_free, t_free, i, what, asked)
    return [r for r in out if r is not None]


def audit(plan: FleetPlan, planner: FleetPlanner, timing_scale: Sequence[float] | None = None,
          release_shift_s: Sequence[float] | None = None) -> SeparationAudit:
    """Sample every pair of tracks as the plan would be flown (:func:`replay_column`: optionally each
    sortie released ``release_shift_s`` later and flown ``timing_scale`` slower, to test the volumes'
    margins, the column given live as in flight) and count what the plan promises."""
    rules = planner.rules
    dt = 0.25
    radius = planner.scenario.limits.vehicle_radius_m
    tracks = [(f.vehicle, r.track) for f, r in zip(plan.flights, replay_column(plan, timing_scale,
                                                                              release_shift_s), strict=True)]
    zone = [planner.in_column_cylinder(f.vehicle) for f in plan.flights]
    least, los, hits = float("inf"), 0, 0
    for i in range(len(tracks)):
        for j in range(i):
            (va, a), (vb, b) = tracks[i], tracks[j]
            if va == vb:
                continue
            lo, hi = max(a.times_s[0], b.times_s[0]), min(a.times_s[-1], b.times_s[-1])
            if lo >= hi:
                continue
            t = np.arange(lo, hi, dt)
            pa, pb = a.position_at(t), b.position_at(t)
            d = np.linalg.norm(pa - pb, axis=1)
            both = np.array([zone[i](p) and zone[j](q) for p, q in zip(pa, pb, strict=True)])
            outside = ~both
            if outside.any():
                least = min(least, float(d[outside].min()))
            los += _episodes(outside & (d < rules.min_separation_m))
            hits += _episodes(d < 2 * radius)
    clearance = min(planner.world.path_clearance_m(f.mission.polyline_m[1:-1].tolist()) for f in plan.flights)
    return SeparationAudit(least, los, hits, clearance)


def _episodes(mask: np.ndarray) -> int:
    m = mask.astype(int)
    return int(((m[1:] - m[:-1]) == 1).sum() + (m[0] if len(m) else 0))


__all__ = ["FleetPlan", "FleetPlanner", "FlightPlan", "Option", "Replayed", "SeparationAudit", "audit",
           "replay_column"]
