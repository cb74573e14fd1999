"""MAVProxy, unmodified, on a running ``sitl``: ``guided`` after a takeoff (DO_REPOSITION and the
current = 2 mission item), a chunked STATUSTEXT, ``wp changealt`` and ``wp move`` on a flying mission
(MISSION_WRITE_PARTIAL_LIST), an invalid edit refused in flight."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.mission_client import download_mission

from .conftest import HOME, SitlProc
from .test_real_clients import CLIENT_SPEEDUP, MavProxy, Monitor, _until, write_wpl

pytestmark = pytest.mark.slow  # a real MAVProxy flying a sitl

M = mavlink


class FlightLog(Monitor):
    """Monitor plus the position at each MISSION_ITEM_REACHED and the MISSION_ACKs MAVProxy got."""

    def __init__(self, port: int):
        self.at_reached: dict[int, object] = {}
        super().__init__(port)

    def on_reached(self, seq: int) -> None:
        self.at_reached.setdefault(seq, self.pos)

    def enu(self) -> np.ndarray:
        return HOME.from_int(self.pos.lat, self.pos.lon, self.pos.relative_alt / 1000.0)


def _acks(mp: MavProxy, result: str) -> int:
    return sum(f"Got MISSION_ACK: TYPE_MISSION: {result}" in line for line in mp.lines)


@pytest.mark.timeout(120)
def test_mavproxy_guided_flies_to_the_point_after_takeoff(city_file, tmp_path):
    with SitlProc(city_file(), speedup=CLIENT_SPEEDUP) as s:
        mon = FlightLog(s.port)
        mp = MavProxy(s.port, tmp_path)
        try:
            assert _until(lambda: mp.saw("Detected vehicle 1:1"), 30), mp.lines[-20:]
            assert _until(lambda: mon.armable, 30)
            mp.type("mode guided")
            assert _until(lambda: mon.hb is not None and mon.hb.custom_mode == 4, 10), mp.lines[-10:]
            mp.type("arm throttle")
            assert _until(lambda: mp.saw("ARMED"), 10), mp.lines[-20:]
            mp.type("takeoff 10")
            assert _until(lambda: mon.pos is not None and mon.pos.relative_alt > 9500, 30), mp.lines[-10:]
            # MAVProxy's default "guided" is DO_REPOSITION (COMMAND_INT, frame above home) ...
            goal = np.array([-30.0, 25.0, 12.0 + 1.0])  # 12 m above home (the truck pad, 1 m up)
            g = HOME.to_geodetic(goal)
            mp.type(f"guided {g.lat_deg:.7f} {g.lon_deg:.7f} 12")
            assert _until(lambda: mp.saw("DO_REPOSITION: ACCEPTED"), 10), mp.lines[-10:]
            assert _until(lambda: np.linalg.norm(mon.enu() - goal) < 1.0, 40), (mon.enu(), s.lines[-10:])
            # ... and with guided_use_reposition off, the current = 2 MISSION_ITEM_INT QGC also sends.
            mp.type("set guided_use_reposition 0")
            goal = np.array([-10.0, -30.0, 8.0 + 1.0])
            g = HOME.to_geodetic(goal)
            mp.type(f"guided {g.lat_deg:.7f} {g.lon_deg:.7f} 8")
            assert _until(lambda: _acks(mp, "ACCEPTED") >= 1, 10), mp.lines[-10:]
            assert _until(lambda: np.linalg.norm(mon.enu() - goal) < 1.0, 40), (mon.enu(), s.lines[-10:])
            assert mon.hb.custom_mode == 4 and mon.hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
            # A refusal longer than one STATUSTEXT: MAVProxy reassembles the MAVLink 2 chunks. (It
            # fetched the parameters while the vehicle flew.)
            fetched = re.compile(r"^Received \d+ parameters")
            assert _until(lambda: any(fetched.match(x) for x in mp.lines), 20), mp.lines[-8:]
            mp.type("param set FS_GCS_TIMEOUT -3")
            refusal = "AP: PARAM_SET refused: FS_GCS_TIMEOUT = -3: outside [0.5, 120]"
            assert _until(lambda: mp.saw(refusal), 10), mp.lines[-8:]
        finally:
            mp.stop()
            mon.close()


@pytest.mark.timeout(150)
def test_mavproxy_wp_changealt_and_move_edit_the_flying_mission(city_file, tmp_path):
    wpl = tmp_path / "mission.waypoints"
    write_wpl(wpl)
    with SitlProc(city_file(), speedup=CLIENT_SPEEDUP) as s:
        mon = FlightLog(s.port)
        mp = MavProxy(s.port, tmp_path)
        try:
            assert _until(lambda: mp.saw("Detected vehicle 1:1"), 30), mp.lines[-20:]
            mp.type(f"wp load {wpl}")
            assert _until(lambda: _acks(mp, "ACCEPTED") >= 1, 20), mp.lines[-20:]
            assert _until(lambda: mon.armable, 30)
            mp.type("arm throttle")
            assert _until(lambda: mp.saw("ARMED"), 10), mp.lines[-20:]
            mp.type("mode auto")
            assert _until(lambda: 1 in mon.reached, 30), s.lines[-10:]  # took off, flying to item 2

            mp.type("wp changealt 3 13")  # the balcony waypoint, 10 m -> 13 m above home
            assert _until(lambda: _acks(mp, "ACCEPTED") >= 2, 10), mp.lines[-10:]
            moved = HOME.to_geodetic((4.0, 6.0, 0.0))  # the way back, (0, 0) -> (4, 6)
            mp.type(f"click {moved.lat_deg:.7f} {moved.lon_deg:.7f}")
            mp.type("wp move 5")
            assert _until(lambda: _acks(mp, "ACCEPTED") >= 3, 10), mp.lines[-10:]
            mp.type("wp changealt 5 nan")  # an invalid edit: refused, the mission flies on unchanged
            assert _until(lambda: _acks(mp, "INVALID_PARAM7") >= 1, 10), mp.lines[-10:]

            items = download_mission(mon.link, target_system=1, target_component=1)
            assert items[3].z == pytest.approx(13.0) and items[5].z == pytest.approx(11.0)
            assert (items[5].x, items[5].y) == (round(moved.lat_deg * 1e7), round(moved.lon_deg * 1e7))
            assert _until(lambda: 3 in mon.at_reached, 60), s.lines[-10:]
            assert mon.at_reached[3].relative_alt / 1000.0 == pytest.approx(13.0, abs=0.5)
            assert _until(lambda: 5 in mon.at_reached, 60), s.lines[-10:]
            p5 = HOME.from_int(mon.at_reached[5].lat, mon.at_reached[5].lon, 0.0)
            # Reached inside its 2 m acceptance radius (the last position seen can be ~1 m older),
            # far from where item 5 was before the move.
            assert math.hypot(p5[0] - 4.0, p5[1] - 6.0) < 3.5 and math.hypot(p5[0], p5[1]) > 6.0
            assert _until(mon.landed_on_truck, 60), s.lines[-10:]
        finally:
            mp.stop()
            mon.close()
