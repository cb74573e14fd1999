"""The vehicle's MAVLink messages, built from what it knows: estimate, GPS fix, battery, commander status.

Telemetry is the vehicle's ESTIMATE (as on a real vehicle), converted from ENU
/ FLU to NED / FRD and WGS-84 with :mod:`protocol.geodesy`. Every timestamp is
simulated time since boot (the snapshot's ``t_s`` minus the first one seen).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.commander import Commander
from autopilot.messages import GPS_UERE_M, BatterySample, Estimate, GpsSample  # UERE: the receiver's
from autopilot.requests import Mode
from protocol.geodesy import GeoOrigin, enu_flu_quaternion_to_ned_frd_euler_rad, enu_to_ned, flu_to_frd

M = mavlink

CAPABILITIES = (
    M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
)
"""What this vehicle really does (no FTP, no fence/rally upload, no terrain)."""

FLIGHT_SW_VERSION = (0 << 24) | (1 << 16) | (0 << 8) | M.FIRMWARE_VERSION_TYPE_DEV

_SENSORS = (
    M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL | M.MAV_SYS_STATUS_SENSOR_3D_MAG
    | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | M.MAV_SYS_STATUS_SENSOR_GPS | M.MAV_SYS_STATUS_AHRS
    | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | M.MAV_SYS_STATUS_SENSOR_BATTERY
)

def gps_accuracy_m(g: GpsSample) -> tuple[float, float]:
    """(horizontal DRMS, vertical 1 sigma) accuracy of a fix, m: GPS_RAW_INT h_acc / v_acc.

    ``GpsSample.eph_m`` / ``epv_m`` are the receiver's 1-sigma error per horizontal
    axis and vertically; the horizontal radial error is sqrt(2) x the per-axis one."""
    return math.sqrt(2.0) * g.eph_m, g.epv_m


@dataclass(frozen=True)
class Snapshot:
    """What the vehicle knows at ``t_s`` (simulated): its estimate, last GPS fix, battery."""

    t_s: float
    estimate: Estimate
    gps: GpsSample | None
    battery: BatterySample
    throttle_pct: float = 0.0
    wind: tuple[float, float] | None = None
    """The vehicle's wind estimate: (speed m/s, direction it blows from, degrees); None: none yet."""


class MessageBuilder:
    """One method per message; :attr:`by_id` is the table the streams and MAV_CMD_REQUEST_MESSAGE use."""

    def __init__(self, commander: Commander, origin: GeoOrigin, system_id: int = 1,
                 unix_time_at_t0_s: float | None = None):
        self.commander = commander
        self.origin = origin
        """Where ENU (0, 0, 0) and home are; the node replaces it on MAV_CMD_DO_SET_HOME."""
        self.system_id = system_id
        self.unix_time_at_t0_s = unix_time_at_t0_s
        self.boot_t_s: float | None = None
        """Simulated time of the first snapshot: time_boot_ms counts from it."""
        self.now_t_s = 0.0
        """The latest snapshot's time (for messages built without one)."""
        self._gps_time_known = False
        self.by_id: dict[int, Callable[[Snapshot], object]] = {
            M.MAVLINK_MSG_ID_SYS_STATUS: self.sys_status,
            M.MAVLINK_MSG_ID_ATTITUDE: self.attitude,
            M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: self.global_position_int,
            M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: self.local_position_ned,
            M.MAVLINK_MSG_ID_GPS_RAW_INT: self.gps_raw_int,
            M.MAVLINK_MSG_ID_BATTERY_STATUS: self.battery_status,
            M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: self.extended_sys_state,
            M.MAVLINK_MSG_ID_VFR_HUD: self.vfr_hud,
            M.MAVLINK_MSG_ID_SYSTEM_TIME: self.system_time,
            M.MAVLINK_MSG_ID_WIND: self.wind,
            M.MAVLINK_MSG_ID_AUTOPILOT_VERSION: lambda s: self.autopilot_version(),
            M.MAVLINK_MSG_ID_HOME_POSITION: lambda s: self.home_position(),
            M.MAVLINK_MSG_ID_MISSION_CURRENT: lambda s: self.mission_current(),
        }

    def seen(self, s: Snapshot) -> None:
        """A tick's snapshot: the clock messages without one are stamped with."""
        if self.boot_t_s is None:
            self.boot_t_s = s.t_s
        self.now_t_s = s.t_s

    def time_boot_ms(self, t_s: float) -> int:
        return int(round((t_s - (self.boot_t_s or 0.0)) * 1000.0)) & 0xFFFFFFFF

    def mission_current(self) -> M.MAVLink_mission_current_message:
        st = self.commander.status
        ex = st.mission
        seq = max(ex.seq, 1 if ex.valid else 0)
        total = ex.total if ex.valid else 0xFFFF
        mode = 1 if st.mode == Mode.AUTO else (2 if ex.in_progress else 0)
        return M.MAVLink_mission_current_message(seq, total, ex.state, mode)

    def autopilot_version(self) -> M.MAVLink_autopilot_version_message:
        return M.MAVLink_autopilot_version_message(
            CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0,
            self.system_id,
        )

    def home_position(self) -> M.MAVLink_home_position_message:
        home = self.origin.home
        x, y, z = (float(v) for v in enu_to_ned(self.origin.home_enu_m))
        return M.MAVLink_home_position_message(
            round(home.lat_deg * 1e7), round(home.lon_deg * 1e7), round(home.alt_m * 1000.0),
            x, y, z, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(self.time_boot_ms(self.now_t_s) * 1000),
        )

    def sys_status(self, s: Snapshot) -> M.MAVLink_sys_status_message:
        c = self.commander
        st = c.status
        est = s.estimate
        present = _SENSORS | M.MAV_SYS_STATUS_PREARM_CHECK
        if st.fence_enabled:
            present |= M.MAV_SYS_STATUS_GEOFENCE
        enabled = present
        healthy = present & ~(M.MAV_SYS_STATUS_PREARM_CHECK | M.MAV_SYS_STATUS_GEOFENCE
                              | M.MAV_SYS_STATUS_SENSOR_GPS | M.MAV_SYS_STATUS_AHRS)
        if s.gps is not None and s.gps.fix_type >= 3:
            healthy |= M.MAV_SYS_STATUS_SENSOR_GPS
        if est.converged and est.healthy:
            healthy |= M.MAV_SYS_STATUS_AHRS
        if st.fence_enabled and st.failsafe != "fence":
            healthy |= M.MAV_SYS_STATUS_GEOFENCE
        if st.armed or c.arm_checks(est, s.battery.remaining_pct).ok:
            healthy |= M.MAV_SYS_STATUS_PREARM_CHECK
        if st.crashed:
            healthy &= ~(M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
                         | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION)
        b = s.battery
        return M.MAVLink_sys_status_message(
            present, enabled, healthy, 0, int(round(b.voltage_v * 1000)), int(round(b.current_a * 100)),
            int(max(0, min(100, round(b.remaining_pct)))), 0, 0, 0, 0, 0, 0,
        )

    def attitude(self, s: Snapshot) -> M.MAVLink_attitude_message:
        roll, pitch, yaw = enu_flu_quaternion_to_ned_frd_euler_rad(s.estimate.quaternion)
        p, q, r = flu_to_frd(s.estimate.angular_velocity_radps)
        return M.MAVLink_attitude_message(self.time_boot_ms(s.t_s), roll, pitch, yaw, p, q, r)

    def _heading_cdeg(self, est: Estimate) -> int:
        _, _, yaw = enu_flu_quaternion_to_ned_frd_euler_rad(est.quaternion)
        return int(round(math.degrees(yaw) * 100)) % 36000

    def global_position_int(self, s: Snapshot) -> M.MAVLink_global_position_int_message:
        est = s.estimate
        lat, lon, alt = self.origin.to_int(est.position_m)
        v = enu_to_ned(est.velocity_mps) * 100.0
        return M.MAVLink_global_position_int_message(
            self.time_boot_ms(s.t_s), lat, lon, int(round(self.origin.amsl_m(est.position_m) * 1000)),
            int(round(alt * 1000)), int(round(v[0])), int(round(v[1])), int(round(v[2])),
            self._heading_cdeg(est),
        )

    def local_position_ned(self, s: Snapshot) -> M.MAVLink_local_position_ned_message:
        p = enu_to_ned(s.estimate.position_m)
        v = enu_to_ned(s.estimate.velocity_mps)
        return M.MAVLink_local_position_ned_message(self.time_boot_ms(s.t_s), *map(float, p), *map(float, v))

    def gps_raw_int(self, s: Snapshot) -> M.MAVLink_gps_raw_int_message:
        g = s.gps
        t_us = self.time_boot_ms(s.t_s) * 1000
        if g is None:
            return M.MAVLink_gps_raw_int_message(t_us, M.GPS_FIX_TYPE_NO_GPS, 0, 0, 0, 65535, 65535, 65535,
                                                 65535, 255)
        if g.fix_type < M.GPS_FIX_TYPE_3D_FIX or not np.all(np.isfinite(g.position_m)):
            # No fix: the receiver's position is NaN; report the fix type with unknown fields.
            return M.MAVLink_gps_raw_int_message(t_us, g.fix_type, 0, 0, 0, 65535, 65535, 65535,
                                                 65535, g.satellites)
        lat, lon, alt = self.origin.to_int(g.position_m)
        vel = float(np.hypot(g.velocity_mps[0], g.velocity_mps[1]))
        cog = (int(round(math.degrees(math.atan2(g.velocity_mps[0], g.velocity_mps[1])) * 100)) % 36000
               if vel > 0.2 else 65535)
        h_acc_m, v_acc_m = gps_accuracy_m(g)
        hdop, vdop = h_acc_m / GPS_UERE_M, v_acc_m / GPS_UERE_M
        return M.MAVLink_gps_raw_int_message(
            t_us, g.fix_type, lat, lon, int(round(self.origin.amsl_m(g.position_m) * 1000)),
            int(min(65534, round(hdop * 100))), int(min(65534, round(vdop * 100))),
            int(round(vel * 100)), cog, g.satellites,
            0, int(min(2**32 - 1, round(h_acc_m * 1000))), int(min(2**32 - 1, round(v_acc_m * 1000))),
        )

    def system_time(self, s: Snapshot) -> M.MAVLink_system_time_message:
        """SYSTEM_TIME: Unix time from the GPS clock (0 until a fix has given it) and time since boot."""
        epoch = self.unix_time_at_t0_s
        fixed = s.gps is not None and s.gps.fix_type >= M.GPS_FIX_TYPE_3D_FIX
        self._gps_time_known = self._gps_time_known or fixed
        unix_us = int(round((epoch + s.t_s) * 1e6)) if epoch is not None and self._gps_time_known else 0
        return M.MAVLink_system_time_message(unix_us, self.time_boot_ms(s.t_s))

    def battery_status(self, s: Snapshot) -> M.MAVLink_battery_status_message:
        b = s.battery
        volts = [min(65534, int(round(b.voltage_v * 1000)))] + [65535] * 9
        return M.MAVLink_battery_status_message(
            0, M.MAV_BATTERY_FUNCTION_ALL, M.MAV_BATTERY_TYPE_LIPO, 32767, volts,
            int(round(b.current_a * 100)), int(round(b.consumed_mah)), int(round(b.energy_used_j / 100.0)),
            int(max(0, min(100, round(b.remaining_pct)))),
        )

    def wind(self, s: Snapshot) -> M.MAVLink_wind_message:
        """ardupilotmega WIND: direction the wind comes from (deg), speed, vertical speed (0)."""
        speed, from_deg = s.wind if s.wind is not None else (0.0, 0.0)
        return M.MAVLink_wind_message(from_deg, speed, 0.0)

    def extended_sys_state(self, s: Snapshot) -> M.MAVLink_extended_sys_state_message:
        landed_state = self.commander.status.landed_state
        return M.MAVLink_extended_sys_state_message(M.MAV_VTOL_STATE_UNDEFINED, landed_state)

    def vfr_hud(self, s: Snapshot) -> M.MAVLink_vfr_hud_message:
        est = s.estimate
        gs = float(np.hypot(est.velocity_mps[0], est.velocity_mps[1]))
        return M.MAVLink_vfr_hud_message(
            gs, gs, self._heading_cdeg(est) // 100, int(round(s.throttle_pct)),
            self.origin.amsl_m(est.position_m), float(est.velocity_mps[2]),
        )


__all__ = ["CAPABILITIES", "FLIGHT_SW_VERSION", "GPS_UERE_M", "MessageBuilder", "Snapshot", "gps_accuracy_m"]
