"""protocol.link.MavLink over real UDP sockets on 127.0.0.1 (OS-assigned ports)."""

from __future__ import annotations

import hashlib
import random
import socket
import threading
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.link import (
    GCS_UNSIGNED_OK,
    HeartbeatFields,
    LinkClosedError,
    MavLink,
    SigningConfig,
    load_signing_key,
    parse_address,
    signing_key_from_passphrase,
)

pytestmark = pytest.mark.timeout(30)


def wait_for(link_or_sub, msg_type: str, timeout_s: float = 3.0, where=None):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = link_or_sub.recv(0.05)
        if m is not None and m.get_type() == msg_type and (where is None or where(m)):
            return m
    return None


def command(n: int = 0):
    return mavlink.MAVLink_command_long_message(
        1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, n, 0, 0, 0, 0, 0, 0)


@pytest.fixture
def pair():
    vehicle = MavLink.listen("127.0.0.1", 0, source_system=1, source_component=1)
    gcs = MavLink.connect("127.0.0.1", vehicle.local_port)
    yield vehicle, gcs
    gcs.close()
    vehicle.close()


def test_port_zero_binds_an_os_port_and_reports_it():
    a = MavLink.listen("127.0.0.1", 0)
    b = MavLink.listen("127.0.0.1", 0)
    try:
        assert a.local_port > 0 and b.local_port > 0 and a.local_port != b.local_port
        raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # the port reported is the one bound
        try:
            raw.sendto(command(3).pack(mavlink.MAVLink(None, 255, 190)), ("127.0.0.1", a.local_port))
        finally:
            raw.close()
        assert wait_for(a, "COMMAND_LONG", where=lambda m: m.param1 == 3) is not None
    finally:
        a.close()
        b.close()


def test_a_port_already_in_use_is_a_clear_error():
    first = MavLink.listen("127.0.0.1", 0)
    try:
        with pytest.raises(OSError, match=f"link udpin:127.0.0.1:{first.local_port}: Address already in use"):
            MavLink.listen("127.0.0.1", first.local_port)
    finally:
        first.close()


def test_messages_flow_both_ways_with_our_ids(pair):
    vehicle, gcs = pair
    gcs.send(command(1))
    got = wait_for(vehicle, "COMMAND_LONG")
    assert got is not None and got.param1 == 1
    assert (got.get_srcSystem(), got.get_srcComponent()) == (255, 190)
    vehicle.send(mavlink.MAVLink_command_ack_message(400, 0, 0, 0, 255, 190))
    ack = wait_for(gcs, "COMMAND_ACK")
    assert ack is not None and (ack.get_srcSystem(), ack.get_srcComponent()) == (1, 1)
    assert gcs.peers == [("127.0.0.1", vehicle.local_port)]
    assert vehicle.peers == [("127.0.0.1", gcs.local_port)]


def test_listening_side_replies_to_every_peer_it_has_heard(pair):
    vehicle, gcs = pair
    other = MavLink.connect("127.0.0.1", vehicle.local_port, source_system=245)
    try:
        gcs.send(command())
        other.send(command())
        assert wait_for(vehicle, "COMMAND_LONG") and wait_for(vehicle, "COMMAND_LONG")
        vehicle.send(mavlink.MAVLink_statustext_message(6, b"hello"))
        assert wait_for(gcs, "STATUSTEXT") and wait_for(other, "STATUSTEXT")
    finally:
        other.close()


def test_heartbeat_fields_come_from_a_callable_every_period():
    state = {"mode": 0}
    vehicle = MavLink.listen(
        "127.0.0.1", 0, source_system=1, source_component=1, heartbeat_period_s=0.1,
        heartbeat=lambda: HeartbeatFields(type=mavlink.MAV_TYPE_QUADROTOR,
                                          autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                          base_mode=1, custom_mode=state["mode"]),
    )
    gcs = MavLink.connect("127.0.0.1", vehicle.local_port)
    try:
        gcs.send(command())  # the vehicle only knows peers it has heard
        hb = wait_for(gcs, "HEARTBEAT")
        assert hb is not None and hb.type == mavlink.MAV_TYPE_QUADROTOR and hb.custom_mode == 0
        state["mode"] = 3
        assert wait_for(gcs, "HEARTBEAT", where=lambda m: m.custom_mode == 3) is not None
    finally:
        gcs.close()
        vehicle.close()


def test_default_heartbeat_period_is_one_second():
    vehicle = MavLink.listen("127.0.0.1", 0)
    gcs = MavLink.connect("127.0.0.1", vehicle.local_port, heartbeat=HeartbeatFields())
    try:
        first = wait_for(vehicle, "HEARTBEAT")
        second = wait_for(vehicle, "HEARTBEAT")
        assert first is not None and second is not None
        assert 0.7 < second._timestamp - first._timestamp < 1.5
        assert first.type == mavlink.MAV_TYPE_GCS
    finally:
        gcs.close()
        vehicle.close()


def test_junk_datagrams_never_kill_the_receive_loop(pair):
    vehicle, gcs = pair
    rng = random.Random(42)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    good = command(7).pack(mavlink.MAVLink(None, 255, 190))
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0xFF
    junk = [
        b"", b"\xfd", b"\xfe", b"\xfd\xff\x00", good[:-3], bytes(bad_crc),
        b"\xfd" * 300, b"\xfe" * 60000, bytes(rng.getrandbits(8) for _ in range(65000)),
        b"hello world" + good,  # junk then a valid packet in one datagram
    ]
    junk += [bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 600))) for _ in range(50)]
    try:
        for j in junk:
            raw.sendto(j, ("127.0.0.1", vehicle.local_port))
    finally:
        raw.close()
    salvaged = wait_for(vehicle, "COMMAND_LONG", where=lambda m: m.param1 == 7)
    assert salvaged is not None  # the packet after the junk prefix
    gcs.send(command(8))
    assert wait_for(vehicle, "COMMAND_LONG", where=lambda m: m.param1 == 8) is not None  # still receiving
    assert vehicle.stats.rx_bad > 0 and vehicle.stats.rx_errors == 0


def test_packet_hook_sees_every_packet_sent_and_received():
    records: dict[str, list[tuple[str, bytes, float]]] = {"v": [], "g": []}
    lock = threading.Lock()

    def hook(name):
        def on_packet(direction, raw, t_s):
            with lock:
                records[name].append((direction, raw, t_s))
        return on_packet

    vehicle = MavLink.listen("127.0.0.1", 0, source_system=1, source_component=1,
                             heartbeat=HeartbeatFields(type=2, autopilot=3), heartbeat_period_s=0.1,
                             on_packet=hook("v"))
    gcs = MavLink.connect("127.0.0.1", vehicle.local_port, heartbeat=HeartbeatFields(),
                          heartbeat_period_s=0.1, on_packet=hook("g"))
    t0 = time.time()
    try:
        gcs.send(command(99))
        assert wait_for(vehicle, "COMMAND_LONG") is not None  # now the vehicle knows the GCS
        for i in range(20):
            gcs.send(command(i))
            vehicle.send(mavlink.MAVLink_command_ack_message(400, 0, 0, 0, 255, 190))
        # Every command and every ACK arrived (each wait bounded): nothing above is still in flight.
        assert sum(wait_for(vehicle, "COMMAND_LONG") is not None for _ in range(20)) == 20
        assert sum(wait_for(gcs, "COMMAND_ACK") is not None for _ in range(20)) == 20
    finally:
        gcs.close()
        vehicle.close()
    g_tx = [r for d, r, _ in records["g"] if d == "tx"]
    v_rx = [r for d, r, _ in records["v"] if d == "rx"]
    v_tx = [r for d, r, _ in records["v"] if d == "tx"]
    g_rx = [r for d, r, _ in records["g"] if d == "rx"]
    assert len(g_tx) == gcs.stats.tx_packets >= 21 and len(v_rx) == vehicle.stats.rx_packets
    # Every packet the GCS sent arrived byte for byte, in order (loopback); only
    # heartbeats racing the two close() calls may be missing at the end.
    assert v_rx == g_tx[: len(v_rx)] and len(g_tx) - len(v_rx) <= 3
    # The vehicle's heartbeats before it heard the GCS went nowhere; the rest arrived.
    start = v_tx.index(g_rx[0])
    assert v_tx[start : start + len(g_rx)] == g_rx and len(v_tx) - start - len(g_rx) <= 3
    assert len(g_rx) >= 20
    parser = mavlink.MAVLink(None)
    assert {parser.parse_buffer(r)[0].get_type() for r in g_tx} == {"HEARTBEAT", "COMMAND_LONG"}
    assert all(t0 - 1 < t < time.time() + 1 for rec in records.values() for _, _, t in rec)


def test_a_failing_hook_does_not_stop_the_link():
    def hook(direction, raw, t_s):
        raise RuntimeError("disk full")

    vehicle = MavLink.listen("127.0.0.1", 0, on_packet=hook)
    gcs = MavLink.connect("127.0.0.1", vehicle.local_port)
    try:
        gcs.send(command(3))
        assert wait_for(vehicle, "COMMAND_LONG") is not None
        assert vehicle.stats.hook_errors == 1
    finally:
        gcs.close()
        vehicle.close()


def test_connecting_to_a_port_nobody_listens_on_keeps_the_link_alive():
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()  # now nothing listens there: the kernel answers ICMP port unreachable
    with MavLink.connect("127.0.0.1", port) as gcs:
        for i in range(5):
            gcs.send(command(i))
            time.sleep(0.02)
        assert gcs.recv(0.1) is None
        # Someone starts listening there: the link still sends and receives.
        with MavLink.listen("127.0.0.1", port) as vehicle:
            gcs.send(command(9))
            assert wait_for(vehicle, "COMMAND_LONG", where=lambda m: m.param1 == 9) is not None
            vehicle.send(mavlink.MAVLink_command_ack_message(400, 0, 0, 0, 255, 190))
            assert wait_for(gcs, "COMMAND_ACK") is not None
        assert gcs.stats.rx_errors == 0


def test_recv_match_skips_other_messages(pair):
    vehicle, gcs = pair
    with vehicle.subscribe() as sub:
        gcs.send(HeartbeatFields().to_msg())
        gcs.send(command(4))
        got = sub.recv_match(lambda m: m.get_type() == "COMMAND_LONG", 2.0)
        assert got is not None and got.param1 == 4
        assert sub.recv_match(lambda m: True, 0.05) is None


def test_subscriptions_each_get_every_message(pair):
    vehicle, gcs = pair
    with vehicle.subscribe() as a, vehicle.subscribe() as b:
        gcs.send(command(5))
        assert wait_for(a, "COMMAND_LONG") and wait_for(b, "COMMAND_LONG")
        assert wait_for(vehicle, "COMMAND_LONG")  # the default stream too
    gcs.send(command(6))  # closed subscriptions get nothing more; the default stream does
    assert wait_for(vehicle, "COMMAND_LONG", where=lambda m: m.param1 == 6) is not None
    assert a.recv(0.1) is None and b.recv(0.0) is None


def test_close_joins_threads_and_closes_the_socket():
    before = set(threading.enumerate())
    link = MavLink.listen("127.0.0.1", 0, heartbeat=HeartbeatFields())
    port = link.local_port
    assert set(threading.enumerate()) - before  # its receive and heartbeat threads
    link.close()
    link.close()
    assert link.closed and set(threading.enumerate()) - before == set()
    with MavLink.listen("127.0.0.1", port):  # the port is free again: the socket is closed
        pass
    with pytest.raises(LinkClosedError):
        link.send(command())


@pytest.mark.parametrize(
    "device", ["udp:1.2.3.4:5", "udpin:127.0.0.1", "udpout:127.0.0.1:0", "udpin:x:-3", "tcp:a",
               "serial:/dev/x", "127.0.0.1:14550"])
def test_bad_device_strings_are_named(device):
    with pytest.raises(ValueError, match="link device"):
        MavLink(device)


# -- signing -----------------------------------------------------------------

KEY = signing_key_from_passphrase("correct horse battery staple")


@pytest.fixture
def signed_vehicle():
    link = MavLink.listen("127.0.0.1", 0, source_system=1, source_component=1, signing=SigningConfig(KEY))
    yield link
    link.close()


def test_signed_link_accepts_signed_packets_and_signs_its_own(signed_vehicle):
    gcs = MavLink.connect("127.0.0.1", signed_vehicle.local_port, signing=SigningConfig(KEY))
    try:
        gcs.send(command(1))
        got = wait_for(signed_vehicle, "COMMAND_LONG")
        assert got is not None and got.get_signed()
        signed_vehicle.send(mavlink.MAVLink_command_ack_message(400, 0, 0, 0, 255, 190))
        ack = wait_for(gcs, "COMMAND_ACK")
        assert ack is not None and ack.get_signed()
    finally:
        gcs.close()


def test_signed_vehicle_accepts_only_radio_status_unsigned(signed_vehicle):
    gcs = MavLink.connect("127.0.0.1", signed_vehicle.local_port)  # no signing (like MAVSDK)
    try:
        gcs.send(command(1))
        gcs.send(HeartbeatFields().to_msg())  # must not count as a ground station (failsafe)
        gcs.send(mavlink.MAVLink_radio_status_message(1, 2, 3, 4, 5, 6, 7))
        assert wait_for(signed_vehicle, "RADIO_STATUS") is not None
        seen = []
        while (m := signed_vehicle.recv(0.0)) is not None:
            seen.append(m.get_type())
        assert seen == []  # RADIO_STATUS came last: the rest was dropped, not delayed
        assert signed_vehicle.stats.rx_rejected_signature == 2
    finally:
        gcs.close()


def test_a_signed_gcs_still_reads_an_unsigned_vehicles_heartbeat():
    vehicle = MavLink.listen("127.0.0.1", 0, source_system=1, source_component=1)
    gcs = MavLink.connect("127.0.0.1", vehicle.local_port,
                          signing=SigningConfig(KEY, allow_unsigned_msgids=GCS_UNSIGNED_OK))
    try:
        gcs.send(HeartbeatFields().to_msg())
        assert wait_for(vehicle, "HEARTBEAT") is not None
        vehicle.send(HeartbeatFields(type=mavlink.MAV_TYPE_QUADROTOR).to_msg())
        vehicle.send(command(1))
        assert wait_for(gcs, "HEARTBEAT") is not None
        assert wait_for(gcs, "COMMAND_LONG", 0.3) is None
    finally:
        gcs.close()
        vehicle.close()


def _forged(msg, link_id: int, src: tuple[int, int], timestamp: int) -> bytes:
    """``msg`` signed with a key nobody has, with a chosen stream and timestamp (an attacker's packet)."""
    mav = mavlink.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    mav.signing.secret_key = bytes(32)
    mav.signing.link_id = link_id
    mav.signing.timestamp = timestamp
    mav.signing.sign_outgoing = True
    return bytes(msg.pack(mav))


def test_a_forged_packet_with_a_future_timestamp_does_not_lock_the_real_gcs_out(signed_vehicle):
    gcs = MavLink.connect("127.0.0.1", signed_vehicle.local_port, signing=SigningConfig(KEY, link_id=7))
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        gcs.send(command(1))
        assert wait_for(signed_vehicle, "COMMAND_LONG") is not None
        far_future = gcs.mav.signing.timestamp + 10**12  # ~115 days ahead, 10 us units
        for stream in ((7, (255, 190)), (8, (255, 190))):  # the GCS's own stream and a new one
            raw.sendto(_forged(command(9), stream[0], stream[1], far_future),
                       ("127.0.0.1", signed_vehicle.local_port))
        gcs.send(command(2))
        got = wait_for(signed_vehicle, "COMMAND_LONG")
        assert got is not None and got.param1 == 2
        assert signed_vehicle.stats.rx_rejected_signature == 2
        assert signed_vehicle.signing_key == KEY
    finally:
        raw.close()
        gcs.close()


def test_set_signing_installs_changes_and_removes_a_key():
    vehicle = MavLink.listen("127.0.0.1", 0, source_system=1, source_component=1)
    other = signing_key_from_passphrase("second")
    plain = MavLink.connect("127.0.0.1", vehicle.local_port)
    signed = MavLink.connect("127.0.0.1", vehicle.local_port, signing=SigningConfig(other))
    try:
        assert vehicle.signing_key is None
        plain.send(command(1))
        assert wait_for(vehicle, "COMMAND_LONG", where=lambda m: m.param1 == 1) is not None
        vehicle.set_signing(SigningConfig(other))
        plain.send(command(2))
        signed.send(command(3))
        got = wait_for(vehicle, "COMMAND_LONG")
        assert got is not None and got.param1 == 3 and vehicle.signing_key == other
        vehicle.set_signing(None)
        plain.send(command(4))
        assert wait_for(vehicle, "COMMAND_LONG", where=lambda m: m.param1 == 4) is not None
    finally:
        plain.close()
        signed.close()
        vehicle.close()


def test_signed_link_rejects_a_wrong_key_and_replays(signed_vehicle):
    captured = []
    gcs = MavLink.connect("127.0.0.1", signed_vehicle.local_port, signing=SigningConfig(KEY),
                          on_packet=lambda d, raw, t: captured.append(raw) if d == "tx" else None)
    wrong = MavLink.connect("127.0.0.1", signed_vehicle.local_port,
                            signing=SigningConfig(signing_key_from_passphrase("guess")))
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        gcs.send(command(1))
        assert wait_for(signed_vehicle, "COMMAND_LONG") is not None
        raw.sendto(captured[-1], ("127.0.0.1", signed_vehicle.local_port))  # replay
        wrong.send(command(2))
        gcs.send(command(3))  # proves the link is still fine and the queue is ordered
        got = wait_for(signed_vehicle, "COMMAND_LONG")
        assert got is not None and got.param1 == 3
        assert signed_vehicle.stats.rx_rejected_signature == 2
    finally:
        raw.close()
        gcs.close()
        wrong.close()


def test_signing_key_from_a_passphrase_file_or_the_environment_hashes_as_mavproxy(tmp_path, monkeypatch):
    thirty_two = "abcdefghijklmnopqrstuvwxyz012345"
    (tmp_path / "32.key").write_text(thirty_two + "\n")
    (tmp_path / "32-raw.key").write_text(thirty_two)  # exactly 32 bytes: still a passphrase
    (tmp_path / "pass.key").write_text("my-secret\n")
    mavproxy = hashlib.sha256(thirty_two.encode("ascii")).digest()  # MAVProxy's passphrase_to_key
    assert load_signing_key(path=tmp_path / "32.key") == mavproxy
    assert load_signing_key(path=tmp_path / "32-raw.key") == mavproxy
    assert load_signing_key(path=tmp_path / "pass.key") == signing_key_from_passphrase("my-secret")
    (tmp_path / "words.key").write_text("correct horse battery staple\n")
    words = hashlib.sha256(b"correct horse battery staple").digest()
    assert load_signing_key(path=tmp_path / "words.key") == words
    (tmp_path / "binary.key").write_bytes(bytes(range(128, 160)))
    with pytest.raises(ValueError, match="binary.key: not an ASCII passphrase"):
        load_signing_key(path=tmp_path / "binary.key")
    monkeypatch.setenv("DRONE_SIGNING_KEY", "my-secret")
    assert load_signing_key(env_var="DRONE_SIGNING_KEY") == signing_key_from_passphrase("my-secret")
    monkeypatch.delenv("DRONE_SIGNING_KEY")
    with pytest.raises(ValueError, match="DRONE_SIGNING_KEY"):
        load_signing_key(env_var="DRONE_SIGNING_KEY")
    with pytest.raises(ValueError, match="missing.key"):
        load_signing_key(path=tmp_path / "missing.key")
    with pytest.raises(ValueError, match="32 bytes"):
        SigningConfig(b"short")


def test_new_peers_arriving_while_the_listener_sends_do_not_break_it():
    vehicle = MavLink.listen("127.0.0.1", 0, source_system=1, source_component=1)
    errors: list[BaseException] = []
    stop = threading.Event()

    def send_forever():
        while not stop.is_set():
            try:
                vehicle.send(HeartbeatFields().to_msg())
            except BaseException as e:  # the failure: "Set changed size during iteration"
                errors.append(e)
                return

    sender = threading.Thread(target=send_forever, daemon=True)
    sender.start()
    peers = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(200)]
    try:
        hb = bytes(HeartbeatFields().to_msg().pack(mavlink.MAVLink(None, srcSystem=255, srcComponent=190)))
        for p in peers:
            p.sendto(hb, ("127.0.0.1", vehicle.local_port))
        deadline = time.monotonic() + 5
        while len(vehicle.peers) < len(peers) and time.monotonic() < deadline and not errors:
            time.sleep(0.01)
    finally:
        stop.set()
        sender.join(2)
        for p in peers:
            p.close()
        vehicle.close()
    assert errors == []
    assert vehicle.stats.rx_errors == 0


@pytest.mark.parametrize("text, kind, port", [
    ("udpout:127.0.0.1:14550", "udpout", 14550), ("udpin:0.0.0.0:0", "udpin", 0),
    ("tcp:127.0.0.1:5760", "tcp", 5760)])
def test_one_address_parser_takes_pymavlinks_forms(text, kind, port):
    a = parse_address(text)
    assert (a.kind, a.port, str(a)) == (kind, port, text)


@pytest.mark.parametrize("text, message", [
    ("udp:127.0.0.1:14550", "ambiguous"), ("127.0.0.1:14550", "ambiguous"), ("tcpin:1.2.3.4:5", "ambiguous"),
    ("serial:/dev/ttyUSB0", "expected udpout:HOST:PORT, udpin:HOST:PORT, tcp:HOST:PORT"),
    ("tcp:127.0.0.1:0", "port 0 outside 1..65535"), ("tcp:127.0.0.1:x", "port 'x' is not a number"),
    ("tcp:no.such.host.invalid:5760", "unknown host")])
def test_every_other_address_is_refused_naming_what_is_wrong(text, message):
    with pytest.raises(ValueError, match=message):
        parse_address(text, resolve=True)


def test_a_tcp_link_parses_frames_split_across_reads_and_sees_the_peer_hang_up():
    """ArduPilot SITL serves MAVLink on TCP: a byte stream, not one packet per datagram."""
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    port = server.getsockname()[1]
    vehicle = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    vehicle.robust_parsing = True
    frames = b"".join(mavlink.MAVLink_heartbeat_message(2, 3, 81, i, 3, 3).pack(vehicle) for i in range(3))

    def serve():
        conn, _ = server.accept()
        with conn:
            for i in range(0, len(frames), 7):  # 7-byte pieces: every frame split
                conn.sendall(frames[i:i + 7])
                time.sleep(0.005)
            time.sleep(0.2)

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    try:
        with MavLink(f"tcp:127.0.0.1:{port}") as link:
            got = [link.recv(2.0) for _ in range(3)]
            assert [m.custom_mode for m in got if m is not None] == [0, 1, 2]
            t.join(5.0)
            deadline = time.monotonic() + 3.0
            while not link.peer_closed and time.monotonic() < deadline:
                time.sleep(0.05)
            assert link.peer_closed
            assert link.stats.rx_bad == 0
    finally:
        server.close()
