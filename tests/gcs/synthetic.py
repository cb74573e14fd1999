"""A scripted vehicle's message stream for report/tlog tests (encoded by pymavlink, no sockets)."""

from __future__ import annotations

import dataclasses

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.logs.report import SCENARIO_TEXT_PREFIX
from gcs.mission.builder import Mission


def flight_packets(mission: Mission, *, offset_m=(0.0, 0.0, 0.0), dt_s: float = 0.5,
                   speed_mps: float = 10.0, power_w: float = 90.0, skip_release_of: int | None = None,
                   scenario_path: str = "missions/manhattan.toml", t0_unix: float = 1.8e9,
                   extended_sys_state: bool = True, stale_pack_wh: float | None = None,
                   late_battery: bool = False, arducopter: bool = False):
    """(unix time, raw bytes) of an upload by a GCS (255/190) and a vehicle (1/1) flying the polyline.

    The vehicle flies each leg's polyline shifted by ``offset_m`` (so the
    cross-track error is known), reports every item reached, and drains energy
    at ``power_w``; ``skip_release_of`` (leg index) suppresses one leg's release;
    without ``extended_sys_state`` it never sends one (an ArduCopter not asked for it);
    ``stale_pack_wh``: the battery reports on the pad up to arming still show the previous
    pack's counter (the swap's reset not yet reported); ``late_battery``: after every battery
    report in flight the one before it arrives again, late (a reordering link), and a second
    battery (id 1) reports its own, smaller counter. ``arducopter``: what ArduCopter 4.5.5 SITL
    sent (issue 18): a GCS HEARTBEAT first, the read-back after the upload with DO_GRIPPER's param3
    gone and item 0 as home at an absolute altitude, two GLOBAL_POSITION_INTs at lat/lon 0
    before the fix, no ITEM_REACHED for the final NAV_LAND and the mission back at item 1 after
    the disarm.
    """
    gcs = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    veh = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    out = []
    clock = {"wall": t0_unix, "sim": 0.0}

    def emit(link, msg):
        clock["wall"] += 0.001
        out.append((clock["wall"], msg.pack(link)))

    if arducopter:
        emit(gcs, mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                                    0, 0, 4, 3))
    emit(gcs, mavlink.MAVLink_statustext_message(6, (SCENARIO_TEXT_PREFIX + scenario_path).encode()))
    emit(gcs, mavlink.MAVLink_mission_count_message(1, 1, len(mission.items), 0))
    for it in mission.items:
        emit(veh, mavlink.MAVLink_mission_request_int_message(255, 190, it.seq, 0))
        emit(gcs, it.to_msg(1, 1))
    emit(veh, mavlink.MAVLink_mission_ack_message(255, 190, 0, 0))
    if arducopter:
        emit(gcs, mavlink.MAVLink_mission_request_list_message(1, 1, 0))
        emit(veh, mavlink.MAVLink_mission_count_message(255, 190, len(mission.items), 0))
        for it in mission.items:
            if it.seq == 0:
                it = dataclasses.replace(it, frame=mavlink.MAV_FRAME_GLOBAL, z=it.z + 52.5)
            elif it.command == mavlink.MAV_CMD_DO_GRIPPER:
                it = dataclasses.replace(it, param3=0.0)
            emit(gcs, mavlink.MAVLink_mission_request_int_message(1, 1, it.seq, 0))
            emit(veh, it.to_msg(255, 190))
        for _ in range(2):
            emit(veh, mavlink.MAVLink_global_position_int_message(0, 0, 0, 0, 0, 0, 0, 0, 0))
    energy_j = 0.0
    off = np.asarray(offset_m, float)

    last_j = [0.0]

    def battery(e_j, battery_id=0):
        emit(veh, mavlink.MAVLink_battery_status_message(
            battery_id, 0, 0, 2500, [11800] + [65535] * 9, 500, int(e_j / 3.6 / 11.8 * 1000 / 1000),
            int(e_j / 100), 90, 0, 0, [0] * 4, 0, 0))

    def telemetry(p, v, armed, landed_state, shown_j=None):
        lat, lon, alt = mission.origin.to_int(p)
        e_j = energy_j if shown_j is None else shown_j
        t_ms = int(round(clock["sim"] * 1000))
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (128 if armed else 0)
        emit(veh, mavlink.MAVLink_heartbeat_message(2, 3, base, 3, 4, 3))
        emit(veh, mavlink.MAVLink_global_position_int_message(
            t_ms, lat, lon, int(alt * 1000), int(alt * 1000), int(v * 100), 0, 0, 0))
        battery(e_j)
        if late_battery and armed:
            battery(last_j[0])
            battery(0.2 * e_j, battery_id=1)
        last_j[0] = e_j
        if extended_sys_state:
            emit(veh, mavlink.MAVLink_extended_sys_state_message(0, landed_state))

    stale_j = None if stale_pack_wh is None else stale_pack_wh * 3600.0
    telemetry(mission.truck_m, 0.0, False, mavlink.MAV_LANDED_STATE_ON_GROUND, stale_j)
    clock["sim"] += dt_s
    telemetry(mission.truck_m, 0.0, True, mavlink.MAV_LANDED_STATE_ON_GROUND, stale_j)
    for k, leg in enumerate(mission.legs):
        poly = leg.polyline_m
        for a, b in zip(poly[:-1], poly[1:], strict=True):
            n = max(1, int(np.ceil(np.linalg.norm(b - a) / (speed_mps * dt_s))))
            for s in np.linspace(0, 1, n + 1)[1:]:
                clock["sim"] += dt_s
                energy_j += power_w * dt_s
                p = a + (b - a) * s
                on_pad = k == len(mission.legs) - 1 and s == 1.0 and b is poly[-1]
                telemetry(p + (0 if on_pad else off), speed_mps, True, mavlink.MAV_LANDED_STATE_IN_AIR)
        for seq in range(leg.first_seq, leg.last_seq + 1):
            if seq == leg.gripper_seq and k == skip_release_of:
                continue
            if arducopter and seq == len(mission.items) - 1:
                continue  # ModeAuto::verify_land disarms instead of reporting it reached
            emit(veh, mavlink.MAVLink_mission_item_reached_message(seq))
            emit(veh, mavlink.MAVLink_mission_current_message(min(seq + 1, len(mission.items) - 1),
                                                              len(mission.items) - 1, 2, 0))
        if k == skip_release_of:
            break
    clock["sim"] += dt_s
    telemetry(mission.truck_m, 0.0, True, mavlink.MAV_LANDED_STATE_ON_GROUND)
    clock["sim"] += dt_s
    telemetry(mission.truck_m, 0.0, False, mavlink.MAV_LANDED_STATE_ON_GROUND)
    if arducopter:  # the disarm resets the mission (AP_Arming_Copter::disarm)
        emit(veh, mavlink.MAVLink_mission_current_message(1, len(mission.items) - 1, 3, 0))
    return out
