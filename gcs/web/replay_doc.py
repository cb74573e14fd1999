"""A recorded delivery (one or several tlogs: sorties, vehicles) as the page's replay document.

Each log is read as ``gcs replay`` reads it (:func:`gcs.logs.replay.replay_log`: the
scenario it names, the mission it uploaded, its report), then its messages are fed
again to a fresh :class:`FlightRecorder` to sample the vehicle as it stood at each
position fix. The page plays the document by itself (play/pause, speed, slider).

Time axis: each vehicle's own clock (``t_s``, seconds since its boot, simulated
time for a sitl), as in the report; a demo's sorties share one vehicle clock, so
they follow each other. Vehicles from separate processes each keep their own
clock (the page shows them side by side from t = 0).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path

from gcs.flight.monitor import distance_to_go_m
from gcs.logs.replay import ReplayError, replay_log
from gcs.logs.report import COPTER_MODE_NAMES, FlightRecorder
from gcs.web.scene import routes_from_missions, scene_dict

ALERT_SEVERITY = 4
"""STATUSTEXT of MAV_SEVERITY_WARNING or worse goes to the event list."""


def _sortie_of(path: Path, default: int) -> int:
    m = re.match(r"sortie(\d+)_", path.name)
    return int(m.group(1)) if m else default


def replay_document(paths: Sequence[str | Path], scenario_path: str | Path | None = None,
                    signing_key: bytes | None = None) -> dict:
    """The scene, every vehicle's sampled states and the events of the given logs."""
    if not paths:
        raise ReplayError("no tlog given")
    scenario = None
    missions: list[tuple[int, object]] = []
    vehicles: dict[int, dict[str, list]] = {}
    events: list[dict] = []
    for k, p in enumerate(paths, start=1):
        p = Path(p)
        r = replay_log(p, scenario_path, signing_key)
        if scenario is None:
            scenario = r.scenario
        elif r.scenario is not None and r.scenario.name != scenario.name:
            raise ReplayError(f"{p}: flown in {r.scenario.name}, the other logs in {scenario.name}")
        sortie = _sortie_of(p, k)
        missions.append((sortie, r.mission))
        vid = r.recorder.vehicle_sysid or 1
        tr = vehicles.setdefault(vid, {"vehicle_id": vid, "t_s": [], "position": [], "heading_deg": [],
                                       "mode": [], "armed": [], "battery_pct": [], "speed_mps": [],
                                       "leg_name": [], "sortie": []})
        events += _sample(r, scenario.home, sortie, vid, tr)
    for tr in vehicles.values():  # sorties of one vehicle in its clock's order
        order = sorted(range(len(tr["t_s"])), key=tr["t_s"].__getitem__)
        for key in tr:
            if isinstance(tr[key], list):
                tr[key] = [tr[key][i] for i in order]
    events.sort(key=lambda e: e["t_s"])
    ts = [t for tr in vehicles.values() for t in tr["t_s"]]
    if not ts:
        raise ReplayError(f"{', '.join(map(str, paths))}: no vehicle position in the log(s)")
    scene = scene_dict(scenario)
    scene["routes"] = routes_from_missions(missions)
    return {"logs": [str(p) for p in paths], "scene": scene,
            "vehicles": {str(k): v for k, v in vehicles.items()}, "events": events,
            "t_min_s": min(ts), "t_max_s": max(ts)}


def _sample(r, origin, sortie: int, vid: int, tr: dict[str, list]) -> list[dict]:
    """Append a state per new position fix to ``tr``; the log's events."""
    rec = FlightRecorder(origin=origin)
    heading = None
    n_track = 0
    for m in r.log.messages:
        rec.add(m)
        if m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == vid and m.hdg != 65535:
            heading = m.hdg / 100.0
        if len(rec.track) == n_track:
            continue
        n_track = len(rec.track)
        s = rec.track[-1]
        seq = rec.mission_seq
        started = seq is not None and seq >= r.mission.legs[0].first_seq
        leg_i, _ = distance_to_go_m(r.mission, seq, s.position_m) if started else (None, None)
        tr["t_s"].append(round(s.t_s, 3))
        tr["position"].append([round(float(c), 3) for c in s.position_m])
        tr["heading_deg"].append(heading)
        tr["mode"].append(COPTER_MODE_NAMES.get(rec.mode, str(rec.mode)) if rec.mode is not None else "-")
        tr["armed"].append(rec.armed)
        tr["battery_pct"].append(rec.battery_pct)
        tr["speed_mps"].append(round(s.speed_mps, 2))
        tr["leg_name"].append(r.mission.legs[leg_i].name if leg_i is not None else "-")
        tr["sortie"].append(sortie)
    events: list[dict] = []
    base = {"vehicle_id": vid}
    armed_at = next((t for t, a in rec.armed_changes if a), None)
    if armed_at is not None:
        events.append(base | {"kind": "sortie_started", "t_s": armed_at, "sortie": sortie,
                              "targets": [lg.name.split("->")[-1] for lg in r.mission.delivery_legs]})
    delivery = [lg for lg in r.report.legs if lg.delivery]
    for (t, _text), leg in zip(rec.release_texts(), delivery, strict=False):
        pos = _position_at(rec, t)
        events.append(base | {"kind": "parcel_released", "t_s": t, "target": leg.name.split("->")[-1],
                              "position_m": pos, "offset_m": leg.release_error_m,
                              "delivered": bool(leg.delivered)})
    for t, src, sev, text in rec.statustext:
        if src == rec.gcs_sysid or sev > ALERT_SEVERITY:
            continue
        kind = "failsafe" if "failsafe" in text.lower() else "alert"
        events.append(base | ({"kind": kind, "t_s": t, "reason": text} if kind == "failsafe"
                              else {"kind": kind, "t_s": t, "text": text, "severity": sev}))
    end = rec.track[-1].t_s if rec.track else rec.t_s
    events.append(base | {"kind": "sortie_done", "t_s": end, "sortie": sortie, "success": r.report.success,
                          "parcels_delivered": r.report.parcels_delivered, "message": None})
    return events


def _position_at(rec: FlightRecorder, t_s: float) -> list[float] | None:
    if not rec.track:
        return None
    best = min(rec.track, key=lambda s: abs(s.t_s - t_s))
    return [round(float(c), 3) for c in best.position_m] if math.isfinite(best.t_s) else None
