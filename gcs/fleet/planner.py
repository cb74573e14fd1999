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

    @property
    def parcels(self) -> int:
        return len(self.sortie.targets)


@dataclass
class FleetPlan:
    n_drones: int
    flights: list[FlightPlan] = field(default_factory=list)
    pack_swap_s: float = 0.0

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
        plan = FleetPlan(n_drones, pack_swap_s=truck.pack_swap_s)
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
        inside = self.in_column(d)
        usable = usable_energy_wh(self.scenario)
        hover_wh_per_s = self.model.hover_power_w() / 3600.0

        def file_volume(c: Candidate, release_s: float) -> Volume | None:
            o = by_candidate[id(c)]
            start = column.earliest_s(d, release_s, o.takeoff_s)
            if start > release_s + 1e-9:
                return None  # the column is busy then: a later trial covers it
            hold, track = 0.0, o.track
            if o.hold_vertex is not None:
                at_hold = start + o.track.time_at_vertex(o.hold_vertex)
                landing_s = o.track.duration_s - o.track.time_at_vertex(o.hold_vertex)
                begin = column.earliest_s(d, at_hold, landing_s)
                if not column.is_free(d, begin, landing_s) or _overlaps(start, o.takeoff_s, begin, landing_s):
                    return None
                hold = begin - at_hold
                if hold > 0.0 and o.energy_wh + hold * hover_wh_per_s > max(usable, o.energy_wh):
                    return None  # holding that long would eat the reserve: wait on the pad instead
                track = o.track.with_stop(o.hold_vertex, hold)
            v = volume(d, f"drone {d + 1} {sortie.name}", track, start, self.rules, inside)
            made[id(v)] = (start, hold, track.shifted(start))
            return v

        res = resolve([c for c, _ in options], ready_s, filed, file_volume, self.rules,
                      what=f"drone {d + 1} {sortie.name}")
        start, hold, track = made[id(res.volume)]
        o = by_candidate[id(res.candidate)]
        landed = float(track.times_s[-1])
        takeoff = Booking(start, start + o.takeoff_s, d, "takeoff")
        if o.hold_vertex is not None:
            leave = start + o.track.time_at_vertex(o.hold_vertex) + hold
            landing = Booking(leave, landed, d, "landing")
        else:
            landing = Booking(landed, landed, d, "landing")
        return FlightPlan(d, sortie, o.mission, res, ready_s, start, hold, landed, takeoff, landing, track,
                          o.energy_wh + hold * hover_wh_per_s)

    @staticmethod
    def _file(f: FlightPlan, column: ColumnSchedule, filed: list[Volume]) -> None:
        """Book the flight's column times and file its volume."""
        for b in (f.takeoff, f.landing):
            if b.end_s > b.start_s:
                column.book(f.vehicle, b.start_s, b.end_s - b.start_s, f.vehicle, b.what)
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


def audit(plan: FleetPlan, planner: FleetPlanner, timing_scale: Sequence[float] | None = None,
          release_shift_s: Sequence[float] | None = None) -> SeparationAudit:
    """Sample every pair of planned tracks (optionally each flown ``timing_scale`` slower and
    ``release_shift_s`` later, to test the volumes' margins) and count what the plan promises."""
    rules = planner.rules
    dt = 0.25
    radius = planner.scenario.limits.vehicle_radius_m
    tracks = []
    for i, f in enumerate(plan.flights):
        s = 1.0 if timing_scale is None else timing_scale[i]
        sh = 0.0 if release_shift_s is None else release_shift_s[i]
        t0 = f.release_s
        tracks.append((f.vehicle, Track(t0 + sh + (f.track.times_s - t0) * s, f.track.points_m)))
    zone = [planner.in_column(f.vehicle) for f in plan.flights]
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


__all__ = ["FleetPlan", "FleetPlanner", "FlightPlan", "Option", "SeparationAudit", "audit"]
