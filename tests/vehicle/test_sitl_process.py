"""The ``sitl`` process over real UDP: CLI contract, commands, parameters, mission, failsafes, crash."""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.command import send_command
from protocol.link import GCS_HEARTBEAT, MavLink
from protocol.mission_client import upload_mission

from .conftest import HOME, ROOT, TRUCK, WALL_X_M, SitlProc, distance_to_truck_m, item, short_delivery

M = mavlink


def _gcs(port: int, heartbeat=True) -> MavLink:
    return MavLink.connect("127.0.0.1", port, heartbeat=GCS_HEARTBEAT if heartbeat else None)


def _wait(link: MavLink, pred, timeout_s: float):
    """The first received message with ``pred(msg)``, or None."""
    deadline = time.monotonic() + timeout_s
    while (left := deadline - time.monotonic()) > 0:
        m = link.recv(min(left, 0.2))
        if m is not None and pred(m):
            return m
    return None


def _wait_armable(link: MavLink, timeout_s: float = 30.0) -> None:
    m = _wait(link, lambda m: m.get_type() == "SYS_STATUS"
              and m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK, timeout_s)
    assert m is not None, "never armable"


def _set_param(link: MavLink, name: str, value: float) -> float:
    link.send(M.MAVLink_param_set_message(1, 1, name.encode(), value, M.MAV_PARAM_TYPE_REAL32))
    m = _wait(link, lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == name, 5)
    assert m is not None, f"no PARAM_VALUE for {name}"
    return m.param_value


def _landed_at_truck(link: MavLink, timeout_s: float, flew: bool = False):
    """Wait for a disarmed heartbeat after flight; return the last GLOBAL_POSITION_INT."""
    pos = None
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = link.recv(0.2)
        if m is None:
            continue
        t = m.get_type()
        if t == "GLOBAL_POSITION_INT":
            pos = m
            flew = flew or m.relative_alt > 3000  # 3 m above home (the truck pad)
        if t == "HEARTBEAT" and m.type == M.MAV_TYPE_QUADROTOR and flew \
                and not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED:
            # One more position after disarming.
            pos = _wait(link, lambda m: m.get_type() == "GLOBAL_POSITION_INT", 2) or pos
            return pos
    return None


def _arm_auto(link: MavLink) -> None:
    assert send_command(link, 1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert send_command(link, 1, 1, M.MAV_CMD_DO_SET_MODE, 1 | 128, 3) == M.MAV_RESULT_ACCEPTED


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_cli_prints_listening_line_and_exits_0_on_sigterm(city_file):
    with SitlProc(city_file(), "--quiet") as s:
        assert s.port and 1024 <= s.port <= 65535
        assert s.lines[0] == f"listening on udpin:127.0.0.1:{s.port}"
        link = _gcs(s.port)
        hb = _wait(link, lambda m: m.get_type() == "HEARTBEAT", 5)
        link.close()
        assert hb.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.type == M.MAV_TYPE_QUADROTOR
        assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and hb.custom_mode == 5  # LOITER
        assert hb.get_srcComponent() == 1
        assert s.stop() == 0


@pytest.mark.timeout(60)
@pytest.mark.parametrize("args, words", [
    (["nope.toml"], "no such file"),
    (["{city}", "--speedup", "0"], "--speedup"),
    (["{city}", "--listen", "udpout:1.2.3.4:5"], "udpin"),
    (["{city}", "--sysid", "300"], "system id"),
    (["{city}", "--seed", "-3"], "seed"),
    (["{city}", "--listen", "udpin:127.0.0.1:99999"], "port"),
    (["{city}", "--signing-key", "env:SITL_TEST_UNSET_KEY"], "SITL_TEST_UNSET_KEY"),
])
def test_cli_rejects_bad_arguments_with_a_clear_message(city_file, args, words):
    city = str(city_file())
    r = subprocess.run([sys.executable, "-m", "sitl.cli", *[a.format(city=city) for a in args]],
                       cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and words in r.stderr


COMMANDS = [
    (M.MAV_CMD_REQUEST_MESSAGE, (M.MAVLINK_MSG_ID_AUTOPILOT_VERSION,), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_REQUEST_MESSAGE, (M.MAVLINK_MSG_ID_HOME_POSITION,), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_SET_MESSAGE_INTERVAL, (M.MAVLINK_MSG_ID_ATTITUDE, 200000), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_GET_MESSAGE_INTERVAL, (M.MAVLINK_MSG_ID_ATTITUDE,), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_GET_HOME_POSITION, (), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, (1,), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_DO_SET_MODE, (1, 17), M.MAV_RESULT_ACCEPTED),  # BRAKE while disarmed
    (M.MAV_CMD_DO_SET_MODE, (1, 4), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_DO_SET_MODE, (1, 99), M.MAV_RESULT_FAILED),
    (M.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, 20), M.MAV_RESULT_FAILED),  # disarmed
    (M.MAV_CMD_MISSION_START, (0, 0), M.MAV_RESULT_FAILED),  # no mission
    (M.MAV_CMD_COMPONENT_ARM_DISARM, (0,), M.MAV_RESULT_ACCEPTED),  # disarm when disarmed
    (M.MAV_CMD_DO_GRIPPER, (1, M.GRIPPER_ACTION_RELEASE), M.MAV_RESULT_FAILED),  # on the ground
    (M.MAV_CMD_DO_CHANGE_SPEED, (1, 6.0), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_NAV_RETURN_TO_LAUNCH, (), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_NAV_LAND, (), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_DO_SET_MODE, (1, 5), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_COMPONENT_ARM_DISARM, (1,), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_COMPONENT_ARM_DISARM, (0,), M.MAV_RESULT_ACCEPTED),
    (M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, (1,), M.MAV_RESULT_UNSUPPORTED),
    (31999, (), M.MAV_RESULT_UNSUPPORTED),
]


@pytest.mark.slow
@pytest.mark.timeout(90)
def test_every_command_long_and_int_gets_an_ack_within_half_a_second(city_file):
    with SitlProc(city_file(), "--quiet") as s:
        link = _gcs(s.port)
        _wait_armable(link)
        for use_int in (False, True):
            for target_comp in (1, 0):
                for cmd, params, want in COMMANDS:
                    t0 = time.monotonic()
                    got = send_command(link, 1, target_comp, cmd, *params, timeout_s=0.5, retries=0,
                                       use_int=use_int)
                    assert time.monotonic() - t0 < 0.5
                    assert got == want, (M.enums["MAV_CMD"][cmd].name if cmd in M.enums["MAV_CMD"] else cmd,
                                         use_int, target_comp, got)
        # Another component's commands are not ours to answer.
        while link.recv(0) is not None:
            pass
        link.send(M.MAVLink_command_long_message(1, 5, M.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0))
        assert _wait(link, lambda m: m.get_type() == "COMMAND_ACK", 1.0) is None
        link.close()


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_telemetry_streams_unasked_and_autopilot_version_capabilities(city_file):
    with SitlProc(city_file(), "--quiet") as s:
        link = _gcs(s.port)
        want = {"HEARTBEAT", "SYS_STATUS", "ATTITUDE", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED",
                "GPS_RAW_INT", "BATTERY_STATUS", "HOME_POSITION", "EXTENDED_SYS_STATE", "VFR_HUD"}
        seen = {}
        deadline = time.monotonic() + 20
        while not want <= set(seen) and time.monotonic() < deadline:
            m = link.recv(0.2)
            if m is not None:
                seen[m.get_type()] = m
        assert want <= set(seen), want - set(seen)
        g = seen["GLOBAL_POSITION_INT"]
        # Home is the truck pad (ArduPilot: where it arms), so relative_alt is ~0 on the pad.
        assert distance_to_truck_m(g) < 1.0 and abs(g.relative_alt / 1000) < 0.5
        h = seen["HOME_POSITION"]
        home = HOME.to_int(TRUCK)
        assert abs(h.latitude - home[0]) <= 1 and abs(h.longitude - home[1]) <= 1
        assert h.altitude == round(HOME.amsl_m(TRUCK) * 1000)
        assert (h.x, h.y, h.z) == pytest.approx((TRUCK[1], TRUCK[0], -TRUCK[2]))
        assert seen["GPS_RAW_INT"].fix_type == 3
        assert seen["EXTENDED_SYS_STATE"].landed_state == M.MAV_LANDED_STATE_ON_GROUND
        bits = seen["SYS_STATUS"].onboard_control_sensors_present
        for b in (M.MAV_SYS_STATUS_SENSOR_3D_GYRO, M.MAV_SYS_STATUS_SENSOR_GPS, M.MAV_SYS_STATUS_GEOFENCE,
                  M.MAV_SYS_STATUS_AHRS, M.MAV_SYS_STATUS_PREARM_CHECK):
            assert bits & b
        assert send_command(link, 1, 1, M.MAV_CMD_REQUEST_MESSAGE, 148) == M.MAV_RESULT_ACCEPTED
        v = _wait(link, lambda m: m.get_type() == "AUTOPILOT_VERSION", 2)
        for cap in (M.MAV_PROTOCOL_CAPABILITY_MISSION_INT, M.MAV_PROTOCOL_CAPABILITY_MAVLINK2,
                    M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT, M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT):
            assert v.capabilities & cap
        assert not v.capabilities & M.MAV_PROTOCOL_CAPABILITY_FTP
        assert send_command(link, 1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_VFR_HUD,
                            -1) == M.MAV_RESULT_ACCEPTED  # what that does: tests/vehicle/test_node.py
        link.close()


@pytest.mark.timeout(60)
@pytest.mark.slow
def test_param_protocol_list_read_set(city_file):
    with SitlProc(city_file(), "--quiet") as s:
        link = _gcs(s.port)
        link.send(M.MAVLink_param_request_list_message(1, 1))
        got = {}
        count = None
        deadline = time.monotonic() + 10
        while (count is None or len(got) < count) and time.monotonic() < deadline:
            m = link.recv(0.2)
            if m is not None and m.get_type() == "PARAM_VALUE":
                got[m.param_index] = m
                count = m.param_count
        assert count and sorted(got) == list(range(count))
        names = {m.param_id for m in got.values()}
        assert {"FS_GCS_TIMEOUT", "FS_BATT_RESERVE", "WPNAV_RADIUS", "WPNAV_SPEED", "PSC_POSXY_P",
                "ATC_RAT_RP_P"} <= names
        link.send(M.MAVLink_param_request_read_message(1, 1, b"FS_GCS_TIMEOUT", -1))
        m = _wait(link, lambda m: m.get_type() == "PARAM_VALUE", 3)
        assert m.param_id == "FS_GCS_TIMEOUT" and m.param_value == 5.0
        assert _set_param(link, "FS_GCS_TIMEOUT", 2.5) == 2.5
        assert _set_param(link, "FS_GCS_TIMEOUT", -3) == 2.5  # refused: value unchanged...
        txt = _wait(link, lambda m: m.get_type() == "STATUSTEXT", 3)
        assert "FS_GCS_TIMEOUT" in txt.text and "outside" in txt.text  # ...and why
        assert _set_param(link, "FENCE_ENABLE", 0.5) == 1.0  # integer parameter
        link.close()


@pytest.mark.timeout(90)
@pytest.mark.slow
def test_mission_uploaded_over_udp_flies_and_completes(city_file):
    with SitlProc(city_file()) as s:
        link = _gcs(s.port)
        _wait_armable(link)
        upload_mission(link, short_delivery())
        _arm_auto(link)
        reached = set()
        complete = None
        deadline = time.monotonic() + 60
        while complete is None and time.monotonic() < deadline:
            m = link.recv(0.2)
            if m is None:
                continue
            if m.get_type() == "MISSION_ITEM_REACHED":
                reached.add(m.seq)
            if m.get_type() == "MISSION_CURRENT" and m.mission_state == M.MISSION_STATE_COMPLETE:
                complete = m
        assert complete is not None and complete.total == 6
        assert reached == {1, 2, 3, 4, 5, 6}
        pos = _landed_at_truck(link, 10, flew=True)
        assert pos is not None and distance_to_truck_m(pos) < 0.5
        assert s.wait_line(r"INFO: Parcel 1 released", 2)
        assert s.wait_line(r"INFO: Reached command #3", 1)
        link.close()


@pytest.mark.slow
@pytest.mark.timeout(90)
def test_gcs_heartbeat_loss_holds_then_returns_and_lands_at_the_truck(city_file):
    with SitlProc(city_file(), speedup="20") as s:
        link = _gcs(s.port, heartbeat=False)
        beating = threading.Event()
        beating.set()

        def heartbeat():
            while beating.is_set():
                link.send(GCS_HEARTBEAT.to_msg())
                time.sleep(0.5)

        threading.Thread(target=heartbeat, daemon=True).start()
        _wait_armable(link)
        assert _set_param(link, "FS_GCS_TIMEOUT", 1.0) == 1.0
        assert _set_param(link, "FS_GCS_HOLD", 1.0) == 1.0
        upload_mission(link, short_delivery())
        _arm_auto(link)
        assert _wait(link, lambda m: m.get_type() == "MISSION_CURRENT" and m.seq >= 3, 30)
        beating.clear()  # the GCS goes silent but keeps listening
        assert s.wait_line(r"GCS failsafe: link lost, holding", 10)
        assert s.wait_line(r"GCS failsafe: returning", 10)
        pos = _landed_at_truck(link, 40, flew=True)
        assert pos is not None and distance_to_truck_m(pos) < 0.5
        assert abs(pos.relative_alt / 1000) < 0.3  # back on the pad: 0 m above home
        link.close()


@pytest.mark.slow
@pytest.mark.timeout(90)
def test_battery_reserve_returns_behind_the_building_along_the_flown_path(city_file):
    W = M.MAV_CMD_NAV_WAYPOINT
    # Around the block's south side to its east face, then hold there: the straight line home
    # from (70, 0) runs through the building, the flown path does not.
    mission = [item(0, W, (0, 0)), item(1, M.MAV_CMD_NAV_TAKEOFF, None, 11.0),
               item(2, W, (30, -25), 11.0), item(3, W, (70, -25), 11.0), item(4, W, (70, 0), 11.0, p1=120),
               item(5, M.MAV_CMD_NAV_LAND, (0, 0))]
    with SitlProc(city_file()) as s:
        link = _gcs(s.port)
        _wait_armable(link)
        # The stock pack (23 Wh at ~73 W): ~29 s of flight use 2.5 %, past item 4.
        assert _set_param(link, "FS_BATT_RESERVE", 97.5) == 97.5
        upload_mission(link, mission)
        _arm_auto(link)
        assert _wait(link, lambda m: m.get_type() == "MISSION_CURRENT" and m.seq == 4, 30)
        assert s.wait_line(r"CRITICAL: Battery failsafe", 30)
        pos = _landed_at_truck(link, 40)
        assert pos is not None and distance_to_truck_m(pos) < 0.5
        assert not any("CRASH" in line for line in s.lines)
        link.close()


@pytest.mark.slow
@pytest.mark.timeout(90)
def test_geofence_breach_holds_then_returns_and_lands_at_the_truck(city_file):
    W = M.MAV_CMD_NAV_WAYPOINT
    mission = [item(0, W, (0, 0)), item(1, M.MAV_CMD_NAV_TAKEOFF, None, 11.0), item(2, W, (-20, -20), 11.0),
               item(3, W, (-20, -20), 30.0), item(4, M.MAV_CMD_NAV_LAND, (0, 0))]
    with SitlProc(city_file(ceiling_m=20.0)) as s:
        link = _gcs(s.port)
        _wait_armable(link)
        assert _set_param(link, "FENCE_HOLD", 2.0) == 2.0
        upload_mission(link, mission)
        _arm_auto(link)
        assert s.wait_line(r"CRITICAL: Fence breach", 30)
        assert s.wait_line(r"Fence failsafe: returning", 20)
        pos = _landed_at_truck(link, 40)
        assert pos is not None and distance_to_truck_m(pos) < 0.5
        link.close()


@pytest.mark.slow
@pytest.mark.timeout(90)
def test_crash_into_a_wall_is_reported_over_mavlink(city_file):
    W = M.MAV_CMD_NAV_WAYPOINT
    # Straight through the building's west face at x = 40 m.
    mission = [item(0, W, (0, 0)), item(1, M.MAV_CMD_NAV_TAKEOFF, None, 11.0), item(2, W, (60, 0), 11.0)]
    with SitlProc(city_file()) as s:
        link = _gcs(s.port)
        _wait_armable(link)
        upload_mission(link, mission)
        _arm_auto(link)
        txt = _wait(link, lambda m: m.get_type() == "STATUSTEXT"
                    and m.severity <= M.MAV_SEVERITY_CRITICAL, 40)
        assert txt is not None and txt.severity == M.MAV_SEVERITY_EMERGENCY and "CRASH" in txt.text
        hb = _wait(link, lambda m: m.get_type() == "HEARTBEAT" and m.type == M.MAV_TYPE_QUADROTOR, 3)
        assert hb.system_status == M.MAV_STATE_EMERGENCY and not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
        # The position the vehicle reports is its estimate, which overshoots in the crash's sudden
        # stop; at rest against the wall its GPS fixes bring it back: judge the last one of 2 s.
        g, end = None, time.monotonic() + 2.0
        while time.monotonic() < end:
            m = link.recv(0.2)
            if m is not None and m.get_type() == "GLOBAL_POSITION_INT":
                g = m
        assert g is not None
        from .conftest import HOME
        x = HOME.from_int(g.lat, g.lon, 0)[0]
        assert abs(x - (WALL_X_M - 0.3)) < 1.0  # stopped at the wall
        assert s.wait_line(r"SIM: CRASH into building #0", 2)  # the simulation's own account
        # Arming is refused after a crash.
        assert send_command(link, 1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_FAILED
        link.close()
