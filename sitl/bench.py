"""``sitl bench``: real-time factor of the whole SITL loop and flight-quality figures.

The whole loop runs as in ``sitl``: physics, sensors, EKF, commander,
executor, guidance, PID and the MAVLink node, with a real UDP link and a
ground station (its own process, as ``gcs`` beside a real ``sitl``, on the
other CPUs when there are) that uploads the mission over MAVLink, arms and
switches to AUTO, then keeps the link up; the loop runs in lockstep as fast
as it can (``--speedup max``), pinned to one CPU.

The default route is the reference delivery: the full Manhattan mission as
``gcs plan missions/manhattan.toml`` writes it (truck -> G1 ... G5 -> truck,
~9.6 km, ~1600 s), stored as ``missions/manhattan_route.waypoints`` because
``sitl`` does not import ``gcs`` (``missions/README.md`` says how to
regenerate it). ``--mission FILE`` flies any other QGC WPL file;
``--route short`` a quick hand-made route (climb to 150 m over the truck,
200 m north, 80 m west, one delivery with a 10 s hold, SmartRTL home).

Figures (truth from the simulation; the vehicle only sees its estimate):

* ``rtf``: simulated seconds per wall second from arming to touchdown;
  ``rtf_cpu`` the same per CPU second of this process (all its threads), which
  shows what another process on the same core took away;
* hover: distance of the true position from the balcony waypoint during the
  holds at the delivery waypoints (max, RMS);
* cross-track: distance of the true position from the mission's own
  polyline (the planned lines between its NAV items) while AUTO follows a
  waypoint leg, takeoff and landing excluded (max, RMS);
* estimator position error: |estimate - truth| over the flight (RMS, max);
* parcels released and whether the flight ended disarmed on the truck pad.

The reference route is the study's single pass, which the real Hummingbird
cannot fly (five parcels are over its payload, the route over its stock
pack). To keep the figures comparable as the planner changes, the bench
flies it with :func:`bench_vehicle`: the stock pack's mass but 60 Wh, and
massless parcels; a performance benchmark, not a delivery (``gcs demo`` flies
the honest sorties).

``--arducopter BINARY`` measures a real ArduCopter SITL instead (idle, its own physics;
sitl/arducopter_rtf.py); both figures side by side: docs/ARDUPILOT_SITL.md.

A run that crashed or did not end on the truck is marked INVALID; medians
are over valid runs only. Prints each run and the medians, or with
``--json`` one JSON object. Exit status 1 when no run is valid.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import statistics
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from missions import MANHATTAN, MISSIONS_DIR
from protocol.airframe import STOCK_PACK
from protocol.command import send_command
from protocol.geodesy import GeoOrigin
from protocol.geometry import polyline_length_m
from protocol.link import GCS_HEARTBEAT, MavLink
from protocol.mission_client import upload_mission
from protocol.mission_items import MissionItem
from protocol.obstacles import ObstacleSet
from protocol.scenario import Scenario, load_scenario
from protocol.wpl import MissionFileError, read_wpl
from sitl.dynamics import POS

M = mavlink
DEFAULT_SCENARIO = MANHATTAN
REFERENCE_ROUTE = MISSIONS_DIR / "manhattan_route.waypoints"
"""The reference delivery mission (``gcs plan missions/manhattan.toml``)."""
CRUISE_Z_M = 150.0
HOLD_S = 10.0
SAMPLE_EVERY_S = 0.1
"""The flight figures sample truth and estimate at 10 Hz (errors change over seconds)."""
MAX_FLIGHT_S = 4000.0
"""A run still flying after this much simulated time is stopped (and invalid)."""
_LOCATED_NAV = (M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LAND)


# -- the short route ----------------------------------------------------------

BENCH_PACK_WH = 60.0


def bench_vehicle(scenario: Scenario) -> Scenario:
    """The scenario with the benchmark's vehicle: a 60 Wh pack at the stock pack's mass, no parcel mass."""
    from dataclasses import replace

    scale = BENCH_PACK_WH / STOCK_PACK.capacity_wh
    pack = replace(STOCK_PACK, name="bench pack (60 Wh at the stock mass)",
                   capacity_mah=STOCK_PACK.capacity_mah * scale)
    targets = tuple(replace(t, parcel_kg=0.0) for t in scenario.targets)
    return replace(scenario, battery=pack, targets=targets)


def route(scenario: Scenario) -> list[np.ndarray]:
    """Short route: truck, over the truck at cruise height, the corner, the delivery point (ENU m)."""
    t = np.array(scenario.truck.position_m, dtype=float)
    over = np.array([t[0], t[1], CRUISE_Z_M])
    corner = over + [0.0, 200.0, 0.0]
    delivery = corner + [-80.0, 0.0, 0.0]
    return [t, over, corner, delivery]


def check_clear(scenario: Scenario, pts: list[np.ndarray], need_m: float = 5.0) -> None:
    world = ObstacleSet(scenario.obstacles)
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        for s in np.linspace(0.0, 1.0, 200):
            p = a + s * (b - a)
            if world.clearance_m(p) < need_m:
                raise SystemExit(f"sitl bench: route point {np.round(p, 1)} is within {need_m} m "
                                 "of a building")


def mission(scenario: Scenario) -> list[MissionItem]:
    """The short route as mission items (takeoff, three waypoints, release, RTL)."""
    home = scenario.home
    t, over, corner, delivery = route(scenario)
    W = M.MAV_CMD_NAV_WAYPOINT

    def wp(seq, p, p1=0.0):
        lat, lon, z = home.to_int(p)
        return MissionItem(seq, W, param1=p1, x=lat, y=lon, z=z)

    lat, lon, _ = home.to_int(t)
    return [
        MissionItem(0, W, current=1, x=lat, y=lon, z=0.0),
        MissionItem(1, M.MAV_CMD_NAV_TAKEOFF, z=10.0),  # above home (the pad)
        wp(2, over), wp(3, corner), wp(4, delivery, HOLD_S),
        MissionItem(5, M.MAV_CMD_DO_GRIPPER, frame=M.MAV_FRAME_MISSION, param1=1,
                    param2=M.GRIPPER_ACTION_RELEASE),
        MissionItem(6, M.MAV_CMD_NAV_RETURN_TO_LAUNCH),
    ]


# -- the mission's geometry (pure) ---------------------------------------------

def _dist_to_segment(p, a, b) -> float:
    # Plain floats: called for every cruise sample of a flight (tens of thousands).
    px, py, pz = float(p[0]), float(p[1]), float(p[2])
    ax, ay, az = float(a[0]), float(a[1]), float(a[2])
    abx, aby, abz = float(b[0]) - ax, float(b[1]) - ay, float(b[2]) - az
    den = abx * abx + aby * aby + abz * abz
    s = 0.0 if den == 0.0 else min(1.0, max(0.0, ((px - ax) * abx + (py - ay) * aby + (pz - az) * abz) / den))
    return math.sqrt((px - ax - s * abx) ** 2 + (py - ay - s * aby) ** 2 + (pz - az - s * abz) ** 2)


@dataclass(frozen=True)
class PlannedLines:
    """The mission's polyline in local ENU: one point per located NAV item, in order.

    ``index[seq]`` is the point of NAV item ``seq``; a takeoff without a
    location is placed above the previous point at its altitude.
    """

    points: tuple[np.ndarray, ...]
    index: dict[int, int]
    holds: dict[int, np.ndarray]
    """Delivery waypoints (followed by a gripper release) -> their position."""

    @classmethod
    def from_items(cls, items: Sequence[MissionItem], origin: GeoOrigin) -> PlannedLines:
        pts: list[np.ndarray] = []
        index: dict[int, int] = {}
        holds: dict[int, np.ndarray] = {}
        for k, it in enumerate(items):
            if k == 0:  # home: where the lines start, not an item the executor flies
                if it.x != 0 or it.y != 0:
                    pts.append(np.asarray(origin.from_int(it.x, it.y, it.z), dtype=float))
                continue
            if it.command not in _LOCATED_NAV:
                continue
            if it.frame not in (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT):
                raise ValueError(f"mission item {k}: frame {it.frame}; the bench measures "
                                 "MAV_FRAME_GLOBAL_RELATIVE_ALT(_INT) missions only")
            if it.x == 0 and it.y == 0:
                if not pts:
                    continue
                p = origin.from_int(*origin.to_int(pts[-1])[:2], it.z)
            else:
                p = origin.from_int(it.x, it.y, it.z)
            index[k] = len(pts)
            pts.append(np.asarray(p, dtype=float))
            nxt = items[k + 1] if k + 1 < len(items) else None
            if (it.command == M.MAV_CMD_NAV_WAYPOINT and nxt is not None
                    and nxt.command == M.MAV_CMD_DO_GRIPPER and nxt.param2 == M.GRIPPER_ACTION_RELEASE):
                holds[k] = pts[-1]
        if len(pts) < 2:
            raise ValueError("the mission has fewer than two located NAV items")
        return cls(tuple(pts), index, holds)

    def cross_track_m(self, p: np.ndarray, seq: int) -> float:
        """Distance from the planned lines next to item ``seq``'s leg (before, the leg, after).

        The neighbours count because a corner is taken early (the executor moves
        to the next item inside the acceptance radius).
        """
        i = self.index[seq]
        lo, hi = max(1, i - 1), min(len(self.points) - 1, i + 1)
        return min(_dist_to_segment(p, self.points[j - 1], self.points[j]) for j in range(lo, hi + 1))

    def length_m(self) -> float:
        return polyline_length_m(self.points)


def judge(samples: list[tuple], lines: PlannedLines, items: Sequence[MissionItem], rec: dict) -> None:
    """Estimator error at every sample; hover error during the delivery holds and cross-track
    while AUTO follows a waypoint leg (appended to ``rec``'s lists)."""
    from autopilot.vehicle import FlightPhase

    W = M.MAV_CMD_NAV_WAYPOINT
    for x0, x1, x2, e0, e1, e2, seq, phase in samples:
        rec["est"].append(math.sqrt((e0 - x0) ** 2 + (e1 - x1) ** 2 + (e2 - x2) ** 2))
        if not 0 < seq < len(items):
            continue
        if phase == FlightPhase.HOLD and seq in lines.holds:
            h = lines.holds[seq]
            rec["hover"].append(math.sqrt((x0 - h[0]) ** 2 + (x1 - h[1]) ** 2 + (x2 - h[2]) ** 2))
        elif phase == FlightPhase.CRUISE and items[seq].command == W and seq in lines.index:
            rec["xtrack"].append(lines.cross_track_m(np.array((x0, x1, x2)), seq))


# -- the ground station -------------------------------------------------------

def _ground_station(port: int, items: list[MissionItem], conn, cpus: set[int] | None) -> None:
    """In its own process: upload, arm, AUTO, then keep the link (heartbeats) until told to stop.

    Reports ``"flying"`` or ``"error: ..."`` on ``conn``; a later message ends it.
    """
    if cpus and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, cpus)
    try:
        with MavLink.connect("127.0.0.1", port, heartbeat=GCS_HEARTBEAT) as link:
            upload_mission(link, items)
            deadline = time.monotonic() + 30
            while send_command(link, 1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != M.MAV_RESULT_ACCEPTED:
                if time.monotonic() > deadline:
                    raise RuntimeError("vehicle never armable")
                time.sleep(0.2)
            if send_command(link, 1, 1, M.MAV_CMD_DO_SET_MODE, 129, 3) != M.MAV_RESULT_ACCEPTED:
                raise RuntimeError("AUTO refused")
            conn.send("flying")
            conn.recv()
    except (EOFError, KeyboardInterrupt):
        pass
    except Exception as e:  # reported by the bench's process
        conn.send(f"error: {type(e).__name__}: {e}")


class GroundStation:
    """The bench's ground station as its own process, as ``gcs`` is beside a real ``sitl``.

    On a thread of the bench's process it would parse every telemetry message on
    the CPU whose real-time factor the bench reports. ``cpus``: where it may run
    (the bench pins itself to one CPU; the station gets the others when there are).
    A failure calls ``on_error`` (which stops the loop) and is returned by :meth:`close`.
    """

    def __init__(self, port: int, items: list[MissionItem], on_error, cpus: set[int] | None):
        ctx = multiprocessing.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_ground_station, args=(port, items, child, cpus), daemon=True)
        self._proc.start()
        child.close()
        self._errors: list[str] = []
        self._watch = threading.Thread(target=self._watch_reports, args=(on_error,), daemon=True)
        self._watch.start()

    def _watch_reports(self, on_error) -> None:
        try:
            report = self._conn.recv()
        except (EOFError, OSError):
            report = "error: the ground station process ended"
        if report != "flying":
            self._errors.append(report.removeprefix("error: "))
            on_error()

    def close(self) -> list[str]:
        """Stop the station; the errors it reported (a normal end reports none)."""
        try:
            self._conn.send("stop")
        except (BrokenPipeError, OSError):
            pass
        self._proc.join(10)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join(5)
        self._watch.join(5)
        self._conn.close()
        return self._errors


# -- one run ------------------------------------------------------------------

def on_pad(scenario: Scenario, p: np.ndarray, tol_m: float = 0.5) -> bool:
    """True position on the truck's pad (within its footprint, at most ``tol_m`` above its top)."""
    t = scenario.truck.position_m
    hx, hy = scenario.truck.pad_size_m[0] / 2, scenario.truck.pad_size_m[1] / 2
    return bool(abs(p[0] - t[0]) <= hx and abs(p[1] - t[1]) <= hy and abs(p[2] - t[2]) <= tol_m)


def run_once(scenario: Scenario, items: list[MissionItem], seed: int,
             ground_cpus: set[int] | None = None) -> dict:
    from autopilot.vehicle import Mode
    from sitl.process import ProcessConfig, SitlProcess, Vehicle, VehicleConfig

    lines = PlannedLines.from_items(items, scenario.home)
    vehicle = Vehicle(scenario, VehicleConfig(seed=seed))
    proc = SitlProcess(vehicle, ProcessConfig(port=0, speedup=math.inf))
    rec = {"armed_at": None, "wall0": None, "cpu0": None, "t0": None, "hover": [], "xtrack": [], "est": []}
    gcs_error: list[str] = []

    ap = vehicle.autopilot

    samples: list[tuple] = []
    """At 10 Hz while armed: truth, estimate, AUTO's item and phase (judged after the flight, so
    the loop whose speed the bench reports does only the copying)."""
    auto = Mode.AUTO
    every = round(SAMPLE_EVERY_S / vehicle.sim.dt_s)

    def on_step(v) -> None:
        if not ap.armed:
            return
        if rec["armed_at"] is None:
            rec["armed_at"], rec["wall0"], rec["t0"] = v.k, time.perf_counter(), v.sim.t_s
            rec["cpu0"] = time.process_time()
        if v.k % every:
            return
        x = v.sim.x
        e = ap.estimate.position_m
        seq = ap.mission.seq if ap.mode == auto else -1
        samples.append((float(x[0]), float(x[1]), float(x[2]), float(e[0]), float(e[1]), float(e[2]),
                        seq, ap.phase))

    done = {"landed": False}

    def stop_when(v) -> bool:
        if rec["armed_at"] is not None and not ap.armed:
            done["landed"] = True
            return True
        return v.sim.t_s > MAX_FLIGHT_S or v.sim.crashed

    station = GroundStation(proc.port, items, proc.stop, ground_cpus)
    try:
        proc.run(on_step=on_step, stop_when=stop_when)
    finally:
        proc.stop()
        gcs_error += station.close()
    if gcs_error:
        raise SystemExit(f"sitl bench: ground station failed: {gcs_error[0]}")
    if rec["wall0"] is None:
        raise SystemExit("sitl bench: the vehicle never armed")
    wall = time.perf_counter() - rec["wall0"]
    cpu = time.process_time() - rec["cpu0"]
    sim_s = vehicle.sim.t_s - rec["t0"]
    end = vehicle.sim.x[POS]
    crash = vehicle.sim.crash
    landed_on_truck = bool(done["landed"] and crash is None and on_pad(scenario, end))
    judge(samples, lines, items, rec)
    hover, xt, est = (np.array(rec[k]) for k in ("hover", "xtrack", "est"))

    def stat(a: np.ndarray, f) -> float | None:
        return float(f(a)) if a.size else None

    rms = lambda a: np.sqrt(np.mean(a**2))  # noqa: E731
    t = scenario.truck.position_m
    problems = []
    if crash is not None:
        problems.append(f"crashed: {crash.describe()}")
    elif not done["landed"]:
        problems.append(f"still flying after {MAX_FLIGHT_S:.0f} s")
    elif not landed_on_truck:
        problems.append(f"landed off the truck at {np.round(end, 1).tolist()}")
    if ap.mission.parcels_delivered < len(lines.holds):
        problems.append(f"{ap.mission.parcels_delivered} of {len(lines.holds)} parcels")
    return {
        "seed": seed,
        "valid": not problems,
        "problems": problems,
        "flight_s": sim_s,
        "wall_s": wall,
        "rtf": sim_s / wall,
        "rtf_cpu": sim_s / cpu,
        "us_per_step": wall / (sim_s / vehicle.sim.dt_s) * 1e6,
        "hover_error_max_m": stat(hover, np.max),
        "hover_error_rms_m": stat(hover, rms),
        "cruise_xtrack_max_m": stat(xt, np.max),
        "cruise_xtrack_rms_m": stat(xt, rms),
        "estimator_error_rms_m": stat(est, rms),
        "estimator_error_max_m": stat(est, np.max),
        "parcels": ap.mission.parcels_delivered,
        "parcels_planned": len(lines.holds),
        "landed_on_truck": landed_on_truck,
        "landing_offset_m": float(np.hypot(end[0] - t[0], end[1] - t[1])),
        "battery_remaining_pct": float(vehicle.sim.battery_state().remaining_pct),
        "final_mode": ap.mode.name,
    }


FIELDS = [
    ("rtf", "real-time factor (x)", "{:.1f}"),
    ("rtf_cpu", "simulated s per CPU s of this process", "{:.1f}"),
    ("us_per_step", "whole loop per 2 ms step (us)", "{:.1f}"),
    ("flight_s", "flight time (s, simulated)", "{:.1f}"),
    ("hover_error_max_m", "hover error max (m)", "{:.3f}"),
    ("hover_error_rms_m", "hover error RMS (m)", "{:.3f}"),
    ("cruise_xtrack_max_m", "cruise cross-track max (m)", "{:.3f}"),
    ("cruise_xtrack_rms_m", "cruise cross-track RMS (m)", "{:.3f}"),
    ("estimator_error_rms_m", "estimator position error RMS (m)", "{:.3f}"),
    ("estimator_error_max_m", "estimator position error max (m)", "{:.3f}"),
    ("parcels", "parcels released", "{:.0f}"),
    ("landing_offset_m", "landing offset from pad centre (m)", "{:.3f}"),
    ("battery_remaining_pct", "battery remaining (%)", "{:.1f}"),
]


def medians(runs: list[dict]) -> dict:
    """Median of every figure over the valid runs (None where no run has it)."""
    out = {}
    for k, _, _ in FIELDS:
        vals = [r[k] for r in runs if r["valid"] and r[k] is not None]
        out[k] = statistics.median(vals) if vals else None
    return out


def _fmt(fmt: str, v) -> str:
    return "-" if v is None else fmt.format(v)


def load_items(args, scenario: Scenario) -> tuple[list[MissionItem], str]:
    if args.route == "short":
        check_clear(scenario, route(scenario)[1:])
        return mission(scenario), "short route (hand-made, one delivery)"
    path = Path(args.mission) if args.mission else REFERENCE_ROUTE
    try:
        return read_wpl(path), str(path)
    except (MissionFileError, OSError) as e:
        raise SystemExit(f"sitl bench: --mission {path}: {e}") from None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="sitl bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default=str(DEFAULT_SCENARIO))
    g = p.add_mutually_exclusive_group()
    g.add_argument("--mission", metavar="FILE",
                   help="QGC WPL mission to fly (default: missions/manhattan_route.waypoints, "
                   "the reference delivery route)")
    g.add_argument("--route", choices=["reference", "short"], default="reference",
                   help="reference: the full Manhattan delivery (~1600 s simulated); short: one "
                   "delivery near the truck (~120 s)")
    p.add_argument("--runs", type=int, default=3, help="runs (seeds 1..N); medians over the valid runs")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.add_argument("--cpu", type=int, default=None, help="pin to this CPU (default: the first allowed)")
    p.add_argument("--arducopter", metavar="BINARY",
                   help="instead: a real ArduCopter SITL binary's real-time factor, idle on the ground "
                   "(sitl/arducopter_rtf.py; e.g. ../shared/arducopter/arducopter)")
    p.add_argument("--arducopter-speedup", type=int, default=1000, metavar="N",
                   help="its --speedup (default 1000: as fast as it goes)")
    p.add_argument("--seconds", type=float, default=15.0, help="wall seconds measured (--arducopter)")
    args = p.parse_args(argv)
    if args.runs < 1:
        p.error("--runs must be >= 1")
    if args.arducopter:
        return _arducopter(args)
    scenario = bench_vehicle(load_scenario(args.scenario))
    items, name = load_items(args, scenario)
    try:
        lines = PlannedLines.from_items(items, scenario.home)
    except ValueError as e:
        raise SystemExit(f"sitl bench: {name}: {e}") from None
    if hasattr(os, "sched_setaffinity"):
        cpus = sorted(os.sched_getaffinity(0))
        cpu = args.cpu if args.cpu is not None else cpus[0]
        if cpu not in cpus:
            p.error(f"--cpu {cpu}: not one of the allowed CPUs {cpus}")
        os.sched_setaffinity(0, {cpu})
        ground_cpus = (set(cpus) - {cpu}) or {cpu}
    else:
        ground_cpus = None
    load0 = _loadavg()
    runs = [run_once(scenario, items, seed, ground_cpus) for seed in range(1, args.runs + 1)]
    load = f"{load0} at start, {_loadavg()} at end (1/5/15 min)"
    med = medians(runs)
    n_valid = sum(r["valid"] for r in runs)
    if args.json:
        print(json.dumps({"scenario": args.scenario, "mission": name, "items": len(items),
                          "planned_length_m": lines.length_m(), "valid_runs": n_valid,
                          "landed_on_truck_all": all(r["landed_on_truck"] for r in runs),
                          "median": med, "runs": runs, "loadavg": load}, indent=2))
        return 0 if n_valid else 1
    print(f"sitl bench: {args.scenario}, mission {name} ({len(items)} items, "
          f"{lines.length_m():.0f} m planned), {len(runs)} runs")
    print(f"  machine load {load}")
    w = max(len(label) for _, label, _ in FIELDS)
    print(f"  {'':<{w}}  {'median':>8}  " + "  ".join(f"{'seed ' + str(r['seed']):>8}" for r in runs))
    for k, label, fmt in FIELDS:
        print(f"  {label:<{w}}  {_fmt(fmt, med[k]):>8}  "
              + "  ".join(f"{_fmt(fmt, r[k]):>8}" for r in runs))
    print(f"  {'landed on the truck':<{w}}  {'':>8}  "
          + "  ".join(f"{'yes' if r['landed_on_truck'] else 'NO':>8}" for r in runs))
    for r in runs:
        if not r["valid"]:
            print(f"  seed {r['seed']}: INVALID, not a benchmark figure: " + "; ".join(r["problems"]))
    if not n_valid:
        print("  no valid run: no medians")
        return 1
    print(f"  medians over {n_valid} valid run(s) of {len(runs)}")
    return 0


def _loadavg() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


if __name__ == "__main__":
    sys.exit(main())


def _arducopter(args) -> int:
    from sitl.arducopter_rtf import measure_arducopter_rtf

    try:
        r = measure_arducopter_rtf(args.arducopter, args.arducopter_speedup, args.seconds)
    except (ValueError, RuntimeError, OSError) as e:
        raise SystemExit(f"sitl bench: {e}") from None
    if args.json:
        print(json.dumps({"arducopter": str(args.arducopter), "speedup": r.speedup,
                          "wall_s": round(r.seconds_wall, 2), "simulated_s": round(r.seconds_simulated, 2),
                          "rtf": round(r.rtf, 1), "simulated_per_cpu_s": round(r.simulated_per_cpu_s, 1),
                          "load_1min": round(os.getloadavg()[0], 2)}))
    else:
        print(f"ArduCopter SITL {args.arducopter} idle at --speedup {r.speedup}: "
              f"{r.seconds_simulated:.1f} s simulated in {r.seconds_wall:.1f} s wall = {r.rtf:.1f}x "
              f"real time, {r.simulated_per_cpu_s:.1f} simulated s per CPU s (load {os.getloadavg()[0]:.2f})")
    return 0
