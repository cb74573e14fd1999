"""The fleet's live rules in one place: the truck's column and tactical separation, from telemetry.

Pure logic: the fleet flier feeds it each drone's latest state (position and
velocity ENU, armed, which leg and how far to go, as ``gcs.events.VehicleState``
carries them) and sends what it returns: ``pause`` (``MAV_CMD_DO_PAUSE_CONTINUE``
0, the vehicle brakes and hovers in AUTO) or ``continue`` (1). A drone is held
while any reason holds it, and continued when none does:

* **column**: a drone coming home asks for the truck's column when it is a
  braking distance (``v^2 / 2a`` + 5 m) before its holding point (the last leg,
  ``to_go_m`` from there to touchdown known from its mission); if another drone
  holds the column it is paused there and continued when the column is free.
  A takeoff asks for the column before the flier uploads (:meth:`request_takeoff`).
  The column is given back when the drone is out of the protection zone
  (takeoff) or reported disarmed on its pad (landing). The flier looks every
  ``status_period_s`` of fleet time: the column is asked for that much flight
  earlier and the separation look-ahead is at least two periods. A loaded ground
  station looks less often than planned: the supervisor measures the actual gap
  between its looks on the fleet clock (the largest of the last
  ``GAP_MEMORY`` looks, at most ``MAX_LOOK_STRETCH`` periods) and uses it in place
  of the period where it is larger, so a hold is still decided a look before the
  pair can close the distance.
* **failsafe return**: a drone in RTL, SMART_RTL or LAND (its battery failsafe,
  say) comes home on its own and refuses a pause; it claims its pad's column
  as a landing as soon as the column is free, so no takeoff meets it there.
* **give way**: a drone the station stopped (at its holding point, say) that stands in the
  way home of a drone on its failsafe is sent straight up out of it and back to its mission
  when the way is clear (:mod:`gcs.fleet.give_way`): ``reposition`` (the flier sends
  ``MAV_CMD_DO_REPOSITION``, GUIDED) and ``auto`` (``DO_SET_MODE`` AUTO, the mission resumes
  at its current item; if the column is still taken it is paused again there).
* **separation**: :class:`gcs.fleet.separation.SeparationMonitor` (predicted
  closest approach under the minimum: hold the lower-priority drone). Priority:
  a drone in the column first, then the drone whose sortie was released first
  (its volume was filed first).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from gcs.fleet.column import ColumnGate, column_groups, in_protection_zone
from gcs.fleet.give_way import GiveWay, distance_to_way_m, give_way_point, way_home
from gcs.fleet.pad_mission import holding_point_m
from gcs.fleet.rules import SeparationRules
from gcs.fleet.separation import Fix, SeparationEvent, SeparationMonitor
from protocol.scenario import Scenario

BRAKE_MPS2 = 2.5
"""The guidance's braking (``protocol.flight_model.FlightModel.accel_mps2``)."""

RETURN_MODES = frozenset({"RTL", "SMART_RTL", "LAND"})
STANDING_MPS = 1.0
"""A returning drone slower than this (stopped before its holding point) waits in the column's line:
one still braking towards it, a look after it asked, does not yet keep a takeoff out (the plan counts
a landing's wait from its arrival at the holding point)."""
"""Modes a drone returns to its pad in on its own (a failsafe): it claims its column."""

GAP_MEMORY = 25
"""Looks over which the largest gap between two looks is remembered (5 s of wall at 5 Hz)."""

MAX_LOOK_STRETCH = 5.0
"""A measured gap counts up to this many planned periods: beyond that the station was not looking
at all (a stall), and a constant-velocity prediction further ahead than that says nothing."""


@dataclass(frozen=True)
class Command:
    action: str
    """"pause" or "continue" (``DO_PAUSE_CONTINUE``), "reposition" (``DO_REPOSITION`` to ``target_m``,
    GUIDED) or "auto" (back to AUTO: the mission resumes at its current item)."""
    vehicle: int
    reason: str
    """"column", "separation" or "give way"."""
    other: int | None = None
    distance_m: float | None = None
    t_s: float = 0.0
    target_m: tuple[float, float, float] | None = None
    """ENU m, for "reposition"."""


@dataclass
class DroneSortie:
    """One drone's sortie as the supervisor follows it: its pad, its phase at the truck, why it is held."""

    vehicle: int
    pad: int
    released_s: float
    hold_to_go_m: float | None
    """``to_go_m`` at the holding point (None: the truck has none)."""
    last_leg: int
    phase: str = "takeoff"
    """takeoff -> cruise -> home (asked for the column) -> landing -> down (disarmed on its pad)."""
    reasons: set = field(default_factory=set)
    paused: bool = False
    climbed: bool = False
    """Seen armed and off its pad in this sortie (a position before that may be the last sortie's)."""


@dataclass(frozen=True)
class DroneState:
    """What the supervisor needs of a drone's telemetry (a ``VehicleState`` gives all of it)."""

    t_s: float
    position_m: tuple[float, float, float] | None
    velocity_mps: tuple[float, float, float] | None
    armed: bool
    leg_index: int
    to_go_m: float | None
    mode: str = "AUTO"
    """ArduCopter mode name: only a drone in AUTO obeys a pause (RTL, LAND refuse it)."""


class FleetSupervisor:
    """Column gate + separation monitor over the drones in the air (module docstring)."""

    def __init__(self, scenario: Scenario, rules: SeparationRules | None = None,
                 status_period_s: float = 1.0,
                 segment_free: Callable[[np.ndarray, np.ndarray], bool] | None = None):
        """``status_period_s``: fleet-clock seconds between two looks (the flier's 5 Hz wall times its
        speed-up): the column is asked for that much flight earlier, and the separation look-ahead is
        at least two periods. ``segment_free(a, b)``: is the straight flight a -> b clear of the city
        (the planner's collision world); a give-way climb is checked with it."""
        self.scenario = scenario
        rules = rules or SeparationRules(cruise_speed_mps=scenario.limits.cruise_speed_mps)
        if rules.lookahead_s < 2.0 * status_period_s:
            import dataclasses

            rules = dataclasses.replace(rules, lookahead_s=2.0 * status_period_s)
        self.rules = rules
        self.status_period_s = status_period_s
        self.groups = column_groups(scenario.truck, self.rules.min_separation_m)
        self.gate = ColumnGate(self.groups)
        self.monitor = SeparationMonitor(self.rules)
        self.column_top_m = scenario.truck.position_m[2] + scenario.limits.takeoff_altitude_m
        self._drones: dict[int, DroneSortie] = {}
        self.commands: list[Command] = []
        """Every command given, in order (the fleet report lists them)."""
        self._last_reason: dict[int, str] = {}
        self._lost: dict[int, tuple[float, int]] = {}
        """Vehicles whose link is lost -> (until when (fleet clock) their column stays theirs, pad)."""
        self._sep_info: dict[int, tuple[int | None, float | None]] = {}
        self._last_look_s: float | None = None
        self._gaps_s: list[float] = []
        self.segment_free = segment_free
        self.giving_way: dict[int, GiveWay] = {}
        """Drones sent off a returning drone's way (GUIDED), until they are sent back to AUTO."""
        self._cannot_give_way: set[tuple[int, int]] = set()
        """(standing drone, drone whose way it is in) with no give-way point: the other is not kept back."""
        self._way_info: dict[int, tuple[int, float]] = {}
        self._back_to_auto: dict[int, float] = {}
        """Drones sent back to AUTO -> when (fleet clock); sent again until the telemetry shows it."""

    @property
    def look_period_s(self) -> float:
        """Fleet seconds between looks as measured lately (never less than the planned period)."""
        return min(max([self.status_period_s, *self._gaps_s]), MAX_LOOK_STRETCH * self.status_period_s)

    def _note_look(self, t_s: float) -> None:
        if self._last_look_s is not None and t_s > self._last_look_s:
            self._gaps_s.append(t_s - self._last_look_s)
            del self._gaps_s[:-GAP_MEMORY]
        self._last_look_s = t_s

    # -- sorties --------------------------------------------------------------
    def request_takeoff(self, vehicle: int, pad: int) -> bool:
        """May ``vehicle`` take off from ``pad`` now? (It then holds the column until out of the zone.)"""
        return self.gate.request(vehicle, pad, "takeoff")

    def start_sortie(self, vehicle: int, pad: int, mission, released_s: float) -> None:
        """``vehicle`` flies ``mission`` (a pad mission, ``gcs.fleet.pad_mission``) from now."""
        hold = holding_point_m(self.scenario, pad)
        to_go = None
        if hold is not None:
            poly = mission.legs[-1].polyline_m
            k = int(np.argmin(np.linalg.norm(poly - hold, axis=1)))
            to_go = float(np.sum(np.linalg.norm(np.diff(poly[k:], axis=0), axis=1)))
        self._drones[vehicle] = DroneSortie(vehicle, pad, released_s, to_go, len(mission.legs) - 1)

    def sortie(self, vehicle: int) -> DroneSortie | None:
        """What the supervisor keeps of ``vehicle``'s sortie in flight (None: none in flight)."""
        return self._drones.get(vehicle)

    def end_sortie(self, vehicle: int) -> list[Command]:
        """The sortie is over (landed, or ended otherwise): its column and holds are given back."""
        self.gate.release(vehicle)
        self._drones.pop(vehicle, None)
        self._lost.pop(vehicle, None)
        self.monitor.held.pop(vehicle, None)
        self.giving_way.pop(vehicle, None)
        self._back_to_auto.pop(vehicle, None)
        self._cannot_give_way = {p for p in self._cannot_give_way if vehicle not in p}
        return []

    def link_lost(self, vehicle: int, pad: int, until_s: float) -> None:
        """``vehicle``'s link is gone mid-sortie: it flies home on its own failsafe (BRAKE, then RTL
        to its pad), so its pad's column is its own until ``until_s`` (fleet clock: its planned
        landing plus a margin) or :meth:`end_sortie`, as soon as the drone in it (if any) is out and
        before anyone waiting; it is no longer paused (it cannot be told)."""
        self.gate.release(vehicle)
        self.gate.request(vehicle, pad, "landing", urgent=True)  # now, or next once the column is free
        self._lost[vehicle] = (until_s, pad)
        self._drones.pop(vehicle, None)
        self.monitor.held.pop(vehicle, None)

    def in_column(self, vehicle: int, p) -> bool:
        d = self._drones.get(vehicle)
        if d is None or p is None:
            return False
        pads = tuple(i for i, g in enumerate(self.groups) if g == self.groups[d.pad])
        return in_protection_zone(self.scenario.truck, pads, p, self.column_top_m,
                                  self.rules.strategic_distance_m)

    def in_column_cylinder(self, vehicle: int, p) -> bool:
        """Is ``p`` inside the column of ``vehicle``'s pad (the cylinder itself, not its zone)?"""
        d = self._drones.get(vehicle)
        if d is None or p is None:
            return False
        pads = tuple(i for i, g in enumerate(self.groups) if g == self.groups[d.pad])
        return in_protection_zone(self.scenario.truck, pads, p, self.column_top_m, 0.0)

    # -- telemetry ------------------------------------------------------------
    def update(self, states: dict[int, DroneState], t_s: float) -> list[Command]:
        """The commands to send for the latest states (``t_s``: the fleet's clock)."""
        out: list[Command] = []
        self._note_look(t_s)
        for vid, (until, pad) in list(self._lost.items()):
            if t_s >= until:
                del self._lost[vid]
                self.gate.release(vid)
            else:
                self.gate.request(vid, pad, "landing", urgent=True)  # keeps it, or takes it once free
        for vid, d in self._drones.items():
            s = states.get(vid)
            if s is None or s.position_m is None or vid in self.giving_way:
                continue  # a drone giving way asks for the column again once back in AUTO
            self._column(d, s, t_s)
        fixes, rank = {}, {}
        for vid, s in states.items():
            d = self._drones.get(vid)
            if d is None or s.position_m is None:
                continue
            inside = self.in_column(vid, s.position_m)
            airborne = s.armed and s.position_m[2] > self.scenario.truck.position_m[2] + 1.0
            # separation is waived only inside the column itself (its booking keeps one drone there),
            # not in its wider protection zone, where the holding points and their approaches are
            fixes[vid] = Fix(vid, s.t_s, tuple(s.position_m), tuple(s.velocity_mps or (0.0, 0.0, 0.0)),
                             airborne, self.in_column_cylinder(vid, s.position_m), s.mode == "AUTO")
            first = d.phase == "landing" or (d.phase == "takeoff" and inside)
            rank[vid] = (1e9 if first else 0.0) - d.released_s
        events = self.monitor.update(fixes, rank, t_s, lookahead_s=2.0 * self.look_period_s)
        for e in events:
            d = self._drones.get(e.vehicle)
            if d is None:
                continue
            if e.kind == "hold":
                d.reasons.add("separation")
                self._sep_event(e)
            elif e.kind == "resume":
                d.reasons.discard("separation")
                self._sep_event(e)
        out += self._give_way(states, t_s)
        for vid, d in self._drones.items():
            if vid in self.giving_way:
                continue  # in GUIDED: a pause or continue means nothing there
            s = states.get(vid)
            if s is not None and s.mode in RETURN_MODES:
                d.paused = False  # on its own failsafe: it refuses both, and its return ends any pause
                continue
            want = bool(d.reasons)
            if want and not d.paused:
                d.paused = True
                reason = next(r for r in ("separation", "way", "column") if r in d.reasons)
                other, dist = self._why(vid, reason, states)
                out.append(Command("pause", vid, reason, other, dist, t_s))
            elif not want and d.paused:
                d.paused = False
                out.append(Command("continue", vid, self._last_reason.get(vid, "column"), None, None, t_s))
            if want:
                self._last_reason[vid] = next(r for r in ("separation", "way", "column") if r in d.reasons)
        self.commands.extend(out)
        return out

    def _give_way(self, states: dict[int, DroneState], t_s: float) -> list[Command]:
        """Send stopped drones off the way home of drones on a failsafe, and back (module docstring)."""
        out: list[Command] = []
        rules = self.rules
        clear = rules.min_separation_m + rules.resume_margin_m
        top = self.column_top_m
        ways = {}
        for vid, s in states.items():
            d = self._drones.get(vid)
            if (d is not None and s.position_m is not None and s.armed and s.mode in RETURN_MODES
                    and s.position_m[2] > self.scenario.truck.position_m[2] + 1.0):
                pad = self.scenario.truck.pad_position_m(d.pad)
                ways[vid] = way_home(s.position_m, s.velocity_mps, pad, top, landing_here=s.mode == "LAND")
        failsafe = set(ways)
        for vid, s in states.items():  # granted the column: its way to it is its mission's end
            d = self._drones.get(vid)
            if (d is not None and d.phase == "landing" and vid not in ways and s.position_m is not None
                    and s.armed and s.mode == "AUTO"
                    and s.position_m[2] > self.scenario.truck.position_m[2] + 1.0):
                ways[vid] = self._landing_way(d, s)
        for vid, sent in list(self._back_to_auto.items()):
            s, d = states.get(vid), self._drones.get(vid)
            if d is None or s is None or s.mode != "GUIDED":
                del self._back_to_auto[vid]  # AUTO (or its own failsafe's mode) as the telemetry shows
            elif t_s - sent >= 3.0 * self.look_period_s:  # lost or refused: again
                self._back_to_auto[vid] = t_s
                d.paused = False
                out.append(Command("auto", vid, "give way", None, None, t_s))
        for vid, g in list(self.giving_way.items()):
            d, s = self._drones.get(vid), states.get(vid)
            way = ways.get(g.other)
            if d is None:
                del self.giving_way[vid]
                continue
            if way is not None and distance_to_way_m(g.stand_m, way) < clear + rules.resume_margin_m:
                continue
            del self.giving_way[vid]
            if s is not None and s.mode == "GUIDED":
                d.paused = False  # AUTO resumes the mission: paused again below if still needed
                self._back_to_auto[vid] = t_s
                out.append(Command("auto", vid, "give way", g.other, None, t_s))
            # still AUTO: the reposition never took, it stands paused and the column logic goes on;
            # another mode (its own failsafe, a Ctrl-C's RTL) is left to the vehicle
        for vid, s in states.items():
            d = self._drones.get(vid)
            if (d is None or vid in self.giving_way or vid in self._back_to_auto or vid in failsafe
                    or not (d.paused or d.reasons) or s.mode != "AUTO" or s.position_m is None
                    or not s.armed or self.in_column_cylinder(vid, s.position_m)):
                continue  # (one about to be stopped this look gives way now, a look earlier)
            for other, way in ways.items():
                if other == vid or (vid in ways and other not in failsafe):
                    continue  # a drone granted the column gives way to a failsafe return only
                dist = distance_to_way_m(s.position_m, way)
                if dist >= clear:
                    continue
                target = give_way_point(s.position_m, way, clear, self.segment_free)
                if target is None:
                    self._cannot_give_way.add((vid, other))
                    continue  # nowhere better straight up: the loss, if any, is reported
                g = GiveWay(vid, other, tuple(float(v) for v in s.position_m),
                            tuple(float(v) for v in target), dist)
                self.giving_way[vid] = g
                if self.gate.held_by(d.pad) == (vid, "landing"):
                    self.gate.release(vid)  # it cannot land from there: the column is the others'
                    d.phase = "home"  # it asks again once back in AUTO
                # (a takeoff keeps its column: it gives it back once out of the zone, as any takeoff)
                out.append(Command("reposition", vid, "give way", other, dist, t_s, g.target_m))
                break
        self._hold_for_way(ways, states, clear)
        return out

    def _landing_way(self, d: DroneSortie, s: DroneState) -> list:
        """A drone granted the column: from where it is to its holding point (unless past it), above
        its pad and down."""
        pad = np.asarray(self.scenario.truck.pad_position_m(d.pad), float)
        above = np.array([pad[0], pad[1], self.column_top_m])
        p = np.asarray(s.position_m, float)
        hold = holding_point_m(self.scenario, d.pad)
        past = hold is None or (s.to_go_m is not None and d.hold_to_go_m is not None
                                and s.to_go_m < d.hold_to_go_m - 1.0)
        pts = [p, above, pad] if past else [p, hold, above, pad]
        return list(zip(pts[:-1], pts[1:], strict=True))

    def _hold_for_way(self, ways: dict, states: dict[int, DroneState], clear: float) -> None:
        """A drone granted the column does not go while a drone standing in its way (one the station
        stopped) is still there: it climbs out first (give way), then this one goes."""
        for vid, way in ways.items():
            d = self._drones.get(vid)
            if d is None or d.phase != "landing":
                continue
            blocker = None
            for o_id, o in states.items():
                od = self._drones.get(o_id)
                if (o_id == vid or od is None or o.position_m is None or not o.armed
                        or (o_id, vid) in self._cannot_give_way or self.in_column_cylinder(o_id, o.position_m)
                        or not (od.paused or o_id in self.giving_way)):
                    continue
                g = self.giving_way.get(o_id)
                if g is not None and math.dist(o.position_m, g.target_m) < 2.0:
                    continue  # up at its give-way point, as far out of the way as it could get
                dist = distance_to_way_m(o.position_m, way)
                if dist < clear:
                    blocker = (o_id, dist)
                    break
            if blocker is None:
                d.reasons.discard("way")
            else:
                d.reasons.add("way")
                self._way_info[vid] = blocker

    def _sep_event(self, e: SeparationEvent) -> None:
        self._sep_info[e.vehicle] = (e.other, e.distance_m)

    def _why(self, vid: int, reason: str, states) -> tuple[int | None, float | None]:
        if reason == "separation":
            return self._sep_info.get(vid, (None, None))
        if reason == "way":
            return self._way_info.get(vid, (None, None))
        holder = self.gate.held_by(self._drones[vid].pad)
        if holder is None:
            return None, None
        other = holder[0]
        a, b = states.get(vid), states.get(other)
        dist = (math.dist(a.position_m, b.position_m)
                if a is not None and b is not None and a.position_m and b.position_m else None)
        return other, dist

    def _column(self, d: DroneSortie, s: DroneState, t_s: float) -> None:
        if s.mode in RETURN_MODES and s.armed and d.phase in ("cruise", "home"):
            # Returning on its own failsafe: it lands on its pad whatever the plan says and cannot be
            # paused, so it takes its column as soon as it is free and no takeoff is let in meanwhile.
            d.reasons.discard("column")
            if self.gate.request(d.vehicle, d.pad, "landing", urgent=True):
                d.phase = "landing"
            return
        if d.phase == "takeoff":
            if s.armed and s.position_m[2] > self.scenario.truck.position_m[2] + 1.0:
                d.climbed = True
            # out of the zone at any height: a route may leave it descending to a low balcony (the plan's
            # booking ends there too); a campaign flight's drone that left it at 7 m kept the column
            # for its whole sortie while two others waited at their holding points
            if d.climbed and not self.in_column(d.vehicle, s.position_m):
                self.gate.release(d.vehicle)
                d.phase = "cruise"
            return
        if d.phase == "cruise" and d.hold_to_go_m is not None and s.leg_index == d.last_leg \
                and s.to_go_m is not None:
            v = math.hypot(*(s.velocity_mps or (0.0, 0.0, 0.0))[:2])
            brake_m = v * v / (2 * BRAKE_MPS2) + 5.0 + v * self.look_period_s
            if s.to_go_m <= d.hold_to_go_m + brake_m:
                d.phase = "home"
        if d.phase == "landing" and not s.armed:
            self.gate.release(d.vehicle)  # down and disarmed: the column is free (the pad is swapping)
            d.phase = "down"
            return
        if d.phase == "home":
            standing = math.hypot(*(s.velocity_mps or (0.0, 0.0, 0.0))) < STANDING_MPS
            if self.gate.request(d.vehicle, d.pad, "landing", queue=standing):
                d.reasons.discard("column")
                d.phase = "landing"
            else:
                d.reasons.add("column")


__all__ = ["BRAKE_MPS2", "Command", "DroneSortie", "DroneState", "FleetSupervisor"]
