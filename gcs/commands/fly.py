"""``gcs fly`` and ``gcs demo``: plan, then fly the delivery through :mod:`gcs.flight.delivery`.

The commands are callers of the library: they build the typed options from their
flags, subscribe the terminal (status line and progress lines) to the event bus,
and print the result the use case returns.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from gcs.commands.args import (
    CONNECT_HELP,
    TIMEOUT_HELP,
    add_city_args,
    add_dispatch_args,
    add_signing_arg,
    add_wind_args,
    link_address,
    plan_options,
    positive_float,
    positive_int,
    seed_int,
    signing_config,
    sitl_signing_spec,
    speedup_arg,
)
from gcs.commands.common import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_VEHICLE, CliError, info, make_out_dir
from gcs.commands.ctrl_c import CtrlC
from gcs.commands.plan import load_scenario_of
from missions import MANHATTAN
from protocol.wind_flags import wind_flags


def register(sub) -> None:
    sp = sub.add_parser("fly", help="plan, upload, arm, start and monitor a delivery flight")
    sp.add_argument("scenario", help="scenario TOML file (the one the vehicle flies in)")
    sp.add_argument("--connect", required=True, type=link_address, metavar="ADDR", action="append",
                    help=CONNECT_HELP + "; repeat it for a fleet (one vehicle each, its own system id, "
                    "vehicle N on the truck's pad N-1)")
    sp.add_argument("--speedup", type=positive_float, default=1.0, metavar="X",
                    help="a fleet's clock: simulated seconds per wall second the vehicles run at (sitl "
                    "--speedup X; real vehicles 1, the default)")
    sp.add_argument("--out", default="out/fly", help="output folder for tlog, report, map (default out/fly)")
    sp.add_argument("--json", action="store_true", help="print the report as JSON")
    sp.add_argument("--timeout", type=positive_float, default=10.0, metavar="S", help=TIMEOUT_HELP)
    sp.add_argument("--flight-timeout", type=positive_float, default=3600.0, metavar="S",
                    help="give up monitoring after this many wall seconds (default 3600)")
    add_signing_arg(sp)
    add_city_args(sp)
    add_wind_args(sp, "the forecast planned with")
    add_dispatch_args(sp, truck_stop=False)
    add_web_arg(sp)
    sp.set_defaults(func=run)

    sp = sub.add_parser("demo", help="start a sitl vehicle and fly the reference route on it")
    sp.add_argument("--scenario", default=str(MANHATTAN), metavar="FILE",
                    help="scenario TOML file the vehicle flies in and the route is planned for "
                    "(default the reference city, missions/manhattan.toml)")
    sp.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    sp.add_argument("--targets", type=positive_int, metavar="N", help="deliver to the first N balconies only")
    sp.add_argument("--speedup", type=speedup_arg, default="max", metavar="N|max",
                    help="simulated seconds per wall second, or 'max' as fast as possible (default max)")
    sp.add_argument("--seed", type=seed_int, default=1, help="planner and simulator seed")
    sp.add_argument("--candidates", type=positive_int, default=4, metavar="N",
                    help="plan N routes and fly the one with the least predicted energy (default 4)")
    sp.add_argument("--telemetry-hz", type=positive_float, default=None,
                    help="most telemetry messages per stream per wall second from the sitl (default 100, "
                    "with --fleet 25 per vehicle: one ground station reads them all; more gives a denser "
                    "flown track when the simulation runs fast)")
    sp.add_argument("--ardupilot-fidelity", action="store_true",
                    help="start the sitl in its ArduPilot fidelity mode (sitl --ardupilot-fidelity: no "
                    "telemetry until asked, missions read back as ArduCopter stores them)")
    sp.add_argument("--json", action="store_true", help="print the report as JSON")
    sp.add_argument("--fleet", type=positive_int, metavar="N",
                    help="start N sitl vehicles (system ids 1..N, each its own port, on the truck's pads "
                    "0..N-1) and fly the delivery with all of them (docs/FLEET.md); the fleet needs one "
                    "rate: --speedup max means 10 here")
    sp.add_argument("--flight-timeout", type=positive_float, default=1800.0, metavar="S",
                    help="give up after this many wall seconds (default 1800)")
    add_signing_arg(sp, " between this ground station and the sitl it starts (both get the key)")
    add_wind_args(sp, "the forecast planned with and the air the sitl flies in")
    add_dispatch_args(sp, truck_stop=False)
    add_web_arg(sp)
    sp.set_defaults(func=run_demo)


def web_address(text: str) -> str:
    """An argparse type: ``HOST:PORT``, ``:PORT``, ``PORT`` or ``HOST`` (checked, kept as text)."""
    import argparse

    from gcs.web.server import parse_web_address

    try:
        parse_web_address(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e).removeprefix("--web ")) from None
    return text


def add_web_arg(sp) -> None:
    sp.add_argument("--web", nargs="?", const="", type=web_address, metavar="HOST:PORT",
                    help="serve the live 3-D map of the flight at HOST:PORT (default 127.0.0.1 and a free "
                    "port; the URL is printed on start); the terminal status line stays")


def start_web(args, scenario, bus):
    """The live map's server following ``bus`` (None without --web); the city is shown while planning."""
    if getattr(args, "web", None) is None:
        return None
    from gcs.web.launch import start_live
    from gcs.web.scene import scene_dict
    from gcs.web.server import WebError

    try:
        return start_live(args.web, bus, scene=scene_dict(scenario))
    except (WebError, ValueError) as e:
        raise CliError(str(e)) from None


class TerminalView:
    """The terminal as a bus subscriber: progress lines on stderr and the live status line."""

    def __init__(self) -> None:
        from gcs.flight.fly import StatusPrinter

        self.status = StatusPrinter()

    def __call__(self, event) -> None:
        from gcs.events import Notice, SortieDone

        if isinstance(event, Notice):
            self.status.done()  # a progress line on a line of its own, not over the status line
            info(event.text)
        elif isinstance(event, SortieDone):
            self.status.done()
        else:
            self.status.on_event(event)


def plan_for_flight(args, scenario, out: Path, bus=None, n_drones: int = 1):
    """Plan the sorties, print their table, write their mission files; the sorties (PlanReady on ``bus``).

    With ``--dispatch``: the dispatch's sorties at the scenario's truck stop (the vehicles stand
    there), its table and the other dispatch's printed; ``args.dispatch_queues`` its per-drone queues."""
    from gcs.mission.delivery_plan import plan_delivery, sorties_table, write_sortie_missions

    args.dispatch_queues = None
    if getattr(args, "dispatch", None) is not None:
        from gcs.commands.plan import plan_dispatch
        from gcs.dispatch.plan import dispatch_table
        from gcs.events import PlanReady

        d, other, _ = plan_dispatch(args, scenario, n_drones)
        info(dispatch_table(scenario, d)[0])
        info(dispatch_table(scenario, other)[0])
        args.dispatch_queues = d.queues()
        sorties = d.sorties if n_drones > 1 else d.queues()[0]
        if bus is not None:
            bus.publish(PlanReady(0, scenario=scenario, sorties=tuple(sorties)))
        make_out_dir(out)
        write_sortie_missions(out, sorties)
        return sorties

    info(f"planning the delivery to {len(scenario.targets)} balconies")
    sorties = plan_delivery(scenario, plan_options(args), log=info, bus=bus)
    table, _ = sorties_table(sorties, scenario)
    info(table)
    make_out_dir(out)
    write_sortie_missions(out, sorties)
    return sorties


def fly_and_print(args, scenario, sorties, scenario_path: str, connect: str, out: Path,
                  timeout_s: float, ctrl_c: CtrlC, bus=None) -> int:
    """Fly the delivery (:func:`gcs.flight.delivery.fly_delivery`) with the terminal subscribed
    (on ``bus`` when given: the live map may follow it too).

    Exit code: 0 delivered; 1 failed, or brought home by Ctrl-C; 130 stopped by Ctrl-C where
    no vehicle flew (before a take-off, between sorties, while the maps were drawn)."""
    from gcs.events import EventBus
    from gcs.flight.delivery import FlyOptions, fly_delivery, scenario_ref
    from gcs.flight.fly import LinkConfig

    make_out_dir(out)
    config = LinkConfig(connect, heartbeat_timeout_s=args.timeout, signing=signing_config(args))
    if bus is None:
        bus = EventBus()
    view = TerminalView()
    bus.subscribe(view)
    if ctrl_c.stop.is_set():  # a Ctrl-C during planning that Python dropped (see gcs.commands.ctrl_c)
        raise KeyboardInterrupt
    ctrl_c.flying = True
    try:
        result = fly_delivery(scenario, sorties, config, bus,
                              FlyOptions(out, scenario_ref(scenario_path), timeout_s), stop=ctrl_c.stop)
    finally:
        view.status.done()  # an error line starts on a line of its own
    if args.json:
        files = [{k: str(v) for k, v in s.files.items()} for s in result.sorties]
        extra = {"files": files[0] if len(files) == 1 and len(sorties) == 1 else files,
                 "wall_time_s": round(result.wall_s, 2)}
        if result.stopped:
            extra["stopped"] = result.stopped
        print(json.dumps(result.summary | extra, indent=2))
    else:
        print(result.text)
        print(f"wall time {result.wall_s:.1f} s")
    if result.error is not None:
        raise CliError(f"{result.error} (report of the flight so far: "
                       f"{result.sorties[-1].files['report_txt']})", EXIT_VEHICLE)
    if result.message:
        info(f"flight ended early: {result.message}")
    if result.brought_home:
        info("flight interrupted by Ctrl-C; the vehicle was sent home (RTL)")
        return EXIT_FAILED
    if result.stopped:
        info(f"interrupted by Ctrl-C: {result.stopped}")
        return EXIT_INTERRUPTED
    return 0 if result.success else EXIT_FAILED


def run(args) -> int:
    return _with_ctrl_c(_fly, args)


def run_demo(args) -> int:
    return _with_ctrl_c(_demo, args)


def _with_ctrl_c(command, args) -> int:
    """Run ``command(args, ctrl_c)`` under the flying commands' Ctrl-C (gcs.commands.ctrl_c)."""
    with CtrlC() as ctrl_c:
        code = command(args, ctrl_c)
        if ctrl_c.stop.is_set() and code == 0:  # after the delivery: output printed, the sitl stopping
            info("interrupted by Ctrl-C after the delivery")
            return EXIT_INTERRUPTED
        return code


def _fly(args, ctrl_c: CtrlC) -> int:
    signing_config(args)  # a bad key fails before planning
    make_out_dir(Path(args.out))
    scenario = load_scenario_of(args)
    from gcs.events import EventBus

    bus = EventBus()
    web = start_web(args, scenario, bus)
    try:
        if len(args.connect) > 1:
            _check_fleet(scenario, len(args.connect), args.scenario)
        sorties = plan_for_flight(args, scenario, Path(args.out), bus, n_drones=len(args.connect))
        if len(args.connect) > 1:
            return fly_fleet_and_print(args, scenario, sorties, args.scenario, args.connect, Path(args.out),
                                       args.flight_timeout, args.speedup, bus, ctrl_c=ctrl_c)
        return fly_and_print(args, scenario, sorties, args.scenario, args.connect[0], Path(args.out),
                             args.flight_timeout, ctrl_c, bus)
    finally:
        if web is not None:
            web.stop()


def _check_fleet(scenario, n: int, path: str) -> None:
    pads = len(scenario.truck.pads_m)
    if n > pads:
        raise CliError(f"{n} vehicles but the truck of {path} has {pads} pad(s) ([truck] pads_m, "
                       "missions/README.md): one vehicle per pad")


class FleetView:
    """The terminal for a fleet: every vehicle's progress lines, prefixed with its id; no status line."""

    def __call__(self, event) -> None:
        from gcs.events import Failsafe, Hold, Notice, ParcelReleased, Resume, SortieDone

        v = f"[vehicle {event.vehicle_id}] " if event.vehicle_id else ""
        if isinstance(event, Notice):
            info(v + event.text)
        elif isinstance(event, Hold):
            other = f" for vehicle {event.other_vehicle_id}" if event.other_vehicle_id else ""
            dist = f", {event.distance_m:.1f} m apart" if event.distance_m is not None else ""
            info(f"{v}HOLD ({event.reason}{other}{dist})")
        elif isinstance(event, Resume):
            info(f"{v}resume ({event.reason})")
        elif isinstance(event, ParcelReleased):
            info(f"{v}parcel {event.target} released" + ("" if event.delivered else " (off target)"))
        elif isinstance(event, Failsafe):
            info(f"{v}FAILSAFE: {event.reason}")
        elif isinstance(event, SortieDone):
            info(f"{v}sortie {event.sortie} {'done' if event.success else 'FAILED'}: "
                 f"{event.parcels_delivered} parcel(s)" + (f" ({event.message})" if event.message else ""))


def fly_fleet_and_print(args, scenario, sorties, scenario_path: str, connects, out: Path, timeout_s: float,
                        speedup: float, bus=None, ctrl_c: CtrlC | None = None) -> int:
    """Fly the delivery with a fleet (:func:`gcs.flight.fleet.fly_fleet`), the terminal subscribed."""
    from gcs.events import EventBus
    from gcs.flight.delivery import scenario_ref
    from gcs.flight.fleet import FleetOptions, fly_fleet
    from gcs.flight.fly import LinkConfig

    make_out_dir(out)
    links = [LinkConfig(c, heartbeat_timeout_s=args.timeout, signing=signing_config(args)) for c in connects]
    if bus is None:
        bus = EventBus()
    bus.subscribe(FleetView())
    options = FleetOptions(out, scenario_ref(scenario_path), speedup=speedup, flight_timeout_s=timeout_s)
    plan = None
    queues = getattr(args, "dispatch_queues", None)
    if queues is not None:  # the dispatch decided who flies what: the fleet plan keeps it
        from gcs.fleet.planner import FleetPlanner
        from gcs.fleet.routes import replanner

        planner = FleetPlanner(scenario, replan=replanner(scenario), replans=options.replans,
                               assign=lambda s, n, pads, swap: queues)
        plan = planner.plan(sorties, len(links), log=info)
    if ctrl_c is not None:
        if ctrl_c.stop.is_set():  # a Ctrl-C during planning that Python dropped (see gcs.commands.ctrl_c)
            raise KeyboardInterrupt
        ctrl_c.flying = True
    result = fly_fleet(scenario, sorties, links, bus, options, plan=plan,
                       stop=ctrl_c.stop if ctrl_c is not None else None)
    if ctrl_c is not None and ctrl_c.stop.is_set():
        info("fleet flight stopped by Ctrl-C: every vehicle in the air was sent home (RTL)")
        return EXIT_INTERRUPTED if not any(r.interrupted for rs in result.sorties.values() for r in rs) \
            else EXIT_FAILED
    if args.json:
        print(json.dumps(result.summary | {"files": {"fleet_json": str(out / "fleet.json"),
                                                     "fleet_txt": str(out / "fleet.txt")}}, indent=2))
    else:
        print(result.text)
        print(f"wall time {result.wall_s:.1f} s; fleet summary {out / 'fleet.txt'}")
    return 0 if result.success else EXIT_FAILED


def _demo(args, ctrl_c: CtrlC) -> int:
    from gcs.flight.sitl_launcher import SitlLauncher, detach_from_ctrl_c

    signing_config(args)  # a bad key fails before anything starts
    scenario = load_scenario_of(args)
    if args.fleet:
        return _run_fleet_demo(args, scenario, ctrl_c)
    out = make_out_dir(Path(args.out))
    args.timeout = 30.0
    t0 = time.monotonic()
    # The vehicle starts (imports, loads its compiled loop) while the route is planned; it waits
    # for the ground station's first packet, so no simulated time passes on the pad meanwhile.
    extra = ["--telemetry-wall-hz", f"{args.telemetry_hz or 100.0:g}", "--wait-gcs"]
    if args.ardupilot_fidelity:
        extra.append("--ardupilot-fidelity")
    if args.signing_key is not None:
        extra += ["--signing-key", sitl_signing_spec(args.signing_key)]
    w = scenario.wind  # the sitl flies in the air the demo forecasts
    extra += wind_flags(w.speed_mps, w.from_deg, w.turbulence_mps)
    # its own process group: a terminal's Ctrl-C reaches this ground station only, which brings
    # the vehicle home before it stops the vehicle (gcs.commands.ctrl_c)
    sitl = SitlLauncher(args.scenario, out / "sitl.log", speedup=args.speedup, seed=args.seed,
                        extra_args=tuple(extra), preexec_fn=detach_from_ctrl_c)
    from gcs.events import EventBus

    bus = EventBus()
    web = None
    sitl.launch()
    try:
        web = start_web(args, scenario, bus)
        sorties = plan_for_flight(args, scenario, out, bus)
        port = sitl.wait_port()
        info(f"sitl vehicle listening on udpin:127.0.0.1:{port} (pid {sitl.proc.pid})")
        code = fly_and_print(args, scenario, sorties, args.scenario, f"udpout:127.0.0.1:{port}", out,
                             args.flight_timeout, ctrl_c, bus)
    finally:
        if web is not None:
            web.stop()
        rc = sitl.stop()
        info(f"sitl stopped (exit code {rc})")
    info(f"demo finished in {time.monotonic() - t0:.1f} s wall")
    print(f"output folder: {out.resolve()}")
    return code


def _run_fleet_demo(args, scenario, ctrl_c: CtrlC) -> int:
    """``gcs demo --fleet N``: N sitl processes (sysid i+1, pad i, own port), one fleet flight."""
    from gcs.flight.sitl_launcher import SitlLauncher, detach_from_ctrl_c

    _check_fleet(scenario, args.fleet, args.scenario)
    out = make_out_dir(Path(args.out))
    args.timeout = 30.0
    speedup = 10.0 if args.speedup == "max" else float(args.speedup)
    t0 = time.monotonic()
    w = scenario.wind
    common = ["--telemetry-wall-hz", f"{args.telemetry_hz or 25.0:g}", "--wait-gcs",
              *wind_flags(w.speed_mps, w.from_deg, w.turbulence_mps)]
    if args.ardupilot_fidelity:
        common.append("--ardupilot-fidelity")
    if args.signing_key is not None:
        common += ["--signing-key", sitl_signing_spec(args.signing_key)]
    sitls = [SitlLauncher(args.scenario, out / f"sitl{i + 1}.log", speedup=f"{speedup:g}", seed=args.seed + i,
                         start_timeout_s=180.0, preexec_fn=detach_from_ctrl_c,
                         extra_args=tuple(common + ["--sysid", str(i + 1), "--pad", str(i)]))
             for i in range(args.fleet)]
    for p in sitls:
        p.launch()
    try:
        sorties = plan_for_flight(args, scenario, out, n_drones=args.fleet)
        ports = [p.wait_port() for p in sitls]
        for i, (p, port) in enumerate(zip(sitls, ports, strict=True)):
            info(f"sitl vehicle {i + 1} (system id {i + 1}, pad {i}) listening on udpin:127.0.0.1:{port} "
                 f"(pid {p.proc.pid}); MAVProxy: mavproxy.py --master udpout:127.0.0.1:{port}")
        code = fly_fleet_and_print(args, scenario, sorties, args.scenario,
                                   [f"udpout:127.0.0.1:{port}" for port in ports], out, args.flight_timeout,
                                   speedup, ctrl_c=ctrl_c)
    finally:
        for i, p in enumerate(sitls):
            info(f"sitl {i + 1} stopped (exit code {p.stop()})")
    info(f"fleet demo finished in {time.monotonic() - t0:.1f} s wall")
    print(f"output folder: {out.resolve()}")
    return code
