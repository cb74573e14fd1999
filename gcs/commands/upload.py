"""``gcs upload``: upload a QGC WPL mission, read it back and verify."""

from __future__ import annotations

from pathlib import Path

from gcs.commands.args import add_link_args, add_signing_arg, signing_config
from gcs.commands.common import CliError, info


def register(sub) -> None:
    sp = sub.add_parser("upload", help="upload a QGC WPL mission, read it back and verify")
    sp.add_argument("mission", help="QGC WPL 110 file (.waypoints)")
    add_link_args(sp)
    sp.add_argument("--tlog", metavar="FILE", help="log every packet sent and received to this .tlog")
    add_signing_arg(sp)
    sp.set_defaults(func=run)


def run(args) -> int:
    from gcs.flight.fly import GroundStation, LinkConfig, StatusPrinter, vehicle_lines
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
        for line in vehicle_lines(v, args.connect, config.signing is not None):
            info(line)
        status = StatusPrinter(every_s=1.0)  # one rewritten line on a terminal, plain lines otherwise

        def notify(text: str) -> None:
            status.done()
            info(text)

        try:
            check = gs.upload_and_verify(
                items, progress=lambda i, n: status(f"uploading {i}/{n}", i in (1, n)), notify=notify)
        finally:
            status.done()
    for note in check.notes:
        info(f"read-back: {note}")
    print(f"uploaded {len(items)} items to {args.connect} and verified them by download")
    return 0
