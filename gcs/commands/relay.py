"""``gcs relay``: a lossy UDP relay between ground stations and a vehicle (:mod:`protocol.relay`)."""

from __future__ import annotations

from gcs.commands.args import (
    add_fault_args,
    link_faults,
    positive_float,
    seed_int,
    split_address,
    udp_address,
)
from gcs.commands.common import CliError


def register(sub) -> None:
    sp = sub.add_parser("relay", help="a lossy UDP relay between ground stations and a vehicle "
                        "(drop, duplicate, reorder, delay; seeded)")
    sp.add_argument("--to", required=True, type=udp_address, metavar="ADDR",
                    help="the vehicle: udpout:HOST:PORT (where it listens, e.g. udpout:127.0.0.1:14550)")
    sp.add_argument("--listen", default="udpin:127.0.0.1:14560", type=udp_address, metavar="ADDR",
                    help="where ground stations connect: udpin:HOST:PORT (port 0: any free port, printed; "
                    "default udpin:127.0.0.1:14560)")
    add_fault_args(sp)
    sp.add_argument("--seed", type=seed_int, default=1, help="seed of the faults (default 1)")
    sp.add_argument("--duration", type=positive_float, metavar="S", help="stop after S seconds")
    sp.set_defaults(func=run)


def run(args) -> int:
    """Relay until Ctrl-C/SIGTERM (or --duration); one ``relaying`` line first, counters at the end."""
    import signal
    import threading

    from protocol.relay import UdpRelay

    if not args.listen.startswith("udpin:"):
        raise CliError(f"--listen {args.listen}: the relay listens: give udpin:HOST:PORT")
    if not args.to.startswith("udpout:"):
        raise CliError(f"--to {args.to}: the vehicle's address: give udpout:HOST:PORT")
    lhost, lport = split_address(args.listen)
    thost, tport = split_address(args.to)
    faults = link_faults(args)
    relay = UdpRelay((thost, tport), faults, seed=args.seed, listen=(lhost, lport))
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
