"""A recorded delivery (one or several tlogs: sorties, vehicles) as the page's replay document.

Each log is read as ``gcs replay`` reads it (:func:`gcs.logs.replay.replay_log`: the
scenario it names, the mission it uploaded, its report, and the events the live
monitor published, made again from the log), then its messages are fed again to a
fresh :class:`FlightRecorder` to sample the vehicle as it stood at each position fix.
The page plays the document by itself (play/pause, speed, slider).

Time axis: each vehicle's own clock (``t_s``, seconds since its boot, simulated
time for a sitl), as in the report; a demo's sorties share one vehicle clock, so
they follow each other. Vehicles from separate processes each keep their own
clock (the page shows them side by side from t = 0).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

from gcs.events import EventBus, ParcelReleased, VehicleState
from gcs.flight.monitor import distance_to_go_m
from gcs.logs.replay import ReplayError, replay_log
from gcs.logs.report import COPTER_MODE_NAMES, FlightRecorder
from gcs.web.model import event_json
from gcs.web.scene import routes_from_missions, scene_dict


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
        bus = EventBus()
        got: list = []
        bus.subscribe(got.append)
        r = replay_log(p, scenario_path, signing_key, bus=bus)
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
        end_t_s = _sample(r, scenario.home, sortie, vid, tr)
        targets = [lg.name.split("->")[-1] for lg in r.mission.delivery_legs]
        events += _log_events(got, sortie, targets, r.report, end_t_s)
        events += _releases(r, vid)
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


def _sample(r, origin, sortie: int, vid: int, tr: dict[str, list]) -> float:
    """Append a state per new position fix to ``tr``; the vehicle clock at the last one."""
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
    return rec.track[-1].t_s if rec.track else rec.t_s


def _log_events(bus_events: list, sortie: int, targets: list[str], report, end_t_s: float) -> list[dict]:
    """The events ``replay_log(bus=)`` published (the live monitor's, from the log), each with a time:
    its own ``t_s``, else the vehicle clock of the state published last before it.

    Releases are taken from the whole log instead (:func:`_releases`): replayed from its first
    record, the log of a later sortie opens with the vehicle still reporting the last sortie's
    mission progress, which the monitor reads as this sortie's first parcel released there."""
    out: list[dict] = []
    t = 0.0
    started = False
    for e in bus_events:
        if isinstance(e, VehicleState):
            t = e.t_s
            if e.armed and not started:
                started = True
                out.append({"kind": "sortie_started", "vehicle_id": e.vehicle_id, "t_s": t, "sortie": sortie,
                            "targets": targets})
            continue
        if isinstance(e, ParcelReleased):
            continue
        j = event_json(e)
        if j.get("t_s") is None:
            j["t_s"] = t
        out.append(j)
    vid = bus_events[0].vehicle_id if bus_events else 0
    out.append({"kind": "sortie_done", "vehicle_id": vid, "t_s": end_t_s, "sortie": sortie,
                "success": report.success, "parcels_delivered": report.parcels_delivered, "message": None})
    return out


def _releases(r, vid: int) -> list[dict]:
    """Each delivery leg's release as the report judged it, at the time its DO_GRIPPER was done."""
    rec = r.recorder
    out = []
    judged = [lg for lg in r.report.legs if lg.delivery]
    for leg, rep in zip(r.mission.delivery_legs, judged, strict=False):
        t = rec.item_done_t_s(leg.gripper_seq) if leg.gripper_seq is not None else None
        if t is None or rep.delivered is None:
            continue  # never released (the log ends first, or the vehicle turned back)
        near = min(rec.track, key=lambda s: abs(s.t_s - t)) if rec.track else None
        out.append({"kind": "parcel_released", "vehicle_id": vid, "t_s": t,
                    "target": leg.name.split("->")[-1],
                    "position_m": None if near is None else [round(float(c), 3) for c in near.position_m],
                    "offset_m": None if rep.release_error_m is None else round(rep.release_error_m, 3),
                    "delivered": bool(rep.delivered)})
    return out
