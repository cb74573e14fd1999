"""``gcs bench link``: mission uploads to a real sitl through a lossy relay; how many arrive intact, how fast.

    gcs bench link [--uploads 20] [--items 50-700] [--drop 0.3] [--dup 0.1] [--reorder 0.1]
                   [--delay-ms 0] [--jitter-ms 0] [--seed 1] [--hang-s 60] [--json]

Starts a ``sitl`` process (real time: nothing flies, the two cores stay free
for the link), puts a :class:`protocol.relay.UdpRelay` with the given faults
in both directions between it and this ground station, and uploads N
missions of random length (seeded) the way ``gcs upload`` does: upload with
restarts, read back, compare.  Each upload is *identical* (read back equal),
*failed* (a clear error: the ground station gave up within its bounds) or a
*hang* (no result after ``--hang-s``; the benchmark stops there).  Prints
the counts, the median and max time of the upload alone and with its
read-back, the median seconds per 100 items, the 250-350-item uploads'
median, and the relay's counters.
"""

from __future__ import annotations

import json
import random
import statistics
import sys
import threading
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.mission_items import MissionItem

FRAME = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


def bench_mission(n: int, lat0_e7: int, lon0_e7: int, rng: random.Random) -> list[MissionItem]:
    """``n`` plausible items near (lat0, lon0): home, takeoff, waypoints with holds, a release, land.

    Floats are exact float32 values, so an exact copy compares equal.
    """
    items = [MissionItem(0, mavlink.MAV_CMD_NAV_WAYPOINT, FRAME, current=1, x=lat0_e7, y=lon0_e7)]
    if n > 1:
        items.append(MissionItem(1, mavlink.MAV_CMD_NAV_TAKEOFF, FRAME, z=10.0, x=lat0_e7, y=lon0_e7))
    while len(items) < n - 1:
        seq = len(items)
        if rng.random() < 0.1:
            items.append(MissionItem(seq, mavlink.MAV_CMD_DO_GRIPPER, mavlink.MAV_FRAME_MISSION, param1=1.0,
                                     param2=float(mavlink.GRIPPER_ACTION_RELEASE)))
            continue
        items.append(MissionItem(seq, mavlink.MAV_CMD_NAV_WAYPOINT, FRAME,
                                 param1=rng.randrange(0, 8) / 4, param2=rng.randrange(0, 8) / 4,
                                 x=lat0_e7 + rng.randrange(-20000, 20000),
                                 y=lon0_e7 + rng.randrange(-20000, 20000), z=rng.randrange(160, 1600) / 16))
    if n > 2:
        items.append(MissionItem(n - 1, mavlink.MAV_CMD_NAV_LAND, FRAME, x=lat0_e7, y=lon0_e7))
    return items[:n]


def run(args, faults) -> int:
    """The benchmark of ``gcs bench link``'s arguments (gcs/commands/bench.py), relayed with ``faults``."""
    from gcs.flight.fly import GroundStation, LinkConfig, VehicleError
    from gcs.flight.sitl_launcher import SitlLauncher
    from gcs.mission.readback import compare_readback
    from protocol.mission_client import MissionTransferError, TransferParams, download_mission, upload_mission
    from protocol.relay import UdpRelay
    from protocol.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OSError(e.errno, f"--out {out}: could not create the output folder: {e.strerror}") from None
    rng = random.Random(args.seed)
    lat0, lon0, _ = scenario.home.to_int(scenario.truck.position_m)
    rows: list[dict] = []

    def log(text: str) -> None:
        if not args.json:
            print(text, file=sys.stderr, flush=True)

    with SitlLauncher(args.scenario, out / "sitl.log", speedup="1", seed=args.seed) as sitl, \
            UdpRelay(("127.0.0.1", sitl.port), faults, seed=args.seed) as relay, \
            GroundStation(LinkConfig(f"udpout:127.0.0.1:{relay.port}", heartbeat_timeout_s=30.0)) as gs:
        v = gs.wait_vehicle()
        log(f"sitl on 127.0.0.1:{sitl.port}, relay on 127.0.0.1:{relay.port} ({faults.describe()}, "
            f"both directions)")
        params = TransferParams(stall_timeout_s=gs.config.transfer_stall_s)
        for k in range(args.uploads):
            n = rng.randint(*args.items)
            items = bench_mission(n, lat0, lon0, rng)
            row: dict = {"items": n}
            notes: list[str] = []

            def one(items=items, row=row, notes=notes) -> None:
                t0 = time.monotonic()
                try:
                    row["attempts"] = upload_mission(gs.link, items, v.system_id, v.component_id,
                                                     params=params, notify=notes.append, timer=gs.rtt)
                    row["upload_s"] = time.monotonic() - t0
                    back = download_mission(gs.link, v.system_id, v.component_id, params=params,
                                            notify=notes.append, timer=gs.rtt)
                    row["total_s"] = time.monotonic() - t0
                    check = compare_readback(items, back)
                    same = back == items
                    row["result"] = "identical" if same else ("failed" if not check.ok else "changed")
                    if not same:
                        row["error"] = "; ".join(check.differences or check.notes)
                except (MissionTransferError, VehicleError, OSError) as e:
                    row["result"], row["error"] = "failed", str(e)
                    row["total_s"] = time.monotonic() - t0

            worker = threading.Thread(target=one, daemon=True)
            worker.start()
            worker.join(args.hang_s)
            if worker.is_alive():
                row["result"], row["total_s"] = "hang", args.hang_s
            rows.append(row)
            log(f"upload {k + 1}/{args.uploads}: {n} items {row['result']} in {row['total_s']:.2f} s"
                + (f" (upload {row['upload_s']:.2f} s, {row.get('attempts', 1)} attempt(s))"
                   if "upload_s" in row else "")
                + (f": {row['error']}" if "error" in row else ""))
            for note in notes:
                log(f"    {note}")
            if row["result"] == "hang":
                log("the ground station hung: stopping the benchmark")
                break
        stats = {d: s.as_dict() for d, s in relay.stats().items()}
        rtt = gs.rtt.rtt_s
    summary = _summary(rows, args, faults, stats, rtt)
    if args.json:
        print(json.dumps(summary | {"uploads": rows}, indent=2))
    else:
        print(_table(summary))
    return 0


def _median(xs: list[float]) -> float | None:
    return round(statistics.median(xs), 3) if xs else None


def _summary(rows: list[dict], args, faults, relay_stats: dict, rtt_s: float | None) -> dict:
    done = [r for r in rows if r["result"] == "identical"]
    up = [r["upload_s"] for r in done]
    tot = [r["total_s"] for r in done]
    mid = [r["upload_s"] for r in done if 250 <= r["items"] <= 350]
    return {
        "faults": {"drop": faults.drop, "duplicate": faults.duplicate, "reorder": faults.reorder,
                   "delay_ms": faults.delay_s * 1000, "jitter_ms": faults.jitter_s * 1000},
        "items_range": list(args.items), "seed": args.seed,
        "runs": len(rows), "identical": len(done),
        "failed": sum(r["result"] in ("failed", "changed") for r in rows),
        "hangs": sum(r["result"] == "hang" for r in rows),
        "restarted": sum(r.get("attempts", 1) > 1 for r in rows),
        "upload_median_s": _median(up), "upload_max_s": round(max(up), 3) if up else None,
        "with_readback_median_s": _median(tot), "with_readback_max_s": round(max(tot), 3) if tot else None,
        "upload_s_per_100_items_median": _median([r["upload_s"] * 100 / r["items"] for r in done]),
        "upload_250_350_items_median_s": _median(mid), "uploads_250_350_items": len(mid),
        "rtt_median_ms": round(rtt_s * 1000, 2) if rtt_s is not None else None,
        "relay": relay_stats,
    }


def _table(s: dict) -> str:
    f = s["faults"]

    def v(x, unit=" s"):
        return "-" if x is None else f"{x:.2f}{unit}"

    lines = [
        f"link: drop {f['drop']:.0%}, duplicate {f['duplicate']:.0%}, reorder {f['reorder']:.0%}, "
        f"delay {f['delay_ms']:g}+{f['jitter_ms']:g} ms; missions of {s['items_range'][0]}-"
        f"{s['items_range'][1]} items, seed {s['seed']}",
        f"uploads           {s['runs']}",
        f"identical         {s['identical']}",
        f"failed            {s['failed']}",
        f"hangs             {s['hangs']}",
        f"started again     {s['restarted']}",
        f"upload median     {v(s['upload_median_s'])}   max {v(s['upload_max_s'])}",
        f"with read-back    {v(s['with_readback_median_s'])}   max {v(s['with_readback_max_s'])}",
        f"per 100 items     {v(s['upload_s_per_100_items_median'])} (median)",
        f"250-350 items     {v(s['upload_250_350_items_median_s'])} (median of {s['uploads_250_350_items']})",
        f"round trip        {v(s['rtt_median_ms'], ' ms')} (median, as the transfers measured it)",
    ]
    for d in ("up", "down"):
        r = s["relay"][d]
        lines.append(f"relay {d:<4}        {r['received']} in, {r['dropped']} dropped, {r['duplicated']} "
                     f"duplicated, {r['reordered']} reordered")
    return "\n".join(lines)
