"""The give-way commands against a real ``sitl``: a paused AUTO mission goes GUIDED to a point
straight above (``MAV_CMD_DO_REPOSITION`` as COMMAND_INT, the flier's "reposition") and resumes its
mission at its current item when set back to AUTO (the flier's "auto"), as an operator does in QGC."""

from __future__ import annotations

import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.flight.fly import (
    MODE_AUTO,
    MODE_GUIDED,
    GroundStation,
    LinkConfig,
    arm_with_position,
    wait_position,
)
from gcs.logs.report import FlightRecorder
from gcs.mission.builder import FRAME
from protocol.mission_items import MissionItem
from protocol.scenario import load_scenario

from .conftest import FIVE_BALCONIES, running_sitl

pytestmark = pytest.mark.slow


def _until(gs, rec, cond, timeout_s: float, what: str) -> None:
    end = time.monotonic() + timeout_s
    while not cond():
        assert time.monotonic() < end, f"timed out waiting for {what}"
        gs.pump(rec, 0.05)
        gs.keep_link()


@pytest.mark.timeout(120)
def test_a_paused_mission_repositions_straight_up_and_resumes_in_auto(tmp_path):
    scenario = load_scenario(FIVE_BALCONIES)
    home = scenario.home
    truck = np.asarray(scenario.truck.position_m, float)

    def item(seq, cmd, up_m, current=0):
        lat, lon, alt = home.to_int(truck + [0.0, 0.0, up_m])
        return MissionItem(seq=seq, command=cmd, frame=FRAME, current=current, x=lat, y=lon, z=float(alt))

    items = [item(0, mavlink.MAV_CMD_NAV_WAYPOINT, 0.0, current=1),
             item(1, mavlink.MAV_CMD_NAV_TAKEOFF, 10.0),
             item(2, mavlink.MAV_CMD_NAV_WAYPOINT, 60.0), item(3, mavlink.MAV_CMD_NAV_WAYPOINT, 20.0)]
    with running_sitl(tmp_path / "sitl.log", speedup="10") as sitl:
        with GroundStation(LinkConfig(f"udpout:127.0.0.1:{sitl.port}"), tmp_path / "g.tlog") as gs:
            gs.wait_vehicle()
            gs.request_streams()
            gs.upload_and_verify(items)
            rec = FlightRecorder(origin=home)
            deadline = time.monotonic() + 40
            wait_position(gs, rec, deadline, lambda s: None)
            arm_with_position(gs, rec, deadline, lambda s: None)
            gs.set_mode(MODE_AUTO)
            gs.mission_start()
            z = lambda: rec.track[-1].position_m[2] - truck[2] if rec.track else 0.0  # noqa: E731
            _until(gs, rec, lambda: z() > 25.0, 60, "the climb to item 2")
            gs.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 0.0, what="pause")
            gs.pump(rec, 1.0)
            stand = np.asarray(rec.track[-1].position_m, float)
            target = stand + [0.0, 0.0, 10.0]
            lat, lon, alt = home.to_int(target)
            gs.command(mavlink.MAV_CMD_DO_REPOSITION, -1.0,
                       float(mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE),
                       0.0, float("nan"), lat, lon, alt, what="reposition", use_int=True)
            _until(gs, rec, lambda: rec.mode == MODE_GUIDED, 10, "GUIDED")
            _until(gs, rec, lambda: abs(z() - (target[2] - truck[2])) < 1.0, 30, "the give-way point")
            gs.pump(rec, 2.0)
            here = np.asarray(rec.track[-1].position_m, float)
            assert np.linalg.norm(here - target) < 1.5  # holds there
            assert 2 not in rec.reached  # the mission waits
            gs.set_mode(MODE_AUTO)
            _until(gs, rec, lambda: 3 in rec.reached, 60, "the mission's last item")
            assert rec.mode == MODE_AUTO and 2 in rec.reached and rec.reached[2] < rec.reached[3]
