"""``gcs campaign``: many seeded flights with faults, in parallel on Dask, summed up."""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from gcs.commands.args import positive_float, positive_int, scheduler_address, seed_int
from gcs.commands.common import EXIT_FAILED, EXIT_VEHICLE, CliError, info, make_out_dir


def register(sub) -> None:
    sp = sub.add_parser("campaign", help="many seeded flights with faults, in parallel on Dask, summed up",
                        description="Monte-Carlo campaign: every flight is its own sitl process and a gcs "
                        "fly against it, over the matrix scenario x wind x fault (flight i flies cell i mod "
                        "cells with seed SEED+i). Faults: none, gps_outage, link_loss, lossy_link, "
                        "low_battery, turbulence (gcs/campaign/matrix.py says what each does and demands).")
    sp.add_argument("scenario", nargs="+", help="scenario TOML file(s)")
    sp.add_argument("--flights", type=positive_int, metavar="N",
                    help="number of flights (default: one per scenario x wind x fault cell)")
    sp.add_argument("--seed", type=seed_int, default=1,
                    help="first seed: flight i uses SEED+i for sensor noise and planning (default 1)")
    sp.add_argument("--wind", metavar="MPS[,MPS...]",
                    help="steady wind speeds in m/s replacing the scenario's, direction drawn per flight "
                    "(default: the scenario's own wind)")
    sp.add_argument("--faults", default="none", metavar="KIND[,KIND...]",
                    help="fault kinds: none, gps_outage, link_loss, lossy_link, low_battery, turbulence "
                    "(default none)")
    sp.add_argument("--targets", type=positive_int, metavar="N", help="deliver to the first N balconies only")
    sp.add_argument("--candidates", type=positive_int, default=4, metavar="N",
                    help="route candidates each flight plans (default 4, as gcs fly)")
    eng = sp.add_mutually_exclusive_group()
    eng.add_argument("--workers", type=positive_int, metavar="N",
                     help="LocalCluster worker processes (default: one per core)")
    eng.add_argument("--scheduler", type=scheduler_address, metavar="tcp://HOST:PORT",
                     help="run on this existing Dask cluster instead of a LocalCluster")
    sp.add_argument("--connect-timeout", type=positive_float, default=30.0, metavar="S",
                    help="wait this many seconds for the --scheduler and its first worker (default 30)")
    sp.add_argument("--retries", type=seed_int, default=2, metavar="N",
                    help="times a flight whose vehicle did not start or whose worker died is retried "
                    "(default 2)")
    sp.add_argument("--out", default="out/campaign",
                    help="output folder: a folder per flight (tlog, report, map), campaign.json, "
                    "summary.txt, histograms (default out/campaign)")
    sp.add_argument("--json", action="store_true", help="print the campaign summary as JSON")
    sp.add_argument("--fleet", type=positive_int, default=1, metavar="N",
                    help="fly each flight as a fleet of N vehicles from the truck's pads (one Dask task: N "
                    "sitl + one gcs fly; the fault on vehicle 1), with separation verdicts (docs/FLEET.md)")
    sp.add_argument("--flight-timeout", type=positive_float, default=1800.0, metavar="S",
                    help="wall seconds each gcs fly may monitor its flight (default 1800)")
    sp.set_defaults(func=run)


def check_injectable(flights) -> None:
    """Refuse, naming what is missing, a campaign whose faults this installation cannot inject."""
    from gcs.campaign.flight import sitl_flags
    from gcs.campaign.matrix import unavailable_faults

    missing = unavailable_faults(flights, sitl_flags())
    if missing:
        raise CliError("this installation cannot inject every fault asked for: " + "; ".join(missing))


def campaign_flights(args, scenarios: list[str]):
    """The flights a campaign's arguments ask for, once it is sure every fault can be injected."""
    from gcs.campaign.matrix import CampaignError, MatrixConfig, make_flights, parse_faults, parse_winds
    from gcs.mission.delivery_plan import scenario_facts

    try:
        faults, winds = parse_faults(args.faults), parse_winds(args.wind)
    except CampaignError as e:
        raise CliError(str(e)) from None
    facts = scenario_facts(scenarios, args.targets, args.seed, args.candidates)
    flights = make_flights(MatrixConfig(tuple(facts), args.flights, args.seed, winds, faults, args.targets,
                                        args.candidates, args.flight_timeout))
    check_injectable(flights)
    return flights, facts, faults, winds


def fleet_separation(results) -> dict:
    """A fleet campaign's separation figures over all its flights."""
    seps = [r["least_separation_m"] for r in results if r.get("least_separation_m") is not None]
    return {"least_separation_m": min(seps) if seps else None,
            "holds": sum(r.get("holds") or 0 for r in results),
            "losses_of_separation": sum(r.get("losses_of_separation") or 0 for r in results),
            "landed_on_pads": sum(r.get("landed_on_pads") or 0 for r in results),
            "vehicles": sum(r.get("drones") or 0 for r in results)}


def run(args) -> int:
    from gcs.campaign.dask_runner import EngineError, run_flights
    from gcs.campaign.matrix import format_summary, summarize, wind_text
    from gcs.campaign.plots import plot_histograms

    flights, facts, faults, winds = campaign_flights(args, args.scenario)
    out = make_out_dir(Path(args.out)).resolve()
    where = args.scheduler or f"a LocalCluster of {args.workers or os.cpu_count()} worker(s)"
    info(f"campaign: {len(flights)} flights on {where}; per-flight output in {out}")
    tty = sys.stderr.isatty()

    def line(r: dict, i: int, n: int) -> None:
        if tty:
            return
        got = (f"{r['parcels_delivered']}/{r['parcels_planned']} parcels"
               if r.get("parcels_planned") is not None else "no report")
        where = "on the truck" if r.get("landed_at_truck") else "NOT on the truck"
        why = f": {r['reason']}" if r["verdict"] == "failed" else ""
        info(f"[{i}/{n}] flight-{r['flight']:03d} seed {r['seed']} {r['fault_text']}, wind "
             f"{wind_text(r['wind_mps'])}: {r['verdict']}{why} ({got}, landed {where}, "
             f"{r.get('wall_s') or 0:.0f} s wall)")

    t0 = time.monotonic()
    try:
        results, engine = run_flights(flights, str(out), workers=args.workers, scheduler=args.scheduler,
                                      retries=args.retries, on_result=line,
                                      connect_timeout_s=args.connect_timeout, fleet=args.fleet)
    except EngineError as e:
        raise CliError(str(e), EXIT_VEHICLE) from None
    summary = summarize(results, time.monotonic() - t0)
    summary["engine"] = engine
    summary["arguments"] = {"scenarios": [f.path for f in facts], "seed": args.seed, "winds_mps": list(winds),
                            "faults": list(faults), "targets": args.targets, "candidates": args.candidates}
    names = ", ".join(Path(f.path).stem for f in facts)
    summary["files"] = {k: str(v) for k, v in plot_histograms(out, results, f"campaign {names}").items()}
    text = format_summary(summary)
    if args.fleet > 1:
        summary["separation"] = fleet_separation(results)
        sep = summary["separation"]
        text += (f"\nfleet of {args.fleet}: least separation {sep['least_separation_m']} m, "
                 f"{sep['holds']} holds, {sep['losses_of_separation']} losses of separation, "
                 f"{sep['landed_on_pads']} vehicles down on their pads of {sep['vehicles']}")
    (out / "summary.txt").write_text(text + "\n", encoding="utf-8")
    (out / "campaign.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    summary["files"] |= {"summary": str(out / "summary.txt"), "json": str(out / "campaign.json")}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(text)
        print(f"output folder: {out}")
    return 0 if not summary["failed"] else EXIT_FAILED
