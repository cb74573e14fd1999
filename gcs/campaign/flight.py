"""One campaign flight on real processes: a ``sitl`` and a ``gcs fly`` against it, with its fault.

:func:`run_flight` is what a Dask worker runs. It starts the vehicle
(``sitl --speedup max --wait-gcs`` on an OS-chosen loopback port, fault flags
from the flight's spec), puts the lossy relay in between for link faults,
runs ``gcs fly`` as a subprocess exactly as a person would (its tlog, report
and map land in the flight's folder), then reads the report and the tlog
back to judge the flight (:func:`gcs.campaign.matrix.judge`). It returns a plain
dict, so the result travels back from any worker.

Errors: whatever the flight does (a refusal, a crash, a ground station that
gives up) is a result with a reason, never an exception; only a vehicle that
cannot be started raises (Dask then retries the flight elsewhere). Both
children die with the worker (Linux ``PR_SET_PDEATHSIG``), so a killed
worker leaves no simulator running at full speed.

CPU time is measured on the children (``RUSAGE_CHILDREN``), which is exact
while a worker process runs one flight at a time (``gcs campaign`` starts
one thread per worker).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import json
import os
import resource
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from gcs.campaign.matrix import FlightSpec, failsafes_in, judge
from protocol.relay import LinkFaults, UdpRelay
from protocol.sitl_faults import LIST_FAULTS_FLAG, parse_fault_list
from protocol.vehicle_texts import ParcelReleasedText, parse, parse_console_line

PR_SET_PDEATHSIG = 1
LINK_LOSS_POLL_S = 0.05


def die_with_parent() -> None:
    """In a child before exec: SIGTERM when the parent goes (Linux; elsewhere nothing)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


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
        args += ["--wind-speed", f"{spec.wind_mps:g}", "--wind-from", f"{spec.wind_from_deg:g}"]
    return args


LINK_LOSS_SPEEDUP = 20
"""The sitl's speed-up in a link_loss flight. The vehicle's GCS failsafe counts wall seconds
(a ground station's heartbeat is a wall-clock 1 Hz), so at full speed (~140x) its 5 s are
~700 simulated seconds, longer than what is left of most sorties after the blackout starts,
and the failsafe would never be put to the test; at 20x the 18-24 s blackout covers 360-480 s
of flight and the failsafe's 5 s + 10 s are 100 + 200 s of it."""


def sitl_speedup(spec: FlightSpec) -> str:
    return str(LINK_LOSS_SPEEDUP) if spec.fault.kind == "link_loss" else "max"


def gcs_fly_command(spec: FlightSpec, port: int, out: Path) -> list[str]:
    cmd = [sys.executable, "-m", "gcs.cli", "fly", spec.scenario, "--connect", f"udpout:127.0.0.1:{port}",
           "--out", str(out), "--json", "--seed", str(spec.seed), "--candidates", str(spec.candidates),
           "--timeout", "60", "--flight-timeout", f"{spec.flight_timeout_s:g}"]
    if spec.targets is not None:
        cmd += ["--targets", str(spec.targets)]
    if spec.wind_mps is not None:  # the forecast the sorties are planned for (module gcs.campaign.matrix)
        cmd += ["--wind-speed", f"{spec.wind_mps:g}", "--wind-from", f"{spec.wind_from_deg:g}"]
    return cmd


class _LogWatch:
    """Reads a growing text file (the sitl's output) line by line as it is written."""

    def __init__(self, path: Path):
        self.path = path
        self._pos = 0
        self._partial = ""

    def new_lines(self) -> list[str]:
        try:
            with open(self.path, encoding="utf-8", errors="replace") as f:
                f.seek(self._pos)
                text = f.read()
                self._pos = f.tell()
        except OSError:
            return []
        text = self._partial + text
        lines = text.split("\n")
        self._partial = lines.pop()
        return lines


class _LinkLoss:
    """A link_loss fault: the link goes when its parcel is released and comes back in wall time.

    Through the relay the uplink (ground station -> vehicle) drops every
    datagram, so the vehicle hears no GCS heartbeat.
    """

    def __init__(self, spec: FlightSpec, sitl_log: Path, relay: UdpRelay):
        self.relay = relay
        self.how = "relay uplink dropped"
        self.after_parcel = spec.fault.after_parcel
        self.duration_s = float(spec.fault.duration_s)
        self.watch = _LogWatch(sitl_log)
        self.started_wall: float | None = None
        self.ended = False

    def _set(self, lost: bool) -> None:
        self.relay.set_faults(LinkFaults(drop=1.0) if lost else LinkFaults(), direction="up")

    def _released_enough(self, line: str) -> bool:
        """A console line of the vehicle saying it released the trigger's parcel (or a later one)."""
        said = parse_console_line(line)
        release = parse(said[2]) if said is not None else None
        return isinstance(release, ParcelReleasedText) and release.count >= self.after_parcel

    def poll(self, now: float) -> None:
        if self.started_wall is None:
            if any(self._released_enough(line) for line in self.watch.new_lines()):
                self._set(True)
                self.started_wall = now
        elif not self.ended and now - self.started_wall >= self.duration_s:
            self._set(False)
            self.ended = True

    def end(self) -> None:
        """Give the link back (a flight that ends during the blackout)."""
        if self.started_wall is not None and not self.ended:
            self._set(False)
            self.ended = True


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
    t0, cpu0, thread0 = time.monotonic(), _children_cpu_s(), time.thread_time()
    worker = {"host": socket.gethostname(), "pid": os.getpid()}
    # who flies it, written first: a person (or a test) can see which worker to look at
    (out / "spec.json").write_text(json.dumps({"spec": spec.to_dict(), "worker": worker}, indent=2) + "\n",
                                   encoding="utf-8")
    base = {"flight": spec.index, "seed": spec.seed, "scenario": spec.scenario, "fault": spec.fault.to_dict(),
            "fault_text": spec.fault.describe(), "wind_mps": spec.wind_mps,
            "wind_from_deg": spec.wind_from_deg, "out": str(out), "worker": worker}
    try:
        from protocol.scenario import ScenarioError, load_scenario

        scenario = load_scenario(spec.scenario)
    except (ScenarioError, OSError) as e:
        return base | _failed(f"scenario on this worker: {e}")
    code, notes = _fly(spec, out)
    result = base | _judge_flight(spec, scenario, out, code, notes)
    result["wall_s"] = round(time.monotonic() - t0, 2)
    result["cpu_s"] = round(_children_cpu_s() - cpu0 + time.thread_time() - thread0, 2)
    (out / "result.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return result


def _failed(reason: str) -> dict:
    return {"verdict": "failed", "reason": reason, "parcels_planned": None, "parcels_delivered": None,
            "collisions": None, "landed_at_truck": False, "failsafes": []}


def _fly(spec: FlightSpec, out: Path) -> tuple[int | None, dict]:
    """Run sitl (+ relay) + gcs fly to the end; (gcs fly's exit code or None on timeout, notes)."""
    from gcs.flight.sitl_launcher import SitlLauncher

    notes: dict = {}
    # a generous start: on a fresh install every worker's first sitl compiles its numba kernels at once
    sitl = SitlLauncher(spec.scenario, out / "sitl.log", speedup=sitl_speedup(spec), seed=spec.seed,
                       start_timeout_s=300.0,
                       extra_args=("--wait-gcs", "--telemetry-wall-hz", "100", *sitl_fault_args(spec)),
                       preexec_fn=die_with_parent)
    port = sitl.start()  # SitlError: let Dask retry the flight
    relay = loss = None
    try:
        f = spec.fault
        if f.kind in ("lossy_link", "link_loss"):
            faults = (LinkFaults(drop=f.drop, duplicate=f.duplicate, reorder=f.reorder)
                      if f.kind == "lossy_link" else LinkFaults())
            relay = UdpRelay(("127.0.0.1", port), faults, seed=spec.seed)
        connect = relay.port if relay is not None else port
        # gcs fly plans before it connects; planning time is bounded by the planner, not by us
        limit_s = spec.flight_timeout_s + 600.0
        with open(out / "fly.json", "w", encoding="utf-8") as so, \
                open(out / "gcs.log", "w", encoding="utf-8") as se:
            gcs = subprocess.Popen(gcs_fly_command(spec, connect, out), stdout=so, stderr=se,
                                   stdin=subprocess.DEVNULL, preexec_fn=die_with_parent)
            if f.kind == "link_loss":
                loss = _LinkLoss(spec, out / "sitl.log", relay)
            end = time.monotonic() + limit_s
            code = None
            while time.monotonic() < end:
                try:
                    code = gcs.wait(LINK_LOSS_POLL_S)
                    break
                except subprocess.TimeoutExpired:
                    pass
                if loss is not None:
                    loss.poll(time.monotonic())
            if loss is not None:
                loss.end()
            if code is None:
                gcs.terminate()
                try:
                    gcs.wait(10.0)
                except subprocess.TimeoutExpired:
                    gcs.kill()
                    gcs.wait()
        if loss is not None:
            notes["link_loss_started"] = loss.started_wall is not None
            notes["link_loss_how"] = loss.how
        if relay is not None:
            notes["relay"] = {k: v.as_dict() for k, v in relay.stats().items()}
        return code, notes
    finally:
        if relay is not None:
            relay.close()
        sitl.stop()


def _gcs_error(out: Path) -> str:
    try:
        lines = (out / "gcs.log").read_text(encoding="utf-8", errors="replace").strip().splitlines()
    except OSError:
        return "no output"
    errs = [ln for ln in lines if "error:" in ln]
    return (errs[-1] if errs else (lines[-1] if lines else "no output")).strip()


def _touchdown(tlog: Path, scenario) -> tuple[np.ndarray | None, float | None]:
    """Where the vehicle touched down and the last simulated time, from a flight's tlog."""
    from gcs.logs.report import FlightRecorder
    from gcs.logs.tlog import read_tlog

    try:
        log = read_tlog(tlog)
    except OSError:
        return None, None
    rec = FlightRecorder(origin=scenario.home)
    for m in log.messages:
        rec.add(m)
    if not rec.track:
        return None, rec.t_s
    if rec.touchdown_t_s is None:
        # the landed-state message can be lost (a frozen ground station's full socket): a
        # vehicle the report calls landed sits where its last position says
        return rec.track[-1].position_m, rec.t_s
    after = [s for s in rec.track if s.t_s >= rec.touchdown_t_s - 1e-9]
    return (after[0] if after else rec.track[-1]).position_m, rec.t_s


def _judge_flight(spec: FlightSpec, scenario, out: Path, code: int | None, notes: dict) -> dict:
    if code is None:
        return _failed(f"gcs fly did not finish within {spec.flight_timeout_s + 600:g} s") | notes
    try:
        rep = json.loads((out / "report.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return _failed(f"gcs fly exit {code} without a report: {_gcs_error(out)}") | notes
    # a delivery flown in sorties reports each sortie under "reports"; the last one lands last
    sorties = rep.get("reports") or [rep]
    legs = [leg for r in sorties for leg in r.get("legs") or []]
    predicted = sum(leg["predicted_energy_wh"] for leg in legs)
    used_each = [r.get("energy_used_wh") for r in sorties]
    used = sum(used_each) if all(u is not None for u in used_each) else None
    clearances = [r["min_clearance_m"] for r in sorties if r.get("min_clearance_m") is not None]
    times = [r.get("flight_time_s") for r in sorties]
    tlog = out / "flight.tlog" if "reports" not in rep else out / f"sortie{len(sorties)}_flight.tlog"
    pos, end_t = _touchdown(tlog, scenario)
    parcels_planned = len(scenario.targets[:spec.targets] if spec.targets else scenario.targets)
    completed = bool(rep.get("mission_completed")) and rep.get("sorties_flown", 1) == rep.get(
        "sorties_planned", 1)
    truck = np.asarray(scenario.truck.position_m, dtype=float)
    half = np.asarray(scenario.truck.pad_size_m, dtype=float) / 2.0
    offset = landed_at_truck = None
    if pos is not None and rep["landed"]:
        offset = float(np.hypot(*(pos[:2] - truck[:2])))
        landed_at_truck = bool(rep["landed"] and np.all(np.abs(pos[:2] - truck[:2]) <= half)
                               and abs(pos[2] - truck[2]) < 1.0)
    # the vehicle's own output as well: a ground station that lost the link also lost those texts
    try:
        sitl_lines = (out / "sitl.log").read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        sitl_lines = []
    warnings = [w for r in sorties for w in r.get("vehicle_warnings") or []]
    # the sitl's console lines are read by the contract (protocol.vehicle_texts)
    console = [said[2] for said in map(parse_console_line, sitl_lines) if said is not None]
    failsafes = failsafes_in([*warnings, *console])
    verdict, reason = judge(spec.fault.kind, parcels_planned=parcels_planned,
                            parcels_delivered=rep["parcels_delivered"], mission_completed=completed,
                            collisions=rep["collisions"], landed_at_truck=bool(landed_at_truck),
                            failsafes=failsafes)
    if code not in (0, 1) and verdict == "failed":
        reason = f"{reason}; gcs fly exit {code}: {_gcs_error(out)}"
    if spec.fault.kind == "link_loss" and not notes.get("link_loss_started"):
        notes["link_loss_note"] = "the blackout never started (its parcel was not released)"
    return {
        "verdict": verdict, "reason": reason, "gcs_exit": code,
        "parcels_planned": parcels_planned, "parcels_delivered": rep["parcels_delivered"],
        "sorties_planned": rep.get("sorties_planned", 1), "sorties_flown": rep.get("sorties_flown", 1),
        "mission_completed": completed, "collisions": rep["collisions"],
        "min_clearance_m": min(clearances) if clearances else None,
        "energy_predicted_wh": round(predicted, 3), "energy_used_wh": used,
        "energy_error_pct": (round(100.0 * (used - predicted) / predicted, 2)
                             if used is not None and predicted > 0 and completed else None),
        "planned_length_m": round(sum(leg["planned_length_m"] for leg in legs), 1),
        "landed": bool(rep["landed"]), "landed_at_truck": bool(landed_at_truck),
        "landing_offset_m": round(offset, 3) if offset is not None else None,
        "failsafes": failsafes,
        "sim_s": round(sum(times), 2) if all(t is not None for t in times) else end_t,
        "battery_remaining_pct": rep.get("battery_remaining_pct"),
    } | notes
