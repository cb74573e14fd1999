"""ArduCopter semantics of commands and messages, pure: node + commander on a point-mass vehicle.

GUIDED targets (global and local frames, position and velocity masks), DO_REPOSITION, the
current = 2 mission item, pause/continue in AUTO, MISSION_START first/last, MISSION_SET_CURRENT
0 and before arming, DO_CHANGE_SPEED types, DO_SET_HOME, SET_MODE's COMMAND_ACK, TIMESYNC,
SYSTEM_TIME, GPS_RAW_INT accuracy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.commander import Commander, CommanderConfig, Mode
from autopilot.messages import BatterySample, GpsSample
from autopilot.mission import MissionState
from autopilot.node import GPS_UERE_M, NodeConfig, Snapshot, VehicleNode
from autopilot.params import VEHICLE_PARAMS, ParamStore
from autopilot.requests import LoadMission, SetModeRequest
from protocol.scenario import scenario_from_dict

from .conftest import small_city
from .kinematic import ORIGIN, SITE, Flight, LineFollower, delivery_mission

M = mavlink
IGNORE_VEL_ACC_YAW = 0b0000_0101_1111_1000  # position only (MAVProxy's build_pt_ignoremask X,Y,Z)
IGNORE_POS_ACC_YAW = 0b0000_0101_1100_0111  # velocity only


def _msg(m, src=(255, 190)):
    mav = M.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    return mav.parse_buffer(m.pack(mav))[0]


class Vehicle:
    """A Flight (commander + point mass) with its MAVLink node fed a snapshot every step."""

    def __init__(self, unix_t0=None):
        self.f = Flight()
        self.speeds: list[float] = []
        """Every speed the commander asked the path follower for."""
        follower = LineFollower()

        class Recording:
            def setpoint(_, estimate, start_m, end_m, next_m, speed_mps):
                self.speeds.append(speed_mps)
                return follower.setpoint(estimate, start_m, end_m, next_m, speed_mps)

        self.f.c = Commander(CommanderConfig(), SITE, Recording())
        self.node = VehicleNode(self.f.c, ParamStore(VEHICLE_PARAMS), ORIGIN,
                                NodeConfig(unix_time_at_t0_s=unix_t0))
        self.out: list = []
        self.tick()

    def snapshot(self) -> Snapshot:
        est = self.f.v.estimate()
        gps = GpsSample(est.t_s, est.position_m, est.velocity_mps, eph_m=0.22, epv_m=0.36)
        return Snapshot(est.t_s, est, gps, BatterySample(est.t_s, 16.0, 5.0, 90.0, 100.0, 3600.0))

    def tick(self):
        self.out += self.node.tick(self.snapshot(), self.f.wall)

    def send(self, m) -> list:
        return self.node.handle(_msg(m), self.f.v.t, self.f.wall)

    def command(self, cmd, *p, use_int=False, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
        p = list(p) + [0.0] * (7 - len(p))
        if use_int:
            m = M.MAVLink_command_int_message(1, 1, frame, cmd, 0, 0, *p[:4], int(p[4]), int(p[5]), p[6])
        else:
            m = M.MAVLink_command_long_message(1, 1, cmd, 0, *p)
        out = self.send(m)
        assert out[0].get_type() == "COMMAND_ACK" and out[0].command == cmd
        return out[0].result

    def run(self, seconds, until=None):
        for _ in range(int(seconds / 0.02)):
            self.f.run(0.02)
            self.tick()
            if until is not None and until(self):
                return True
        return False

    def fly_guided(self, height_m=10.0):
        assert self.f.c.request(SetModeRequest(Mode.GUIDED)).ok
        assert self.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
        self.run(0.1)
        assert self.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, height_m) == M.MAV_RESULT_ACCEPTED
        assert self.run(20, until=lambda v: v.p[2] > height_m - 0.1 and abs(v.f.v.v[2]) < 0.02)
        self.run(1)

    @property
    def p(self) -> np.ndarray:
        return self.f.v.p

    def texts(self):
        return [text for _, text in self.node.statustext_log] + self.f.texts()


# -- GUIDED -----------------------------------------------------------------------------


def _global_target(lat, lon, alt):
    return M.MAVLink_set_position_target_global_int_message(
        0, 1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, IGNORE_VEL_ACC_YAW, lat, lon, alt,
        0, 0, 0, 0, 0, 0, 0, 0)


def test_set_position_target_global_int_flies_there_and_holds():
    v = Vehicle()
    v.fly_guided()
    goal = np.array([40.0, 25.0, 15.0])
    lat, lon, alt = ORIGIN.to_int(goal)
    v.send(_global_target(lat, lon, alt))
    assert v.run(30, until=lambda v: np.linalg.norm(v.p - goal) < 0.5)
    v.run(3)
    assert np.linalg.norm(v.p - goal) < 0.5 and v.f.c.mode == Mode.GUIDED


def test_set_position_target_local_ned_frames_offsets_and_velocity():
    v = Vehicle()
    v.fly_guided()
    start = v.p.copy()
    # LOCAL_OFFSET_NED: 10 m north, 5 m east, 3 m up from here.
    v.send(M.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, M.MAV_FRAME_LOCAL_OFFSET_NED, IGNORE_VEL_ACC_YAW, 10, 5, -3, 0, 0, 0, 0, 0, 0, 0, 0))
    goal = start + [5.0, 10.0, 3.0]
    assert v.run(30, until=lambda v: np.linalg.norm(v.p - goal) < 0.5)
    # BODY_NED, MAVProxy's "guided forward 8": 8 m ahead along the heading (yaw 0 = facing east).
    v.send(M.MAVLink_set_position_target_local_ned_message(
        0, 1, 0, M.MAV_FRAME_BODY_NED, IGNORE_VEL_ACC_YAW, 8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0))
    goal2 = goal + [8.0, 0.0, 0.0]
    assert v.run(30, until=lambda v: np.linalg.norm(v.p - goal2) < 0.5)
    # Velocity only, LOCAL_NED: 2 m/s south for the 3 s timeout, then it stops.
    v.send(M.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, M.MAV_FRAME_LOCAL_NED, IGNORE_POS_ACC_YAW, 0, 0, 0, -2, 0, 0, 0, 0, 0, 0, 0))
    v.run(1.5)
    assert v.f.v.v[1] == pytest.approx(-2.0, abs=0.5)
    v.run(4)
    assert np.linalg.norm(v.f.v.v) < 0.2
    assert v.p[1] - goal2[1] == pytest.approx(-6.0, abs=1.0)


def test_guided_targets_are_ignored_outside_guided_and_refused_outside_the_fence():
    v = Vehicle()
    v.fly_guided()
    here = v.p.copy()
    lat, lon, _ = ORIGIN.to_int((500.0, 0.0, 0.0))  # beyond the 200 m fence
    v.send(_global_target(lat, lon, 10))
    v.run(1)
    assert np.linalg.norm(v.p - here) < 0.3 and "Guided: destination outside fence" in v.texts()
    v.f.c.request(SetModeRequest(Mode.LOITER))
    lat, lon, _ = ORIGIN.to_int((here[0] + 20, here[1], 0.0))
    v.send(_global_target(lat, lon, 10))
    v.run(2)
    assert np.linalg.norm(v.p - here) < 0.3


def test_do_reposition_changes_mode_only_with_the_flag_and_denies_lat_lon_0():
    v = Vehicle()
    v.fly_guided()
    v.f.c.request(SetModeRequest(Mode.LOITER))
    goal = v.p + [30.0, 0.0, 0.0]
    lat, lon, alt = ORIGIN.to_int(goal)
    R = M.MAV_CMD_DO_REPOSITION
    assert v.command(R, -1, 0, 0, 0, lat, lon, alt, use_int=True) == M.MAV_RESULT_DENIED
    assert v.command(R, -1, 0, 0, 0, 0, 0, alt, use_int=True, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT) \
        in (M.MAV_RESULT_DENIED,)
    flag = M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
    assert v.command(R, -1, flag, 0, 0, lat, lon, alt, use_int=True) == M.MAV_RESULT_ACCEPTED
    assert v.f.c.mode == Mode.GUIDED
    assert v.run(30, until=lambda v: np.linalg.norm(v.p - goal) < 0.5)
    # COMMAND_LONG carries degrees, altitude above home.
    goal2 = goal + [0.0, -20.0, 5.0]
    lat2, lon2, alt2 = ORIGIN.to_int(goal2)
    v.speeds.clear()
    assert v.command(R, 3.0, 0, 0, 0, lat2 * 1e-7, lon2 * 1e-7, alt2) == M.MAV_RESULT_ACCEPTED
    assert v.run(30, until=lambda v: np.linalg.norm(v.p - goal2) < 1.0)  # float32 degrees: ~1 m
    assert set(v.speeds) == {3.0}  # param1: the ground speed


def test_guided_mission_item_current_2_is_acked_and_never_stored():
    v = Vehicle()
    mission = delivery_mission()
    v.f.c.request(LoadMission(mission))
    v.fly_guided()
    goal = v.p + [-15.0, 12.0, 2.0]
    lat, lon, alt = ORIGIN.to_int(goal)
    # MAVProxy's "guided LAT LON ALT": MISSION_ITEM_INT in frame 3 with current = 2.
    out = v.send(M.MAVLink_mission_item_int_message(1, 1, 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                                    M.MAV_CMD_NAV_WAYPOINT, 2, 0, 0, 0, 0, 0, lat, lon, alt))
    assert [(m.get_type(), m.type) for m in out] == [("MISSION_ACK", M.MAV_MISSION_ACCEPTED)]
    assert v.run(30, until=lambda v: np.linalg.norm(v.p - goal) < 0.5)
    assert v.f.c.mission_status.state == MissionState.NOT_STARTED  # the stored mission is untouched
    v.f.c.request(SetModeRequest(Mode.LOITER))  # not GUIDED: the item is refused with ERROR
    out = v.send(M.MAVLink_mission_item_message(1, 1, 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                                M.MAV_CMD_NAV_WAYPOINT, 2, 0, 0, 0, 0, 0, lat * 1e-7,
                                                lon * 1e-7, alt))
    assert [(m.get_type(), m.type) for m in out] == [("MISSION_ACK", M.MAV_MISSION_ERROR)]


# -- AUTO ---------------------------------------------------------------------------------


def _fly_auto(v: Vehicle, until_seq: int):
    v.f.c.request(LoadMission(delivery_mission()))
    assert v.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert v.command(M.MAV_CMD_DO_SET_MODE, 1 | 128, Mode.AUTO) == M.MAV_RESULT_ACCEPTED
    assert v.run(60, until=lambda v: v.f.c.mission_status.seq >= until_seq)


def test_pause_stays_in_auto_holds_and_continue_resumes_the_same_item():
    v = Vehicle()
    _fly_auto(v, 2)
    v.run(2)
    P = M.MAV_CMD_DO_PAUSE_CONTINUE
    assert v.command(P, 0) == M.MAV_RESULT_ACCEPTED
    assert v.f.c.mode == Mode.AUTO and v.f.c.mission_status.state == MissionState.PAUSED
    v.run(10)  # brake from cruise speed and settle
    held = v.p.copy()
    v.run(3)
    assert np.linalg.norm(v.p - held) < 0.05 and v.f.c.mission_status.seq == 2
    assert v.node.messages.mission_current().mission_state == M.MISSION_STATE_PAUSED
    assert v.command(P, 1) == M.MAV_RESULT_ACCEPTED
    assert v.run(30, until=lambda v: v.f.c.mission_status.seq >= 3)


def test_continue_fails_unless_paused_armed_in_auto():
    v = Vehicle()
    v.f.c.request(LoadMission(delivery_mission()))
    P = M.MAV_CMD_DO_PAUSE_CONTINUE
    assert v.command(P, 1) == M.MAV_RESULT_FAILED  # disarmed, LOITER: no switch to AUTO
    assert v.f.c.mode == Mode.LOITER
    v.f.c.request(SetModeRequest(Mode.AUTO))
    assert v.command(P, 1) == M.MAV_RESULT_FAILED  # disarmed in AUTO
    assert v.command(P, 0) == M.MAV_RESULT_FAILED  # nothing flying to pause
    assert not v.f.c.armed and v.f.c.mission_status.state == MissionState.NOT_STARTED


def test_mission_start_with_first_or_last_item_is_denied():
    v = Vehicle()
    v.f.c.request(LoadMission(delivery_mission()))
    S = M.MAV_CMD_MISSION_START
    assert v.command(S, 2, 0) == M.MAV_RESULT_DENIED
    assert v.command(S, 0, 5) == M.MAV_RESULT_DENIED
    assert v.f.c.mode == Mode.LOITER
    assert v.command(S, 0, 0) == M.MAV_RESULT_ACCEPTED and v.f.c.mode == Mode.AUTO


def test_mission_set_current_0_restarts_at_1_and_a_current_set_before_arming_is_kept():
    v = Vehicle()
    v.f.c.request(LoadMission(delivery_mission()))
    out = v.send(M.MAVLink_mission_set_current_message(1, 1, 0))
    assert [m.seq for m in out] == [1]
    v.tick()
    assert v.node.messages.mission_current().seq == 1
    out = v.send(M.MAVLink_mission_set_current_message(1, 1, 3))
    assert [m.seq for m in out] == [3]
    v.f.c.request(SetModeRequest(Mode.AUTO))
    assert v.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    v.run(0.5)
    assert v.f.c.mission_status.state == MissionState.ACTIVE and v.f.c.mission_status.seq == 3
    assert v.node.messages.mission_current().seq == 3


def test_do_change_speed_honours_the_speed_type():
    v = Vehicle()
    def status():
        return v.f.c.mission_status

    cruise, climb = status().cruise_speed_mps, status().climb_speed_mps
    C = M.MAV_CMD_DO_CHANGE_SPEED
    assert v.command(C, M.SPEED_TYPE_CLIMB_SPEED, 1.2) == M.MAV_RESULT_ACCEPTED
    assert (status().cruise_speed_mps, status().climb_speed_mps) == pytest.approx((cruise, 1.2))
    assert v.command(C, M.SPEED_TYPE_DESCENT_SPEED, 0.8) == M.MAV_RESULT_ACCEPTED
    assert (status().descent_speed_mps, status().cruise_speed_mps) == pytest.approx((0.8, cruise))
    assert v.command(C, M.SPEED_TYPE_GROUNDSPEED, 6.0) == M.MAV_RESULT_ACCEPTED
    assert (status().cruise_speed_mps, status().climb_speed_mps) == pytest.approx((6.0, 1.2))
    assert v.command(C, M.SPEED_TYPE_AIRSPEED, -3.0) == M.MAV_RESULT_DENIED
    # The climb limit is what a takeoff flies.
    v.f.c.request(SetModeRequest(Mode.GUIDED))
    v.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    v.run(0.1)
    assert v.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10) == M.MAV_RESULT_ACCEPTED
    v.run(3)
    assert v.f.v.v[2] == pytest.approx(1.2, abs=0.15)
    assert climb != 1.2


def test_do_set_home_moves_home_position_and_relative_altitudes():
    v = Vehicle()
    H = M.MAV_CMD_DO_SET_HOME
    lat, lon, _ = ORIGIN.to_int((30.0, 40.0, 0.0))
    # COMMAND_INT in frame GLOBAL: the altitude is AMSL.
    assert v.command(H, 0, 0, 0, 0, lat, lon, ORIGIN.alt_amsl_m + 5.0, use_int=True,
                     frame=M.MAV_FRAME_GLOBAL_INT) == M.MAV_RESULT_ACCEPTED
    hp = v.node.messages.home_position()
    assert (hp.latitude, hp.longitude, hp.altitude) == (lat, lon, round((ORIGIN.alt_amsl_m + 5.0) * 1000))
    assert v.node.messages.global_position_int(v.snapshot()).relative_alt == round((v.p[2] - 5.0) * 1000)
    far_lat, far_lon, _ = ORIGIN.to_int((900.0, 0.0, 0.0))
    assert v.command(H, 0, 0, 0, 0, far_lat, far_lon, 0, use_int=True) == M.MAV_RESULT_FAILED
    assert v.command(H, 1) == M.MAV_RESULT_ACCEPTED  # here
    assert v.node.messages.home_position().altitude == round(ORIGIN.amsl_m(v.p) * 1000)
    # COMMAND_LONG: degrees as float32 (about 1 m), altitude AMSL.
    assert v.command(H, 0, 0, 0, 0, lat * 1e-7, lon * 1e-7, ORIGIN.alt_amsl_m + 2.0) == M.MAV_RESULT_ACCEPTED
    hp = v.node.messages.home_position()
    assert abs(hp.latitude - lat) < 200 and abs(hp.longitude - lon) < 200 and hp.altitude == 2000


# -- messages -------------------------------------------------------------------------------


def test_set_mode_is_answered_with_a_command_ack_as_ardupilot_does():
    v = Vehicle()
    out = v.send(M.MAVLink_set_mode_message(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, Mode.GUIDED))
    assert [(m.get_type(), m.command, m.result, m.target_system) for m in out] == [
        ("COMMAND_ACK", M.MAVLINK_MSG_ID_SET_MODE, M.MAV_RESULT_ACCEPTED, 255)]
    assert v.f.c.mode == Mode.GUIDED
    out = v.send(M.MAVLink_set_mode_message(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 99))
    assert out[0].result == M.MAV_RESULT_FAILED


def test_timesync_answers_a_request_with_the_vehicles_clock():
    v = Vehicle()
    v.run(2.0)
    out = v.send(M.MAVLink_timesync_message(0, 123456789))
    assert len(out) == 1 and out[0].ts1 == 123456789
    assert out[0].tc1 == pytest.approx(2.0e9, rel=0.02)  # ns since boot, the telemetry clock
    assert v.send(M.MAVLink_timesync_message(5, 123456789)) == []  # someone's answer, not a request


def test_system_time_is_the_gps_clock_and_boot_time():
    v = Vehicle(unix_t0=1.7e9)
    v.run(1.0)
    st = v.node.messages.system_time(v.snapshot())
    assert st.time_unix_usec == pytest.approx((1.7e9 + v.f.v.t) * 1e6, abs=1e3)
    assert st.time_boot_ms == pytest.approx(1000, abs=25)
    no_clock = VehicleNode(v.f.c, ParamStore(VEHICLE_PARAMS), ORIGIN)
    assert no_clock.messages.system_time(v.snapshot()).time_unix_usec == 0


def test_gps_raw_int_eph_is_hdop_and_the_accuracies_travel_in_h_acc_v_acc():
    v = Vehicle()
    m = v.node.messages.gps_raw_int(v.snapshot())
    drms = math.sqrt(2) * 0.22
    assert m.eph == round(100 * drms / GPS_UERE_M) and m.epv == round(100 * 0.36 / GPS_UERE_M)
    assert 50 <= m.eph <= 120  # the HDOP of a good sky, not metres x 100
    assert (m.h_acc, m.v_acc) == (round(drms * 1000), 360)


def test_batt_capacity_is_what_the_remaining_percentage_counts_against():
    from sitl.process import Vehicle as SitlVehicle

    sitl = SitlVehicle(scenario_from_dict(small_city()))
    ap = sitl.autopilot
    capacity = ap.params.get("BATT_CAPACITY")
    assert capacity == pytest.approx(sitl.scenario.battery.capacity_mah)  # the pack it carries, mAh
    ap.sense([BatterySample(1.0, 11.5, 10.0, 90.0, 0.25 * capacity, 0.0)])  # a quarter drawn
    assert ap.snapshot(1.0).battery.remaining_pct == pytest.approx(75.0)
    ap.set_param("BATT_CAPACITY", capacity / 2)  # a smaller pack declared: half of it is gone
    assert ap.snapshot(1.0).battery.remaining_pct == pytest.approx(50.0)
    assert ap.mission.cruise_speed_mps == 8.0  # nothing else moved
