"""One fleet flight of a campaign: N ``sitl`` and one ``gcs fly --connect ... x N``, a fault on drone 1.

What a Dask worker runs for ``gcs campaign --fleet N`` (one task = the whole
fleet: its N vehicles and its ground station). Vehicle *i* is ``sitl --sysid i
--pad i-1`` at ``FLEET_SPEEDUP`` (the fleet needs one rate); the flight's fault
(``gcs.campaign.matrix``) goes to vehicle 1 only (its sitl flags, or the lossy
relay in front of it for link faults), the others fly clean. The verdict is
per vehicle (vehicle 1 as its fault demands, :func:`gcs.campaign.matrix.judge`;
the others must deliver everything they were given) plus the fleet's
separation: 0 collisions, 0 losses of separation, every vehicle down on its
own pad; the least separation, the holds and the least building clearance are
the flight's figures.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from gcs.campaign.flight import (
    LINK_LOSS_POLL_S,
    _LinkLoss,
    _touchdown,
    die_with_parent,
    sitl_fault_args,
    warm_sitl,
)
from gcs.campaign.matrix import FlightSpec, failsafes_in, judge
from protocol.vehicle_texts import ParcelReleasedText, parse, parse_console_line

FLEET_SPEEDUP = 10
"""Simulated seconds per wall second of every vehicle of a fleet flight (the fleet clock's rate)."""


class _ConsoleLinkLoss:
    """The link_loss fault of a fleet flight: its ``gcs fly`` is another process, so the blackout
    starts when drone 1's console (its sitl log, the vehicle-text contract) says its k-th parcel is
    released; the relay then drops drone 1's uplink for the fault's wall seconds
    (:class:`gcs.campaign.flight._LinkLoss` does the dropping and the timer)."""

    def __init__(self, spec: FlightSpec, sitl_log: Path, relay):
        self.loss = _LinkLoss(spec, relay)
        self.sitl_log = sitl_log
        self._offset = 0

    @property
    def how(self) -> str:
        return self.loss.how

    @property
    def started_wall(self) -> float | None:
        return self.loss.started_wall

    def poll(self, _now: float) -> None:
        if self.loss.started_wall is not None:
            return
        try:
            with open(self.sitl_log, encoding="utf-8", errors="replace") as f:
                f.seek(self._offset)
                chunk = f.read()
        except OSError:
            return
        complete = chunk[:chunk.rfind("\n") + 1]
        self._offset += len(complete.encode("utf-8"))
        for line in complete.splitlines():
            said = parse_console_line(line)
            text = parse(said[2]) if said is not None else None
            # the vehicle repeats each release text: its count, not the lines, says which parcel
            if isinstance(text, ParcelReleasedText) and text.count >= self.loss.after_parcel:
                self.loss.start()
                return

    def end(self) -> None:
        self.loss.end()


def run_fleet_flight(spec_dict: dict, out_root: str, n: int) -> dict:
    """Fly one fleet flight; a plain dict (the campaign's fields plus the separation figures)."""
    from gcs.flight.sitl_launcher import SitlLauncher
    from protocol.scenario import ScenarioError, load_scenario

    spec = FlightSpec.from_dict(spec_dict)
    out = Path(out_root) / spec.name
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True, exist_ok=True)
    warm_sitl(spec.scenario)
    t0 = time.monotonic()
    base = {"flight": spec.index, "seed": spec.seed, "scenario": spec.scenario, "fault": spec.fault.to_dict(),
            "fault_text": spec.fault.describe() + " (drone 1)", "wind_mps": spec.wind_mps,
            "wind_from_deg": spec.wind_from_deg, "out": str(out), "drones": n}
    try:
        scenario = load_scenario(spec.scenario)
    except (ScenarioError, OSError) as e:
        return base | {"verdict": "failed", "reason": f"scenario on this worker: {e}"}
    f = spec.fault
    sitls = []
    for i in range(n):
        extra = ["--wait-gcs", "--telemetry-wall-hz", "50", "--sysid", str(i + 1), "--pad", str(i)]
        wind = sitl_fault_args(spec) if i == 0 else (
            ["--wind-speed", f"{spec.wind_mps:g}", "--wind-from", f"{spec.wind_from_deg:g}"]
            if spec.wind_mps is not None else [])
        sitls.append(SitlLauncher(spec.scenario, out / f"sitl{i + 1}.log", speedup=str(FLEET_SPEEDUP),
                                 seed=spec.seed + i, start_timeout_s=300.0, extra_args=(*extra, *wind),
                                 preexec_fn=die_with_parent))
    relay = loss = None
    code = None
    try:
        for p in sitls:
            p.launch()
        ports = [p.wait_port() for p in sitls]
        if f.kind in ("lossy_link", "link_loss"):
            from protocol.relay import LinkFaults, UdpRelay

            faults = (LinkFaults(drop=f.drop, duplicate=f.duplicate, reorder=f.reorder)
                      if f.kind == "lossy_link" else LinkFaults())
            relay = UdpRelay(("127.0.0.1", ports[0]), faults, seed=spec.seed)
            ports[0] = relay.port
        cmd = [sys.executable, "-m", "gcs.cli", "fly", spec.scenario, "--out", str(out), "--json",
               "--seed", str(spec.seed), "--candidates", str(spec.candidates), "--timeout", "60",
               "--flight-timeout", f"{spec.flight_timeout_s:g}", "--speedup", str(FLEET_SPEEDUP)]
        for port in ports:
            cmd += ["--connect", f"udpout:127.0.0.1:{port}"]
        if spec.targets is not None:
            cmd += ["--targets", str(spec.targets)]
        if spec.wind_mps is not None:
            cmd += ["--wind-speed", f"{spec.wind_mps:g}", "--wind-from", f"{spec.wind_from_deg:g}"]
        with open(out / "fly.json", "w", encoding="utf-8") as so, \
                open(out / "gcs.log", "w", encoding="utf-8") as se:
            gcs = subprocess.Popen(cmd, stdout=so, stderr=se, stdin=subprocess.DEVNULL,
                                   preexec_fn=die_with_parent)
            if f.kind == "link_loss":
                loss = _ConsoleLinkLoss(spec, out / "sitl1.log", relay)
            end = time.monotonic() + spec.flight_timeout_s + 600.0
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
                gcs.wait(10.0)
    finally:
        if relay is not None:
            relay.close()
        for p in sitls:
            p.stop()
    result = base | judge_fleet(spec, scenario, out, code, n)
    if loss is not None:
        result["link_loss_started"] = loss.started_wall is not None
        result["link_loss_how"] = loss.how
    result["wall_s"] = round(time.monotonic() - t0, 2)
    (out / "result.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return result


def _touchdown_from_log(tlog: Path, scenario):
    """Where a vehicle touched down, from its last sortie's tlog."""
    from gcs.logs.report import FlightRecorder
    from gcs.logs.tlog import read_tlog

    try:
        log = read_tlog(tlog)
    except OSError:
        return None
    rec = FlightRecorder(origin=scenario.home)
    for m in log.messages:
        rec.add(m)
    return _touchdown(rec)


def judge_fleet(spec: FlightSpec, scenario, out: Path, code: int | None, n: int) -> dict:
    """Per-vehicle verdicts and the fleet's separation (module docstring)."""
    if code is None:
        return {"verdict": "failed", "reason": "gcs fly did not finish in time"}
    try:
        fleet = json.loads((out / "fleet.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {"verdict": "failed", "reason": f"gcs fly exit {code} without fleet.json"}
    truck = scenario.truck
    half = np.asarray(truck.pad_size_m, float) / 2.0
    vehicles, reasons, collisions, clearances, on_pads = [], [], 0, [], 0
    predicted_wh, used_wh, offsets, all_completed = 0.0, 0.0, [], True
    for row in fleet["rows"]:
        i = row["vehicle"] - 1
        reports = []
        for files in row["files"]:
            try:
                reports.append(json.loads(Path(files["report_json"]).read_text(encoding="utf-8")))
            except (OSError, ValueError):
                pass
        collisions += sum(r.get("collisions") or 0 for r in reports)
        clearances += [r["min_clearance_m"] for r in reports if r.get("min_clearance_m") is not None]
        pad = np.asarray(truck.pad_position_m(i), float)
        on_pad = False
        if row["files"]:
            pos = _touchdown_from_log(Path(row["files"][-1]["tlog"]), scenario)
            on_pad = pos is not None and bool(np.all(np.abs(pos[:2] - pad[:2]) <= half)
                                              and abs(pos[2] - pad[2]) < 1.0)
            if pos is not None:
                offsets.append(float(np.hypot(*(pos[:2] - pad[:2]))))
        predicted_wh += sum(r.get("predicted_energy_wh") or 0.0 for r in reports)
        if used_wh is not None and all(r.get("energy_used_wh") is not None for r in reports):
            used_wh += sum(r["energy_used_wh"] for r in reports)
        else:
            used_wh = None
        on_pads += on_pad
        sitl_lines = (out / f"sitl{i + 1}.log").read_text(encoding="utf-8", errors="replace").splitlines()
        fs = failsafes_in([*(w for r in reports for w in r.get("vehicle_warnings") or []), *sitl_lines])
        kind = spec.fault.kind if i == 0 else "none"
        planned = sum(len(p["targets"]) for p in fleet["plan"] if p["vehicle"] == row["vehicle"])
        completed = row["sorties_flown"] == row["sorties_planned"] and all(
            r.get("mission_completed") for r in reports)
        verdict, reason = judge(kind, parcels_planned=planned, parcels_delivered=row["parcels_delivered"],
                                mission_completed=completed, collisions=sum(r.get("collisions") or 0
                                                                            for r in reports),
                                landed_at_truck=on_pad, failsafes=fs)
        vehicles.append({"vehicle": row["vehicle"], "fault": kind, "verdict": verdict, "reason": reason,
                         "parcels_planned": planned, "parcels_delivered": row["parcels_delivered"],
                         "on_pad": on_pad, "failsafes": fs})
        all_completed = all_completed and completed
        if verdict == "failed":
            reasons.append(f"vehicle {row['vehicle']}: {reason}")
    if fleet["losses_of_separation"]:
        reasons.append(f"{fleet['losses_of_separation']} losses of separation")
    if collisions:
        reasons.append(f"{collisions} collisions")
    return {
        "verdict": "failed" if reasons else vehicles[0]["verdict"],
        "reason": "; ".join(reasons) if reasons else vehicles[0]["reason"],
        "gcs_exit": code, "vehicles": vehicles,
        "parcels_planned": fleet["parcels_planned"], "parcels_delivered": fleet["parcels_delivered"],
        "collisions": collisions, "landed_at_truck": on_pads == n, "landed_on_pads": on_pads,
        "least_separation_m": fleet["least_separation_m"], "holds": fleet["holds"],
        "losses_of_separation": fleet["losses_of_separation"],
        "min_clearance_m": min(clearances) if clearances else None,
        "failsafes": sorted({x for v in vehicles for x in v["failsafes"]}),
        # every vehicle's sorties together; the error only when every mission was completed
        "energy_predicted_wh": round(predicted_wh, 3), "energy_used_wh": used_wh and round(used_wh, 3),
        "energy_error_pct": (round(100.0 * (used_wh - predicted_wh) / predicted_wh, 2)
                             if used_wh is not None and predicted_wh > 0 and all_completed else None),
        "landing_offset_m": round(max(offsets), 3) if offsets else None,  # the worst vehicle, from its pad
    }


__all__ = ["FLEET_SPEEDUP", "judge_fleet", "run_fleet_flight"]
