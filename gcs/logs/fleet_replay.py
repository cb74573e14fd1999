"""``gcs replay FLEET_FOLDER``: a fleet flight's reports and its separation again, from the tlogs alone.

Every vehicle's sortie logs (``vehicleN/sortieK_flight.tlog``, named in the
folder's ``fleet.json``) are replayed as ``gcs replay`` replays one
(:func:`gcs.logs.replay.replay_log`); then their GLOBAL_POSITION_INT tracks are
put on the logs' common wall clock (every record's timestamp: the vehicles ran
at one rate, so the same wall instant is the same moment of the flight) and
every pair is compared every 0.1 s while both are airborne: the least distance
outside the truck's column and the losses of separation (episodes under the
minimum), next to what the live supervisor recorded.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs.fleet.column import in_protection_zone
from gcs.fleet.rules import SeparationRules
from gcs.logs.replay import ReplayError, replay_log


@dataclass(frozen=True)
class FleetReplay:
    summary: dict
    text: str


def _track(r, vehicle_sysid: int) -> np.ndarray:
    """(wall s, x, y, z) rows of the vehicle's GLOBAL_POSITION_INT in the scenario's ENU frame."""
    origin = r.scenario.home
    rows = []
    for m in r.log.messages:
        if m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == vehicle_sysid:
            p = origin.to_enu(m.lat * 1e-7, m.lon * 1e-7, m.relative_alt * 1e-3)
            rows.append((m._timestamp, *p))
    return np.array(rows) if rows else np.zeros((0, 4))


def replay_fleet(folder: str | Path, scenario_path: str | None = None) -> FleetReplay:
    folder = Path(folder)
    try:
        live = json.loads((folder / "fleet.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ReplayError(f"{folder}: not a fleet folder (fleet.json: {e})") from None
    rules = SeparationRules()
    tracks: dict[int, list[np.ndarray]] = {}
    rows, scenario = [], None
    for row in live.get("rows", []):
        reports = []
        for files in row.get("files", []):
            tlog = Path(files["tlog"])
            if not tlog.is_absolute() and not tlog.exists():
                tlog = folder / f"vehicle{row['vehicle']}" / tlog.name
            r = replay_log(tlog, scenario_path)
            scenario = scenario or r.scenario
            reports.append(r.report)
            sysid = r.recorder.vehicle_sysid
            tracks.setdefault(row["vehicle"], []).append(_track(r, sysid))
        rows.append({"vehicle": row["vehicle"], "system_id": row.get("system_id"),
                     "sorties": len(reports), "parcels_delivered": sum(x.parcels_delivered for x in reports),
                     "success": all(x.success for x in reports) and bool(reports)})
    if scenario is None:
        raise ReplayError(f"{folder}: fleet.json names no flown sortie")
    truck = scenario.truck
    top = truck.position_m[2] + scenario.limits.takeoff_altitude_m
    pads = tuple(range(len(truck.pads_m)))
    merged = {v: np.vstack(ts) for v, ts in tracks.items() if sum(len(t) for t in ts)}
    least, losses, dt = float("inf"), [], 0.1
    ids = sorted(merged)
    for i, a in enumerate(ids):
        for b in ids[i + 1:]:
            ta, tb = merged[a], merged[b]
            lo, hi = max(ta[0, 0], tb[0, 0]), min(ta[-1, 0], tb[-1, 0])
            if hi <= lo:
                continue
            t = np.arange(lo, hi, dt)
            pa = np.stack([np.interp(t, ta[:, 0], ta[:, k]) for k in (1, 2, 3)], axis=1)
            pb = np.stack([np.interp(t, tb[:, 0], tb[:, k]) for k in (1, 2, 3)], axis=1)
            # airborne: above the pads by a metre, and no gap of > 2 s in either log (between sorties)
            ground = truck.position_m[2] + 1.0
            gap_a = np.interp(t, ta[1:, 0], np.diff(ta[:, 0])) > 2.0
            gap_b = np.interp(t, tb[1:, 0], np.diff(tb[:, 0])) > 2.0
            up = (pa[:, 2] > ground) & (pb[:, 2] > ground) & ~gap_a & ~gap_b
            # waived only with both inside the column itself (the cylinder its booking keeps to one
            # drone), not in its protection zone, where the holding points and their approaches are
            col = np.array([in_protection_zone(truck, pads, p, top, 0.0)
                            and in_protection_zone(truck, pads, q, top, 0.0)
                            for p, q in zip(pa, pb, strict=True)])
            d = np.linalg.norm(pa - pb, axis=1)
            ok = up & ~col
            if ok.any():
                least = min(least, float(d[ok].min()))
            bad = ok & (d < rules.min_separation_m)
            starts = np.flatnonzero(bad & ~np.concatenate([[False], bad[:-1]]))
            for k in starts:
                losses.append({"vehicles": [a, b], "wall_s": round(float(t[k] - t[0]), 1),
                               "distance_m": round(float(d[k]), 2)})
    summary = {
        "folder": str(folder),
        "rows": rows,
        "parcels_delivered": sum(r["parcels_delivered"] for r in rows),
        "least_separation_m": None if least == float("inf") else round(least, 2),
        "losses_of_separation": len(losses),
        "losses": losses,
        "live": {k: live.get(k) for k in ("parcels_delivered", "least_separation_m", "losses_of_separation",
                                          "holds", "success")},
    }
    text = "\n".join(
        [f"fleet replay of {folder}: {summary['parcels_delivered']} parcels delivered (live: "
         f"{live.get('parcels_delivered')}); least separation outside the column "
         f"{summary['least_separation_m']} m from the logs (live: {live.get('least_separation_m')} m); "
         f"{len(losses)} losses of separation (live: {live.get('losses_of_separation')})"]
        + [f"  vehicle {r['vehicle']} (system id {r['system_id']}): {r['sorties']} sortie(s), "
           f"{r['parcels_delivered']} parcel(s), {'ok' if r['success'] else 'FAILED'}" for r in rows]
        + [f"  LOSS OF SEPARATION vehicles {x['vehicles']} {x['distance_m']} m" for x in losses])
    return FleetReplay(summary, text)


__all__ = ["FleetReplay", "replay_fleet"]
