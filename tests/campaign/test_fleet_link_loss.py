"""The link_loss fault of a fleet flight starts from drone 1's console, on real UDP through the relay.

A fleet flight's ``gcs fly`` is its own process, so the campaign task cannot hear its
ParcelReleased events: it reads drone 1's sitl log (the vehicle-text contract) and drops
the relay's uplink when the fault's parcel is released, for the fault's wall seconds.
"""

from __future__ import annotations

import socket
import time

import pytest

from gcs.campaign.fleet_flight import _ConsoleLinkLoss
from gcs.campaign.matrix import Fault, FlightSpec
from protocol.relay import UdpRelay
from protocol.vehicle_texts import console_line, parcel_released_text

INFO = 6  # MAV_SEVERITY_INFO


def _passes(client: socket.socket, relay: UdpRelay, target: socket.socket) -> bool:
    """Does one datagram from the ground station's side reach the vehicle's side?"""
    while True:  # drain what came before
        try:
            target.recv(2048)
        except BlockingIOError:
            break
    client.sendto(b"heartbeat", ("127.0.0.1", relay.port))
    target.settimeout(0.5)
    try:
        return target.recv(2048) == b"heartbeat"
    except TimeoutError:
        return False
    finally:
        target.setblocking(False)


@pytest.mark.timeout(30)
def test_the_uplink_goes_when_the_consoles_kth_parcel_is_released_and_comes_back(tmp_path):
    target = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    target.bind(("127.0.0.1", 0))
    target.setblocking(False)
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    log = tmp_path / "sitl1.log"
    log.write_text("listening on udpin:127.0.0.1:1\n[t=     0.00s] SIM: air: still air\n", encoding="utf-8")
    spec = FlightSpec(0, "x.toml", 1, fault=Fault("link_loss", duration_s=1.0, after_parcel=2))
    with UdpRelay(("127.0.0.1", target.getsockname()[1])) as relay:
        loss = _ConsoleLinkLoss(spec, log, relay)
        loss.poll(time.monotonic())
        assert loss.started_wall is None and _passes(client, relay, target)
        with open(log, "a", encoding="utf-8") as f:  # parcel 1, said three times: not the fault's parcel
            for _ in range(3):
                f.write(console_line(100.0, INFO, parcel_released_text(1, 7, 40.7, -74.0, 30.0)) + "\n")
            f.write("[t=  120.00s] INFO: Parcel 2 rel")  # a line the sitl is still writing
            f.flush()
        loss.poll(time.monotonic())
        assert loss.started_wall is None and _passes(client, relay, target)
        with open(log, "a", encoding="utf-8") as f:
            f.write("eased (cmd #12) at 40.7,-74.0,30.0\n")
        loss.poll(time.monotonic())
        assert loss.started_wall is not None and loss.how == "relay uplink dropped"
        assert not _passes(client, relay, target)
        time.sleep(1.2)  # the fault's wall seconds are over: the link is back
        assert _passes(client, relay, target)
        loss.end()
    client.close()
    target.close()
