"""The ``gcs`` command: plan, upload, fly, demo, replay and bench delivery missions.

Every failure a person can cause (missing or bad files, bad addresses, bad
numbers, a vehicle that does not answer or rejects the mission, a mission over
the energy budget) ends with one ``gcs CMD: error: ...`` line naming what is
wrong and a non-zero exit code, never a traceback. Exit codes: 0 success,
1 the job ran but failed (a delivery failed, energy refused), 2 bad input,
3 the vehicle did not answer / refused, 130 Ctrl-C.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import json
import math
import os
import sys
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from missions import MANHATTAN

EXIT_FAILED, EXIT_INPUT, EXIT_VEHICLE, EXIT_INTERRUPTED = 1, 2, 3, 130
DEFAULT_SCENARIO = MANHATTAN
SIGNING_KEY_ENV = "GCS_SIGNING_KEY"
"""``--signing-key env`` reads the passphrase from this environment variable."""


class CliError(Exception):
    def __init__(self, message: str, code: int = EXIT_INPUT):
        super().__init__(message)
        self.code = code


# --------------------------------------------------------------------------
# Argument types (argparse turns their ValueError/ArgumentTypeError into a usage error)


def positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return v


def _int_at_least(minimum: int, what: str):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must be {what}")
        return v

    return parse


def nonneg_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a number >= 0")
    return v


def finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} must be finite")
    return v


positive_int = _int_at_least(1, "at least 1")
seed_int = _int_at_least(0, "0 or more")


def speedup_arg(text: str) -> str:
    if text == "max":
        return text
    positive_float(text)
    return text


def link_address(text: str) -> str:
    """A vehicle address in pymavlink's form (protocol.link.parse_address: udpout:, udpin:, tcp:)."""
    from protocol.link import parse_address

    try:
        return str(parse_address(text, resolve=True))
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def udp_address(text: str) -> str:
    """``udpin:`` / ``udpout:`` only (the relay and replay's stream speak UDP)."""
    from protocol.link import parse_address

    try:
        return str(parse_address(text, kinds=("udpout", "udpin"), resolve=True))
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def worker_counts(text: str) -> tuple[int, ...]:
    try:
        counts = tuple(int(v) for v in text.split(","))
    except ValueError:
        counts = ()
    if not counts or any(c < 1 for c in counts):
        raise argparse.ArgumentTypeError(f"{text!r}: comma-separated worker counts >= 1, e.g. 1,2")
    return counts


def scheduler_address(text: str) -> str:
    """``tcp://HOST:PORT`` of a Dask scheduler (bare ``HOST:PORT`` means tcp)."""
    rest = text.removeprefix("tcp://")
    host, sep, port = rest.rpartition(":")
    if "://" in rest or not sep or not host or not port.isdigit() or not 0 < int(port) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r}: expected tcp://HOST:PORT of a Dask scheduler")
    return f"tcp://{host}:{int(port)}"


# --------------------------------------------------------------------------
# Parser


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gcs", description="Drone-delivery ground station.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    def city_args(sp):
        sp.add_argument("--seed", type=seed_int, default=1, help="planner seed (default 1)")
        sp.add_argument("--candidates", type=positive_int, default=4, metavar="N",
                        help="plan N routes (seeds SEED..SEED+N-1) and keep the one with the least "
                        "predicted energy (default 4)")
        sp.add_argument("--city-csv", metavar="FILE", help="replace the scenario's buildings by a "
                        "box CSV (min_x,min_y,min_z,len_x,len_y,len_z per line)")
        sp.add_argument("--city-mesh", metavar="FILE", help="replace the buildings by an OBJ/STL mesh")
        sp.add_argument("--scale", type=positive_float, default=1.0,
                        help="scale of --city-csv/--city-mesh coordinates to metres (the study's CSV: 100)")
        sp.add_argument("--targets", type=positive_int, metavar="N",
                        help="deliver to the first N balconies only")
        sp.add_argument("--time-limit", type=positive_float, default=30.0, metavar="S",
                        help="planner wall-time limit per leg in seconds, OMPL-style: the best path "
                        "by then, or an error naming the leg (default 30)")

    def signing_arg(sp, what: str):
        from protocol.link import SIGNING_KEY_SPEC

        sp.add_argument("--signing-key", metavar=SIGNING_KEY_SPEC,
                        help=f"MAVLink 2 signing{what}: a passphrase file (hashed as MAVProxy's "
                        f"signing setup does), or a passphrase in ${SIGNING_KEY_ENV} (env) or $VAR "
                        "(env:VAR); the same key as the vehicle's (sitl --signing-key); default: no signing")

    def wind_args(sp, what: str):
        sp.add_argument("--wind-speed", type=nonneg_float, metavar="MPS",
                        help=f"steady wind speed, m/s ({what}; default the scenario's [wind])")
        sp.add_argument("--wind-from", type=finite_float, metavar="DEG",
                        help="direction the wind blows from, degrees clockwise from north")
        sp.add_argument("--turbulence", type=nonneg_float, metavar="MPS",
                        help="turbulence: rms gust speed per horizontal axis, m/s")

    connect_help = ("vehicle address: udpout:HOST:PORT (the vehicle listens there, e.g. "
                    "udpout:127.0.0.1:14550, the sitl default), udpin:HOST:PORT (wait for it; an "
                    "ArduPilot SITL's --serial0 udpclient:HOST:PORT) or tcp:HOST:PORT (ArduPilot "
                    "SITL's TCP port, 5760 + 10 x instance)")
    timeout_help = "wait this many wall seconds for the vehicle's first HEARTBEAT (default 10)"

    sp = sub.add_parser("plan", help="plan every leg, write the QGC WPL mission and the map picture")
    sp.add_argument("scenario", help="scenario TOML file (e.g. missions/manhattan.toml)")
    sp.add_argument("--out", default="out/plan", help="output folder (default out/plan)")
    sp.add_argument("--json", action="store_true", help="machine-readable output")
    city_args(sp)
    wind_args(sp, "the forecast planned with")
    sp.set_defaults(func=cmd_plan)

    sp = sub.add_parser("upload", help="upload a QGC WPL mission, read it back and verify")
    sp.add_argument("mission", help="QGC WPL 110 file (.waypoints)")
    sp.add_argument("--connect", required=True, type=link_address, metavar="ADDR", help=connect_help)
    sp.add_argument("--timeout", type=positive_float, default=10.0, metavar="S", help=timeout_help)
    sp.add_argument("--tlog", metavar="FILE", help="log every packet sent and received to this .tlog")
    signing_arg(sp, "")
    sp.set_defaults(func=cmd_upload)

    sp = sub.add_parser("fly", help="plan, upload, arm, start and monitor a delivery flight")
    sp.add_argument("scenario", help="scenario TOML file (the one the vehicle flies in)")
    sp.add_argument("--connect", required=True, type=link_address, metavar="ADDR", help=connect_help)
    sp.add_argument("--out", default="out/fly", help="output folder for tlog, report, map (default out/fly)")
    sp.add_argument("--json", action="store_true", help="print the report as JSON")
    sp.add_argument("--timeout", type=positive_float, default=10.0, metavar="S", help=timeout_help)
    sp.add_argument("--flight-timeout", type=positive_float, default=3600.0, metavar="S",
                    help="give up monitoring after this many wall seconds (default 3600)")
    signing_arg(sp, "")
    city_args(sp)
    wind_args(sp, "the forecast planned with")
    sp.set_defaults(func=cmd_fly)

    sp = sub.add_parser("demo", help="start a sitl vehicle and fly the reference route on it")
    sp.add_argument("--scenario", default=str(DEFAULT_SCENARIO), metavar="FILE",
                    help="scenario TOML file the vehicle flies in and the route is planned for "
                    "(default the reference city, missions/manhattan.toml)")
    sp.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    sp.add_argument("--targets", type=positive_int, metavar="N", help="deliver to the first N balconies only")
    sp.add_argument("--speedup", type=speedup_arg, default="max", metavar="N|max",
                    help="simulated seconds per wall second, or 'max' as fast as possible (default max)")
    sp.add_argument("--seed", type=seed_int, default=1, help="planner and simulator seed")
    sp.add_argument("--candidates", type=positive_int, default=4, metavar="N",
                    help="plan N routes and fly the one with the least predicted energy (default 4)")
    sp.add_argument("--telemetry-hz", type=positive_float, default=100.0,
                    help="most telemetry messages per stream per wall second from the sitl (default 100; "
                    "more gives a denser flown track when the simulation runs fast)")
    sp.add_argument("--ardupilot-fidelity", action="store_true",
                    help="start the sitl in its ArduPilot fidelity mode (sitl --ardupilot-fidelity: no "
                    "telemetry until asked, missions read back as ArduCopter stores them)")
    sp.add_argument("--json", action="store_true", help="print the report as JSON")
    sp.add_argument("--flight-timeout", type=positive_float, default=1800.0, metavar="S",
                    help="give up after this many wall seconds (default 1800)")
    signing_arg(sp, " between this ground station and the sitl it starts (both get the key)")
    wind_args(sp, "the forecast planned with and the air the sitl flies in")
    sp.set_defaults(func=cmd_demo)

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
    sp.add_argument("--flight-timeout", type=positive_float, default=1800.0, metavar="S",
                    help="wall seconds each gcs fly may monitor its flight (default 1800)")
    sp.set_defaults(func=cmd_campaign)

    sp = sub.add_parser("replay", help="rebuild the report and map from a tlog; optionally re-stream it")
    sp.add_argument("log", help=".tlog file written by gcs fly/demo/upload")
    sp.add_argument("--scenario", metavar="FILE", help="scenario file (default: the one named in the log)")
    sp.add_argument("--out", help="output folder (default: LOGDIR/replay)")
    sp.add_argument("--json", action="store_true", help="print the report as JSON")
    sp.add_argument("--stream", type=udp_address, metavar="ADDR",
                    help="re-send the vehicle's packets byte for byte (signed ones stay signed with "
                    "the vehicle's key) to udpout:HOST:PORT")
    sp.add_argument("--rate", type=positive_float, default=1.0, metavar="X",
                    help="stream X times faster than the flight (default 1)")
    from protocol.link import SIGNING_KEY_SPEC

    sp.add_argument("--signing-key", metavar=SIGNING_KEY_SPEC,
                    help="the flight's MAVLink 2 signing key (as for gcs fly): every signed record's "
                    "signature is checked, and one that does not verify ends the log as damage")
    sp.set_defaults(func=cmd_replay)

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
    cp.set_defaults(func=cmd_bench_campaign)
    bp = bsub.add_parser("planner", help="the study's Fig. 4 planner benchmark")
    try:
        from gcs.bench import planner as bench_planner
    except ImportError:
        bench_planner = None
    if bench_planner is not None:
        bench_planner.add_arguments(bp)
        bp.set_defaults(func=lambda a: bench_planner.run(a) or 0)
    else:
        bp.set_defaults(func=_no_bench)
    from gcs.bench import cities as bench_cities

    bc = bsub.add_parser("cities", help="the planner on a zoo of 200 seeded cities (solved, time, length)")
    bench_cities.add_arguments(bc)
    bc.set_defaults(func=lambda a: bench_cities.run(a) or 0)
    from gcs.bench import link as bench_link

    bp = bsub.add_parser("link", help="mission uploads to a sitl through a lossy relay: intact, failed, "
                         "hung, how fast")
    bench_link.add_arguments(bp)
    bp.set_defaults(func=bench_link.run)
    sp.set_defaults(func=lambda a: (sp.print_help(), 0)[1] if a.bench is None else a.func(a))

    sp = sub.add_parser("relay", help="a lossy UDP relay between ground stations and a vehicle "
                        "(drop, duplicate, reorder, delay; seeded)")
    sp.add_argument("--to", required=True, type=udp_address, metavar="ADDR",
                    help="the vehicle: udpout:HOST:PORT (where it listens, e.g. udpout:127.0.0.1:14550)")
    sp.add_argument("--listen", default="udpin:127.0.0.1:14560", type=udp_address, metavar="ADDR",
                    help="where ground stations connect: udpin:HOST:PORT (port 0: any free port, printed; "
                    "default udpin:127.0.0.1:14560)")
    bench_link.add_fault_arguments(sp)
    sp.add_argument("--seed", type=seed_int, default=1, help="seed of the faults (default 1)")
    sp.add_argument("--duration", type=positive_float, metavar="S", help="stop after S seconds")
    sp.set_defaults(func=cmd_relay)
    return p


def _no_bench(args) -> int:
    raise CliError("the planner benchmark (gcs/bench/planner.py) is not installed", EXIT_FAILED)


# --------------------------------------------------------------------------
# Shared steps


def load_city_scenario(path: str, city_csv: str | None = None, city_mesh: str | None = None,
                       scale: float = 1.0, targets: int | None = None):
    from protocol.scenario import ScenarioError, check_points, load_scenario

    try:
        scenario = load_scenario(path)
    except ScenarioError:
        if _looks_like_box_csv(Path(path)):
            raise CliError(f"{path}: a box CSV (min_x,min_y,min_z,len_x,len_y,len_z per line), not a "
                           f"scenario TOML: give a scenario and the boxes as --city-csv, e.g. "
                           f"gcs plan {_shown(DEFAULT_SCENARIO)} --city-csv {path} --scale 100 (the study's "
                           f"1:100 model)") from None
        raise
    if city_csv and city_mesh:
        raise CliError("give --city-csv or --city-mesh, not both")
    if city_csv or city_mesh:
        src = Path(city_csv or city_mesh)
        if not src.is_file():
            raise CliError(f"{src}: no such file")
        from gcs.planning.world_source import load_world_source

        obstacles = tuple(load_world_source(src, scale))
        scenario = dataclasses.replace(scenario, obstacles=obstacles)
        try:
            check_points(scenario)  # truck/targets clear of the new city
        except ScenarioError as e:
            raise CliError(f"{src}: {e}") from None
    if targets is not None:
        if targets > len(scenario.targets):
            raise CliError(f"--targets {targets}: the scenario has only {len(scenario.targets)} balconies")
        scenario = dataclasses.replace(scenario, targets=scenario.targets[:targets])
    return scenario


def _shown(path: Path) -> str:
    """A path as a person types it here: relative to the working folder when inside it."""
    try:
        return str(path.resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _looks_like_box_csv(path: Path) -> bool:
    """An existing .csv file, or one whose first line is six comma-separated numbers."""
    if not path.is_file():
        return False
    if path.suffix.lower() == ".csv":
        return True
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            first = f.readline()
    except OSError:
        return False
    fields = first.strip().split(",")
    try:
        return len(fields) == 6 and all(math.isfinite(float(v)) for v in fields)
    except ValueError:
        return False


def signing_config(args):
    """The ``--signing-key`` of a command as a SigningConfig (None: no signing); bad key -> CliError."""
    from protocol.link import GCS_UNSIGNED_OK, SigningConfig, signing_key_from_spec

    spec = getattr(args, "signing_key", None)
    if spec is None:
        return None
    try:
        return SigningConfig(signing_key_from_spec(spec, SIGNING_KEY_ENV),
                             allow_unsigned_msgids=GCS_UNSIGNED_OK)
    except ValueError as e:
        raise CliError(f"--signing-key {spec}: {e}") from None


def _sitl_signing_spec(spec: str) -> str:
    """The same key for the sitl subprocess: a file by absolute path, ``env`` by our variable's name."""
    if spec == "env":
        return f"env:{SIGNING_KEY_ENV}"
    if spec.startswith("env:"):
        return spec
    return str(Path(spec).resolve())


def make_out_dir(out: Path) -> Path:
    """Create the output folder; a folder that cannot be made is named in a CliError."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CliError(f"--out {out}: could not create the output folder: {e.strerror or e}") from None
    return out


def _vehicle_line(args, v, connect: str) -> None:
    """Say which vehicle answered and whether signing matches."""
    signing = " (MAVLink 2 signing)" if v.signs else ""
    _info(args, f"vehicle {v.system_id}/{v.component_id} on {connect}{signing}")
    if v.signs and getattr(args, "signing_key", None) is None:
        _info(args, "warning: the vehicle signs its messages; without --signing-key it drops our commands")


def plan_mission(scenario, seed: int, candidates: int = 1, log=None, time_limit_s: float | None = 30.0):
    """Plan every leg (funnel RRT*) and build the mission; (route, mission, predictions, seed).

    The planner minimises path length, but a shorter path that climbs over a
    building can cost more time and energy (the vehicle climbs at 2.5 m/s and
    descends at 1.5 m/s against 10 m/s cruise), so with ``candidates`` > 1 the
    route with the least predicted energy among that many seeds is kept.
    """
    from gcs.mission.builder import build_mission
    from gcs.planning.funnel_rrt_star import PlannerConfig
    from gcs.planning.route import plan_route

    best = None
    tried = []
    config = PlannerConfig(time_limit_s=time_limit_s)
    for k in range(candidates):
        route = plan_route(scenario, config, seed + k)
        mission, preds = build_mission(scenario, route, check_budget=False)
        energy = sum(p.energy_wh for p in preds)
        tried.append((seed + k, energy))
        if best is None or energy < best[0]:
            best = (energy, seed + k, route, mission, preds)
    assert best is not None
    if log is not None and candidates > 1:
        log(f"planned {candidates} candidate routes (seed: predicted Wh) "
            + ", ".join(f"{s}: {e:.1f}" for s, e in tried) + f"; keeping seed {best[1]}")
    return best[2], best[3], best[4], best[1]


def plan_table(route, preds, scenario) -> tuple[str, dict]:
    from gcs.mission.builder import usable_energy_wh

    limits = scenario.limits

    rows = []
    for leg, pr in zip(route.legs, preds, strict=False):
        st = leg.stats
        rows.append({"leg": leg.name, "length_m": pr.length_m,
                     "straight_m": getattr(st, "straight_length_m", None),
                     "planning_time_s": getattr(st, "planning_time_s", None),
                     "iterations": getattr(st, "iterations", None),
                     "tree_nodes": getattr(st, "tree_nodes", None),
                     "predicted_time_s": pr.time_s, "predicted_energy_wh": pr.energy_wh,
                     "min_clearance_m": getattr(st, "min_clearance_m", None)})
    total_e = sum(p.energy_wh for p in preds)
    data = {"legs": rows, "total_length_m": sum(p.length_m for p in preds),
            "total_planning_time_s": sum(r["planning_time_s"] or 0.0 for r in rows),
            "total_time_s": sum(p.time_s for p in preds), "total_energy_wh": total_e,
            "usable_energy_wh": usable_energy_wh(scenario)}
    head = (f"{'leg':<12} {'length m':>9} {'straight m':>10} {'plan ms':>8} {'pred s':>7} "
            f"{'pred Wh':>8} {'clear m':>8}")
    lines = [head, "-" * len(head)]

    def f(v, fmt):
        return format(v, fmt) if v is not None else "-"

    for r in rows:
        pt = r["planning_time_s"] * 1000 if r["planning_time_s"] is not None else None
        lines.append(f"{r['leg']:<12} {r['length_m']:9.1f} {f(r['straight_m'], '10.1f'):>10} "
                     f"{f(pt, '8.1f'):>8} {r['predicted_time_s']:7.1f} "
                     f"{r['predicted_energy_wh']:8.2f} {f(r['min_clearance_m'], '8.1f'):>8}")
    lines.append("-" * len(head))
    lines.append(f"{'total':<12} {data['total_length_m']:9.1f} {'':>10} "
                 f"{data['total_planning_time_s'] * 1000:8.1f} {data['total_time_s']:7.1f} "
                 f"{total_e:8.2f}")
    lines.append(f"usable battery {data['usable_energy_wh']:.1f} Wh "
                 f"({scenario.battery.capacity_wh:.1f} Wh {scenario.battery.name} minus "
                 f"{limits.battery_reserve_pct:g} % reserve)")
    return "\n".join(lines), data


def _info(args, text: str) -> None:
    """Progress messages: stderr, so stdout stays the table / JSON."""
    print(text, file=sys.stderr, flush=True)


def _scenario_ref(path: str) -> str:
    """How the log names the scenario: the shortest of the given and the cwd-relative path."""
    p = Path(path)
    try:
        rel = str(p.resolve().relative_to(Path.cwd()))
    except ValueError:
        rel = str(p)
    from gcs.logs.report import SCENARIO_TEXT_PREFIX

    room = 50 - len(SCENARIO_TEXT_PREFIX)  # STATUSTEXT carries 50 characters
    best = min((str(p), rel), key=len)
    return best if len(best) <= room else p.name


# --------------------------------------------------------------------------
# Commands


def plan_scenario(args):
    """What ``gcs plan`` plans for its arguments: (scenario, route, mission, predictions, seed)."""
    scenario = load_city_scenario(args.scenario, args.city_csv, args.city_mesh, args.scale, args.targets)
    route, mission, preds, seed = plan_mission(scenario, args.seed, args.candidates,
                                               log=lambda t: _info(args, t), time_limit_s=args.time_limit)
    return scenario, route, mission, preds, seed


def apply_wind(args, scenario):
    """The scenario with the wind flags' forecast (each flag replaces one field of ``[wind]``)."""
    changes = {k: v for k, v in (("speed_mps", getattr(args, "wind_speed", None)),
                                 ("from_deg", getattr(args, "wind_from", None)),
                                 ("turbulence_mps", getattr(args, "turbulence", None))) if v is not None}
    if not changes:
        return scenario
    try:
        wind = dataclasses.replace(scenario.wind, **changes)
    except ValueError as e:
        raise CliError(str(e).replace("wind.speed_mps", "--wind-speed").replace(
            "wind.turbulence_mps", "--turbulence")) from None
    return dataclasses.replace(scenario, wind=wind)


def plan_delivery(args, scenario):
    """The sorties that deliver the scenario's parcels (:mod:`gcs.mission.sorties`)."""
    from gcs.mission.sorties import plan_sorties

    def plan(sub, round_index):
        # round r plans seeds seed + r * candidates ..: fresh ones in every round
        return plan_mission(sub, args.seed + round_index * args.candidates, args.candidates,
                            time_limit_s=getattr(args, "time_limit", 30.0))

    return plan_sorties(scenario, plan, log=lambda t: _info(args, t))


def sorties_table(sorties, scenario) -> tuple[str, dict]:
    """The plan table: a block per sortie (its legs and totals), then the delivery's totals."""
    from gcs.mission.builder import usable_energy_wh

    blocks, data_sorties = [], []
    for s in sorties:
        table, data = plan_table(s.route, list(s.predictions), scenario)
        mass = scenario.empty_mass_kg + s.payload_kg
        head = (f"sortie {s.index} of {len(sorties)}: truck -> {' -> '.join(t.name for t in s.targets)}"
                f" -> truck; parcels {s.payload_kg:.2f} kg of {scenario.payload_limit_kg:.2f} kg, "
                f"take-off mass {mass:.2f} kg, {s.energy_wh:.2f} Wh of {usable_energy_wh(scenario):.1f} Wh "
                f"usable")
        blocks.append(head + "\n" + table)
        data.update(sortie=s.index, targets=[t.name for t in s.targets], payload_kg=s.payload_kg,
                    takeoff_mass_kg=mass, seed=s.seed, items=len(s.mission.items))
        data_sorties.append(data)
    if len(sorties) == 1:
        blocks.append("one sortie: every parcel in a single pass")
    else:
        blocks.append(f"{len(sorties)} sorties from the truck (payload and pack do not carry every "
                      f"parcel in one flight): land on the truck, swap the pack, load the next parcels")
    blocks.append(f"vehicle {scenario.empty_mass_kg:.2f} kg with {scenario.battery.name} "
                  f"({scenario.battery.mass_kg:.2f} kg, {scenario.battery.capacity_wh:.1f} Wh); "
                  f"forecast wind: {scenario.wind.describe()}")
    data = {"sorties": data_sorties, "scenario": scenario.name,
            "legs": [leg for d in data_sorties for leg in d["legs"]],
            "total_length_m": sum(d["total_length_m"] for d in data_sorties),
            "total_time_s": sum(d["total_time_s"] for d in data_sorties),
            "total_energy_wh": sum(d["total_energy_wh"] for d in data_sorties),
            "total_planning_time_s": sum(d["total_planning_time_s"] for d in data_sorties),
            "usable_energy_wh": usable_energy_wh(scenario), "payload_limit_kg": scenario.payload_limit_kg,
            "empty_mass_kg": scenario.empty_mass_kg, "battery": scenario.battery.name,
            "wind": dataclasses.asdict(scenario.wind)}
    return "\n\n".join(blocks), data


def write_sortie_missions(out: Path, sorties) -> dict[str, str]:
    """``sortieN.waypoints`` per sortie, and ``mission.waypoints`` when there is only one."""
    from protocol.wpl import write_wpl

    files = {}
    for s in sorties:
        path = out / f"sortie{s.index}.waypoints"
        write_wpl(path, list(s.mission.items))
        files[f"sortie{s.index}"] = str(path)
    if len(sorties) == 1:
        write_wpl(out / "mission.waypoints", list(sorties[0].mission.items))
        files["mission"] = str(out / "mission.waypoints")
    return files


def cmd_plan(args) -> int:
    import numpy as np

    from gcs.logs.mapplot import plot_map
    from gcs.mission.sorties import SortieError

    out = make_out_dir(Path(args.out))  # before planning: fail fast
    scenario = apply_wind(args, load_city_scenario(args.scenario, args.city_csv, args.city_mesh,
                                                   args.scale, args.targets))
    try:
        sorties = plan_delivery(args, scenario)
    except SortieError as e:
        raise CliError(f"mission refused: {e}", EXIT_FAILED) from None
    table, data = sorties_table(sorties, scenario)
    files = write_sortie_missions(out, sorties)
    files["map"] = str(out / "map.png")
    planned = np.vstack([s.mission.polyline_m for s in sorties])
    plot_map(out / "map.png", scenario.obstacles, truck_m=sorties[0].mission.truck_m,
             targets=[(t.name, t.position_m) for t in scenario.targets], planned_m=planned,
             title=f"{scenario.name}: {len(sorties)} sortie(s), {data['total_length_m']:.0f} m",
             bounds=scenario.bounds)
    data.update(files=files, refused=None, items=sum(len(s.mission.items) for s in sorties),
                seed=sorties[0].seed)
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(table)
        for k, v in files.items():
            print(f"{k}: {v}")
    return 0


def cmd_upload(args) -> int:
    from gcs.flight.fly import GroundStation, LinkConfig, StatusPrinter
    from protocol.wpl import read_wpl

    path = Path(args.mission)
    if not path.is_file():
        raise CliError(f"{path}: no such mission file")
    items = read_wpl(path)
    if not items:
        raise CliError(f"{path}: mission has no items")
    config = LinkConfig(args.connect, heartbeat_timeout_s=args.timeout, signing=signing_config(args))
    with GroundStation(config, args.tlog) as gs:
        v = gs.wait_vehicle()
        _vehicle_line(args, v, args.connect)
        status = StatusPrinter(every_s=1.0)  # one rewritten line on a terminal, plain lines otherwise

        def notify(text: str) -> None:
            status.done()
            _info(args, text)

        try:
            check = gs.upload_and_verify(
                items, progress=lambda i, n: status(f"uploading {i}/{n}", i in (1, n)), notify=notify)
        finally:
            status.done()
    for note in check.notes:
        _info(args, f"read-back: {note}")
    print(f"uploaded {len(items)} items to {args.connect} and verified them by download")
    return 0


def _plan_for_flight(args, scenario, out: Path):
    """Plan the sorties, print their table, write their mission files; the sorties."""
    sorties = plan_delivery(args, scenario)
    table, _ = sorties_table(sorties, scenario)
    _info(args, table)
    make_out_dir(out)
    write_sortie_missions(out, sorties)
    return sorties


def _fly(args, scenario, sorties, scenario_path: str, connect: str, out: Path, timeout_s: float) -> int:
    """Fly the sorties in sequence (connect, [pack swap], upload, arm, fly, land), report; fly and demo.

    Between sorties the vehicle is on the truck, disarmed: the crew swaps the pack
    (``MAV_CMD_BATTERY_RESET`` to 100 % tells the vehicle's battery monitor, as
    after a swap on ArduPilot) and loads the next parcels, then the next mission
    is uploaded and flown. One sortie writes ``flight.tlog``, ``report.*`` and
    ``map.png``; several write them per sortie (``sortieN_*``) plus a summary
    ``report.json`` / ``report.txt`` with a row per sortie.
    """
    from gcs.flight.fly import LinkConfig

    t0 = time.monotonic()
    deadline = time.monotonic() + timeout_s
    make_out_dir(out)
    config = LinkConfig(connect, heartbeat_timeout_s=args.timeout, signing=signing_config(args))
    with concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="map") as maps:
        # a sortie's map is drawn while the next one flies (the vehicle flies on regardless)
        jobs: list[concurrent.futures.Future] = []
        code = _fly_sorties(args, scenario, sorties, scenario_path, config, out, deadline, t0,
                            lambda job: jobs.append(maps.submit(job)))
        for job in jobs:
            job.result()  # a failed map is an error here, not a silent gap
    return code


def _fly_sorties(args, scenario, sorties, scenario_path: str, config, out: Path, deadline: float,
                 t0: float, defer_map) -> int:
    from gcs.flight.fly import GroundStation, StatusPrinter, VehicleError, fly_mission, write_flight_outputs
    from gcs.logs.report import FlightRecorder, build_report, format_report, format_sorties, sorties_summary
    from protocol.flight_model import FlightModel
    from protocol.obstacles import ObstacleSet

    many = len(sorties) > 1
    energy = FlightModel.for_scenario(scenario)
    obstacles = ObstacleSet(scenario.obstacles)
    reports, all_paths = [], []
    lost: VehicleError | None = None
    outcome = None
    for s in sorties:
        prefix = f"sortie{s.index}_" if many else ""
        tlog = out / f"{prefix}flight.tlog"
        rec = FlightRecorder(origin=scenario.home)
        status = StatusPrinter()
        with GroundStation(config, tlog) as gs:
            v = gs.wait_vehicle()
            if s.index == 1:
                _vehicle_line(args, v, config.connect)
            gs.announce_scenario(_scenario_ref(scenario_path))
            try:
                if s.index > 1:
                    _info(args, f"sortie {s.index}: pack swapped on the truck, parcels "
                          f"{' '.join(t.name for t in s.targets)} loaded ({s.payload_kg:.2f} kg)")
                    gs.command(mavlink.MAV_CMD_BATTERY_RESET, 1.0, 100.0, what="battery reset after the swap")
                elif many:
                    _info(args, f"sortie 1: parcels {' '.join(t.name for t in s.targets)} loaded "
                          f"({s.payload_kg:.2f} kg)")
                outcome = fly_mission(gs, s.mission, rec, status=status,
                                      log=lambda t: _info(args, t),
                                      flight_timeout_s=max(1.0, deadline - time.monotonic()))
            except VehicleError as e:
                if not rec.armed_changes:
                    raise  # nothing flew: no report to give
                lost, outcome = e, None  # report what was seen, then the error
            finally:
                status.done()
                gs.finish(rec)
        report = build_report(rec, s.mission, obstacles, scenario.limits, energy=energy,
                              scenario=scenario.name, log=str(tlog), sortie=s.index if many else None,
                              wind_forecast=scenario.wind.describe())
        paths = write_flight_outputs(out, report, s.mission, scenario, rec, prefix=prefix,
                                     defer_map=defer_map)
        paths["tlog"] = tlog
        reports.append(report)
        all_paths.append(paths)
        if lost is not None or outcome.interrupted or not report.success:
            break
    if many:
        summary = sorties_summary(reports, len(sorties))
        (out / "report.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        text = format_sorties(reports, len(sorties))
        (out / "report.txt").write_text(text + "\n", encoding="utf-8")
    else:
        summary = json.loads(reports[0].to_json())
        text = format_report(reports[0])
    success = (len(reports) == len(sorties) and all(r.success for r in reports))
    if args.json:
        files = [{k: str(v) for k, v in p.items()} for p in all_paths]
        extra = {"files": files[0] if not many else files, "wall_time_s": round(time.monotonic() - t0, 2)}
        print(json.dumps(summary | extra, indent=2))
    else:
        print(text)
        print(f"wall time {time.monotonic() - t0:.1f} s")
    if lost is not None:
        raise CliError(f"{lost} (report of the flight so far: {all_paths[-1]['report_txt']})", EXIT_VEHICLE)
    if outcome.message:
        _info(args, f"flight ended early: {outcome.message}")
    if outcome.interrupted:
        _info(args, "flight interrupted by Ctrl-C; the vehicle was sent home (RTL)")
    return 0 if success and not outcome.interrupted else EXIT_FAILED


def cmd_fly(args) -> int:
    signing_config(args)  # a bad key fails before planning
    make_out_dir(Path(args.out))
    scenario = apply_wind(args, load_city_scenario(args.scenario, args.city_csv, args.city_mesh,
                                                   args.scale, args.targets))
    sorties = _plan_for_flight(args, scenario, Path(args.out))
    return _fly(args, scenario, sorties, args.scenario, args.connect, Path(args.out), args.flight_timeout)


def cmd_demo(args) -> int:
    from gcs.flight.sitl_launcher import SitlProcess

    signing_config(args)  # a bad key fails before anything starts
    scenario = apply_wind(args, load_city_scenario(args.scenario, targets=args.targets))
    out = make_out_dir(Path(args.out))
    args.timeout = 30.0
    t0 = time.monotonic()
    # The vehicle starts (imports, loads its compiled loop) while the route is planned; it waits
    # for the ground station's first packet, so no simulated time passes on the pad meanwhile.
    extra = ["--telemetry-wall-hz", f"{args.telemetry_hz:g}", "--wait-gcs"]
    if args.ardupilot_fidelity:
        extra.append("--ardupilot-fidelity")
    if args.signing_key is not None:
        extra += ["--signing-key", _sitl_signing_spec(args.signing_key)]
    w = scenario.wind  # the sitl flies in the air the demo forecasts
    extra += ["--wind-speed", f"{w.speed_mps:g}", "--wind-from", f"{w.from_deg:g}",
              "--turbulence", f"{w.turbulence_mps:g}"]
    sitl = SitlProcess(args.scenario, out / "sitl.log", speedup=args.speedup, seed=args.seed,
                       extra_args=tuple(extra))
    sitl.launch()
    try:
        sorties = _plan_for_flight(args, scenario, out)
        port = sitl.wait_port()
        _info(args, f"sitl vehicle listening on udpin:127.0.0.1:{port} (pid {sitl.proc.pid})")
        code = _fly(args, scenario, sorties, args.scenario, f"udpout:127.0.0.1:{port}", out,
                    args.flight_timeout)
    finally:
        rc = sitl.stop()
        _info(args, f"sitl stopped (exit code {rc})")
    _info(args, f"demo finished in {time.monotonic() - t0:.1f} s wall")
    print(f"output folder: {out.resolve()}")
    return code


def cmd_relay(args) -> int:
    """Relay until Ctrl-C/SIGTERM (or --duration); one ``relaying`` line first, counters at the end."""
    import signal
    import threading

    from gcs.bench.link import faults_from_args
    from protocol.link import parse_address
    from protocol.relay import UdpRelay

    if not args.listen.startswith("udpin:"):
        raise CliError(f"--listen {args.listen}: the relay listens: give udpin:HOST:PORT")
    if not args.to.startswith("udpout:"):
        raise CliError(f"--to {args.to}: the vehicle's address: give udpout:HOST:PORT")
    listen, to = parse_address(args.listen), parse_address(args.to)
    lhost, thost, tport = listen.host, to.host, to.port
    faults = faults_from_args(args)
    relay = UdpRelay((thost, tport), faults, seed=args.seed, listen=(lhost, listen.port))
    stop = threading.Event()
    old = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGTERM,)}
    print(f"relaying udpin:{lhost}:{relay.port} -> {thost}:{tport} ({faults.describe()}, both directions, "
          f"seed {args.seed})", flush=True)
    try:
        stop.wait(args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        relay.close()
        for sig, h in old.items():
            signal.signal(sig, h)
    for d, st in relay.stats().items():
        print(f"{d}: {st.received} in, {st.dropped} dropped, {st.duplicated} duplicated, "
              f"{st.reordered} reordered, {st.delivered} delivered", flush=True)
    return 0


def scenario_facts(paths, targets: int | None, seed: int, candidates: int = 1) -> list:
    """What the campaign matrix needs of each scenario (bad files -> the loader's named errors)."""
    from gcs.campaign.matrix import ScenarioFacts
    from gcs.mission.sorties import plan_sorties

    facts = []
    for path in paths:
        sc = load_city_scenario(path, targets=targets)
        # The first sortie's prediction sizes the GPS-outage and low-battery faults (both strike
        # the first sortie: the outage is timed from the first arming, the swap refills the pack).
        first = plan_sorties(sc, lambda sub, r: plan_mission(sub, seed + r * candidates, candidates))[0]
        pct = 100.0 * first.energy_wh / sc.battery.capacity_wh
        facts.append(ScenarioFacts(str(Path(path).resolve()), len(sc.targets), sc.limits.battery_reserve_pct,
                                   pct, first.time_s))
    return facts


def check_injectable(flights) -> None:
    """Refuse, naming what is missing, a campaign whose faults this installation cannot inject."""
    from gcs.campaign.flight import have_relay, sitl_flags
    from gcs.campaign.matrix import unavailable_faults

    missing = unavailable_faults(flights, have_relay(), sitl_flags())
    if missing:
        raise CliError("this installation cannot inject every fault asked for: " + "; ".join(missing))


def campaign_flights(args, scenarios: list[str]):
    """The flights a campaign's arguments ask for, once it is sure every fault can be injected."""
    from gcs.campaign.matrix import CampaignError, MatrixConfig, make_flights, parse_faults, parse_winds

    try:
        faults, winds = parse_faults(args.faults), parse_winds(args.wind)
    except CampaignError as e:
        raise CliError(str(e)) from None
    facts = scenario_facts(scenarios, args.targets, args.seed, args.candidates)
    flights = make_flights(MatrixConfig(tuple(facts), args.flights, args.seed, winds, faults, args.targets,
                                        args.candidates, args.flight_timeout))
    check_injectable(flights)
    return flights, facts, faults, winds


def cmd_bench_campaign(args) -> int:
    from gcs.campaign.bench import format_runs, run

    flights, _, _, _ = campaign_flights(args, [args.scenario])
    out = make_out_dir(Path(args.out)).resolve()
    runs = run(flights, out, args.workers, log=lambda t: _info(args, t))
    if args.json:
        print(json.dumps({"scenario": args.scenario, "flights": len(flights), "runs": runs}, indent=2))
    else:
        print(format_runs(runs))
    if any(r.get("differences") for r in runs):
        raise CliError("the runs did not repeat each other's deterministic figures", EXIT_FAILED)
    return 0


def cmd_campaign(args) -> int:
    from gcs.campaign.dask_runner import EngineError, run_flights
    from gcs.campaign.matrix import format_summary, summarize, wind_text
    from gcs.campaign.plots import plot_histograms

    flights, facts, faults, winds = campaign_flights(args, args.scenario)
    out = make_out_dir(Path(args.out)).resolve()
    where = args.scheduler or f"a LocalCluster of {args.workers or os.cpu_count()} worker(s)"
    _info(args, f"campaign: {len(flights)} flights on {where}; per-flight output in {out}")
    tty = sys.stderr.isatty()

    def line(r: dict, i: int, n: int) -> None:
        if tty:
            return
        got = (f"{r['parcels_delivered']}/{r['parcels_planned']} parcels"
               if r.get("parcels_planned") is not None else "no report")
        where = "on the truck" if r.get("landed_at_truck") else "NOT on the truck"
        why = f": {r['reason']}" if r["verdict"] == "failed" else ""
        _info(args, f"[{i}/{n}] flight-{r['flight']:03d} seed {r['seed']} {r['fault_text']}, wind "
                    f"{wind_text(r['wind_mps'])}: {r['verdict']}{why} ({got}, landed {where}, "
                    f"{r.get('wall_s') or 0:.0f} s wall)")

    t0 = time.monotonic()
    try:
        results, engine = run_flights(flights, str(out), workers=args.workers, scheduler=args.scheduler,
                                      retries=args.retries, on_result=line,
                                      connect_timeout_s=args.connect_timeout)
    except EngineError as e:
        raise CliError(str(e), EXIT_VEHICLE) from None
    summary = summarize(results, time.monotonic() - t0)
    summary["engine"] = engine
    summary["arguments"] = {"scenarios": [f.path for f in facts], "seed": args.seed, "winds_mps": list(winds),
                            "faults": list(faults), "targets": args.targets, "candidates": args.candidates}
    names = ", ".join(Path(f.path).stem for f in facts)
    summary["files"] = {k: str(v) for k, v in plot_histograms(out, results, f"campaign {names}").items()}
    text = format_summary(summary)
    (out / "summary.txt").write_text(text + "\n", encoding="utf-8")
    (out / "campaign.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    summary["files"] |= {"summary": str(out / "summary.txt"), "json": str(out / "campaign.json")}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(text)
        print(f"output folder: {out}")
    return 0 if not summary["failed"] else EXIT_FAILED


def cmd_replay(args) -> int:
    from gcs.flight.fly import write_flight_outputs
    from gcs.logs.replay import replay_log, stream_log
    from gcs.logs.report import format_report

    cfg = signing_config(args)
    r = replay_log(args.log, args.scenario, None if cfg is None else cfg.key)
    out = make_out_dir(Path(args.out) if args.out else Path(args.log).parent / "replay")
    paths = write_flight_outputs(out, r.report, r.mission, r.scenario, r.recorder)
    if not r.log.complete or r.log.unverified:
        _info(args, r.log.summary())
    if r.readback is not None and not r.readback.ok:
        _info(args, "warning: the vehicle's read-back differs from the uploaded mission: "
              + "; ".join(r.readback.differences))
    if args.json:
        print(json.dumps(json.loads(r.report.to_json()) | {"files": {k: str(v) for k, v in paths.items()}},
                         indent=2))
    else:
        print(format_report(r.report))
        print(f"report and map: {out}")
    if args.stream:
        _info(args, f"streaming the vehicle's telemetry to {args.stream} at {args.rate:g}x")
        n = stream_log(r.log, args.stream, args.rate, vehicle_sysid=r.recorder.vehicle_sysid)
        _info(args, f"sent {n} packets")
    return 0 if r.report.success else EXIT_FAILED


# --------------------------------------------------------------------------


def _known_errors() -> tuple[tuple[type, int], ...]:
    """Exception types that are a person's input or the vehicle, with their exit codes."""
    from gcs.flight.fly import VehicleError
    from gcs.flight.sitl_launcher import SitlError
    from gcs.logs.replay import ReplayError
    from gcs.logs.tlog import TlogError
    from gcs.mission.builder import EnergyBudgetError, MissionBuildError
    from gcs.mission.sorties import SortieError
    from gcs.planning.funnel_rrt_star import PlanningError
    from protocol.scenario import ScenarioError
    from protocol.wpl import MissionFileError

    return (
        (EnergyBudgetError, EXIT_FAILED), (SortieError, EXIT_FAILED), (MissionBuildError, EXIT_INPUT),
        (ScenarioError, EXIT_INPUT),
        (ReplayError, EXIT_INPUT), (TlogError, EXIT_INPUT), (MissionFileError, EXIT_INPUT),
        (VehicleError, EXIT_VEHICLE), (SitlError, EXIT_FAILED), (PlanningError, EXIT_FAILED),
        (OSError, EXIT_INPUT),
    )


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except CliError as e:
        print(f"gcs {args.command}: error: {e}", file=sys.stderr)
        return e.code
    except KeyboardInterrupt:
        print(f"\ngcs {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:
        for typ, code in _known_errors():
            if isinstance(e, typ):
                print(f"gcs {args.command}: error: {e}", file=sys.stderr)
                return code
        raise


def entry() -> None:
    """The process entry point (console script and ``python -m``): main(), then a fast exit."""
    from protocol.process_exit import run_and_exit

    run_and_exit(main)


if __name__ == "__main__":
    entry()
