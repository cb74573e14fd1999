"""One campaign flight: a real ``sitl`` process and the ground-station library flying against it.

:func:`run_flight` is what a Dask worker runs. It starts the vehicle
(``sitl --speedup max --wait-gcs`` on an OS-chosen loopback port, fault flags
from the flight's spec), puts the lossy relay in between for link faults, and
plans and flies the delivery with the same library calls as ``gcs fly``
(:func:`gcs.mission.delivery_plan.plan_delivery`,
:func:`gcs.flight.delivery.fly_delivery`; its tlog, reports and maps land in the
flight's folder). The verdict (:func:`gcs.campaign.matrix.judge`) comes from
the typed results (each sortie's ``DeliveryReport`` and recorder) and events
(``Failsafe``, ``ParcelReleased``, which also times a link_loss fault), plus the
vehicle's own console for the failsafes a lost link hid from the ground station.
It returns a plain dict, so the result travels back from any worker.

Errors: whatever the flight does (a refusal, a crash, a ground station that
gives up) is a result with a reason, never an exception; only a vehicle that
cannot be started raises (Dask then retries the flight elsewhere). The sitl
dies with the worker (Linux ``PR_SET_PDEATHSIG``), so a killed worker leaves no
simulator running at full speed.

CPU time is the sitl's (``RUSAGE_CHILDREN``) plus this worker process's own
(``time.process_time``: the ground station's threads), exact while a worker
process runs one flight at a time (``gcs campaign`` starts one thread per worker).
"""

from __future__ import annotations

import functools
import json
import os
import resource
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from gcs.campaign.matrix import FlightSpec, failsafes_in, judge
from gcs.flight.sitl_launcher import die_with_parent
from protocol.relay import LinkFaults, UdpRelay
from protocol.sitl_faults import LIST_FAULTS_FLAG, parse_fault_list
from protocol.vehicle_texts import parse_console_line
from protocol.wind_flags import wind_flags

LINK_LOSS_POLL_S = 0.05


def sitl_flags() -> set[str]:
    """The fault flags this installation's ``sitl`` accepts: its ``--list-faults`` answer
    (:mod:`protocol.sitl_faults`). An older sitl without that query injects nothing we know of.

    Asked of the program, as of any vehicle: the ground station never imports the simulator.
    """
    r = subprocess.run([sys.executable, "-m", "sitl.cli", LIST_FAULTS_FLAG], capture_output=True, text=True,
                       timeout=60, stdin=subprocess.DEVNULL)
    if r.returncode != 0:
        return set()
    return set(parse_fault_list(r.stdout))


def sitl_fault_args(spec: FlightSpec) -> list[str]:
    f = spec.fault
    args = []
    if f.kind == "gps_outage":
        args += ["--gps-outage", f"{f.start_s:g}:{f.duration_s:g}"]
    elif f.kind == "low_battery":
        args += ["--battery-pct", f"{f.battery_pct:g}"]
    elif f.kind == "turbulence":
        args += ["--turbulence", f"{f.turbulence_mps:g}", "--wind-seed", str(spec.seed)]
    if spec.wind_mps is not None:
        args += wind_flags(spec.wind_mps, spec.wind_from_deg)
    return args


LINK_LOSS_SPEEDUP = 20
"""The sitl's speed-up in a link_loss flight. The vehicle's GCS failsafe counts wall seconds
(a ground station's heartbeat is a wall-clock 1 Hz), so at full speed (~140x) its 5 s are
~700 simulated seconds, longer than what is left of most sorties after the blackout starts,
and the failsafe would never be put to the test; at 20x the 18-24 s blackout covers 360-480 s
of flight and the failsafe's 5 s + 10 s are 100 + 200 s of it."""


def sitl_speedup(spec: FlightSpec) -> str:
    return str(LINK_LOSS_SPEEDUP) if spec.fault.kind == "link_loss" else "max"


class _LinkLoss:
    """A link_loss fault: the uplink goes when its parcel is released and comes back in wall time.

    A bus subscriber: the k-th :class:`~gcs.events.ParcelReleased` makes the relay drop
    every datagram to the vehicle, so the vehicle hears no GCS heartbeat; a timer gives
    the link back ``duration_s`` wall seconds later.
    """

    def __init__(self, spec: FlightSpec, relay):
        self.relay = relay
        self.how = "relay uplink dropped"
        self.after_parcel = int(spec.fault.after_parcel)
        self.duration_s = float(spec.fault.duration_s)
        self.released = 0
        self.started_wall: float | None = None
        self.ended = False
        self._lock = threading.Lock()
        self._timer: threading.Timer | None = None

    def _set(self, lost: bool) -> None:
        self.relay.set_faults(LinkFaults(drop=1.0) if lost else LinkFaults(), direction="up")

    def __call__(self, event) -> None:
        from gcs.events import ParcelReleased

        if not isinstance(event, ParcelReleased):
            return
        with self._lock:
            self.released += 1
            if self.released == self.after_parcel:
                self._start()

    def start(self) -> None:
        """Drop the uplink now, for ``duration_s`` wall seconds (once)."""
        with self._lock:
            self._start()

    def _start(self) -> None:
        if self.started_wall is None:
            self._set(True)
            self.started_wall = time.monotonic()
            self._timer = threading.Timer(self.duration_s, self.end)
            self._timer.daemon = True
            self._timer.start()

    def end(self) -> None:
        """Give the link back (also when the flight ends during the blackout)."""
        with self._lock:
            if self._timer is not None:
                self._timer.cancel()
            if self.started_wall is not None and not self.ended:
                self._set(False)
                self.ended = True


class _Journal:
    """A bus subscriber: what a person would have read (``gcs.log``) and the failsafes announced."""

    def __init__(self, path: Path):
        self._f = open(path, "w", encoding="utf-8")  # noqa: SIM115 - closed in close()
        self.failsafes: list[str] = []
        self.released: list[str] = []

    def __call__(self, event) -> None:
        from gcs.events import Alert, Failsafe, Notice, ParcelReleased

        if isinstance(event, Failsafe):
            self.failsafes.append(event.reason)
        elif isinstance(event, ParcelReleased):
            self.released.append(event.target)
        if isinstance(event, Notice | Alert):
            self._f.write(event.text + "\n")

    def close(self) -> None:
        self._f.close()


@functools.cache
def warm_sitl(scenario: str) -> float:
    """Once per worker process: a 1 s sitl run, so the flights' sitl find their numba kernels compiled.

    A cold cache (fresh install, new code) costs a sitl ~15 CPU-seconds of compiling
    on its first steps, during which it cannot answer the ground station's upload.
    Returns the wall seconds it took.
    """
    t0 = time.monotonic()
    subprocess.run([sys.executable, "-m", "sitl.cli", scenario, "--listen", "udpin:127.0.0.1:0", "--duration",
                    "1", "--speedup", "max", "--quiet"], capture_output=True, timeout=900,
                   stdin=subprocess.DEVNULL, preexec_fn=die_with_parent)
    return time.monotonic() - t0


def _children_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_flight(spec_dict: dict, out_root: str) -> dict:
    """Fly one flight of the campaign; its result (fields: :func:`gcs.campaign.matrix.summarize`)."""
    spec = FlightSpec.from_dict(spec_dict)
    out = Path(out_root) / spec.name
    shutil.rmtree(out, ignore_errors=True)  # a retried flight starts clean
    out.mkdir(parents=True, exist_ok=True)
    warm_sitl(spec.scenario)  # not counted in the flight's time
    t0, cpu0, own0 = time.monotonic(), _children_cpu_s(), time.process_time()
    worker = {"host": socket.gethostname(), "pid": os.getpid()}
    # who flies it, written first: a person (or a test) can see which worker to look at
    (out / "spec.json").write_text(json.dumps({"spec": spec.to_dict(), "worker": worker}, indent=2) + "\n",
                                   encoding="utf-8")
    base = {"flight": spec.index, "seed": spec.seed, "scenario": spec.scenario, "fault": spec.fault.to_dict(),
            "fault_text": spec.fault.describe(), "wind_mps": spec.wind_mps,
            "wind_from_deg": spec.wind_from_deg, "out": str(out), "worker": worker}
    try:
        scenario, sorties = _plan(spec)
    except Exception as e:  # noqa: BLE001 - any planning failure is this flight's result, not the campaign's end
        return base | _failed(f"planning on this worker: {e}")
    result = base | _fly(spec, scenario, sorties, out)
    result["wall_s"] = round(time.monotonic() - t0, 2)
    result["cpu_s"] = round(_children_cpu_s() - cpu0 + time.process_time() - own0, 2)
    (out / "result.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return result


def _failed(reason: str) -> dict:
    return {"verdict": "failed", "reason": reason, "parcels_planned": None, "parcels_delivered": None,
            "collisions": None, "landed_at_truck": False, "failsafes": []}


def _plan(spec: FlightSpec):
    """The flight's scenario (its cell's forecast wind) and sorties, as ``gcs fly`` plans them."""
    from gcs.mission.delivery_plan import (
        CityOptions,
        PlanOptions,
        WindOptions,
        apply_wind,
        load_city,
        plan_delivery,
    )

    scenario = apply_wind(load_city(CityOptions(spec.scenario, targets=spec.targets)),
                          WindOptions(spec.wind_mps, spec.wind_from_deg))  # module gcs.campaign.matrix
    return scenario, plan_delivery(scenario, PlanOptions(seed=spec.seed, candidates=spec.candidates))


def _fly(spec: FlightSpec, scenario, sorties, out: Path) -> dict:
    """sitl (+ relay) + :func:`~gcs.flight.delivery.fly_delivery` to the end; the judged result."""
    from gcs.events import EventBus
    from gcs.flight.delivery import FlyOptions, fly_delivery, scenario_ref
    from gcs.flight.fly import LinkConfig
    from gcs.flight.sitl_launcher import SitlLauncher

    notes: dict = {}
    # a generous start: on a fresh install every worker's first sitl compiles its numba kernels at once
    sitl = SitlLauncher(spec.scenario, out / "sitl.log", speedup=sitl_speedup(spec), seed=spec.seed,
                       start_timeout_s=300.0,
                       extra_args=("--wait-gcs", "--telemetry-wall-hz", "100", *sitl_fault_args(spec)),
                       preexec_fn=die_with_parent)
    port = sitl.start()  # SitlError: let Dask retry the flight
    relay = loss = None
    bus = EventBus()
    journal = _Journal(out / "gcs.log")
    bus.subscribe(journal)
    try:
        f = spec.fault
        if f.kind in ("lossy_link", "link_loss"):
            faults = (LinkFaults(drop=f.drop, duplicate=f.duplicate, reorder=f.reorder)
                      if f.kind == "lossy_link" else LinkFaults())
            relay = UdpRelay(("127.0.0.1", port), faults, seed=spec.seed)
        if f.kind == "link_loss":
            loss = _LinkLoss(spec, relay)
            bus.subscribe(loss)
        connect = relay.port if relay is not None else port
        try:
            result = fly_delivery(scenario, sorties, LinkConfig(f"udpout:127.0.0.1:{connect}",
                                                                heartbeat_timeout_s=60.0),
                                  bus, FlyOptions(out, scenario_ref(spec.scenario), spec.flight_timeout_s))
        except Exception as e:  # noqa: BLE001 - a refusal, a silent vehicle, a bug: this flight's result
            return _failed(f"ground station: {e}") | notes
        finally:
            if loss is not None:
                loss.end()
        if loss is not None:
            notes["link_loss_started"] = loss.started_wall is not None
            notes["link_loss_how"] = loss.how
        if relay is not None:
            notes["relay"] = {k: v.as_dict() for k, v in relay.stats().items()}
    finally:
        journal.close()
        if relay is not None:
            relay.close()
        sitl.stop()
    return _judge_flight(spec, scenario, out, result, journal) | notes


def _touchdown(rec) -> np.ndarray | None:
    """Where the vehicle touched down, from what the ground station heard of the last sortie."""
    if rec is None or not rec.track:
        return None
    if rec.touchdown_t_s is None:
        # the landed-state message can be lost (a lossy link): a vehicle the report calls
        # landed sits where its last position says
        return rec.track[-1].position_m
    after = [s for s in rec.track if s.t_s >= rec.touchdown_t_s - 1e-9]
    return (after[0] if after else rec.track[-1]).position_m


def _judge_flight(spec: FlightSpec, scenario, out: Path, result, journal: _Journal) -> dict:
    """The verdict from the delivery's typed result and the events the flight published."""
    reports = result.reports
    if not reports:
        return _failed(f"no sortie flown: {result.stopped or result.error}")
    legs = [leg for r in reports for leg in r.legs]
    predicted = sum(leg.predicted_energy_wh for leg in legs)
    used_each = [r.energy_used_wh for r in reports]
    used = sum(used_each) if all(u is not None for u in used_each) else None
    clearances = [r.min_clearance_m for r in reports if r.min_clearance_m is not None]
    times = [r.flight_time_s for r in reports]
    last = result.sorties[-1]
    pos = _touchdown(last.recorder)
    end_t = last.recorder.t_s if last.recorder is not None else None
    parcels_planned = len(scenario.targets)  # cut to the spec's targets when loaded
    parcels_delivered = sum(r.parcels_delivered for r in reports)
    completed = all(r.mission_completed for r in reports) and len(reports) == result.planned
    landed = all(r.landed for r in reports)
    truck = np.asarray(scenario.truck.position_m, dtype=float)
    half = np.asarray(scenario.truck.pad_size_m, dtype=float) / 2.0
    offset = None
    landed_at_truck = False
    if pos is not None and reports[-1].landed:
        offset = float(np.hypot(*(pos[:2] - truck[:2])))
        landed_at_truck = bool(np.all(np.abs(pos[:2] - truck[:2]) <= half) and abs(pos[2] - truck[2]) < 1.0)
    # the vehicle's own output as well: a ground station that lost the link also lost those texts
    try:
        sitl_lines = (out / "sitl.log").read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        sitl_lines = []
    warnings = [w for r in reports for w in r.vehicle_warnings]
    # the sitl's console lines are read by the contract (protocol.vehicle_texts)
    console = [said[2] for said in map(parse_console_line, sitl_lines) if said is not None]
    failsafes = failsafes_in([*journal.failsafes, *warnings, *console])
    verdict, reason = judge(spec.fault.kind, parcels_planned=parcels_planned,
                            parcels_delivered=parcels_delivered, mission_completed=completed,
                            collisions=sum(r.collisions for r in reports), landed_at_truck=landed_at_truck,
                            failsafes=failsafes)
    if result.error is not None and verdict == "failed":
        reason = f"{reason}; ground station: {result.error}"
    notes = {}
    if spec.fault.kind == "link_loss" and len(journal.released) < int(spec.fault.after_parcel):
        notes["link_loss_note"] = "the blackout never started (its parcel was not released)"
    return {
        "verdict": verdict, "reason": reason,
        "gcs_error": str(result.error) if result.error is not None else None,
        "parcels_planned": parcels_planned, "parcels_delivered": parcels_delivered,
        "parcels_released": journal.released,
        "sorties_planned": result.planned, "sorties_flown": len(reports),
        "mission_completed": completed, "collisions": sum(r.collisions for r in reports),
        "min_clearance_m": min(clearances) if clearances else None,
        "energy_predicted_wh": round(predicted, 3), "energy_used_wh": used,
        "energy_error_pct": (round(100.0 * (used - predicted) / predicted, 2)
                             if used is not None and predicted > 0 and completed else None),
        "planned_length_m": round(sum(leg.planned_length_m for leg in legs), 1),
        "landed": landed, "landed_at_truck": landed_at_truck,
        "landing_offset_m": round(offset, 3) if offset is not None else None,
        "failsafes": failsafes,
        "sim_s": round(sum(times), 2) if all(t is not None for t in times) else end_t,
        "battery_remaining_pct": reports[-1].battery_remaining_pct,
    } | notes
