"""The vehicle node and parameters, pure: messages in -> messages out."""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.messages import BatterySample, Estimate, GpsSample
from autopilot.node import NodeConfig, Snapshot, VehicleNode
from autopilot.params import VEHICLE_PARAMS, ParamError, ParamServer, ParamSpec, ParamStore
from autopilot.requests import ArmRequest
from protocol.scenario import scenario_from_dict

from .conftest import small_city
from .kinematic import ORIGIN, delivery_mission, make_commander

M = mavlink


def _msg(m, src=(255, 190)):
    """Pack and parse, so the message carries a sender like one off the wire."""
    mav = M.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    mav.robust_parsing = True
    return mav.parse_buffer(m.pack(mav))[0]


def _node():
    c = make_commander()
    return VehicleNode(c, ParamStore(VEHICLE_PARAMS), ORIGIN), c


def _snap(t=10.0, yaw=0.0, pos=(100.0, 200.0, 30.0), vel=(1.0, 2.0, 3.0)):
    q = np.array([math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
    est = Estimate(t, np.array(pos), np.array(vel), q, np.array([0.1, 0.2, 0.3]), 0.1, True)
    gps = GpsSample(t, np.array(pos), np.array(vel))
    return Snapshot(t, est, gps, BatterySample(t, 16.0, 5.0, 80.0, 100.0, 3600.0), 40.0)


def test_heartbeat_identity_and_armed_bit():
    node, c = _node()
    hb = node.heartbeat()
    assert (hb.type, hb.autopilot, hb.custom_mode) == (M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA, 5)
    assert hb.base_mode == M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert c.request(ArmRequest(True, estimate=_snap().estimate, battery_pct=100.0)).ok
    assert node.heartbeat().base_mode == M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_SAFETY_ARMED


def test_telemetry_is_the_estimate_in_ned_frd_and_wgs84():
    node, _ = _node()
    s = _snap(yaw=0.0)  # facing east
    node.tick(s, 0.0)
    g = node.messages.global_position_int(s)
    assert (g.vx, g.vy, g.vz) == (200, 100, -300)  # north, east, down in cm/s
    assert g.relative_alt == 30000 and g.hdg == 9000
    p = ORIGIN.from_int(g.lat, g.lon, 30.0)
    assert np.allclose(p, [100, 200, 30], atol=0.01)
    a = node.messages.attitude(s)
    assert a.yaw == pytest.approx(math.pi / 2) and a.roll == pytest.approx(0) and a.pitch == pytest.approx(0)
    assert (a.rollspeed, a.pitchspeed, a.yawspeed) == pytest.approx((0.1, -0.2, -0.3))
    lp = node.messages.local_position_ned(s)
    assert (lp.x, lp.y, lp.z, lp.vz) == pytest.approx((200, 100, -30, -3))


def test_streams_follow_set_message_interval_and_the_wall_cap():
    def count(wall_step):
        node, _ = _node()
        node.handle(_msg(M.MAVLink_command_long_message(
            1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, M.MAVLINK_MSG_ID_ATTITUDE, 500000, 0, 0, 0, 0, 0)), 0, 0)
        n = 0
        for k in range(500):  # 10 s of ticks at 50 Hz
            t = 0.02 * k
            n += sum(m.get_type() == "ATTITUDE" for m in node.tick(_snap(t=t), wall_step * k))
        return n

    assert count(1.0) == pytest.approx(20, abs=1)  # 2 Hz of simulated time
    assert count(0.001) <= 1 + 500 * 0.001 * 25  # 25 Hz of wall time at most (a 50x simulation)


def test_command_ack_addressed_to_the_asker_and_unsupported_for_unknown():
    node, _ = _node()
    out = node.handle(_msg(M.MAVLink_command_long_message(1, 0, 31999, 0, 0, 0, 0, 0, 0, 0, 0),
                           src=(245, 190)), 0, 0)
    ack = out[0]
    assert ack.get_type() == "COMMAND_ACK" and ack.result == M.MAV_RESULT_UNSUPPORTED
    assert (ack.target_system, ack.target_component, ack.command) == (245, 190, 31999)


def _upload(node, items):
    """The mission protocol by hand; returns the vehicle's MISSION_ACK."""
    out = node.handle(_msg(M.MAVLink_mission_count_message(1, 1, len(items), 0)), 0, 0.0)
    for it in items:
        assert out[-1].get_type() == "MISSION_REQUEST_INT" and out[-1].seq == it.seq
        out = node.handle(_msg(it.to_msg(1, 1)), 0, 0.1)
        if out and out[-1].get_type() == "MISSION_ACK":
            return out[-1]
    raise AssertionError("no MISSION_ACK")


def test_mission_upload_rejects_an_unsupported_command_with_its_result():
    node, c = _node()
    items = delivery_mission()
    items[2] = dataclasses.replace(items[2], command=M.MAV_CMD_NAV_LOITER_TURNS)
    assert _upload(node, items).type == M.MAV_MISSION_UNSUPPORTED
    assert not c.mission_status.valid  # nothing stored
    assert _upload(node, delivery_mission()).type == M.MAV_MISSION_ACCEPTED
    assert c.mission_status.valid and c.mission_status.total == 6


def test_mission_set_current_is_answered_with_mission_current():
    node, c = _node()
    _upload(node, delivery_mission())
    out = node.handle(_msg(M.MAVLink_mission_set_current_message(1, 1, 3)), 0, 0)
    assert out[0].get_type() == "MISSION_CURRENT" and out[0].seq == 3 and c.mission_status.seq == 3


def test_param_store_types_ranges_and_protocol_indices():
    store = ParamStore([ParamSpec("A_INT", 1, 0, 3, integer=True), ParamSpec("B_FLOAT", 0.5, 0, 1)])
    server = ParamServer(store)
    out = server.handle(_msg(M.MAVLink_param_request_list_message(1, 1)))
    assert [(m.param_id, m.param_index, m.param_count, m.param_type) for m in out] == [
        ("A_INT", 0, 2, M.MAV_PARAM_TYPE_INT32), ("B_FLOAT", 1, 2, M.MAV_PARAM_TYPE_REAL32)]
    out = server.handle(_msg(M.MAVLink_param_request_read_message(1, 1, b"", 1)))
    assert out[0].param_id == "B_FLOAT"
    out = server.handle(_msg(M.MAVLink_param_set_message(1, 1, b"A_INT", 2.5, M.MAV_PARAM_TYPE_INT32)))
    assert out[0].param_value == 1 and "integer" in out[1].text
    out = server.handle(_msg(M.MAVLink_param_set_message(1, 1, b"NOPE", 1, M.MAV_PARAM_TYPE_REAL32)))
    assert "unknown parameter NOPE" in out[0].text
    with pytest.raises(ParamError, match="outside"):
        store.set("B_FLOAT", 2.0)
    with pytest.raises(ParamError, match="16"):
        ParamSpec("THIS_NAME_IS_TOO_LONG", 0, 0, 1)


@pytest.mark.timeout(60)
def test_gains_and_failsafe_params_reach_the_controller_and_commander():
    from sitl.process import Vehicle

    v = Vehicle(scenario_from_dict(small_city()))
    ap = v.autopilot
    v.set_param("PSC_POSXY_P", 1.7)
    assert ap.inner.controller.gains.pos_xy_p == 1.7
    v.set_param("FENCE_ENABLE", 0)
    sys_status = next(m for m in ap.telemetry(0.0, 0.0) if m.get_type() == "SYS_STATUS")
    assert not sys_status.onboard_control_sensors_present & M.MAV_SYS_STATUS_GEOFENCE
    assert ap.params.get("WPNAV_SPEED") == 800.0  # the test city's 8 m/s, in ArduCopter's cm/s
    v.set_param("WPNAV_SPEED", 700.0)
    assert ap.mission.cruise_speed_mps == 7.0
    v.set_param("WPNAV_SPEED_UP", 150.0)
    v.set_param("LAND_ALT_LOW", 300.0)
    assert ap.mission.climb_speed_mps == 1.5
    with pytest.raises(ParamError, match="WPNAV_SPEED"):
        v.set_param("WPNAV_SPEED", 7.0)  # m/s where cm/s is meant: below the 50 cm/s minimum
    with pytest.raises(ParamError, match="ATC_TILT_MAX"):
        v.set_param("ATC_TILT_MAX", 85.0)  # the controller's own validation refuses it
    assert ap.params.get("ATC_TILT_MAX") == ap.inner.controller.gains.tilt_max_deg == 35.0


def test_gps_raw_int_without_a_fix_reports_the_fix_type_and_no_position():
    node, _ = _node()
    s = _snap()
    nofix = GpsSample(s.t_s, np.full(3, np.nan), np.full(3, np.nan), fix_type=1, eph_m=99.99, epv_m=99.99)
    m = node.messages.gps_raw_int(Snapshot(s.t_s, s.estimate, nofix, s.battery))
    assert m.fix_type == 1 and m.lat == 0 and m.lon == 0 and m.eph == 65535


def test_no_position_streams_before_the_first_converged_estimate():
    """A GCS must never see the uninitialised estimate (0, 0, 0) as a position."""
    from dataclasses import replace

    node, _ = _node()
    position_types = {"GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"}
    early = []
    for k in range(100):
        s = _snap(t=0.02 * k)
        s = replace(s, estimate=replace(s.estimate, converged=False))
        early += [m.get_type() for m in node.tick(s, 0.02 * k)]
    assert "ATTITUDE" in early and not position_types & set(early)
    later = [m.get_type() for k in range(100, 200) for m in node.tick(_snap(t=0.02 * k), 0.02 * k)]
    assert position_types <= set(later)


@pytest.mark.timeout(60)
def test_request_data_stream_sets_and_stops_the_position_group_rate():
    """REQUEST_DATA_STREAM (MAVProxy's way): POSITION at 2 Hz, another system's request ignored, stop,
    restart; counted in simulated seconds with the wall clock injected (it keeps simulated time)."""
    from sitl.process import Vehicle

    v = Vehicle(scenario_from_dict(small_city()))

    def run(seconds: float) -> dict[str, int]:
        n: dict[str, int] = {}
        for _ in range(round(seconds / v.sim.dt_s)):
            v.step(v.sim.t_s)
            for m in v.take_outbox():
                n[m.get_type()] = n.get(m.get_type(), 0) + 1
        return n

    def request(rate_hz: int, start: int, target_system: int = 1) -> None:
        v.handle(_msg(M.MAVLink_request_data_stream_message(target_system, 1, M.MAV_DATA_STREAM_POSITION,
                                                            rate_hz, start)), v.sim.t_s)

    while not v.autopilot.estimate.converged:
        v.step(v.sim.t_s)
    run(1.0)
    before = run(4.0)
    assert before["GLOBAL_POSITION_INT"] >= 4 * 8  # the default 10 Hz, on 25 Hz telemetry ticks
    request(2, 1)
    run(1.0)
    slow = run(4.0)
    assert 7 <= slow["GLOBAL_POSITION_INT"] <= 9 and 7 <= slow["LOCAL_POSITION_NED"] <= 9, slow
    assert slow["ATTITUDE"] == before["ATTITUDE"]  # another group: unchanged
    request(2, 0, target_system=7)  # another vehicle's stop changes nothing here
    assert 7 <= run(4.0)["GLOBAL_POSITION_INT"] <= 9
    request(2, 0)  # start_stop = 0: stop the group
    stopped = run(2.0)
    assert "GLOBAL_POSITION_INT" not in stopped and "LOCAL_POSITION_NED" not in stopped, stopped
    assert stopped["ATTITUDE"] >= 2 * 8
    request(10, 1)  # and back
    run(1.0)
    assert run(2.0)["GLOBAL_POSITION_INT"] >= 2 * 8
    # SET_MESSAGE_INTERVAL: -1 stops one stream, 0 restores its default rate.
    def interval(msg_id: int, us: float) -> None:
        v.handle(_msg(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, us,
                                                     0, 0, 0, 0, 0)), v.sim.t_s)

    interval(M.MAVLINK_MSG_ID_VFR_HUD, -1)
    assert "VFR_HUD" not in run(2.0)
    interval(M.MAVLINK_MSG_ID_VFR_HUD, 0)
    run(1.0)
    assert run(2.0)["VFR_HUD"] >= 2 * 3  # 4 Hz by default



def test_a_stream_keeps_its_rate_when_the_ticks_do_not_divide_its_interval():
    """Ticked at 25 Hz (every 40 ms), a 10 Hz stream sends 100 messages in 10 s, not one per
    120 ms (the first tick after each 100 ms) = 84."""
    node, _ = _node()
    node.handle(_msg(M.MAVLink_command_long_message(
        1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, M.MAVLINK_MSG_ID_ATTITUDE, 100000, 0, 0, 0, 0, 0)), 0, 0)
    n = sum(m.get_type() == "ATTITUDE" for k in range(250)
            for m in node.tick(_snap(t=0.04 * k), 0.04 * k))
    assert n == pytest.approx(100, abs=1)


def test_position_keeps_five_hz_of_simulated_time_above_the_wall_cap():
    """A 100x simulation under a 25 Hz wall cap: positions still every 0.2 s of flight (issue 21),
    the other streams stay thinned, and with the floor off positions are thinned too."""
    def count(node):
        n = collections.Counter()
        for k in range(2500):  # 100 s of simulated time in 1 s of wall time, ticks at 25 Hz simulated
            t = 0.04 * k
            n.update(m.get_type() for m in node.tick(_snap(t=t), 0.0004 * k))
        return n

    floored = count(_node()[0])
    assert floored["GLOBAL_POSITION_INT"] == pytest.approx(500, abs=2)  # 5 Hz of 100 s
    assert floored["ATTITUDE"] <= 30  # still under the 25 Hz wall cap
    c = make_commander()
    off = count(VehicleNode(c, ParamStore(VEHICLE_PARAMS), ORIGIN, NodeConfig(position_floor_sim_hz=0.0)))
    assert off["GLOBAL_POSITION_INT"] <= 30
