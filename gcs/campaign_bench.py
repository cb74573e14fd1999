"""``gcs bench campaign``: campaign throughput against the number of Dask workers, and repeatability.

The same flights (same seeds, same faults) are flown once per worker count
on a LocalCluster. Printed per run: wall time, flights per wall hour, CPU
seconds per flight (the flights' sitl and gcs processes), CPU use as a share
of the workers' cores, the machine's load average at start and end (other
work on the machine slows the wall figures, not the CPU ones), and the
speed-up against the first run. Every run must reproduce the first run's
deterministic per-flight figures (``gcs.campaign.DETERMINISTIC_FIELDS``);
differences are listed.

Scaling beyond one machine: flights are independent, each needs one core
for its sitl and a little for its ``gcs fly``, and sends back a few kB, so a
cluster's throughput is about (flights per core-hour) x (cores); what limits
it is per-flight start-up (two Python processes, planning) and, on a shared
``--out``, the file system that takes the tlogs.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path


def _worker_counts(text: str) -> tuple[int, ...]:
    try:
        counts = tuple(int(v) for v in text.split(","))
    except ValueError:
        counts = ()
    if not counts or any(c < 1 for c in counts):
        raise argparse.ArgumentTypeError(f"{text!r}: comma-separated worker counts >= 1, e.g. 1,2")
    return counts


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario TOML file")
    p.add_argument("--flights", type=int, default=6, metavar="N", help="flights per run (default 6)")
    p.add_argument("--workers", type=_worker_counts, default=(1, 2), metavar="N[,N...]",
                   help="LocalCluster sizes to compare (default 1,2)")
    p.add_argument("--faults", default="none", metavar="KIND[,KIND...]", help="fault kinds (default none)")
    p.add_argument("--wind", metavar="MPS[,MPS...]", help="wind speeds (default: the scenario's)")
    p.add_argument("--seed", type=int, default=1, help="first seed (default 1)")
    p.add_argument("--targets", type=int, metavar="N", help="deliver to the first N balconies only")
    p.add_argument("--candidates", type=int, default=4, metavar="N", help="route candidates per flight")
    p.add_argument("--out", default="out/bench-campaign", help="output folder (default out/bench-campaign)")
    p.add_argument("--json", action="store_true", help="machine-readable output")


def run(args) -> int:
    from gcs.campaign import DETERMINISTIC_FIELDS, summarize
    from gcs.campaign_dask import run_flights
    from gcs.cli import CliError, make_out_dir

    flights = campaign_flights(args)
    out = make_out_dir(Path(args.out)).resolve()
    runs, first = [], None
    for w in args.workers:
        load0 = os.getloadavg()[0]
        t0 = time.monotonic()
        results, engine = run_flights(flights, str(out / f"workers-{w}"), workers=w, progress=False)
        wall = time.monotonic() - t0
        s = summarize(results, wall)
        cpu = s["cpu_time_s"]
        row = {"workers": w, "flights": len(results), "passed": s["passed"], "wall_s": round(wall, 1),
               "flights_per_wall_hour": s["flights_per_wall_hour"],
               "cpu_s_per_flight": round(cpu / len(results), 2),
               "cpu_share_of_workers": round(cpu / (wall * w), 3),
               "load_start": round(load0, 2), "load_end": round(os.getloadavg()[0], 2)}
        det = [{k: r.get(k) for k in DETERMINISTIC_FIELDS} for r in results]
        if first is None:
            first = (row, det)
        else:
            row["speedup"] = round(row["flights_per_wall_hour"] / first[0]["flights_per_wall_hour"], 2)
            row["differences"] = [f"flight {a['flight']}: {k} {a[k]!r} vs {b[k]!r}"
                                  for a, b in zip(first[1], det, strict=True) for k in a if a[k] != b[k]]
        runs.append(row)
        (out / f"workers-{w}.json").write_text(json.dumps(s, indent=2) + "\n", encoding="utf-8")
    if args.json:
        print(json.dumps({"scenario": args.scenario, "flights": len(flights), "runs": runs}, indent=2))
    else:
        head = (f"{'workers':>7} {'flights':>7} {'passed':>6} {'wall s':>7} {'flights/h':>9} "
                f"{'CPU s/flt':>9} {'CPU/cores':>9} {'load':>11} {'speedup':>7}")
        print(head)
        print("-" * len(head))
        for r in runs:
            print(f"{r['workers']:>7} {r['flights']:>7} {r['passed']:>6} {r['wall_s']:>7.1f} "
                  f"{r['flights_per_wall_hour']:>9.1f} {r['cpu_s_per_flight']:>9.2f} "
                  f"{r['cpu_share_of_workers']:>9.2f} {r['load_start']:>5.1f}-{r['load_end']:<5.1f} "
                  f"{r.get('speedup', 1.0):>7.2f}")
        for r in runs:
            for d in r.get("differences", []):
                print(f"workers {r['workers']}: not repeated: {d}")
    if any(r.get("differences") for r in runs):
        raise CliError("the runs did not repeat each other's deterministic figures", 1)
    return 0


def campaign_flights(args):
    """The flights ``gcs campaign`` would fly for the same arguments."""
    from gcs.campaign import CampaignError, MatrixConfig, make_flights, parse_faults, parse_winds
    from gcs.cli import CliError, check_injectable, scenario_facts

    try:
        faults, winds = parse_faults(args.faults), parse_winds(args.wind)
    except CampaignError as e:
        raise CliError(str(e)) from None
    facts = scenario_facts([args.scenario], args.targets, args.seed)
    flights = make_flights(MatrixConfig(tuple(facts), args.flights, args.seed, winds, faults, args.targets,
                                        args.candidates))
    check_injectable(flights)
    return flights
