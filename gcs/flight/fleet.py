"""Fly a delivery with a fleet from one truck: N vehicles, one ground station, one event stream.

The use case behind ``gcs fly SCENARIO --connect A --connect B ...`` and ``gcs demo
--fleet N``. The fleet plan (:mod:`gcs.fleet.planner`: which drone flies which
sortie from which pad, released when, resolved how) is made first, then every
vehicle has a thread that flies its queue with :func:`gcs.flight.delivery.fly_sortie`
(its own link, tlog, report and map under ``vehicleN/``), all publishing on one
:class:`~gcs.events.EventBus` whose events carry the vehicle's system id. A sortie
is released when the fleet clock reaches its planned release and the truck's column
is free for its takeoff.

The **fleet clock** is simulated seconds since the fleet started: wall seconds times
``speedup``, the rate every vehicle is asked to run at (``sitl --speedup N``; real
vehicles: 1). Vehicles that run at different rates (``--speedup max``) would meet
at different simulated times than planned: the fleet needs one rate.

A supervisor thread (:class:`gcs.fleet.supervisor.FleetSupervisor`) reads each
vehicle's latest :class:`~gcs.events.VehicleState` at 5 Hz wall and decides the
column's gate and the separation holds; the vehicle's own thread sends them (its
link, ``MAV_CMD_DO_PAUSE_CONTINUE``) and publishes :class:`~gcs.events.Hold` /
:class:`~gcs.events.Resume`. One vehicle's failure (link lost, a failsafe return,
a crash) ends its own queue and gives its column back; the others fly on.

Files: ``vehicleN/sortieK_*`` (tlog, report, map) per sortie, ``vehicleN/report.*``
per vehicle, the fleet's map ``fleet_map.png`` (every vehicle's flown tracks, one colour
each), and the fleet's ``fleet.json`` / ``fleet.txt`` (plan, per-vehicle rows,
every hold and resume with both vehicles, the distance and the time, the least
separation seen, losses of separation).
"""

from __future__ import annotations

import dataclasses
import json
import queue
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.events import EventBus, Hold, Notice, Resume, VehicleState
from gcs.fleet.planner import FleetPlan, FleetPlanner
from gcs.fleet.routes import replanner
from gcs.fleet.supervisor import Command, DroneState, FleetSupervisor
from gcs.flight.delivery import SortieResult, fly_sortie
from gcs.flight.fly import MODE_AUTO, GroundStation, LinkConfig, StopRequested, VehicleError
from gcs.logs.report import FlightRecorder, format_sorties, sorties_summary

SUPERVISOR_PERIOD_S = 0.2
"""Wall seconds between the supervisor's looks at the fleet (5 Hz, the status rate)."""


@dataclass(frozen=True)
class FleetOptions:
    out_dir: Path
    scenario_ref: str
    speedup: float = 1.0
    """Simulated seconds per wall second every vehicle runs at (the fleet clock's rate)."""
    flight_timeout_s: float = 3600.0
    """Wall seconds the whole fleet delivery may take."""
    replans: int = 3
    """Alternative routes the deconfliction may take per conflicting sortie."""
    lost_column_margin_s: float = 300.0
    """A vehicle lost in flight keeps its column this long past its planned landing (fleet clock), on top
    of its failsafe's wait before it turns home (``lost_failsafe_wall_s``)."""
    lost_failsafe_wall_s: float = 15.0
    """Wall seconds a vehicle whose link is lost waits before its RTL: ``FS_GCS_TIMEOUT`` 5 s, then
    ``FS_GCS_HOLD`` 10 s of BRAKE (autopilot/params.py); on the fleet clock times the speed-up."""


@dataclass
class FleetResult:
    plan: FleetPlan
    sorties: dict[int, list[SortieResult]]
    """Per vehicle index (0-based, its pad): the sorties it flew."""
    system_ids: dict[int, int]
    commands: list[Command]
    losses: list
    least_separation_m: float
    summary: dict
    text: str
    wall_s: float
    errors: dict[int, str] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        flown = sum(len(v) for v in self.sorties.values())
        return (flown == len(self.plan.flights) and not self.errors
                and all(r.report.success and r.error is None for v in self.sorties.values() for r in v))


class _Fleet:
    """The threads of one fleet flight and what they share."""

    def __init__(self, scenario, plan: FleetPlan, links: Sequence[LinkConfig], bus: EventBus,
                 options: FleetOptions, supervisor: FleetSupervisor,
                 user_stop: threading.Event | None = None):
        self.scenario, self.plan, self.links, self.bus, self.options = scenario, plan, links, bus, options
        self.sup = supervisor
        self.lock = threading.Lock()
        self.t0 = time.monotonic()
        self.deadline = self.t0 + options.flight_timeout_s
        self.sysid: dict[int, int] = {}
        self.index_of: dict[int, int] = {}
        self.states: dict[int, DroneState] = {}
        self.pending: dict[int, queue.SimpleQueue] = {i: queue.SimpleQueue() for i in range(len(links))}
        self.results: dict[int, list[SortieResult]] = {i: [] for i in range(len(links))}
        self.errors: dict[int, str] = {}
        self.stop = threading.Event()
        """The flight is over: the supervisor and the waiting vehicles stop."""
        self.user_stop = user_stop or threading.Event()
        """Ctrl-C (gcs.commands.ctrl_c): no vehicle takes off again, every one in the air goes home."""
        self.maps: list = []
        """Map pictures, drawn after the flight: matplotlib in a vehicle's thread holds the interpreter for
        seconds, long enough for the other vehicles' GCS failsafe (5 s without our heartbeat)."""
        self._losses_seen = 0
        bus.subscribe(self._on_event)

    def clock_s(self) -> float:
        return (time.monotonic() - self.t0) * self.options.speedup

    def _on_event(self, e) -> None:
        if isinstance(e, VehicleState):
            i = self.index_of.get(e.vehicle_id)
            if i is not None:
                with self.lock:
                    self.states[i] = DroneState(e.t_s, e.position_m, e.velocity_mps, e.armed, e.leg_index,
                                                e.to_go_m, e.mode)

    # -- the supervisor thread ------------------------------------------------
    def supervise(self) -> None:
        while not self.stop.wait(SUPERVISOR_PERIOD_S):
            with self.lock:
                states = dict(self.states)
                cmds = self.sup.update(states, self.clock_s())
                losses = [e for e in self.sup.monitor.events if e.kind == "loss"]
            for c in cmds:
                self.pending[c.vehicle].put(c)
            for e in losses[self._losses_seen:]:
                self.bus.publish(Notice(self.sysid.get(e.vehicle, 0),
                                        text=f"LOSS OF SEPARATION: vehicle {self.sysid.get(e.vehicle)} and "
                                        f"{self.sysid.get(e.other)} {e.distance_m:.1f} m apart at "
                                        f"t={e.t_s:.1f} s"))
            self._losses_seen = len(losses)

    # -- a vehicle's thread -------------------------------------------------
    def control(self, i: int):
        """The fly thread's hook: send vehicle ``i``'s pending pause/continue on its own link."""

        def send(gs: GroundStation, rec: FlightRecorder) -> None:
            q = self.pending[i]
            while not q.empty():
                c: Command = q.get()
                vid = self.sysid.get(i, 0)
                other = self.sysid.get(c.other) if c.other is not None else None
                try:
                    self._send(gs, c)
                except VehicleError as e:
                    self.bus.publish(Notice(vid, text=f"{c.action} for {c.reason} refused: {e}"))
                    continue
                if c.action in ("pause", "reposition"):
                    self.bus.publish(Hold(vid, reason=c.reason, other_vehicle_id=other,
                                          distance_m=c.distance_m))
                else:
                    self.bus.publish(Resume(vid, reason=c.reason))

        return send

    def _send(self, gs: GroundStation, c: Command) -> None:
        """One supervisor command as an operator sends it in MAVProxy or QGC."""
        if c.action == "reposition":  # "go to location": GUIDED to the give-way point
            lat, lon, alt = self.scenario.home.to_int(c.target_m)
            gs.command(mavlink.MAV_CMD_DO_REPOSITION, -1.0,
                       float(mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE),
                       0.0, float("nan"), lat, lon, alt, what=f"reposition ({c.reason})", use_int=True)
        elif c.action == "auto":  # back to the mission, at its current item
            gs.set_mode(MODE_AUTO)
        else:
            gs.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 0.0 if c.action == "pause" else 1.0,
                       what=f"{c.action} ({c.reason})")

    def fly_queue(self, i: int) -> None:
        link = self.links[i]
        out = self.options.out_dir / f"vehicle{i + 1}"
        out.mkdir(parents=True, exist_ok=True)
        flights = self.plan.by_vehicle(i)
        for k, f in enumerate(flights):
            while self.clock_s() < f.release_s and not self._stopping():
                time.sleep(0.02)
            while not self._stopping() and not self._takeoff_granted(i, f.vehicle):
                time.sleep(0.02)
            if self._stopping() or time.monotonic() > self.deadline:
                break
            preds = tuple(f.mission.predict(self.scenario.limits))
            sortie = dataclasses.replace(f.sortie, mission=f.mission, predictions=preds)
            with self.lock:
                self.sup.start_sortie(i, f.vehicle, f.mission, self.clock_s())
            # from its second sortie on, only this vehicle's system id is this vehicle: the port a
            # new link gets may be one another vehicle still answers (its earlier sortie's)
            this_link = (dataclasses.replace(link, expect_system_id=self.sysid[i]) if i in self.sysid
                         and link.expect_system_id is None else link)
            try:
                r = fly_sortie(self.scenario, sortie, this_link, self.bus, out_dir=out,
                               scenario_ref=self.options.scenario_ref, sorties_planned=max(2, len(flights)),
                               deadline=self.deadline, control=self.control(i), pack_swap=k > 0,
                               defer_map=self.maps.append,
                               on_vehicle=lambda v, i=i: self._known(i, v.system_id), stop=self.user_stop)
            except StopRequested as e:  # Ctrl-C before this vehicle took off: it stays disarmed
                self.bus.publish(Notice(self.sysid.get(i, 0), text=str(e)))
                with self.lock:
                    self.sup.end_sortie(i)
                break
            except VehicleError as e:
                self.errors[i] = str(e)
                with self.lock:
                    self.sup.end_sortie(i)
                break
            with self.lock:
                if r.error is not None and not r.report.landed:
                    # lost in the air: it comes home on its own failsafe; its column stays its own
                    wait_s = self.options.lost_failsafe_wall_s * self.options.speedup
                    until = max(f.landed_s, self.clock_s()) + wait_s + self.options.lost_column_margin_s
                    self.sup.link_lost(i, f.vehicle, until)
                    self.bus.publish(Notice(self.sysid.get(i, 0),
                                            text=f"link lost in flight: the column of pad {f.vehicle} stays "
                                            f"this vehicle's until t={until:.0f} s"))
                else:
                    self.sup.end_sortie(i)
            while not self.pending[i].empty():  # a hold for a sortie that is over
                self.pending[i].get()
            self.results[i].append(r)
            if r.ended:
                why = str(r.error) if r.error is not None else (r.outcome.message if r.outcome else None)
                self.errors[i] = why or "sortie did not deliver"
                break

    def _stopping(self) -> bool:
        return self.stop.is_set() or self.user_stop.is_set()

    def _takeoff_granted(self, i: int, pad: int) -> bool:
        with self.lock:
            return self.sup.request_takeoff(i, pad)

    def _known(self, i: int, system_id: int) -> None:
        with self.lock:
            other = self.index_of.get(system_id)
            if other is not None and other != i:
                raise VehicleError(f"--connect {self.links[i].connect}: system id {system_id} is also "
                                   f"{self.links[other].connect}'s: every vehicle needs its own "
                                   "(sitl --sysid)")
            self.sysid[i] = system_id
            self.index_of[system_id] = i


def fly_fleet(scenario, sorties: Sequence, links: Sequence[LinkConfig], bus: EventBus, options: FleetOptions,
              plan: FleetPlan | None = None, stop: threading.Event | None = None) -> FleetResult:
    """Plan the fleet (unless given), fly it, write the fleet's files (module docstring).

    ``stop`` set (Ctrl-C): no vehicle takes off again, every vehicle in the air is sent home
    and the flight ends when they have landed (:func:`gcs.flight.fly.fly_mission`)."""
    t0 = time.monotonic()
    n = len(links)
    planner = FleetPlanner(scenario, replan=replanner(scenario), replans=options.replans)
    if plan is None:
        plan = planner.plan(sorties, n, log=lambda t: bus.publish(Notice(0, text=t)))
    options.out_dir.mkdir(parents=True, exist_ok=True)
    sup = FleetSupervisor(scenario, planner.rules, status_period_s=SUPERVISOR_PERIOD_S * options.speedup,
                          segment_free=planner.world.segment_free)
    fleet = _Fleet(scenario, plan, links, bus, options, sup, user_stop=stop)
    threads = [threading.Thread(target=fleet.fly_queue, args=(i,), name=f"vehicle{i + 1}", daemon=True)
               for i in range(n)]
    watcher = threading.Thread(target=fleet.supervise, name="fleet-supervisor", daemon=True)
    watcher.start()
    for t in threads:
        t.start()
    try:
        for t in threads:
            while t.is_alive():
                t.join(0.2)
    finally:
        fleet.stop.set()
        watcher.join(2.0)
        for job in fleet.maps:  # every vehicle is down (or gone): now the pictures
            job()
        _fleet_map(scenario, fleet, options.out_dir / "fleet_map.png")
    result = _result(scenario, plan, fleet, sup, time.monotonic() - t0, options)
    (options.out_dir / "fleet.json").write_text(json.dumps(result.summary, indent=2) + "\n", encoding="utf-8")
    (options.out_dir / "fleet.txt").write_text(result.text + "\n", encoding="utf-8")
    return result


def _fleet_map(scenario, fleet: _Fleet, path: Path) -> None:
    """One map of every vehicle's flown tracks (all its sorties), one colour per vehicle."""
    import numpy as np

    from gcs.logs.mapplot import plot_map

    tracks = []
    for i, results in sorted(fleet.results.items()):
        pts = [s.position_m for r in results if r.recorder is not None for s in r.recorder.track]
        if pts:
            tracks.append((f"vehicle {fleet.sysid.get(i, i + 1)} (pad {i})", np.vstack(pts)))
    if not tracks:
        return
    n = sum(len(r) for r in fleet.results.values())
    plot_map(path, scenario.obstacles, truck_m=scenario.truck.position_m,
             targets=[(t.name, t.position_m) for t in scenario.targets], tracks=tracks,
             bounds=scenario.bounds,
             title=f"{scenario.name}: fleet of {len(fleet.links)}, {n} sortie(s) flown")


def _result(scenario, plan: FleetPlan, fleet: _Fleet, sup: FleetSupervisor, wall_s: float,
            options: FleetOptions) -> FleetResult:
    rows = []
    for i, results in fleet.results.items():
        reports = [r.report for r in results]
        planned = len(plan.by_vehicle(i))
        out = options.out_dir / f"vehicle{i + 1}"
        if reports:
            summary = sorties_summary(reports, planned)
            (out / "report.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
            (out / "report.txt").write_text(format_sorties(reports, planned) + "\n", encoding="utf-8")
        rows.append({
            "vehicle": i + 1, "system_id": fleet.sysid.get(i), "pad": i, "sorties_planned": planned,
            "sorties_flown": len(results),
            "parcels_delivered": sum(r.report.parcels_delivered for r in results),
            "success": all(r.report.success and r.error is None for r in results) and len(results) == planned,
            "error": fleet.errors.get(i),
            "files": [{k: str(v) for k, v in r.files.items()} for r in results],
        })
    sysid = fleet.sysid
    events = [{"t_s": round(c.t_s, 1), "action": c.action, "vehicle": sysid.get(c.vehicle),
               "reason": c.reason, "other": sysid.get(c.other) if c.other is not None else None,
               "distance_m": None if c.distance_m is None else round(c.distance_m, 1)} for c in sup.commands]
    losses = [e for e in sup.monitor.events if e.kind == "loss"]
    least = sup.monitor.least_m
    fleet_map = options.out_dir / "fleet_map.png"
    summary = {
        "vehicles": len(fleet.links), "speedup": options.speedup,
        "parcels_planned": plan.parcels,
        "parcels_delivered": sum(r["parcels_delivered"] for r in rows),
        "planned_parcels_per_hour": round(plan.parcels_per_hour, 2),
        "planned_makespan_s": round(plan.makespan_s, 1),
        "least_separation_m": None if least == float("inf") else round(least, 2),
        "holds": sum(1 for c in sup.commands if c.action == "pause"),
        "holds_column": sum(1 for c in sup.commands if c.action == "pause" and c.reason == "column"),
        "holds_separation": sum(1 for c in sup.commands if c.action == "pause" and c.reason == "separation"),
        "holds_way": sum(1 for c in sup.commands if c.action == "pause" and c.reason == "way"),
        "give_ways": sum(1 for c in sup.commands if c.action == "reposition"),
        "losses_of_separation": len(losses),
        "losses": [{"t_s": round(e.t_s, 1), "vehicles": [sysid.get(e.vehicle), sysid.get(e.other)],
                    "distance_m": round(e.distance_m, 2)} for e in losses],
        "events": events,
        "plan": [{"vehicle": f.vehicle + 1, "sortie": f.sortie.index,
                  "targets": [t.name for t in f.sortie.targets], "release_s": round(f.release_s, 1),
                  "resolution": f.resolution.strategy, "planned_hold_s": round(f.hold_s, 1),
                  "planned_landing_s": round(f.landed_s, 1)} for f in plan.flights],
        "rows": rows,
        "map": str(fleet_map) if fleet_map.is_file() else None,
        "wall_time_s": round(wall_s, 1),
    }
    result = FleetResult(plan, fleet.results, dict(sysid), list(sup.commands), losses,
                         least, summary, "", wall_s, dict(fleet.errors))
    summary["success"] = result.success
    result.text = format_fleet(summary)
    return result


def format_fleet(s: dict) -> str:
    """The fleet summary as text (fleet.txt)."""
    lines = [f"fleet of {s['vehicles']}: {s['parcels_delivered']}/{s['parcels_planned']} parcels delivered, "
             f"planned {s['planned_parcels_per_hour']:.1f} parcels/h ({s['planned_makespan_s']:.0f} s), "
             f"{'success' if s['success'] else 'NOT all delivered'}",
             f"separation: least {s['least_separation_m']} m between airborne drones outside the column, "
             f"{s['losses_of_separation']} losses of separation; holds: {s['holds_column']} for the column, "
             f"{s['holds_separation']} for separation, {s.get('holds_way', 0)} for a drone in the way; "
             f"{s.get('give_ways', 0)} gave way",
             "", f"{'vehicle':>7} {'sysid':>5} {'pad':>3} {'sorties':>9} {'parcels':>7}  result"]
    for r in s["rows"]:
        lines.append(f"{r['vehicle']:>7} {r['system_id'] or '-':>5} {r['pad']:>3} "
                     f"{r['sorties_flown']:>4}/{r['sorties_planned']:<4} {r['parcels_delivered']:>7}  "
                     f"{'ok' if r['success'] else r['error'] or 'failed'}")
    if s["events"]:
        lines += ["", "holds and resumes (fleet clock, simulated s):"]
        for e in s["events"]:
            other = f" for vehicle {e['other']}" if e["other"] is not None else ""
            dist = ("" if e["distance_m"] is None else f", its way home {e['distance_m']} m off"
                    if e["action"] == "reposition" else f", {e['distance_m']} m apart")
            lines.append(f"  t={e['t_s']:8.1f} s  {e['action']:<8} vehicle {e['vehicle']} ({e['reason']}"
                         f"{other}{dist})")
    for e in s["losses"]:
        lines.append(f"  LOSS OF SEPARATION t={e['t_s']} s vehicles {e['vehicles']} {e['distance_m']} m")
    lines += ["", "plan:"]
    for p in s["plan"]:
        lines.append(f"  vehicle {p['vehicle']} sortie {p['sortie']} ({' '.join(p['targets'])}): release "
                     f"{p['release_s']:.0f} s, {p['resolution']}, planned hold {p['planned_hold_s']:.0f} s")
    return "\n".join(lines)


__all__ = ["FleetOptions", "FleetResult", "fly_fleet", "format_fleet"]
