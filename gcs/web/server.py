"""The page's HTTP + WebSocket server (aiohttp), in its own thread and event loop.

The ground station stays synchronous: it publishes events on its
:class:`gcs.events.EventBus`; the server subscribes a :class:`gcs.events.LatestQueue`
and a pump thread hands what it takes to the server's loop. Each tab has its own
newest-state-per-vehicle slot and a bounded event list, and its own sender task: a
slow tab drops old positions (never events up to the bound, and never the
ground station's pace), a tab that closes or reconnects touches nothing but its
own slot, and a new tab first gets the flight as it stands (:class:`LiveModel`).

aiohttp: one well-kept dependency for static files, JSON and WebSockets on
asyncio, small enough to run beside the flight loop in a thread (Starlette would
need uvicorn as well).

Routes: ``/`` the page, ``/static/*`` its code, ``/vendor/three/*`` three.js as npm
installed it (``web/node_modules``, see :data:`WEB_DIR`), ``/api/replay`` a recorded
flight (replay mode), ``/ws`` the live stream.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import json
import re
import threading
import time
from pathlib import Path

from aiohttp import WSMsgType, web

from gcs.events import Event, EventBus, LatestQueue
from gcs.web.model import LiveModel

STATIC_DIR = Path(__file__).resolve().parent / "static"
WEB_DIR = Path(__file__).resolve().parents[2] / "web"
"""The front end's npm project (package.json); ``npm ci`` there installs three.js (``make web``)."""
THREE_DIR = WEB_DIR / "node_modules" / "three"
SEND_MIN_INTERVAL_S = 1 / 30
"""A tab is sent at most 30 messages a second (states coalesce meanwhile: newest wins)."""
TAB_EVENTS_MAX = 1000
"""Events waiting for one slow tab; past it the oldest are dropped (and counted)."""


class WebError(RuntimeError):
    """The page cannot be served (address in use, front end not installed); the message says which."""


def three_installed() -> bool:
    return (THREE_DIR / "build" / "three.module.js").is_file()


class _Tab:
    """One open WebSocket: what it has not been sent yet."""

    def __init__(self, ws: web.WebSocketResponse) -> None:
        self.ws = ws
        self.states: dict[int, dict] = {}
        self.events: collections.deque[dict] = collections.deque()
        self.dropped = 0
        self.wake = asyncio.Event()

    def put_state(self, j: dict) -> None:
        self.states[j["vehicle_id"]] = j
        self.wake.set()

    def put_event(self, j: dict) -> None:
        if len(self.events) >= TAB_EVENTS_MAX:
            self.events.popleft()
            self.dropped += 1
        self.events.append(j)
        self.wake.set()


class WebServer:
    """``start()`` binds and serves in a thread; ``attach(bus)`` follows a flight; ``stop()``."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0, *, replay: dict | None = None,
                 scene: dict | None = None) -> None:
        if not three_installed():
            raise WebError(f"the page's three.js is not installed ({THREE_DIR} missing): run `make web` "
                           f"(npm ci in {WEB_DIR})")
        self.host, self.port = host, port
        self.replay = replay
        self.model = LiveModel(scene)
        self.tabs: set[_Tab] = set()
        self.tabs_opened = 0
        self._loop: asyncio.AbstractEventLoop | None = None
        self._runner: web.AppRunner | None = None
        self._thread: threading.Thread | None = None
        self._pumps: list[tuple[threading.Thread, threading.Event, object]] = []
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self.url = ""

    # -- life -------------------------------------------------------------
    def start(self, timeout_s: float = 10.0) -> str:
        """Bind (port 0: a free one) and serve; returns the page's URL."""
        self._thread = threading.Thread(target=self._run, name="web-server", daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout_s):
            raise WebError(f"web server on {self.host}:{self.port} did not start within {timeout_s:g} s")
        if self._error is not None:
            raise WebError(f"cannot serve the page on {self.host}:{self.port}: {self._error}")
        return self.url

    def attach(self, bus: EventBus) -> None:
        """Follow the events of ``bus`` (a LatestQueue: the bus's publisher never waits for us)."""
        q = LatestQueue()
        unsubscribe = bus.subscribe(q)
        stop = threading.Event()
        t = threading.Thread(target=self._pump, args=(q, stop), name="web-pump", daemon=True)
        t.start()
        self._pumps.append((t, stop, unsubscribe))

    def stop(self) -> None:
        for t, stop, unsubscribe in self._pumps:
            unsubscribe()
            stop.set()
            t.join(2.0)
        self._pumps.clear()
        loop = self._loop
        if loop is not None and loop.is_running():
            fut = asyncio.run_coroutine_threadsafe(self._shutdown(), loop)
            with contextlib.suppress(Exception):
                fut.result(5.0)
            loop.call_soon_threadsafe(loop.stop)
        if self._thread is not None:
            self._thread.join(5.0)

    def __enter__(self) -> WebServer:
        self.start()
        return self

    def __exit__(self, *_exc) -> None:
        self.stop()

    def feed(self, states: list[Event], events: list[Event]) -> None:
        """Hand events to the server from any thread (what the pump does; tests may call it)."""
        loop = self._loop
        if loop is not None and loop.is_running():
            loop.call_soon_threadsafe(self._dispatch, events, states)

    # -- threads ------------------------------------------------------------
    def _pump(self, q: LatestQueue, stop: threading.Event) -> None:
        while not stop.is_set():
            states, events = q.take(0.1)
            if states or events:
                self.feed(states, events)

    def _run(self) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        try:
            loop.run_until_complete(self._serve())
        except BaseException as e:  # noqa: BLE001 - told to start() (address in use ...)
            self._error = e
            self._ready.set()
            loop.close()
            return
        self._loop = loop
        self._ready.set()
        try:
            loop.run_forever()
        finally:
            loop.close()

    async def _serve(self) -> None:
        app = web.Application()
        app.router.add_get("/", self._index)
        app.router.add_get("/api/replay", self._replay)
        app.router.add_get("/api/snapshot", self._snapshot)
        app.router.add_get("/ws", self._ws)
        app.router.add_static("/static/", STATIC_DIR)
        app.router.add_static("/vendor/three/", THREE_DIR)
        self._runner = web.AppRunner(app, access_log=None)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        await site.start()
        self.port = self._runner.addresses[0][1]  # the OS-chosen port when port was 0
        host = f"[{self.host}]" if ":" in self.host else self.host
        self.url = f"http://{host}:{self.port}/"

    async def _shutdown(self) -> None:
        for tab in list(self.tabs):
            with contextlib.suppress(Exception):
                await tab.ws.close()
        if self._runner is not None:
            await self._runner.cleanup()

    # -- on the loop -----------------------------------------------------------
    def _dispatch(self, events: list[Event], states: list[Event]) -> None:
        for e in events:
            j = self.model.apply(e)
            if j is None:
                continue
            for tab in self.tabs:
                tab.put_event(j)
        for s in states:
            j = self.model.apply(s)
            for tab in self.tabs:
                tab.put_state(j)

    async def _index(self, request: web.Request) -> web.StreamResponse:
        return web.FileResponse(STATIC_DIR / "index.html", headers={"Cache-Control": "no-store"})

    async def _replay(self, request: web.Request) -> web.Response:
        if self.replay is None:
            raise web.HTTPNotFound(text="no replay: this page follows a live flight")
        return web.json_response(self.replay, dumps=_dumps)

    async def _snapshot(self, request: web.Request) -> web.Response:
        return web.json_response(self._hello(), dumps=_dumps)

    def _hello(self) -> dict:
        return {"kind": "hello", "mode": "replay" if self.replay is not None else "live",
                "clock_offset_s": time.time() - time.monotonic(), "snapshot": self.model.snapshot()}

    async def _ws(self, request: web.Request) -> web.WebSocketResponse:
        ws = web.WebSocketResponse(heartbeat=10.0)
        await ws.prepare(request)
        tab = _Tab(ws)
        self.tabs.add(tab)
        self.tabs_opened += 1
        sender = asyncio.ensure_future(self._send_loop(tab))
        try:
            async for msg in ws:  # the page sends nothing that matters; this ends when it closes
                if msg.type == WSMsgType.ERROR:
                    break
        finally:
            self.tabs.discard(tab)
            sender.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await sender
        return ws

    async def _send_loop(self, tab: _Tab) -> None:
        try:
            await tab.ws.send_str(_dumps(self._hello()))
            while not tab.ws.closed:
                await tab.wake.wait()
                tab.wake.clear()
                events, tab.events = list(tab.events), collections.deque()
                states, tab.states = list(tab.states.values()), {}
                msg = {"kind": "batch", "events": events, "states": states,
                       "sent_wall_s": time.monotonic()}
                if tab.dropped:
                    msg["dropped"], tab.dropped = tab.dropped, 0
                await tab.ws.send_str(_dumps(msg))  # waits while this tab is slow: its slot coalesces
                await asyncio.sleep(SEND_MIN_INTERVAL_S)
        except (ConnectionError, RuntimeError):
            return  # the tab went away mid-send


def _dumps(obj) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


def parse_web_address(text: str) -> tuple[str, int]:
    """``HOST:PORT``, ``:PORT``, ``PORT`` or ``HOST`` (free port) -> (host, port); ValueError names it."""
    text = text.strip()
    if not text:
        return "127.0.0.1", 0
    if text.isdigit():
        host, port_s = "127.0.0.1", text
    elif text.startswith("[") and "]" in text:  # [::1]:8080
        host, _, rest = text[1:].partition("]")
        port_s = rest[1:] if rest.startswith(":") else "0"
    elif text.count(":") == 1:
        host, port_s = text.split(":")
        host = host or "127.0.0.1"
    elif ":" in text:
        host, port_s = text, "0"
    else:
        host, port_s = text, "0"
    if text.lower().endswith(".tlog") or not re.fullmatch(r"[A-Za-z0-9.\-]+|[0-9A-Fa-f:]+", host):
        raise ValueError(f"--web {text!r}: not a HOST:PORT (a log? give the logs first: "
                         "gcs replay LOG... --web)")
    try:
        port = int(port_s)
    except ValueError:
        raise ValueError(f"--web {text!r}: port {port_s!r} is not a number") from None
    if not 0 <= port <= 65535:
        raise ValueError(f"--web {text!r}: port {port} outside 0..65535")
    return host, port
