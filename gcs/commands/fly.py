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
    sp.add_argument("--connect", required=True, type=link_address, metavar="ADDR", help=CONNECT_HELP)
    sp.add_argument("--out", default="out/fly", help="output folder for tlog, report, map (default out/fly)")
    sp.add_argument("--json", action="store_true", help="print the report as JSON")
    sp.add_argument("--timeout", type=positive_float, default=10.0, metavar="S", help=TIMEOUT_HELP)
    sp.add_argument("--flight-timeout", type=positive_float, default=3600.0, metavar="S",
                    help="give up monitoring after this many wall seconds (default 3600)")
    add_signing_arg(sp)
    add_city_args(sp)
    add_wind_args(sp, "the forecast planned with")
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
    sp.add_argument("--telemetry-hz", type=positive_float, default=100.0,
                    help="most telemetry messages per stream per wall second from the sitl (default 100; "
                    "more gives a denser flown track when the simulation runs fast)")
    sp.add_argument("--ardupilot-fidelity", action="store_true",
                    help="start the sitl in its ArduPilot fidelity mode (sitl --ardupilot-fidelity: no "
                    "telemetry until asked, missions read back as ArduCopter stores them)")
    sp.add_argument("--json", action="store_true", help="print the report as JSON")
    sp.add_argument("--flight-timeout", type=positive_float, default=1800.0, metavar="S",
                    help="give up after this many wall seconds (default 1800)")
    add_signing_arg(sp, " between this ground station and the sitl it starts (both get the key)")
    add_wind_args(sp, "the forecast planned with and the air the sitl flies in")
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


def plan_for_flight(args, scenario, out: Path, bus=None):
    """Plan the sorties, print their table, write their mission files; the sorties (PlanReady on ``bus``)."""
    from gcs.mission.delivery_plan import plan_delivery, sorties_table, write_sortie_missions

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
        sorties = plan_for_flight(args, scenario, Path(args.out), bus)
        return fly_and_print(args, scenario, sorties, args.scenario, args.connect, Path(args.out),
                             args.flight_timeout, ctrl_c, bus)
    finally:
        if web is not None:
            web.stop()


def _demo(args, ctrl_c: CtrlC) -> int:
    from gcs.flight.sitl_launcher import SitlLauncher, detach_from_ctrl_c

    signing_config(args)  # a bad key fails before anything starts
    scenario = load_scenario_of(args)
    out = make_out_dir(Path(args.out))
    args.timeout = 30.0
    t0 = time.monotonic()
    # The vehicle starts (imports, loads its compiled loop) while the route is planned; it waits
    # for the ground station's first packet, so no simulated time passes on the pad meanwhile.
    extra = ["--telemetry-wall-hz", f"{args.telemetry_hz:g}", "--wait-gcs"]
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
