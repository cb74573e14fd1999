"""The lossy relay: its pure fault model (seeded, simulated time) and its UDP edge on real sockets."""

from __future__ import annotations

import socket
import time

import pytest

from protocol.relay import FaultyChannel, LinkFaults, UdpRelay

pytestmark = pytest.mark.timeout(30)


def _through(faults: LinkFaults, n: int = 2000, seed: int = 1, gap_s: float = 0.01):
    ch = FaultyChannel(faults, seed)
    out = []
    for i in range(n):
        ch.push(i.to_bytes(4, "big"), i * gap_s)
        out += [int.from_bytes(d, "big") for _, d in ch.pop_due(i * gap_s)]
    out += [int.from_bytes(d, "big") for _, d in ch.pop_due(1e9)]
    return ch, out


def test_a_clean_channel_delivers_everything_once_in_order():
    ch, out = _through(LinkFaults())
    assert out == list(range(2000))
    assert ch.stats.delivered == ch.stats.received == 2000


def test_drop_duplicate_and_reorder_rates_follow_the_probabilities():
    ch, out = _through(LinkFaults(drop=0.3, duplicate=0.1, reorder=0.1))
    s = ch.stats
    assert 0.26 < s.dropped / s.received < 0.34
    assert 0.07 < s.duplicated / (s.received - s.dropped) < 0.13
    assert 0.07 < s.reordered / (s.received - s.dropped) < 0.13
    assert s.delivered == len(out) == s.received - s.dropped + s.duplicated
    assert len(set(out)) == s.received - s.dropped
    inversions = sum(1 for a, b in zip(out, out[1:], strict=False) if b < a)
    assert inversions >= s.reordered * 0.9  # a held datagram comes after the one that overtook it


def test_the_same_seed_gives_the_same_faults():
    assert _through(LinkFaults(drop=0.2, duplicate=0.2, reorder=0.2), seed=7)[1] == \
        _through(LinkFaults(drop=0.2, duplicate=0.2, reorder=0.2), seed=7)[1]
    assert _through(LinkFaults(drop=0.2), seed=7)[1] != _through(LinkFaults(drop=0.2), seed=8)[1]


def test_delay_and_jitter_hold_datagrams_until_due():
    ch = FaultyChannel(LinkFaults(delay_s=0.1, jitter_s=0.05), seed=3)
    ch.push(b"a", 0.0)
    assert ch.pop_due(0.099) == [] and 0.1 <= ch.next_due_s() <= 0.15
    assert ch.pop_due(0.15) == [(None, b"a")]


def test_a_held_datagram_is_delivered_after_the_hold_when_nothing_overtakes_it():
    ch = FaultyChannel(LinkFaults(reorder=1.0, reorder_hold_s=0.2), seed=1)
    ch.push(b"x", 0.0)
    assert ch.pop_due(0.19) == [] and ch.pop_due(0.2) == [(None, b"x")]


@pytest.mark.parametrize("bad", [dict(drop=1.5), dict(duplicate=-0.1), dict(delay_s=-1.0)])
def test_bad_fault_values_are_named(bad):
    name = next(iter(bad))
    with pytest.raises(ValueError, match=f"LinkFaults.{name}"):
        LinkFaults(**bad)


class Echo:
    """A UDP peer that answers every datagram with b'echo:' + it (the 'vehicle')."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.peers = set()

    def serve(self, seconds: float):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                data, addr = self.sock.recvfrom(2048)
            except TimeoutError:
                continue
            self.peers.add(addr)
            self.sock.sendto(b"echo:" + data, addr)


def _client(port: int) -> socket.socket:
    c = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    c.bind(("127.0.0.1", 0))
    c.settimeout(0.5)
    c.connect(("127.0.0.1", port))
    return c


def _exchange(c: socket.socket, echo: Echo, payload: bytes) -> bytes | None:
    import threading

    t = threading.Thread(target=echo.serve, args=(0.3,))
    t.start()
    c.send(payload)
    try:
        return c.recv(2048)
    except TimeoutError:
        return None
    finally:
        t.join()


@pytest.mark.slow
def test_relay_forwards_both_ways_and_gives_each_client_its_own_upstream_port():
    echo = Echo()
    with UdpRelay(("127.0.0.1", echo.port)) as relay:
        a, b = _client(relay.port), _client(relay.port)
        assert _exchange(a, echo, b"one") == b"echo:one"
        assert _exchange(b, echo, b"two") == b"echo:two"
        assert len(echo.peers) == 2 and relay.port not in {p for _, p in echo.peers}
        st = relay.stats()
        assert (st["up"].delivered, st["down"].delivered) == (2, 2)
        relay.set_faults(LinkFaults(drop=1.0), direction="down")  # a one-way blackout
        assert _exchange(a, echo, b"three") is None
        st = relay.stats()
        assert st["up"].delivered == 3 and st["down"].dropped == 1
        relay.set_faults(LinkFaults())
        assert _exchange(a, echo, b"four") == b"echo:four"
        a.close()
        b.close()
    echo.sock.close()


def test_relay_names_a_port_it_cannot_listen_on():
    taken = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    taken.bind(("127.0.0.1", 0))
    try:
        with pytest.raises(OSError, match="relay cannot listen on 127.0.0.1:"):
            UdpRelay(("127.0.0.1", 9), listen=("127.0.0.1", taken.getsockname()[1]))
    finally:
        taken.close()
