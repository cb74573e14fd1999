"""The ``sitl`` command: the simulated Hummingbird and its autopilot, reachable over MAVLink 2 UDP.

    sitl SCENARIO.toml [--listen udpin:127.0.0.1:14550] [--speedup N|max] [--seed S]
                       [--signing-key FILE|env|env:VAR] [--sysid 1] [--duration S]
                       [--telemetry-wall-hz 25] [--ardupilot-fidelity] [--quiet] [--wait-gcs]
                       [--gps-outage START_S:DURATION_S] [--battery-pct P]
                       [--wind-speed MPS] [--wind-from DEG] [--turbulence MPS]
                       [--turbulence-length M] [--wind-seed N]
    sitl bench [--json] ...                     (see sitl/bench.py)
    sitl gps-sky SCENARIO [--duration S]        (see sitl/gps_sky.py)
    sitl --list-faults                          (the fault flags, JSON: protocol/sitl_faults.py)

The air is the scenario's ``[wind]``; each wind flag replaces one of its
fields (steady speed, the direction it blows from, rms gust per horizontal
axis, gust correlation length, the turbulence's own seed, independent of the
sensor ``--seed``), so a campaign can fly one scenario in many winds.

Stdout contract (parsed by ``gcs demo`` and the tests): once the socket is
bound, exactly one line ``listening on udpin:HOST:PORT`` (PORT is the real
port, also with ``:0``), flushed; then, unless ``--quiet``, one line per
STATUSTEXT the vehicle sends, ``[t=   12.34s] INFO: Reached command #1``, and
simulation-side lines ``[t=...s] SIM: ...`` (crash details; the estimator's
error against truth at exit). A passphrase is hashed with sha256 as MAVProxy's
``signing setup`` / ``signing key`` do; signing is off by default (MAVSDK cannot
sign), and a ground station may install a key with SETUP_SIGNING while disarmed.
Fault injection (``gcs campaign`` uses it; each flag is deterministic, the
campaign draws the values from its seeds): ``--gps-outage START:DURATION``
makes the receiver report no fix for DURATION simulated seconds, START
simulated seconds after the vehicle first arms; ``--battery-pct P`` boots
with the pack at P % state of charge (a pack not fully charged: the battery
failsafe triggers after less flight). ``--wait-gcs`` holds the simulation
until the first packet from a ground station arrives (ArduPilot's SITL waits
for a connection the same way), so at ``--speedup max`` a flight starts at
the same simulated time however long the ground station takes to start.
Exit status: 0 after SIGINT/SIGTERM or ``--duration``, 2 for bad arguments or
a bad scenario (the message on stderr names what is wrong), 1 on a failure
while running.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys

from protocol.arg_types import seed_int
from protocol.scenario import ScenarioError, load_scenario
from protocol.sitl_faults import LIST_FAULTS_FLAG, fault_list_json
from protocol.wind_flags import add_wind_args, apply_wind_changes, wind_changes

SIGNING_KEY_ENV = "SITL_SIGNING_KEY"
"""``--signing-key env`` reads the passphrase from this environment variable."""


def _listen(text: str) -> tuple[str, int]:
    from protocol.link import parse_address

    try:
        a = parse_address(text, kinds=("udpin",))
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"{e} (the vehicle listens; port 0 = any free port)") from None
    return a.host, a.port


def _speedup(text: str) -> float:
    from sitl.clock import parse_speedup

    try:
        return parse_speedup(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _sysid(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        v = 0
    if not 1 <= v <= 254:
        raise argparse.ArgumentTypeError(f"{text!r}: system id must be 1..254")
    return v


def _outage(text: str) -> tuple[float, float]:
    start, sep, dur = text.partition(":")
    try:
        v = (float(start), float(dur)) if sep else (-1.0, -1.0)
    except ValueError:
        v = (-1.0, -1.0)
    if not (math.isfinite(v[0]) and math.isfinite(v[1]) and v[0] >= 0 and v[1] > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: expected START_S:DURATION_S (simulated seconds after "
                                         "arming, START >= 0, DURATION > 0)")
    return v


def _battery_pct(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = -1.0
    if not 0 < v <= 100:
        raise argparse.ArgumentTypeError(f"{text!r}: the state of charge is a percentage in (0, 100]")
    return v


class GpsOutageAtArming:
    """Schedules a GPS outage ``start_s`` simulated seconds after the vehicle first arms.

    An outage in boot time would fall at a different point of each flight
    (the ground station arms when it is ready); counted from arming it is the
    same point of the flight every time.
    """

    def __init__(self, start_s: float, duration_s: float, log=None):
        self.start_s, self.duration_s, self.log = start_s, duration_s, log
        self.scheduled = False

    def __call__(self, vehicle) -> None:
        if self.scheduled or not vehicle.autopilot.armed:
            return
        self.scheduled = True
        t0 = vehicle.sim.t_s + self.start_s
        vehicle.sim.sensors.gps_outage(t0, t0 + self.duration_s)
        if self.log is not None:
            self.log(f"[t={vehicle.sim.t_s:9.2f}s] SIM: GPS outage (fault injection) from t={t0:.2f} s "
                     f"for {self.duration_s:g} s")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sitl", description="Simulated Hummingbird autopilot over MAVLink 2.")
    p.add_argument("scenario", help="scenario TOML file (e.g. missions/manhattan.toml), or 'bench'")
    p.add_argument("--listen", type=_listen, default=("127.0.0.1", 14550), metavar="udpin:HOST:PORT",
                   help="UDP address to listen on (port 0: any free port, printed on stdout)")
    p.add_argument("--speedup", type=_speedup, default=1.0, metavar="N|max",
                   help="simulated seconds per wall second (1 = real time, max = as fast as possible)")
    p.add_argument("--seed", type=seed_int, default=0, help="sensor noise seed (integer >= 0)")
    p.add_argument("--signing-key", metavar="FILE|env|env:VAR",
                   help="MAVLink 2 signing: a passphrase file (hashed as MAVProxy's signing setup does), "
                   "or a passphrase in "
                   f"${SIGNING_KEY_ENV} (env) or $VAR (env:VAR); default: no signing")
    p.add_argument("--sysid", type=_sysid, default=1, help="MAVLink system id (1..254)")
    p.add_argument("--pad", type=seed_int, default=0, metavar="I",
                   help="start on (and take as home and RTL point) pad I of the scenario's truck "
                   "(0-based, [truck] pads_m; default 0): a fleet's vehicles each on their own pad")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="stop after S simulated seconds")
    p.add_argument("--telemetry-wall-hz", type=float, default=25.0,
                   help="most messages per stream per wall second; faster than real time the "
                   "streams are thinned keeping their ratios (docs/MAVLINK.md)")
    p.add_argument("--position-floor-hz", type=float, default=5.0, metavar="HZ",
                   help="GLOBAL_POSITION_INT at least HZ per simulated second whatever the wall cap, so the "
                   "ground station's log holds the track densely at any speed-up (0: off; default 5)")
    p.add_argument("--ardupilot-fidelity", action="store_true",
                   help="behave as an ArduCopter where a ground station can tell: no telemetry until asked "
                   "(REQUEST_DATA_STREAM / SET_MESSAGE_INTERVAL), missions read back as ArduPilot stores "
                   "them (item 0 = home, cm altitudes, Copter's params), float MISSION_ITEM for a legacy "
                   "MISSION_REQUEST, 1 s re-requests")
    p.add_argument("--quiet", action="store_true", help="print only the listening line")
    p.add_argument("--no-warm-up", action="store_true",
                   help="skip the warm-up hop that compiles the vehicle's numba kernels before listening "
                        "(then a cold cache compiles them in flight, stalling the vehicle for seconds)")
    p.add_argument("--wait-gcs", action="store_true",
                   help="hold the simulation (time 0) until a ground station's first packet arrives")
    p.add_argument("--gps-outage", type=_outage, metavar="START_S:DURATION_S",
                   help="fault: no GPS fix for DURATION_S simulated seconds, from START_S after first arming")
    p.add_argument("--battery-pct", type=_battery_pct, default=100.0, metavar="P",
                   help="fault: boot with the pack at P %% state of charge (default 100)")
    add_wind_args(p.add_argument_group("wind (default: the scenario's [wind])"), "the air it flies in",
                  gust_field=True)
    return p


def wind_from_args(args, scenario):
    """The scenario's wind with the command line's overrides (ValueError names the bad flag)."""
    return apply_wind_changes(scenario.wind, wind_changes(args))


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "bench":
        from sitl.bench import main as bench_main

        return bench_main(argv[1:])
    if argv and argv[0] == "gps-sky":
        from sitl.gps_sky import main as gps_sky_main

        return gps_sky_main(argv[1:])
    parser = build_parser()
    if argv == [LIST_FAULTS_FLAG]:  # what a campaign asks (protocol.sitl_faults): no scenario needed
        print(fault_list_json(parser._option_string_actions))
        return 0
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as e:
        print(f"sitl: {e}", file=sys.stderr)
        return 2
    if args.pad >= len(scenario.truck.pads_m):
        print(f"sitl: --pad {args.pad}: the truck of {args.scenario} has {len(scenario.truck.pads_m)} "
              f"pad(s) (0..{len(scenario.truck.pads_m) - 1}, [truck] pads_m)", file=sys.stderr)
        return 2
    if scenario.truck.pads_m != ((0.0, 0.0),) or args.pad:
        import dataclasses

        # The vehicle's world is the scenario seen from its pad: home, start, landing, RTL (pad 0
        # too: its centre need not be the truck point).
        scenario = dataclasses.replace(scenario, truck=scenario.truck.for_pad(args.pad),
                                       home=dataclasses.replace(
                                           scenario.home,
                                           home_enu_m=scenario.truck.pad_position_m(args.pad)))
    if args.duration is not None and not args.duration > 0:
        parser.error(f"--duration {args.duration}: must be > 0")
    if not (args.position_floor_hz >= 0 and math.isfinite(args.position_floor_hz)):
        parser.error(f"--position-floor-hz {args.position_floor_hz}: must be a number >= 0")
    if not args.telemetry_wall_hz > 0:
        parser.error(f"--telemetry-wall-hz {args.telemetry_wall_hz}: must be > 0")
    signing = None
    if args.signing_key:
        from protocol.link import SigningConfig, signing_key_from_spec

        try:
            key = signing_key_from_spec(args.signing_key, SIGNING_KEY_ENV)
        except ValueError as e:
            print(f"sitl: --signing-key: {e}", file=sys.stderr)
            return 2
        signing = SigningConfig(key)

    try:
        wind = wind_from_args(args, scenario)
    except ValueError as e:
        print(f"sitl: {e}", file=sys.stderr)
        return 2

    from sitl.process import ProcessConfig, SitlProcess, Vehicle, VehicleConfig, print_log

    host, port = args.listen
    config = VehicleConfig(seed=args.seed, system_id=args.sysid, telemetry_wall_cap_hz=args.telemetry_wall_hz,
                           wind=wind, battery_start_pct=args.battery_pct,
                           ardupilot_fidelity=args.ardupilot_fidelity,
                           position_floor_sim_hz=args.position_floor_hz)
    if not args.no_warm_up:
        from sitl.warmup import warm_up

        warm_up(scenario, config)  # compile the kernels now, not in the air (sitl/warmup.py)
    vehicle = Vehicle(scenario, config)
    log = None if args.quiet else print_log
    try:
        proc = SitlProcess(vehicle, ProcessConfig(host=host, port=port, speedup=args.speedup, signing=signing,
                                                  duration_s=args.duration,
                                                  log=log))
    except OSError as e:
        print(f"sitl: cannot listen on udpin:{host}:{port}: {e}", file=sys.stderr)
        return 2

    def _stop(_signum, _frame):
        proc.stop()

    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    print(f"listening on udpin:{host}:{proc.port}", flush=True)
    if not args.quiet:
        print(f"[t=     0.00s] SIM: air: {wind.describe()}"
              + (f", gust length {wind.turbulence_length_m:g} m, seed {wind.seed}"
                 if wind.turbulence_mps > 0 else "")
              + f"; vehicle {vehicle.sim.mass_kg:.3f} kg with {scenario.battery.name}", flush=True)
    on_step = GpsOutageAtArming(*args.gps_outage, log=log) if args.gps_outage else None
    try:
        if args.wait_gcs and not _wait_for_gcs(proc):
            return 0  # stopped before anyone connected
        proc.run(on_step=on_step)
    except Exception as e:  # a bug: say so, non-zero exit
        print(f"sitl: stopped by an error: {type(e).__name__}: {e}", file=sys.stderr)
        raise SystemExit(1) from e
    return 0


def _wait_for_gcs(proc) -> bool:
    """Block until a first packet arrives (handed to the vehicle); False if stopped first."""
    import time

    while not proc.stop_event.is_set():
        msg = proc.link.recv(0.2)
        if msg is not None:
            proc.vehicle.handle(msg, time.monotonic())
            return True
    proc.link.close()
    return False


def entry() -> None:
    """The process entry point (console script and ``python -m``): main(), then a fast exit."""
    from protocol.process_exit import run_and_exit

    run_and_exit(main)


if __name__ == "__main__":
    entry()
