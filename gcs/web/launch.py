"""``--web [HOST:PORT]`` for the commands: start the page's server, say where it is, stop it."""

from __future__ import annotations

import sys
import threading
from collections.abc import Sequence

from gcs.events import EventBus
from gcs.web.server import WebServer, parse_web_address

WEB_HELP = ("serve the live 3-D map at HOST:PORT (default 127.0.0.1 and a free port; the URL is printed "
            "on start)")


def start_live(address: str, bus: EventBus, out=None, scene: dict | None = None) -> WebServer:
    """Serve the page following ``bus`` (``scene``: shown until a plan comes); prints its URL (stderr)
    and returns the running server."""
    host, port = parse_web_address(address)
    server = WebServer(host, port, scene=scene)
    url = server.start()
    server.attach(bus)
    print(f"web page: {url}", file=out or sys.stderr, flush=True)
    return server


def serve_replay(logs: Sequence[str], address: str, scenario: str | None = None,
                 signing_key: bytes | None = None, until: threading.Event | None = None, out=None) -> int:
    """Serve the replay page of ``logs`` until Ctrl-C (or ``until`` is set); 0."""
    from gcs.web.replay_doc import replay_document

    doc = replay_document(logs, scenario, signing_key)
    host, port = parse_web_address(address)
    with WebServer(host, port, replay=doc) as server:
        span_s = doc["t_max_s"] - doc["t_min_s"]
        print(f"web page: {server.url} (replay of {len(logs)} log(s), {span_s:.0f} s; Ctrl-C to stop)",
              file=out or sys.stderr, flush=True)
        stop = until or threading.Event()
        try:
            while not stop.wait(0.5):
                pass
        except KeyboardInterrupt:
            pass
    return 0
