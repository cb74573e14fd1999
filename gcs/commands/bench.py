"""``gcs bench campaign|planner|cities|link|fleet|dispatch``: the benchmark commands (tables, ``--json``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from gcs.commands.args import (
    add_fault_args,
    positive_float,
    positive_int,
    seed_int,
    speedup_arg,
    worker_counts,
)
from gcs.commands.common import EXIT_FAILED, CliError, info, make_out_dir


def _size_range(text: str) -> tuple[int, int]:
    lo, sep, hi = text.partition("-")
    try:
        a, b = int(lo), int(hi) if sep else int(lo)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: N or MIN-MAX item counts") from None
    if not 1 <= a <= b <= 1000:
        raise argparse.ArgumentTypeError(f"{text!r}: item counts 1..1000 MIN <= MAX")
    return a, b


def register(sub) -> None:
    sp = sub.add_parser("bench", help="benchmarks")
    bsub = sp.add_subparsers(dest="bench", metavar="BENCH")
    cp = bsub.add_parser("campaign", help="campaign throughput against the number of Dask workers",
                         description="The same flights once per LocalCluster size (gcs/campaign/bench.py).")
    cp.add_argument("scenario", help="scenario TOML file")
    cp.add_argument("--flights", type=positive_int, default=6, metavar="N",
                    help="flights per run (default 6)")
    cp.add_argument("--workers", type=worker_counts, default=(1, 2), metavar="N[,N...]",
                    help="LocalCluster sizes to compare (default 1,2)")
    cp.add_argument("--faults", default="none", metavar="KIND[,KIND...]", help="fault kinds (default none)")
    cp.add_argument("--wind", metavar="MPS[,MPS...]", help="wind speeds (default: the scenario's)")
    cp.add_argument("--seed", type=seed_int, default=1, help="first seed (default 1)")
    cp.add_argument("--targets", type=positive_int, metavar="N", help="deliver to the first N balconies only")
    cp.add_argument("--candidates", type=positive_int, default=4, metavar="N",
                    help="route candidates per flight (default 4)")
    cp.add_argument("--flight-timeout", type=positive_float, default=1800.0, metavar="S",
                    help="wall seconds each gcs fly may monitor its flight (default 1800)")
    cp.add_argument("--out", default="out/bench-campaign", help="output folder (default out/bench-campaign)")
    cp.add_argument("--json", action="store_true", help="machine-readable output")
    cp.set_defaults(func=run_campaign)

    bp = bsub.add_parser("planner", help="the study's Fig. 4 planner benchmark")
    add_planner_args(bp)
    bp.set_defaults(func=run_planner)
    bc = bsub.add_parser("cities", help="the planner on a zoo of 200 seeded cities (solved, time, length)")
    add_cities_args(bc)
    bc.set_defaults(func=run_cities)

    bf = bsub.add_parser("fleet", help="deliveries per hour per truck with 1, 2, 4 drones; separation audit")
    add_fleet_args(bf)
    bf.set_defaults(func=run_fleet)

    bd = bsub.add_parser("dispatch", help="makespan of the optimised dispatch against in-order, N = 1, 2, 4; "
                         "the truck's stop; solve time for 50 balconies")
    add_dispatch_bench_args(bd)
    bd.set_defaults(func=run_dispatch)

    from missions import MANHATTAN

    bl = bsub.add_parser("link", help="mission uploads to a sitl through a lossy relay: intact, failed, "
                         "hung, how fast")
    bl.add_argument("--uploads", type=positive_int, default=20, metavar="N",
                    help="missions to upload (default 20)")
    bl.add_argument("--items", type=_size_range, default=(50, 700), metavar="N|MIN-MAX",
                    help="items per mission, uniform in MIN-MAX (default 50-700)")
    add_fault_args(bl)
    bl.add_argument("--seed", type=int, default=1, help="seed of the mission sizes and the relay's faults")
    bl.add_argument("--hang-s", type=float, default=60.0, metavar="S",
                    help="an upload with no result after S wall seconds is a hang (default 60)")
    bl.add_argument("--scenario", default=str(MANHATTAN), metavar="FILE",
                    help="scenario the sitl loads (default the reference city)")
    bl.add_argument("--out", default="out/bench_link",
                    help="folder for the sitl's log (default out/bench_link)")
    bl.add_argument("--json", action="store_true", help="machine-readable output")
    bl.set_defaults(func=run_link)

    bw = bsub.add_parser("web", help="the live map: page load to the first city frame (reference and a "
                         "500-mesh city), the page's lag behind the ground station, a demo with 0 vs 3 tabs")
    bw.add_argument("--runs", type=positive_int, default=3, metavar="N",
                    help="page loads and demos per case (default 3)")
    bw.add_argument("--buildings", type=positive_int, default=500, metavar="N",
                    help="mesh buildings of the synthetic city (default 500)")
    bw.add_argument("--targets", type=positive_int, default=2, metavar="N",
                    help="balconies each demo delivers to (default 2)")
    bw.add_argument("--speedup", type=speedup_arg, default="max", metavar="N|max",
                    help="the demos' speed-up (default max)")
    bw.add_argument("--skip-demo", action="store_true", help="page loads only (no demo flights)")
    bw.add_argument("--json", action="store_true", help="machine-readable output")
    bw.set_defaults(func=run_web)

    from gcs.commands import city  # noqa: PLC0415 (the city command owns its benchmark's parser)

    city.register_bench(bsub)
    sp.set_defaults(func=lambda a: (sp.print_help(), 0)[1] if a.bench is None else a.func(a))


def add_planner_args(parser: argparse.ArgumentParser) -> None:
    """``gcs bench planner``'s flags (gcs/bench/planner.py checks their ranges)."""
    from gcs.bench.planner import DEFAULT_SCENARIO, SAMPLERS

    parser.add_argument("--runs", type=int, default=None,
                        help="seeded runs per sampler (default 20; 10 with --study, like the study)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first run (default 0)")
    parser.add_argument("--scenario", default=str(DEFAULT_SCENARIO), help="scenario TOML (default manhattan)")
    parser.add_argument(
        "--sampler", choices=("both", *SAMPLERS), default="both", help="which samplers to run (default both)"
    )
    parser.add_argument(
        "--json", action="store_true", help="print machine-readable JSON instead of the table"
    )
    parser.add_argument("--plot", metavar="FILE.png", help="write the Fig. 4 bar charts to a PNG")
    parser.add_argument("--time-limit", type=float, default=30.0, metavar="S",
                        help="planner wall-time limit per leg in seconds (default 30)")
    parser.add_argument("--study", action="store_true",
                        help="the study's Fig. 4 experiment rerun with the study's own planner as its "
                        "published code runs it (steer 150 m in 5 m steps, first solution, its funnel and "
                        "its uniform cube, boxes as given; gcs/bench/study_rrt.py), beside the product "
                        "planner, and its fourth metric, flight time per leg flown in a sitl")
    parser.add_argument("--no-fly", action="store_true", help="with --study: skip the sitl flights")
    parser.add_argument("--fly-runs", type=int, default=None, metavar="N",
                        help="with --study: fly only the first N runs per sampler (default: every run)")
    parser.add_argument("--study-code", metavar="DIR",
                        help="with --study: the study's Code/ folder (a copy of sion559/PDM-python-RRT); "
                        "its code is timed here to measure the machine factor for its planning times")
    parser.add_argument("--no-product", action="store_true",
                        help="with --study: skip the product planner's comparison runs")
    parser.add_argument("--out", default="out/bench_study",
                        help="with --study: folder for the flown scenario and the sitl logs "
                        "(default out/bench_study)")


def add_cities_args(parser: argparse.ArgumentParser) -> None:
    from gcs.bench.city_zoo import FAMILIES

    parser.add_argument("--count", type=int, default=200, help="cities (default 200; families in turn)")
    parser.add_argument("--seed", type=int, default=0, help="zoo seed (default 0)")
    parser.add_argument("--planner-seed", type=int, default=1, help="planner seed (default 1)")
    parser.add_argument(
        "--family", action="append", choices=tuple(FAMILIES), help="only this family (repeatable)"
    )
    parser.add_argument("--time-limit", type=float, default=30.0, metavar="S",
                        help="planner wall-time limit per leg in seconds (default 30)")
    parser.add_argument(
        "--json", action="store_true", help="print JSON (every city and leg) instead of the table"
    )


def run_planner(args) -> int:
    from gcs.bench import planner as bench_planner

    return bench_planner.run(args) or 0


def add_fleet_args(parser: argparse.ArgumentParser) -> None:
    from missions import MANHATTAN

    fleet = str(Path(MANHATTAN).parent / "manhattan_fleet.toml")
    parser.add_argument("scenario", nargs="?", default=fleet,
                        help="scenario with a multi-pad [truck] (default missions/manhattan_fleet.toml)")
    parser.add_argument("--drones", default="1,2,4", metavar="N,N,...",
                        help="fleet sizes to compare (default 1,2,4; at most the truck's pads)")
    parser.add_argument("--seed", type=seed_int, default=1, help="planner seed of the sorties (default 1)")
    parser.add_argument("--replans", type=int, default=3,
                        help="alternative routes offered per conflicting sortie (default 3)")
    parser.add_argument("--trials", type=int, default=20,
                        help="Monte-Carlo timing draws for the separation audit (default 20)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of the table")


def run_fleet(args) -> int:
    from gcs.bench.fleet import format_output, parse_sizes, run
    from protocol.scenario import ScenarioError

    try:
        out = run(args.scenario, parse_sizes(args.drones), args.seed, args.replans, args.trials)
    except (ValueError, ScenarioError) as e:
        raise CliError(str(e)) from None
    if args.json:
        print(json.dumps({k: v for k, v in out.items() if not k.startswith("_")}, indent=2))
    else:
        print(format_output(out))
    return 0


def add_dispatch_bench_args(parser: argparse.ArgumentParser) -> None:
    from gcs.commands.args import add_dispatch_args

    fleet = str(Path(__file__).resolve().parents[2] / "missions" / "manhattan_fleet.toml")
    parser.add_argument("scenario", nargs="?", default=fleet,
                        help="scenario with a multi-pad [truck] (default missions/manhattan_fleet.toml)")
    parser.add_argument("--drones", default="1,2,4", metavar="N,N,...",
                        help="numbers of drones to compare (default 1,2,4; at most the truck's pads)")
    parser.add_argument("--stops", type=int, default=12, metavar="K",
                        help="truck stops proposed on the street grid when the scenario gives no "
                             "[[truck.candidates]] (default 12; 0: skip the truck-stop choice)")
    parser.add_argument("--big", type=int, default=50, metavar="N",
                        help="generated balconies for the solve-time figure (default 50; 0: skip)")
    parser.add_argument("--no-fleet", action="store_true",
                        help="skip the fleet plan (column, deconfliction, separation audit) per dispatch")
    parser.add_argument("--fly", action="store_true",
                        help="also fly every dispatch in the sitl: N sitl vehicles and the fleet flier per "
                             "dispatch and N (slow: the makespans at --speedup)")
    parser.add_argument("--speedup", type=positive_float, default=10.0, metavar="X",
                        help="with --fly: simulated seconds per wall second of the fleet (default 10)")
    parser.add_argument("--out", default="out/bench-dispatch", help="with --fly: the flights' folders")
    add_dispatch_args(parser, dispatch=False)
    parser.add_argument("--json", action="store_true", help="print JSON instead of the table")


def run_dispatch(args) -> int:
    from gcs.bench.dispatch import format_output, run
    from gcs.bench.fleet import parse_sizes
    from gcs.commands.args import dispatch_settings, leg_cache_dir, leg_settings, leg_workers
    from protocol.scenario import ScenarioError

    fly_dir = make_out_dir(Path(args.out)) if args.fly else None
    try:
        solver = dispatch_settings(args)
        out = run(args.scenario, parse_sizes(args.drones), solver.time_limit_s,
                  leg_settings(args), leg_cache_dir(args), args.stops, args.big, not args.no_fleet,
                  fly_dir, args.speedup, log=info, stall_s=solver.stall_s, workers=leg_workers(args))
    except (ValueError, ScenarioError) as e:
        raise CliError(str(e)) from None
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(format_output(out))
    return 0


def run_cities(args) -> int:
    from gcs.bench import cities as bench_cities

    return bench_cities.run(args) or 0


def run_link(args) -> int:
    from gcs.bench import link as bench_link
    from gcs.commands.args import link_faults

    return bench_link.run(args, link_faults(args))


def run_campaign(args) -> int:
    from gcs.campaign.bench import format_runs, run
    from gcs.commands.campaign import campaign_flights

    flights, _, _, _ = campaign_flights(args, [args.scenario])
    out = make_out_dir(Path(args.out)).resolve()
    runs = run(flights, out, args.workers, log=info)
    if args.json:
        print(json.dumps({"scenario": args.scenario, "flights": len(flights), "runs": runs}, indent=2))
    else:
        print(format_runs(runs))
    if any(r.get("differences") for r in runs):
        raise CliError("the runs did not repeat each other's deterministic figures", EXIT_FAILED)
    return 0


def run_web(args) -> int:
    from gcs.bench.web import WebBenchOptions, run

    return run(WebBenchOptions(runs=args.runs, buildings=args.buildings, targets=args.targets,
                               speedup=args.speedup, skip_demo=args.skip_demo, json=args.json))
