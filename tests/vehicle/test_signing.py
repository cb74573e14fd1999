"""MAVLink 2 signing on a real ``sitl`` process: MAVProxy's ``signing setup``, forged packets,
unsigned heartbeats on a signed link."""

from __future__ import annotations

import socket
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.command import CommandTimeoutError, send_command
from protocol.link import GCS_HEARTBEAT, MavLink, SigningConfig, load_signing_key

from .conftest import SitlProc
from .test_real_clients import CLIENT_SPEEDUP, MavProxy, _until

M = mavlink


def _forged_command(link_id: int, timestamp: int) -> bytes:
    """A COMMAND_LONG from 255/190 with a garbage signature (no key) and a chosen stream timestamp."""
    mav = M.MAVLink(None, srcSystem=255, srcComponent=190)
    mav.signing.secret_key = bytes(32)
    mav.signing.link_id = link_id
    mav.signing.timestamp = timestamp
    mav.signing.sign_outgoing = True
    return bytes(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
                 .pack(mav))


def _texts(link: MavLink, pattern: str, timeout_s: float):
    deadline = time.monotonic() + timeout_s
    while (left := deadline - time.monotonic()) > 0:
        m = link.recv(min(left, 0.2))
        if m is not None and m.get_type() == "STATUSTEXT" and pattern in m.text:
            return m
    return None


@pytest.mark.slow
@pytest.mark.timeout(90)
def test_mavproxy_signing_setup_installs_its_key_on_the_vehicle(city_file, tmp_path):
    (tmp_path / "passphrase").write_text("drone-delivery-test\n")
    key = load_signing_key(path=tmp_path / "passphrase")  # what sitl/gcs --signing-key FILE read
    with SitlProc(city_file(), speedup=CLIENT_SPEEDUP) as s:
        mp = MavProxy(s.port, tmp_path)
        try:
            assert _until(lambda: mp.saw("Detected vehicle 1:1"), 30), mp.lines[-20:]
            mp.type("signing setup drone-delivery-test")
            assert s.wait_line(r"INFO: Signing key installed", 10), (mp.lines[-10:], s.lines[-10:])
            with MavLink.connect("127.0.0.1", s.port, heartbeat=GCS_HEARTBEAT) as plain:
                with pytest.raises(CommandTimeoutError):
                    send_command(plain, 1, 1, M.MAV_CMD_GET_HOME_POSITION, timeout_s=0.5, retries=1)
            with MavLink.connect("127.0.0.1", s.port, signing=SigningConfig(key)) as signed:
                assert send_command(signed, 1, 1, M.MAV_CMD_GET_HOME_POSITION) == M.MAV_RESULT_ACCEPTED
            mp.type("mode guided")  # MAVProxy signs with the same key from now on
            assert _until(lambda: mp.saw("DO_SET_MODE: ACCEPTED") or mp.saw("GUIDED>"), 10), mp.lines[-10:]
        finally:
            mp.stop()


@pytest.mark.slow
@pytest.mark.timeout(90)
def test_signed_vehicle_ignores_forged_packets_and_unsigned_heartbeats(city_file, tmp_path):
    (tmp_path / "passphrase").write_text("another-test-pass")
    key = load_signing_key(path=tmp_path / "passphrase")
    with SitlProc(city_file(), "--signing-key", str(tmp_path / "passphrase"), speedup=CLIENT_SPEEDUP) as s:
        gcs = MavLink.connect("127.0.0.1", s.port, heartbeat=GCS_HEARTBEAT,
                              signing=SigningConfig(key, link_id=7))
        raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            assert send_command(gcs, 1, 1, M.MAV_CMD_GET_HOME_POSITION) == M.MAV_RESULT_ACCEPTED
            # One forged packet on the GCS's own stream, far in the future: it must not lock it out.
            raw.sendto(_forged_command(7, gcs.mav.signing.timestamp + 10**12), ("127.0.0.1", s.port))
            time.sleep(0.2)
            assert send_command(gcs, 1, 1, M.MAV_CMD_GET_HOME_POSITION) == M.MAV_RESULT_ACCEPTED

            # Fly, then let only unsigned heartbeats arrive: the link-loss failsafe must still trigger.
            deadline = time.monotonic() + 30
            while send_command(gcs, 1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != M.MAV_RESULT_ACCEPTED:
                assert time.monotonic() < deadline, "never armed"
                time.sleep(0.5)
            assert send_command(gcs, 1, 1, M.MAV_CMD_DO_SET_MODE, 1 | 128, 4) == M.MAV_RESULT_ACCEPTED
            takeoff = send_command(gcs, 1, 1, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5)
            assert takeoff == M.MAV_RESULT_ACCEPTED
            with MavLink.connect("127.0.0.1", s.port, heartbeat=GCS_HEARTBEAT):  # unsigned, 1 Hz
                gcs.close()
                with MavLink.connect("127.0.0.1", s.port, signing=SigningConfig(key)) as listener:
                    listener.send(M.MAVLink_radio_status_message(200, 200, 100, 0, 0, 0, 0))
                    assert _texts(listener, "GCS failsafe", 15) is not None, s.lines[-10:]
        finally:
            raw.close()
            gcs.close()
