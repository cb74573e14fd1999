"""``gcs replay``: rebuild the report and map from a tlog (:func:`gcs.logs.replay.replay_log`)."""

from __future__ import annotations

import json
from pathlib import Path

from gcs.commands.args import positive_float, signing_config, udp_address
from gcs.commands.common import EXIT_FAILED, CliError, info, make_out_dir


def register(sub) -> None:
    from protocol.arg_types import SIGNING_KEY_SPEC

    sp = sub.add_parser("replay", help="rebuild the report and map from a tlog; optionally re-stream it")
    sp.add_argument("log", nargs="+", help=".tlog file(s) written by gcs fly/demo/upload (several: --web), "
                    "or a fleet flight's folder (its fleet.json: every vehicle's reports and the "
                    "separation again)")
    from gcs.commands.fly import web_address

    sp.add_argument("--web", nargs="?", const="", type=web_address, metavar="HOST:PORT",
                    help="serve the 3-D replay page of the log(s) (play/pause, speed, time slider) at "
                    "HOST:PORT (default 127.0.0.1 and a free port, printed) until Ctrl-C")
    sp.add_argument("--scenario", metavar="FILE", help="scenario file (default: the one named in the log)")
    sp.add_argument("--out", help="output folder (default: LOGDIR/replay)")
    sp.add_argument("--json", action="store_true", help="print the report as JSON")
    sp.add_argument("--stream", type=udp_address, metavar="ADDR",
                    help="re-send the vehicle's packets byte for byte (signed ones stay signed with "
                    "the vehicle's key) to udpout:HOST:PORT")
    sp.add_argument("--rate", type=positive_float, default=1.0, metavar="X",
                    help="stream X times faster than the flight (default 1)")
    sp.add_argument("--signing-key", metavar=SIGNING_KEY_SPEC,
                    help="the flight's MAVLink 2 signing key (as for gcs fly): every signed record's "
                    "signature is checked, and one that does not verify ends the log as damage")
    sp.set_defaults(func=run)


def run(args) -> int:
    from gcs.flight.fly import write_flight_outputs
    from gcs.logs.replay import replay_log, stream_log
    from gcs.logs.report import format_report

    cfg = signing_config(args)
    if args.web is not None:
        from gcs.web.launch import serve_replay
        from gcs.web.server import WebError

        try:
            return serve_replay(args.log, args.web, args.scenario, None if cfg is None else cfg.key)
        except (WebError, ValueError) as e:
            raise CliError(str(e)) from None
    if len(args.log) > 1:
        raise CliError(f"{len(args.log)} logs given: a report is made of one log; several are replayed "
                       "together with --web")
    args.log = args.log[0]
    if Path(args.log).is_dir():
        from gcs.logs.fleet_replay import replay_fleet

        fr = replay_fleet(args.log, args.scenario)
        print(json.dumps(fr.summary, indent=2) if args.json else fr.text)
        return 0 if all(r["success"] for r in fr.summary["rows"]) else EXIT_FAILED
    r = replay_log(args.log, args.scenario, None if cfg is None else cfg.key)
    out = make_out_dir(Path(args.out) if args.out else Path(args.log).parent / "replay")
    paths = write_flight_outputs(out, r.report, r.mission, r.scenario, r.recorder)
    if not r.log.complete or r.log.unverified:
        info(r.log.summary())
    if r.readback is not None and not r.readback.ok:
        info("warning: the vehicle's read-back differs from the uploaded mission: "
             + "; ".join(r.readback.differences))
    if args.json:
        print(json.dumps(json.loads(r.report.to_json()) | {"files": {k: str(v) for k, v in paths.items()}},
                         indent=2))
    else:
        print(format_report(r.report))
        print(f"report and map: {out}")
    if args.stream:
        info(f"streaming the vehicle's telemetry to {args.stream} at {args.rate:g}x")
        n = stream_log(r.log, args.stream, args.rate, vehicle_sysid=r.recorder.vehicle_sysid)
        info(f"sent {n} packets")
    return 0 if r.report.success else EXIT_FAILED
