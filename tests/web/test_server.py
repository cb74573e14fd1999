"""The live map's server against events published by hand on a real bus, read by real WebSocket clients.

(The page itself, in a real browser against a real sitl and ``gcs demo --web``, is
tests/web/test_browser.py.)
"""

from __future__ import annotations

import asyncio
import base64
import json
import os
import socket
import time

import aiohttp
import pytest

from gcs.events import EventBus, Failsafe, ParcelReleased, PlanReady, VehicleState
from gcs.web.server import WebServer, parse_web_address, three_installed
from missions import MISSIONS_DIR
from protocol.scenario import load_scenario

pytestmark = pytest.mark.skipif(not three_installed(), reason="three.js not installed: run `make web`")


def _state(i: int, vid: int = 1) -> VehicleState:
    return VehicleState(vid, t_s=0.1 * i, position_m=(float(i), 2.0, 60.0), velocity_mps=(3.0, 4.0, 0.0),
                        heading_deg=90.0, mode="AUTO", armed=True, battery_pct=90, leg_index=0,
                        leg_name="S->G1", to_go_m=100.0 - i)


async def _messages(url: str, n: int, timeout_s: float = 5.0) -> list[dict]:
    async with aiohttp.ClientSession() as s, s.ws_connect(url + "ws") as ws:
        out = []
        end = time.monotonic() + timeout_s
        while len(out) < n and time.monotonic() < end:
            m = await ws.receive(timeout=max(0.01, end - time.monotonic()))
            out.append(json.loads(m.data))
        return out


def _wait(pred, timeout_s: float = 5.0) -> None:
    end = time.monotonic() + timeout_s
    while not pred():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.02)


def test_a_tab_gets_the_scene_states_and_events_and_a_new_tab_the_flight_as_it_stands():
    scenario = load_scenario(MISSIONS_DIR / "manhattan.toml")
    bus = EventBus()
    with WebServer() as server:
        server.attach(bus)
        bus.publish(PlanReady(0, scenario=scenario, sorties=()))
        for i in range(5):  # the server takes states newest-first: one at a time for the whole trail
            bus.publish(_state(i))
            _wait(lambda i=i: server.model.vehicles.get(1, {}).get("position", [None])[0] == i)
        bus.publish(ParcelReleased(1, t_s=0.5, target="G1", position_m=(4.0, 2.0, 60.0), offset_m=0.1,
                                   delivered=True))
        bus.publish(Failsafe(1, t_s=0.6, reason="battery"))
        _wait(lambda: server.model.balconies.get("G1") == "delivered")
        (hello,) = asyncio.run(_messages(server.url, 1))
        assert hello["kind"] == "hello" and hello["mode"] == "live"
        snap = hello["snapshot"]
        assert snap["scene"]["name"] == scenario.name
        assert len(snap["scene"]["obstacles"]["boxes"]) == len(scenario.obstacles)
        assert snap["vehicles"][0]["position"] == [4.0, 2.0, 60.0]
        assert snap["vehicles"][0]["speed_mps"] == 5.0
        assert [p[0] for p in snap["trails"]["1"]] == [0.0, 1.0, 2.0, 3.0, 4.0]
        assert snap["balconies"]["G1"] == "delivered" and snap["balconies"]["G2"] == "pending"
        assert [e["kind"] for e in snap["events"]] == ["parcel_released", "failsafe"]


def test_live_states_reach_every_tab_newest_last():
    bus = EventBus()
    with WebServer() as server:
        server.attach(bus)

        async def two_tabs():
            async with aiohttp.ClientSession() as s, s.ws_connect(server.url + "ws") as a, \
                    s.ws_connect(server.url + "ws") as b:
                for ws in (a, b):
                    assert json.loads((await ws.receive(timeout=5)).data)["kind"] == "hello"
                for i in range(50):
                    bus.publish(_state(i))
                    await asyncio.sleep(0.005)
                got = []
                for ws in (a, b):
                    last = None
                    while last is None or last["position"][0] < 49:
                        m = json.loads((await ws.receive(timeout=5)).data)
                        if m["states"]:
                            last = m["states"][-1]
                    got.append(last)
                return got

        a, b = asyncio.run(two_tabs())
        assert a["position"] == b["position"] == [49.0, 2.0, 60.0]


def test_a_tab_that_never_reads_does_not_slow_the_publisher_and_others_still_get_the_newest():
    bus = EventBus()
    with WebServer() as server:
        server.attach(bus)

        # the stalled tab: a WebSocket handshake on a raw socket with a tiny buffer, never read
        stalled = socket.socket()
        stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 2048)
        stalled.connect(("127.0.0.1", server.port))
        key = base64.b64encode(os.urandom(16)).decode()
        stalled.sendall(f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
                        "Connection: Upgrade\r\n"
                        f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n".encode())
        _wait(lambda: len(server.tabs) == 1)

        async def run():
            async with aiohttp.ClientSession() as s:
                async with s.ws_connect(server.url + "ws") as live:
                    await live.receive(timeout=5)
                    t0 = time.perf_counter()
                    for i in range(3000):
                        bus.publish(_state(i))
                    publish_s = time.perf_counter() - t0
                    last = None
                    while last is None or last["position"][0] < 2999:
                        m = json.loads((await live.receive(timeout=5)).data)
                        if m["states"]:
                            last = m["states"][-1]
                return publish_s, last

        publish_s, last = asyncio.run(run())
        assert last["position"][0] == 2999.0
        assert publish_s < 1.0, f"3000 publishes took {publish_s:.2f} s with a stalled tab"
        assert bus.errors == []
        stalled.close()


def test_a_tab_that_closes_and_comes_back_resumes_the_live_view():
    bus = EventBus()
    with WebServer() as server:
        server.attach(bus)
        bus.publish(_state(1))
        first = asyncio.run(_messages(server.url, 1))[0]
        assert first["snapshot"]["vehicles"][0]["position"][0] == 1.0
        bus.publish(_state(7))
        _wait(lambda: server.model.vehicles[1]["position"][0] == 7.0)
        again = asyncio.run(_messages(server.url, 1))[0]
        assert again["snapshot"]["vehicles"][0]["position"][0] == 7.0
        _wait(lambda: not server.tabs)
        assert server.tabs_opened == 2


def test_web_addresses():
    assert parse_web_address("") == ("127.0.0.1", 0)
    assert parse_web_address("8080") == ("127.0.0.1", 8080)
    assert parse_web_address("0.0.0.0:9000") == ("0.0.0.0", 9000)
    assert parse_web_address(":9001") == ("127.0.0.1", 9001)
    assert parse_web_address("[::1]:9002") == ("::1", 9002)
    for bad in ("host:port", "127.0.0.1:70000", "out/demo/flight.tlog", "flight.tlog"):
        with pytest.raises(ValueError, match="--web"):
            parse_web_address(bad)


def test_a_port_in_use_is_a_clear_error():
    from gcs.web.server import WebError

    with WebServer() as a, pytest.raises(WebError, match=f"127.0.0.1:{a.port}"):
        WebServer("127.0.0.1", a.port).start()


def test_cli_names_bad_web_input(capsys, tmp_path):
    from gcs.cli import main

    a, b = tmp_path / "a.tlog", tmp_path / "b.tlog"
    a.write_bytes(b"")
    b.write_bytes(b"")
    assert main(["replay", str(a), str(b)]) == 2
    assert "several are replayed together with --web" in capsys.readouterr().err
    assert main(["replay", str(a), "--web"]) == 2  # an empty log is bad input, with or without the page
    assert "no MAVLink messages" in capsys.readouterr().err
    for argv in (["replay", str(a), "--web", "localhost:notaport"], ["demo", "--web", "127.0.0.1:99999"]):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
    err = capsys.readouterr().err
    assert "argument --web: 'localhost:notaport': port 'notaport' is not a number" in err
    assert "argument --web: '127.0.0.1:99999': port 99999 outside 0..65535" in err
