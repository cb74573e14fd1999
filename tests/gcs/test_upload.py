"""Upload + verify against a real ``sitl`` process; rejection, refusal and silence are clear errors."""

from __future__ import annotations

import dataclasses
import socket
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.flight.fly import (
    MODE_AUTO,
    MODE_RTL,
    GroundStation,
    LinkConfig,
    VehicleError,
    arm_with_position,
    wait_battery,
    wait_position,
)
from gcs.logs.report import FlightRecorder
from gcs.logs.tlog import read_tlog
from protocol.mission_client import download_mission
from protocol.scenario import load_scenario
from protocol.wpl import read_wpl

from .conftest import FIVE_BALCONIES, running_sitl


@pytest.fixture(scope="module")
def items(five_plan):
    return read_wpl(five_plan / "mission.waypoints")


@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
def test_upload_verifies_by_download_and_is_logged(tmp_path, items, sitl_port):
    with GroundStation(LinkConfig(f"udpout:127.0.0.1:{sitl_port}"), tmp_path / "u.tlog") as gs:
        v = gs.wait_vehicle()
        assert (v.system_id, v.component_id, v.signs) == (1, 1, False)
        seen = []
        gs.upload_and_verify(items, progress=lambda i, n: seen.append((i, n)))
    assert seen[-1] == (len(items), len(items))
    # a second, independent station reads the same mission back from the vehicle
    with GroundStation(LinkConfig(f"udpout:127.0.0.1:{sitl_port}")) as gs2:
        gs2.wait_vehicle()
        stored = download_mission(gs2.link, target_system=1, target_component=1)
    assert [(it.command, it.x, it.y) for it in stored] == [(it.command, it.x, it.y) for it in items]
    log = read_tlog(tmp_path / "u.tlog")
    assert log.complete
    sent = [m for m in log.messages if m.get_type() == "MISSION_ITEM_INT" and m.get_srcSystem() == 255]
    back = [m for m in log.messages if m.get_type() == "MISSION_ITEM_INT" and m.get_srcSystem() == 1]
    assert len(sent) >= len(items) and len(back) >= len(items)
    assert log.messages[0].get_type() == "HEARTBEAT" and log.messages[0].get_srcSystem() == 255


@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
def test_unsupported_frame_is_rejected_with_the_vehicle_reason(items, sitl_port):
    # a NAV_WAYPOINT in a local frame: the vehicle takes global positions only
    k = next(i for i, it in enumerate(items) if it.command == mavlink.MAV_CMD_NAV_WAYPOINT and i > 1)
    bad = list(items)
    bad[k] = dataclasses.replace(items[k], frame=mavlink.MAV_FRAME_LOCAL_NED)
    with GroundStation(LinkConfig(f"udpout:127.0.0.1:{sitl_port}")) as gs:
        gs.wait_vehicle()
        with pytest.raises(VehicleError, match="vehicle rejected mission: MAV_MISSION_UNSUPPORTED_FRAME"):
            gs.upload_and_verify(bad)


@pytest.mark.slow
@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
def test_refused_arming_names_the_result_and_the_vehicle_text(tmp_path):
    # a fresh vehicle in AUTO with no mission refuses to arm and says why in a STATUSTEXT
    with running_sitl(tmp_path / "sitl.log") as sitl:
        with GroundStation(LinkConfig(f"udpout:127.0.0.1:{sitl.port}")) as gs:
            gs.wait_vehicle()
            gs.set_mode(MODE_AUTO)
            with pytest.raises(VehicleError, match=r"refused arming: MAV_RESULT_FAILED \(PreArm: "):
                gs.arm()


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_a_vehicle_left_in_rtl_is_armed_from_guided(tmp_path):
    # what a failsafe that ended the previous sortie leaves: disarmed on the pad in RTL
    with running_sitl(tmp_path / "sitl.log") as sitl:
        with GroundStation(LinkConfig(f"udpout:127.0.0.1:{sitl.port}")) as gs:
            gs.wait_vehicle()
            gs.set_mode(MODE_RTL)
            with pytest.raises(VehicleError, match="cannot arm in RTL"):
                gs.arm()
            rec = FlightRecorder(origin=load_scenario(FIVE_BALCONIES).home)
            deadline = time.monotonic() + 30
            while rec.mode != MODE_RTL and time.monotonic() < deadline:
                gs.pump(rec, 0.1)
            said: list[str] = []
            wait_position(gs, rec, deadline, said.append)
            arm_with_position(gs, rec, deadline, said.append)
            assert said[-3:] == ["GUIDED (a mode that needs a position)", "arming", "armed"]


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_the_battery_is_asked_for_before_arming_when_its_stream_is_silent(tmp_path):
    # a fast sitl thins BATTERY_STATUS to one in many simulated seconds; here it is switched off:
    # the energy baseline before take-off is asked for (MAV_CMD_REQUEST_MESSAGE), not waited for
    with running_sitl(tmp_path / "sitl.log") as sitl:
        with GroundStation(LinkConfig(f"udpout:127.0.0.1:{sitl.port}")) as gs:
            gs.wait_vehicle()
            gs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, float(mavlink.MAVLINK_MSG_ID_BATTERY_STATUS),
                       -1.0, what="battery stream off")
            drain = FlightRecorder(origin=load_scenario(FIVE_BALCONIES).home)
            gs.pump(drain, 0.5)
            rec = FlightRecorder(origin=drain.origin)
            gs.pump(rec, 1.0)
            assert not rec.battery  # the stream is off
            said: list[str] = []
            assert wait_battery(gs, rec, said.append)
            assert rec.battery and said == []


@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
def test_silent_vehicle_is_a_bounded_wait():
    # a socket that never answers: bind one and keep it quiet
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    try:
        t0 = time.monotonic()
        with GroundStation(LinkConfig(f"udpout:127.0.0.1:{s.getsockname()[1]}",
                                      heartbeat_timeout_s=1.0)) as gs:
            with pytest.raises(VehicleError, match="no vehicle HEARTBEAT .* within 1 s"):
                gs.wait_vehicle()
        assert time.monotonic() - t0 < 5.0
    finally:
        s.close()


@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
@pytest.mark.slow
def test_vehicle_silent_mid_transfer_is_a_bounded_error(items):
    """Total silence after the HEARTBEAT: only the fake vehicle can be made to do that."""
    from .fake_vehicle import FakeVehicle

    with FakeVehicle(answer_missions=False) as veh:
        with GroundStation(LinkConfig(f"udpout:127.0.0.1:{veh.port}", transfer_stall_s=0.5,
                                      boot_wait_s=0.0)) as gs:
            gs.wait_vehicle()
            t0 = time.monotonic()
            with pytest.raises(VehicleError, match=r"no answer from vehicle for 0.5 s \(waiting for "
                               r"MISSION_REQUEST_INT 0; \d+ re-sends\)"):
                gs.upload_and_verify(items)
            assert time.monotonic() - t0 < 2.0  # no answer at all: not started again
        # With a boot wait, silence is asked again for that long, then it is final and says so.
        with GroundStation(LinkConfig(f"udpout:127.0.0.1:{veh.port}", transfer_stall_s=0.5,
                                      boot_wait_s=1.5)) as gs:
            gs.wait_vehicle()
            t0 = time.monotonic()
            told: list[str] = []
            with pytest.raises(VehicleError, match=r"never became ready"):
                gs.upload_and_verify(items, notify=told.append)
            assert 1.0 <= time.monotonic() - t0 < 3.5
            assert any("may still be booting" in t for t in told)
