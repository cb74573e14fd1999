"""The sitl in ArduPilot fidelity mode, and the GCS that flies it as it would fly a real ArduCopter."""

from __future__ import annotations

import json
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.cli import main
from gcs.flight.fly import GroundStation, LinkConfig
from gcs.flight.sitl_launcher import SitlLauncher
from protocol.command import send_command
from protocol.link import GCS_HEARTBEAT, MavLink
from protocol.wpl import read_wpl

from .conftest import FIVE_BALCONIES, running_sitl

pytestmark = pytest.mark.slow  # real flights against a sitl

M = mavlink
FIDELITY = "--ardupilot-fidelity"


@pytest.fixture(scope="module")
def fidelity_port(tmp_path_factory):
    with running_sitl(tmp_path_factory.mktemp("fidelity") / "sitl.log", FIDELITY) as sitl:
        yield sitl.port


def _types_for(link: MavLink, seconds: float, until: str | None = None) -> set[str]:
    """Message types from the vehicle for ``seconds`` (or until ``until`` arrives)."""
    end, seen = time.monotonic() + seconds, set()
    while time.monotonic() < end and until not in seen:
        m = link.recv(0.05)
        if m is not None and m.get_srcSystem() == 1:
            seen.add(m.get_type())
    return seen


@pytest.mark.timeout(180)  # a cold sitl compiles its fast loop first (~60 s at load 15)
def test_nothing_is_streamed_until_asked_and_extended_sys_state_only_by_interval(fidelity_port):
    with MavLink.connect("127.0.0.1", fidelity_port, heartbeat=GCS_HEARTBEAT) as link:
        seen = _types_for(link, 2.0)
        assert "HEARTBEAT" in seen
        assert not seen & {"SYS_STATUS", "BATTERY_STATUS", "ATTITUDE", "VFR_HUD", "EXTENDED_SYS_STATE"}
        link.send(M.MAVLink_request_data_stream_message(1, 1, M.MAV_DATA_STREAM_EXTRA3, 2, 1))
        assert "BATTERY_STATUS" in _types_for(link, 10.0, until="BATTERY_STATUS")
        assert "EXTENDED_SYS_STATE" not in _types_for(link, 2.0)  # not in Copter's EXTRA3
        assert send_command(link, 1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL,
                            M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 500_000) == M.MAV_RESULT_ACCEPTED
        assert "EXTENDED_SYS_STATE" in _types_for(link, 10.0, until="EXTENDED_SYS_STATE")


@pytest.mark.timeout(180)
def test_read_back_is_arducopter_s_and_the_gcs_accepts_it_naming_the_changes(five_plan, fidelity_port):
    items = read_wpl(five_plan / "mission.waypoints")
    with GroundStation(LinkConfig(f"udpout:127.0.0.1:{fidelity_port}")) as gs:
        gs.wait_vehicle()
        check = gs.upload_and_verify(items)
        assert check.ok
        text = "\n".join(check.notes)
        assert "item 0 read back as the vehicle's home" in text
        assert "NAV_WAYPOINT acceptance radius not kept by ArduCopter" in text
        # a legacy MISSION_REQUEST gets a float MISSION_ITEM (degrees), as from ArduPilot
        with gs.link.subscribe() as sub:
            gs.link.send(M.MAVLink_mission_request_message(1, 1, 2, 0))
            reply = sub.recv_match(lambda m: m.get_type() in ("MISSION_ITEM", "MISSION_ITEM_INT"), 3.0)
    assert reply is not None and reply.get_type() == "MISSION_ITEM" and reply.seq == 2
    assert reply.x == pytest.approx(items[2].x * 1e-7, abs=1e-6)


@pytest.mark.timeout(180)
def test_gcs_fly_delivers_five_parcels_against_the_fidelity_sitl(tmp_path, capsys):
    extra = (FIDELITY, "--telemetry-wall-hz", "100")
    with SitlLauncher(FIVE_BALCONIES, tmp_path / "sitl.log", speedup="max", seed=1, extra_args=extra) as sitl:
        code = main(["fly", str(FIVE_BALCONIES), "--connect", f"udpout:127.0.0.1:{sitl.port}",
                     "--out", str(tmp_path / "fly"), "--json", "--flight-timeout", "150"])
    out, err = capsys.readouterr()
    assert code == 0, err[-3000:]
    report = json.loads(out[:out.rindex("}") + 1])
    assert report["parcels_planned"] == 5 and report["parcels_delivered"] == 5
    assert report["collisions"] == 0 and report["landed"] and report["success"]
    assert report["mission_completed"]
    assert "read-back: item 0 read back as the vehicle's home" in err
