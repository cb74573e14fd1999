"""A lossy UDP relay: drops, duplicates, reorders and delays datagrams, seeded, in both directions.

Put it between a ground station and a vehicle to see how the link protocols
behave on a weak radio::

    gcs  --udp-->  relay.port  [faults]  --udp-->  vehicle (udpin:HOST:PORT)
         <-------             [faults]  <--------

Two layers, as everywhere in the project:

* :class:`FaultyChannel` is the pure fault model of one direction: ``push(datagram,
  now_s)`` and ``pop_due(now_s)``; no sockets, no clock, a seeded
  ``random.Random`` of its own, so a test or a campaign replays the same faults.
* :class:`UdpRelay` is the socket edge: it listens on ``listen`` (port 0: any
  free port, see ``port``), forwards every client's datagrams to ``target``
  from a socket of that client's own (so the vehicle sees one peer per client,
  as through a NAT) and the vehicle's replies back, each direction through its
  own channel.  One thread; ``close()`` joins it.

API::

    relay = UdpRelay(("127.0.0.1", vehicle_port), LinkFaults(drop=0.3, duplicate=0.1, reorder=0.1),
                     seed=1)
    relay.port                                   # connect ground stations here
    relay.set_faults(LinkFaults(drop=1.0))       # e.g. a blackout, both directions
    relay.set_faults(LinkFaults(), direction="down")
    relay.stats()                                # {"up": ChannelStats, "down": ChannelStats}
    relay.close()

``gcs relay`` is the command-line face (gcs/commands/relay.py).
"""

from __future__ import annotations

import bisect
import random
import select
import socket
import threading
import time
from dataclasses import dataclass, field, replace

__all__ = ["ChannelStats", "FaultyChannel", "LinkFaults", "UdpRelay"]

_MAX_DATAGRAM = 65535


@dataclass(frozen=True)
class LinkFaults:
    """What one direction of the link does to each datagram (probabilities 0..1, times in s)."""

    drop: float = 0.0
    """Probability a datagram is lost."""
    duplicate: float = 0.0
    """Probability a datagram that got through arrives twice."""
    reorder: float = 0.0
    """Probability a datagram is held back until the next one has overtaken it."""
    delay_s: float = 0.0
    """Fixed one-way latency."""
    jitter_s: float = 0.0
    """Extra latency, uniform in 0..jitter_s (also reorders when larger than the gaps)."""
    reorder_hold_s: float = 0.2
    """A held-back datagram is delivered after this long even when nothing overtook it."""

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "reorder"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"LinkFaults.{name} = {v!r}: a probability, 0..1")
        for name in ("delay_s", "jitter_s", "reorder_hold_s"):
            v = getattr(self, name)
            if not 0.0 <= v < 3600.0:
                raise ValueError(f"LinkFaults.{name} = {v!r}: seconds, 0 or more")

    def describe(self) -> str:
        parts = [f"drop {self.drop:.0%}", f"duplicate {self.duplicate:.0%}", f"reorder {self.reorder:.0%}"]
        if self.delay_s or self.jitter_s:
            parts.append(f"delay {self.delay_s * 1000:g}+{self.jitter_s * 1000:g} ms")
        return ", ".join(parts)


@dataclass
class ChannelStats:
    """Datagrams one direction saw; read them, don't write them."""

    received: int = 0
    dropped: int = 0
    duplicated: int = 0
    reordered: int = 0
    delivered: int = 0

    def as_dict(self) -> dict[str, int]:
        return dict(vars(self))


@dataclass(order=True)
class _Pending:
    due_s: float
    order: int
    tag: object = field(compare=False)
    data: bytes = field(compare=False)


class FaultyChannel:
    """One direction of a lossy link: datagrams in, the survivors out when they are due.

    ``tag`` travels with each datagram (the relay uses it for the address to
    deliver to).  Reordering holds a datagram back until the next one pushed
    has been delivered (then it follows at once), or ``reorder_hold_s`` passes.
    """

    def __init__(self, faults: LinkFaults | None = None, seed: int | str = 0) -> None:
        self.faults = faults or LinkFaults()
        self._rng = random.Random(seed)
        self._queue: list[_Pending] = []
        self._held: list[_Pending] = []
        self._order = 0
        self.stats = ChannelStats()

    def push(self, data: bytes, now_s: float, tag: object = None) -> None:
        f, rng = self.faults, self._rng
        self.stats.received += 1
        if f.drop and rng.random() < f.drop:
            self.stats.dropped += 1
            return
        copies = 2 if f.duplicate and rng.random() < f.duplicate else 1
        if copies == 2:
            self.stats.duplicated += 1
        hold = bool(f.reorder) and rng.random() < f.reorder
        due = now_s + f.delay_s + (rng.uniform(0.0, f.jitter_s) if f.jitter_s else 0.0)
        overtaken, self._held = (self._held, []) if not hold else ([], self._held)
        for k in range(copies):
            p = _Pending(due, self._next_order(), tag, data)
            if hold and k == 0:
                self.stats.reordered += 1
                p.due_s = due + f.reorder_hold_s
                self._held.append(p)
            else:
                self._insert(p)
        for h in overtaken:  # this datagram overtook them: they follow right after it
            h.due_s, h.order = due, self._next_order()
            self._insert(h)

    def pop_due(self, now_s: float) -> list[tuple[object, bytes]]:
        """(tag, datagram) of everything due by ``now_s``, in delivery order."""
        self._release_stale_holds(now_s)
        out = []
        while self._queue and self._queue[0].due_s <= now_s:
            p = self._queue.pop(0)
            out.append((p.tag, p.data))
        self.stats.delivered += len(out)
        return out

    def next_due_s(self) -> float | None:
        """When the next datagram is due (None: nothing in flight)."""
        times = [p.due_s for p in self._queue[:1]] + [h.due_s for h in self._held]
        return min(times) if times else None

    @property
    def in_flight(self) -> int:
        return len(self._queue) + len(self._held)

    def _release_stale_holds(self, now_s: float) -> None:
        keep = []
        for h in self._held:
            if h.due_s <= now_s:
                self._insert(h)
            else:
                keep.append(h)
        self._held = keep

    def _insert(self, p: _Pending) -> None:
        bisect.insort(self._queue, p)

    def _next_order(self) -> int:
        self._order += 1
        return self._order


class UdpRelay:
    """The lossy relay on real UDP sockets (one thread)."""

    def __init__(self, target: tuple[str, int], faults: LinkFaults | None = None, *,
                 down_faults: LinkFaults | None = None, seed: int = 0,
                 listen: tuple[str, int] = ("127.0.0.1", 0)) -> None:
        """``faults`` for both directions unless ``down_faults`` (vehicle -> clients) is given."""
        faults = faults or LinkFaults()
        self.target = target
        self.seed = seed
        self._lock = threading.Lock()
        self._up = FaultyChannel(faults, f"{seed}:up")
        self._down = FaultyChannel(down_faults if down_faults is not None else faults, f"{seed}:down")
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind(listen)
        except OSError as e:
            self._sock.close()
            raise OSError(e.errno, f"relay cannot listen on {listen[0]}:{listen[1]}: {e.strerror}") from e
        self._sock.setblocking(False)
        self.port: int = self._sock.getsockname()[1]
        self._upstream: dict[tuple[str, int], socket.socket] = {}
        self._client_of: dict[socket.socket, tuple[str, int]] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"udp-relay:{self.port}", daemon=True)
        self._thread.start()

    # -- public -------------------------------------------------------------
    @property
    def faults(self) -> dict[str, LinkFaults]:
        return {"up": self._up.faults, "down": self._down.faults}

    def set_faults(self, faults: LinkFaults, direction: str = "both") -> None:
        """Change the faults from now on (``direction``: 'up' to the vehicle, 'down', or 'both')."""
        if direction not in ("up", "down", "both"):
            raise ValueError(f"direction {direction!r}: 'up', 'down' or 'both'")
        with self._lock:
            if direction in ("up", "both"):
                self._up.faults = replace(faults)
            if direction in ("down", "both"):
                self._down.faults = replace(faults)

    def stats(self) -> dict[str, ChannelStats]:
        with self._lock:
            return {"up": replace(self._up.stats), "down": replace(self._down.stats)}

    @property
    def clients(self) -> list[tuple[str, int]]:
        with self._lock:
            return sorted(self._upstream)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not threading.current_thread():
            self._thread.join(5.0)
        for s in [self._sock, *self._upstream.values()]:
            s.close()

    def __enter__(self) -> UdpRelay:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    # -- the thread ---------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set():
            with self._lock:
                due = [t for t in (self._up.next_due_s(), self._down.next_due_s()) if t is not None]
                socks = [self._sock, *self._upstream.values()]
            wait = 0.05 if not due else min(0.05, max(0.0, min(due) - time.monotonic()))
            try:
                readable, _, _ = select.select(socks, [], [], wait)
            except (OSError, ValueError):
                if self._stop.is_set():
                    return
                continue
            now = time.monotonic()
            for s in readable:
                self._read(s, now)
            self._deliver(time.monotonic())

    def _read(self, s: socket.socket, now: float) -> None:
        for _ in range(256):
            try:
                data, addr = s.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return  # ICMP port unreachable from a gone peer, closed socket
            with self._lock:
                if s is self._sock:
                    self._open_upstream(addr)
                    self._up.push(data, now, addr)
                else:
                    self._down.push(data, now, self._client_of.get(s))

    def _open_upstream(self, client: tuple[str, int]) -> None:
        if client in self._upstream:
            return
        up = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        up.bind((self._sock.getsockname()[0], 0))
        up.setblocking(False)
        self._upstream[client] = up
        self._client_of[up] = client

    def _deliver(self, now: float) -> None:
        with self._lock:
            ups = self._up.pop_due(now)
            downs = self._down.pop_due(now)
            upstream = dict(self._upstream)
        for client, data in ups:
            s = upstream.get(client)
            if s is not None:
                self._sendto(s, data, self.target)
        for client, data in downs:
            if client is not None:
                self._sendto(self._sock, data, client)

    @staticmethod
    def _sendto(s: socket.socket, data: bytes, addr: tuple[str, int]) -> None:
        try:
            s.sendto(data, addr)
        except OSError:
            pass  # a peer that is gone is a lost datagram, as on a radio
