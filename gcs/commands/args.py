"""The argparse types and flag groups every command shares (one of each).

Types raise ``argparse.ArgumentTypeError`` (argparse turns it into a usage error,
exit 2). Flag groups add the flags and turn the parsed namespace into the
library's typed options (:class:`~gcs.mission.delivery_plan.CityOptions`,
:class:`~gcs.mission.delivery_plan.WindOptions`, ``SigningConfig``, ``LinkFaults``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from gcs.commands.common import CliError
from protocol.arg_types import finite_float, nonneg_float, positive_float, positive_int, probability, seed_int

__all__ = ["finite_float", "nonneg_float", "positive_float", "positive_int", "probability", "seed_int"]

SIGNING_KEY_ENV = "GCS_SIGNING_KEY"
"""``--signing-key env`` reads the passphrase from this environment variable."""

CONNECT_HELP = ("vehicle address: udpout:HOST:PORT (the vehicle listens there, e.g. "
                "udpout:127.0.0.1:14550, the sitl default), udpin:HOST:PORT (wait for it; an "
                "ArduPilot SITL's --serial0 udpclient:HOST:PORT) or tcp:HOST:PORT (ArduPilot "
                "SITL's TCP port, 5760 + 10 x instance)")
TIMEOUT_HELP = "wait this many wall seconds for the vehicle's first HEARTBEAT (default 10)"


# --------------------------------------------------------------------------
# Types


# (the numeric types are protocol.arg_types, shared with the sitl)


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
    """``udpout:`` / ``udpin:`` only (the relay and replay's stream speak UDP)."""
    from protocol.link import parse_address

    try:
        return str(parse_address(text, kinds=("udpout", "udpin"), resolve=True))
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def split_address(address: str) -> tuple[str, int]:
    """(host, port) of a :func:`link_address` result."""
    from protocol.link import parse_address

    a = parse_address(address)
    return a.host, a.port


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
# Flag groups


def add_city_args(sp: argparse.ArgumentParser) -> None:
    """Seed, route candidates, a replacement city, the first N balconies, the planner's time limit."""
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


def city_options(args):
    from gcs.mission.delivery_plan import CityOptions

    return CityOptions(args.scenario, getattr(args, "city_csv", None), getattr(args, "city_mesh", None),
                       getattr(args, "scale", 1.0), getattr(args, "targets", None))


def plan_options(args):
    from gcs.mission.delivery_plan import PlanOptions

    return PlanOptions(args.seed, args.candidates, getattr(args, "time_limit", 30.0))


def add_signing_arg(sp: argparse.ArgumentParser, what: str = "", help_text: str | None = None) -> None:
    from protocol.arg_types import SIGNING_KEY_SPEC

    sp.add_argument("--signing-key", metavar=SIGNING_KEY_SPEC,
                    help=help_text or f"MAVLink 2 signing{what}: a passphrase file (hashed as MAVProxy's "
                    f"signing setup does), or a passphrase in ${SIGNING_KEY_ENV} (env) or $VAR "
                    "(env:VAR); the same key as the vehicle's (sitl --signing-key); default: no signing")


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


def sitl_signing_spec(spec: str) -> str:
    """The same key for a sitl subprocess: a file by absolute path, ``env`` by our variable's name."""
    if spec == "env":
        return f"env:{SIGNING_KEY_ENV}"
    if spec.startswith("env:"):
        return spec
    return str(Path(spec).resolve())


def add_wind_args(sp: argparse.ArgumentParser, what: str) -> None:
    """The wind flags (:mod:`protocol.wind_flags`, the same as the sitl's)."""
    from protocol.wind_flags import add_wind_args as add

    add(sp, what)


def wind_options(args):
    from gcs.mission.delivery_plan import WindOptions
    from protocol.wind_flags import wind_changes

    return WindOptions(**wind_changes(args))


def add_link_args(sp: argparse.ArgumentParser, timeout_default_s: float = 10.0) -> None:
    """--connect (required) and --timeout of a command that talks to a vehicle."""
    sp.add_argument("--connect", required=True, type=link_address, metavar="ADDR", help=CONNECT_HELP)
    sp.add_argument("--timeout", type=positive_float, default=timeout_default_s, metavar="S",
                    help=TIMEOUT_HELP)


def add_fault_args(p: argparse.ArgumentParser) -> None:
    """--drop/--dup/--reorder/--delay-ms/--jitter-ms: a lossy relay's faults (relay, bench link)."""
    p.add_argument("--drop", type=probability, default=0.0, metavar="P",
                   help="probability each datagram is lost, each direction (e.g. 0.3)")
    p.add_argument("--dup", type=probability, default=0.0, metavar="P",
                   help="probability a datagram arrives twice")
    p.add_argument("--reorder", type=probability, default=0.0, metavar="P",
                   help="probability a datagram is held back until the next one overtakes it")
    p.add_argument("--delay-ms", type=nonneg_float, default=0.0, metavar="MS", help="one-way latency")
    p.add_argument("--jitter-ms", type=nonneg_float, default=0.0, metavar="MS",
                   help="extra one-way latency, uniform 0..MS")


def link_faults(args):
    from protocol.relay import LinkFaults

    return LinkFaults(drop=args.drop, duplicate=args.dup, reorder=args.reorder,
                      delay_s=args.delay_ms / 1000.0, jitter_s=args.jitter_ms / 1000.0)


# --------------------------------------------------------------------------
# Dispatch (issue 22)


def add_dispatch_args(sp: argparse.ArgumentParser, dispatch: bool = True, truck_stop: bool = True) -> None:
    """``--dispatch``, ``--objective``, ``--solve-time``, ``--leg-candidates``, ``--leg-cache``."""
    if dispatch:
        sp.add_argument("--dispatch", choices=("optimised", "in-order"), default=None,
                        help="who carries which parcels in what order: optimised (OR-Tools routing over "
                             "the leg table, the in-order baseline printed beside it) or in-order (the "
                             "delivery order cut greedily); default: the single-route planner as before")
    if dispatch and truck_stop:
        sp.add_argument("--drones", type=int, default=None, metavar="N",
                        help="drones the dispatch shares the sorties among (default 1)")
    if dispatch and truck_stop:
        sp.add_argument("--truck-stop", choices=("scenario", "best"), default="scenario",
                        help="with --dispatch: the scenario's stop, or the best of its [[truck.candidates]] "
                             "(or stops proposed on the street grid); default scenario")
    sp.add_argument("--objective", choices=("makespan", "sum"), default="makespan",
                    help="what the optimised dispatch minimises: the makespan or the sum of delivery "
                         "times (default makespan)")
    sp.add_argument("--solve-time", type=positive_float, default=5.0, metavar="S",
                    help="wall seconds of the routing search per dispatch, at most (default 5)")
    sp.add_argument("--solve-stall", default=None, metavar="S",
                    help="stop the routing search once its best has not improved for S seconds of CPU time "
                         f"(default {_solver_default('stall_s')}; 'none': always search --solve-time)")
    sp.add_argument("--leg-candidates", type=int, default=3, metavar="N",
                    help="paths planned per leg of the leg table, least energy kept (default 3; one "
                         "once a path is within --leg-straight of the straight line)")
    sp.add_argument("--leg-straight", type=float, default=None, metavar="R",
                    help="no more candidates once a leg's path is at most R x its straight line "
                         f"(default {_leg_default('straight_ratio')}; 1: always --leg-candidates)")
    sp.add_argument("--leg-neighbours", default=None, metavar="K",
                    help="plan balcony pairs only between each balcony's K nearest (and delivery-order "
                         "neighbours); 'all': every pair that can share a sortie (default: "
                         f"{_leg_default('neighbours')} nearest above {_leg_default('neighbours_above')} "
                         "balconies, all below)")
    sp.add_argument("--leg-workers", type=int, default=None, metavar="N",
                    help="processes planning the leg table (default: one per core; 1: no pool)")
    sp.add_argument("--leg-cache", default=None, metavar="DIR",
                    help="disk cache of the leg table (default ~/.cache/gcs/legs; 'none': no disk cache)")


def _solver_default(name: str):
    from gcs.dispatch.solver import SolverSettings

    return getattr(SolverSettings(), name)


def _leg_default(name: str):
    from gcs.dispatch.legs import LegSettings

    return getattr(LegSettings(), name)


def dispatch_settings(args):
    from gcs.dispatch.solver import SolverSettings

    stall = _solver_default("stall_s")
    if args.solve_stall is not None:
        if args.solve_stall.lower() == "none":
            stall = None
        else:
            try:
                stall = float(args.solve_stall)
            except ValueError:
                stall = -1.0
            if not stall > 0:
                raise CliError(f"--solve-stall {args.solve_stall}: expected a positive number of seconds "
                               "or 'none'")
    return SolverSettings(objective=args.objective, time_limit_s=args.solve_time, stall_s=stall)


def leg_settings(args):
    from gcs.dispatch.legs import LegSettings

    if args.leg_candidates < 1:
        raise CliError(f"--leg-candidates {args.leg_candidates}: need at least 1")
    kw: dict = {"candidates": args.leg_candidates}
    straight = getattr(args, "leg_straight", None)
    if straight is not None:
        if not straight >= 1.0:
            raise CliError(f"--leg-straight {straight}: must be at least 1")
        kw["straight_ratio"] = straight
    k = getattr(args, "leg_neighbours", None)
    if k is not None:
        if k.lower() == "all":
            kw["neighbours"] = None
        else:
            try:
                kw["neighbours"], kw["neighbours_above"] = int(k), 0
            except ValueError:
                kw["neighbours"] = 0
            if kw["neighbours"] < 1:
                raise CliError(f"--leg-neighbours {k}: expected a positive whole number or 'all'")
    return LegSettings(**kw)


def leg_workers(args) -> int | None:
    w = getattr(args, "leg_workers", None)
    if w is not None and w < 1:
        raise CliError(f"--leg-workers {w}: need at least 1")
    return w


def leg_cache_dir(args):
    from gcs.dispatch.legs import default_cache_dir

    if args.leg_cache is None:
        return default_cache_dir()
    if args.leg_cache.lower() == "none":
        return None
    return Path(args.leg_cache)
