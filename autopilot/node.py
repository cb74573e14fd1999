"""The vehicle's MAVLink node: MAVLink in -> typed requests, vehicle state -> MAVLink out.

Pure where it can be: ``handle(msg, t_s, wall_s)`` and ``tick(snapshot, wall_s)``
return the pymavlink messages to send; the caller (``sitl.process``) owns the
socket. Identity, modes and message details follow
docs/MAVLINK.md: ArduPilot + QUADROTOR, component 1,
ArduCopter mode numbers, a COMMAND_ACK for every COMMAND_LONG/COMMAND_INT
(UNSUPPORTED when unknown), ArduPilot-style mission progress reporting.

Telemetry is the vehicle's ESTIMATE (as on a real vehicle), converted from ENU
/ FLU to NED / FRD and WGS-84 with :mod:`protocol.geodesy`. Stream intervals
are in simulated seconds (telemetry timestamps are simulated time). A
simulation faster than real time thins them in wall time, keeping their ratios:
the link carries what a vehicle flying at ``k`` times real time would send, with
``k = max(1, telemetry_wall_cap_hz / fastest stream's rate)``, and no stream goes
above the cap. A ground station that asked for position at 10 Hz and the battery at
1 Hz of a sitl at 180x with a 100 Hz cap gets 100 position and 10 battery messages
a wall second (not 100 of each), and HEARTBEAT at 10 Hz: the link is not flooded
with slow streams and a 1 Hz stream stays at least 1 Hz of wall time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.ardupilot_boot import ArduCopterBoot
from autopilot.ardupilot_storage import home_item, stored_as_arducopter
from autopilot.commander import Commander
from autopilot.messages import BatterySample, Estimate, GpsSample, GuidedTarget
from autopilot.mission import validate_item
from autopilot.notices import CurrentChanged, ItemReached, Notice, StatusText
from autopilot.params import ParamServer, ParamStore
from autopilot.requests import (
    ArmRequest,
    ChangeSpeed,
    EditMission,
    GcsHeartbeat,
    GuidedRequest,
    LoadMission,
    MissionStart,
    Mode,
    PauseContinue,
    ReleaseParcel,
    SetCurrent,
    SetHome,
    SetModeRequest,
    TakeoffRequest,
)
from protocol.command import command_ack
from protocol.geodesy import (
    GeoOrigin,
    enu_flu_quaternion_to_ned_frd_euler_rad,
    enu_to_ned,
    flu_to_frd,
    ned_heading_to_enu_yaw_rad,
    ned_to_enu,
)
from protocol.geometry import yaw_from_quaternion
from protocol.link import HeartbeatFields
from protocol.mission_items import MissionItem
from protocol.mission_server import MissionServer, MissionServerParams
from protocol.retransmit import RtoParams
from protocol.statustext import StatusTextSender

M = mavlink

HEARTBEAT_INTERVAL_S = 1.0
"""The vehicle's HEARTBEAT period, in its own (simulated) time."""

# Streams sent unasked (MAVSDK never asks), in Hz of simulated time.
DEFAULT_RATES_HZ: dict[int, float] = {
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    M.MAVLINK_MSG_ID_ATTITUDE: 10.0,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 10.0,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: 2.0,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    M.MAVLINK_MSG_ID_HOME_POSITION: 0.2,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    M.MAVLINK_MSG_ID_VFR_HUD: 4.0,
    M.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    M.MAVLINK_MSG_ID_WIND: 1.0,
    M.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
}

# REQUEST_DATA_STREAM groups, as ArduPilot maps them.
DATA_STREAMS: dict[int, tuple[int, ...]] = {
    M.MAV_DATA_STREAM_EXTENDED_STATUS: (M.MAVLINK_MSG_ID_SYS_STATUS, M.MAVLINK_MSG_ID_GPS_RAW_INT,
                                        M.MAVLINK_MSG_ID_MISSION_CURRENT),
    M.MAV_DATA_STREAM_POSITION: (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED),
    M.MAV_DATA_STREAM_EXTRA1: (M.MAVLINK_MSG_ID_ATTITUDE,),
    M.MAV_DATA_STREAM_EXTRA2: (M.MAVLINK_MSG_ID_VFR_HUD,),
    M.MAV_DATA_STREAM_EXTRA3: (M.MAVLINK_MSG_ID_BATTERY_STATUS, M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
                               M.MAVLINK_MSG_ID_SYSTEM_TIME, M.MAVLINK_MSG_ID_WIND),
}
_POSITION_STREAMS = (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED)
DATA_STREAMS[M.MAV_DATA_STREAM_ALL] = tuple(i for v in DATA_STREAMS.values() for i in v)

# ArduCopter's groups (ArduCopter/GCS_Mavlink.cpp STREAM_*_msgs), of the messages this vehicle has:
# EXTENDED_SYS_STATE is in none of them (only SET_MESSAGE_INTERVAL turns it on).
ARDUCOPTER_DATA_STREAMS: dict[int, tuple[int, ...]] = {
    **DATA_STREAMS,
    M.MAV_DATA_STREAM_EXTRA3: tuple(i for i in DATA_STREAMS[M.MAV_DATA_STREAM_EXTRA3]
                                    if i != M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE)
    + (M.MAVLINK_MSG_ID_EKF_STATUS_REPORT,),  # MSG_EKF_STATUS_REPORT is in STREAM_EXTRA3
}
ARDUCOPTER_DATA_STREAMS[M.MAV_DATA_STREAM_ALL] = tuple(
    i for k, v in ARDUCOPTER_DATA_STREAMS.items() if k != M.MAV_DATA_STREAM_ALL for i in v)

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

FORCE_DISARM_MAGIC = 21196

GPS_UERE_M = 0.4
"""User-equivalent range error (1 sigma, m) of the simulated receiver: the one assumption
behind GPS_RAW_INT's HDOP/VDOP. A receiver's 1-sigma error is DOP x UERE (horizontal: the
radial DRMS), so HDOP = DRMS / UERE. The simulated receiver's 0.2 m per-axis noise is that
of a dual-frequency, corrected receiver (UERE ~0.4 m), which makes the HDOP ~0.8 that 14
satellites in open sky give; a single-frequency receiver (UERE 1-2 m) would be ~5x noisier."""


def gps_accuracy_m(g: GpsSample) -> tuple[float, float]:
    """(horizontal DRMS, vertical 1 sigma) accuracy of a fix, m: GPS_RAW_INT h_acc / v_acc.

    ``GpsSample.eph_m`` / ``epv_m`` are the receiver's 1-sigma error per horizontal
    axis and vertically; the horizontal radial error is sqrt(2) x the per-axis one."""
    return math.sqrt(2.0) * g.eph_m, g.epv_m


@dataclass(frozen=True)
class NodeConfig:
    system_id: int = 1
    component_id: int = 1
    telemetry_wall_cap_hz: float = 25.0
    """Most messages per stream per wall second (the fastest stream's; see the module docstring)."""
    ardupilot_fidelity: bool = False
    """Behave as an ArduCopter does where a GCS can tell: no telemetry until asked (stream rates 0,
    ArduCopter's REQUEST_DATA_STREAM groups), missions stored and read back as AP_Mission does
    (autopilot/ardupilot_storage.py), legacy MISSION_REQUEST answered with a float MISSION_ITEM,
    re-requests every 1 s, INVALID_SEQUENCE for late duplicates."""
    unix_time_at_t0_s: float | None = None
    """Unix time at simulated t = 0: the GPS clock of SYSTEM_TIME (None: unknown, reported as 0)."""
    ardupilot_boot: ArduCopterBoot | None = None
    """With ``ardupilot_fidelity``: ArduCopter's first seconds (the commander's timeline too)."""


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


@dataclass(frozen=True)
class _Location:
    """The location fields of a command: frame, lat/lon in 1e-7 degrees, altitude in metres."""

    frame: int
    lat_e7: int
    lon_e7: int
    alt_m: float


def _body_to_enu(frd, yaw_enu_rad: float) -> np.ndarray:
    """A (forward, right, down) vector turned by the heading only (ArduCopter's rotate_body_frame_to_NE)."""
    f, r, d = (float(v) for v in frd)
    c, s = math.cos(yaw_enu_rad), math.sin(yaw_enu_rad)
    return np.array([f * c + r * s, f * s - r * c, -d])


class VehicleNode:
    """The vehicle's MAVLink face: commands, parameters, mission protocol, telemetry streams."""

    def __init__(self, commander: Commander, params: ParamStore, origin: GeoOrigin,
                 cfg: NodeConfig | None = None, capacity: int = 1000):
        self.cfg = cfg or NodeConfig()
        self.commander = commander
        self.params = params
        self._texts = StatusTextSender()
        self.param_server = ParamServer(params, say=self.text)
        self.origin = origin
        frames = frozenset({M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_MISSION,
                            M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})
        ap = self.cfg.ardupilot_fidelity
        server_params = MissionServerParams(capacity=capacity, supported_frames=frames,
                                            system_id=self.cfg.system_id, component_id=self.cfg.component_id)
        if ap:
            # GCS_MAVLINK re-requests every 1 s (MissionItemProtocol::update) and NACKs strays.
            server_params = replace(server_params, rto=RtoParams(initial_s=1.0, min_s=1.0, max_s=1.0),
                                    legacy_request_reply_int=False, nack_stale_items=True)
        self.mission_server = MissionServer(
            server_params,
            validator=validate_item,
            on_mission_changed=self._mission_changed,
            on_set_current=self._set_current,
            store=stored_as_arducopter if ap else None,
            home_item=(lambda: home_item(origin)) if ap else None,
            on_mission_edited=self._mission_edited,
        )
        self.data_streams = ARDUCOPTER_DATA_STREAMS if ap else DATA_STREAMS
        self.intervals_s: dict[int, float] = {
            k: math.inf if ap else 1.0 / v for k, v in DEFAULT_RATES_HZ.items()}
        self._last_sent: dict[int, tuple[float, float]] = {}
        self._wall_gate = -math.inf
        """No stream is due before this wall time (all wall-capped); -inf: look at every tick."""
        self._heartbeat_at: tuple[float, float] = (-math.inf, -math.inf)
        """(simulated, wall) time of the last HEARTBEAT from :meth:`tick`."""
        self._snap: Snapshot | None = None
        self._boot_t_s: float | None = None
        self._last_mission_key: tuple[int, int, int] | None = None
        self._last_state_key: tuple | None = None
        """(armed, mode, MAV_STATE, landed state) last sent: a change goes out at once."""
        self._gps_time_known = False
        self._position_known = False
        """Position streams wait for the first converged estimate (ArduPilot sends none before it)."""
        self._builders = {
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
            M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: self.ekf_status_report,
        }
        self._boot: ArduCopterBoot | None = self.cfg.ardupilot_boot
        """ArduCopter's first seconds (fidelity; autopilot/ardupilot_boot.py), None otherwise."""
        self.statustext_log: list[tuple[int, str]] = []
        """Every STATUSTEXT sent (severity, text), for the process's console and tests."""
        self.on_setup_signing: Callable[[bytes | None, int], None] | None = None
        """Installs (key, initial timestamp in 10 us units) or removes (None) the link's signing key."""
        self.on_battery_reset: Callable[[float], None] | None = None
        """MAV_CMD_BATTERY_RESET accepted on the ground: the battery monitor now counts from
        this percentage (the pack was swapped); the vehicle's battery owner resets it."""

    # -- identity -------------------------------------------------------------

    def heartbeat(self) -> HeartbeatFields:
        st = self.commander.status
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (M.MAV_MODE_FLAG_SAFETY_ARMED if st.armed else 0)
        return HeartbeatFields(type=M.MAV_TYPE_QUADROTOR, autopilot=M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                               base_mode=base, custom_mode=int(st.mode), system_status=st.system_status)

    # -- input ------------------------------------------------------------------

    def handle(self, msg, t_s: float, wall_s: float) -> list:
        """One received message -> the messages to send."""
        t = msg.get_type()
        if t == "HEARTBEAT":
            if msg.type == M.MAV_TYPE_GCS:
                self.commander.request(GcsHeartbeat(wall_s))
            return []
        if t in ("COMMAND_LONG", "COMMAND_INT"):
            return self._command(msg)
        if t.startswith("PARAM_"):
            if not self._for_us(msg):
                return []
            return self.param_server.handle(msg)
        if t == "SET_MODE":
            return self._set_mode_msg(msg)
        if t == "TIMESYNC":
            return self._timesync(msg, t_s)
        if t in ("SET_POSITION_TARGET_GLOBAL_INT", "SET_POSITION_TARGET_LOCAL_NED"):
            if msg.target_system in (0, self.cfg.system_id):
                target = self._position_target(msg)
                if target is not None:
                    # No answer in MAVLink; the commander says why it refused in a STATUSTEXT.
                    self.commander.request(GuidedRequest(target))
            return []

        if t == "REQUEST_DATA_STREAM":
            if not self._for_us(msg):
                return []
            ids = self.data_streams.get(msg.req_stream_id, ())
            for i in ids:
                if msg.start_stop == 0 or msg.req_message_rate <= 0:
                    self.intervals_s[i] = math.inf
                    self._wall_gate = -math.inf
                else:
                    self.intervals_s[i] = 1.0 / msg.req_message_rate
                    self._wall_gate = -math.inf
            return []
        if t in ("MISSION_ITEM", "MISSION_ITEM_INT") and msg.current == 2:
            return self._guided_item(msg) if self._for_us(msg) else []
        if t == "MISSION_SET_CURRENT":
            return self._mission_set_current(msg.seq) if self._for_us(msg) else []
        if t.startswith("MISSION_"):
            if (t == "MISSION_COUNT" and self._boot is not None and self._for_us(msg)
                    and not self._boot.mission_store_ready(t_s - (self._boot_t_s or 0.0))):
                # MissionItemProtocol::handle_mission_count before mission.init(): no room yet
                ack = M.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                    M.MAV_MISSION_NO_SPACE, msg.mission_type)
                return [ack, *self.text(M.MAV_SEVERITY_WARNING, "Only 0 items are supported")]
            self._sync_server()
            return self.mission_server.handle(msg, wall_s)
        if t == "SETUP_SIGNING":
            return self._setup_signing(msg)
        return []

    def _setup_signing(self, msg) -> list:
        """SETUP_SIGNING (MAVProxy ``signing setup``/``signing remove``), as ArduPilot handles it.

        Refused while armed. An all-zero key with timestamp 0 turns signing off.
        The link only lets this message through when it passed the signing
        check (signed with the current key, or the vehicle does not sign yet).
        """
        if not self._for_us(msg):
            return []
        if self.commander.status.armed:
            return self.text(M.MAV_SEVERITY_WARNING, "Refusing signing setup while armed")
        if self.on_setup_signing is None:
            return self.text(M.MAV_SEVERITY_WARNING, "Signing setup not available on this link")
        key = bytes(msg.secret_key)
        if not any(key) and msg.initial_timestamp == 0:
            self.on_setup_signing(None, 0)
            return self.text(M.MAV_SEVERITY_INFO, "Signing disabled")
        self.on_setup_signing(key, int(msg.initial_timestamp))
        return self.text(M.MAV_SEVERITY_INFO, "Signing key installed")

    def _set_mode_msg(self, msg) -> list:
        """SET_MODE, answered with a COMMAND_ACK whose command is SET_MODE's message id, as ArduPilot."""
        if msg.target_system not in (0, self.cfg.system_id):
            return []
        if not msg.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            result = M.MAV_RESULT_UNSUPPORTED
        else:
            ok = self.commander.request(SetModeRequest(msg.custom_mode)).ok
            result = M.MAV_RESULT_ACCEPTED if ok else M.MAV_RESULT_FAILED
        return [M.MAVLink_command_ack_message(M.MAVLINK_MSG_ID_SET_MODE, result, 0, 0,
                                              msg.get_srcSystem(), msg.get_srcComponent())]

    def _timesync(self, msg, t_s: float) -> list:
        """TIMESYNC request (tc1 = 0) -> the same ts1 with our clock in tc1 (ns of flight time since boot).

        The vehicle's clock is the one its telemetry timestamps use (simulated
        time), so a GCS that estimates the offset from TIMESYNC can line
        ``time_boot_ms`` up with its own clock."""
        if msg.tc1 != 0:
            return []  # an answer to someone else's request
        boot = self._boot_t_s if self._boot_t_s is not None else t_s
        return [M.MAVLink_timesync_message(int(round((t_s - boot) * 1e9)), msg.ts1)]

    def _mission_set_current(self, seq: int) -> list:
        """MISSION_SET_CURRENT -> MISSION_CURRENT of the item that is current now (0 restarts at 1)."""
        if not self.commander.request(SetCurrent(seq)).ok:
            return []
        self._sync_server()
        return [self.mission_current()]

    def _here(self) -> np.ndarray | None:
        snap = self._snap
        if snap is None or not snap.estimate.converged:
            return None
        return np.array(snap.estimate.position_m, dtype=float)

    def _global_enu(self, frame: int, lat_e7: int, lon_e7: int, alt_m: float) -> np.ndarray | None:
        """A WGS-84 point of a MAVLink global frame -> ENU (None: a frame we cannot place, e.g. terrain)."""
        if not (math.isfinite(alt_m) and -900_000_000 <= lat_e7 <= 900_000_000
                and -1_800_000_000 <= lon_e7 <= 1_800_000_000):
            return None
        if frame in (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
            return self.origin.from_int(lat_e7, lon_e7, alt_m)
        if frame in (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT):
            p = self.origin.from_int(lat_e7, lon_e7, 0.0)
            p[2] = self.origin.up_from_amsl_m(alt_m)
            return p
        return None

    def _position_target(self, msg) -> GuidedTarget | None:
        """SET_POSITION_TARGET_GLOBAL_INT / _LOCAL_NED -> a GUIDED target, as ArduCopter reads them.

        A position needs all three position bits clear of the type mask, a
        velocity all three velocity bits (MAVProxy and ArduCopter 4.6 never
        ignore single axes). Local frames: LOCAL_NED is about the origin that
        LOCAL_POSITION_NED uses; LOCAL_OFFSET_NED is an offset from here;
        BODY_NED and BODY_OFFSET_NED are offsets from here rotated by the
        heading (velocities rotate, never offset). Yaw is a NED heading, relative
        in the body frames. Other frames, or a mask that ignores both, are ignored.
        """
        mask = msg.type_mask
        use_pos = mask & 0b111 != 0b111
        use_vel = mask & 0b111000 != 0b111000
        use_yaw = not mask & M.POSITION_TARGET_TYPEMASK_YAW_IGNORE
        if not (use_pos or use_vel):
            return None
        est = self._snap.estimate if self._snap is not None else None
        here = self._here()
        if here is None or est is None:
            return None
        yaw_now = yaw_from_quaternion(est.quaternion)
        frame = msg.coordinate_frame
        body = False
        pos = vel = None
        if msg.get_type() == "SET_POSITION_TARGET_GLOBAL_INT":
            if use_pos:
                pos = self._global_enu(frame, msg.lat_int, msg.lon_int, msg.alt)
                if pos is None:
                    return None
            elif frame not in (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                               M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT,
                               M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT):
                return None
            if use_vel:
                vel = ned_to_enu([msg.vx, msg.vy, msg.vz])
        else:
            body = frame in (M.MAV_FRAME_BODY_NED, M.MAV_FRAME_BODY_OFFSET_NED)
            offset = body or frame == M.MAV_FRAME_LOCAL_OFFSET_NED
            if not (offset or frame == M.MAV_FRAME_LOCAL_NED):
                return None
            if use_pos:
                xyz = [msg.x, msg.y, msg.z]
                d = _body_to_enu(xyz, yaw_now) if body else ned_to_enu(xyz)
                pos = here + d if offset else d
            if use_vel:
                vel = (_body_to_enu([msg.vx, msg.vy, msg.vz], yaw_now) if body
                       else ned_to_enu([msg.vx, msg.vy, msg.vz]))
        yaw = None
        if use_yaw and math.isfinite(msg.yaw):
            yaw = yaw_now - msg.yaw if body else ned_heading_to_enu_yaw_rad(msg.yaw)
        return GuidedTarget(position_m=pos, velocity_mps=vel, yaw_rad=yaw)

    def _guided_item(self, msg) -> list:
        """A MISSION_ITEM(_INT) with current = 2: QGC's and MAVProxy's "fly to here" in GUIDED.

        Answered with MISSION_ACK ACCEPTED, or ERROR when refused (ArduCopter's
        ``handle_guided_request``); it never touches the stored mission."""
        item = MissionItem.from_msg(msg)
        ok = False
        if item.command == M.MAV_CMD_NAV_WAYPOINT and item.mission_type == M.MAV_MISSION_TYPE_MISSION:
            pos = self._global_enu(item.frame, item.x, item.y, item.z)
            ok = pos is not None and self.commander.request(GuidedRequest(GuidedTarget(position_m=pos))).ok
        result = M.MAV_MISSION_ACCEPTED if ok else M.MAV_MISSION_ERROR
        return [M.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(), result,
                                              M.MAV_MISSION_TYPE_MISSION)]

    def poll(self, wall_s: float) -> list:
        """Wall-clock timers (mission upload re-requests)."""
        return self.mission_server.poll(wall_s)

    def _for_us(self, msg) -> bool:
        return (getattr(msg, "target_system", 0) in (0, self.cfg.system_id)
                and getattr(msg, "target_component", 0) in (0, self.cfg.component_id))

    # -- mission storage --------------------------------------------------------

    def _mission_changed(self, items) -> None:
        self.commander.request(LoadMission(tuple(items)))

    def _mission_edited(self, items, first: int, last: int) -> None:
        """A partial write landed: the mission is edited in place, a flying mission goes on."""
        self.commander.request(EditMission(tuple(items), first, last))

    def _set_current(self, seq: int) -> None:
        self.commander.request(SetCurrent(seq))
        self.mission_server.mission_state = self.commander.status.mission.state

    def _sync_server(self) -> None:
        s = self.mission_server
        ms = self.commander.status.mission
        s.current_seq = max(ms.seq, 1 if ms.valid else 0)
        s.mission_state = ms.state

    def mission_current(self) -> M.MAVLink_mission_current_message:
        st = self.commander.status
        ex = st.mission
        seq = max(ex.seq, 1 if ex.valid else 0)
        total = ex.total if ex.valid else 0xFFFF
        mode = 1 if st.mode == Mode.AUTO else (2 if ex.in_progress else 0)
        return M.MAVLink_mission_current_message(seq, total, ex.state, mode)

    # -- commands ---------------------------------------------------------------

    def _command(self, msg) -> list:
        if msg.target_system not in (0, self.cfg.system_id) or msg.target_component not in (
            0, self.cfg.component_id
        ):
            return []
        cmd = msg.command
        p = [msg.param1, msg.param2, msg.param3, msg.param4]
        if msg.get_type() == "COMMAND_INT":
            p += [msg.x, msg.y, msg.z]
            loc = _Location(msg.frame, msg.x, msg.y, msg.z)
        else:
            p += [msg.param5, msg.param6, msg.param7]
            # COMMAND_LONG carries degrees; ArduPilot reads its altitude as in COMMAND_INT's default
            # frame for the command (above home; AMSL for DO_SET_HOME, as the spec says).
            frame = M.MAV_FRAME_GLOBAL if cmd == M.MAV_CMD_DO_SET_HOME else M.MAV_FRAME_GLOBAL_RELATIVE_ALT
            ok = all(math.isfinite(v) for v in (msg.param5, msg.param6))
            loc = _Location(frame, round(msg.param5 * 1e7) if ok else 0, round(msg.param6 * 1e7) if ok else 0,
                            msg.param7)
        result, extra = self._run_command(cmd, p, loc)
        return [command_ack(msg, result), *extra]

    def _run_command(self, cmd: int, p: list[float], loc: _Location) -> tuple[int, list]:

        c = self.commander
        snap = self._snap
        accepted, failed = M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_FAILED
        if cmd == M.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] == 1:
                v = c.request(ArmRequest(True, estimate=snap.estimate if snap else None,
                                         battery_pct=snap.battery.remaining_pct if snap else 0.0))
            elif p[0] == 0:
                v = c.request(ArmRequest(False, force=int(p[1]) == FORCE_DISARM_MAGIC))
            else:
                return M.MAV_RESULT_DENIED, self.text(M.MAV_SEVERITY_WARNING, f"ARM_DISARM param1={p[0]:g}")
            return (accepted if v.ok else failed), []
        if cmd == M.MAV_CMD_DO_SET_MODE:
            if not int(p[0]) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return M.MAV_RESULT_DENIED, self.text(M.MAV_SEVERITY_WARNING, "DO_SET_MODE needs custom mode")
            v = c.request(SetModeRequest(int(p[1])))
            return (accepted if v.ok else failed), []
        if cmd == M.MAV_CMD_MISSION_START:
            if p[0] != 0 or p[1] != 0:
                return M.MAV_RESULT_DENIED, []  # first/last item: ArduCopter does not support them
            v = c.request(MissionStart())
            return (accepted if v.ok else failed), []
        if cmd == M.MAV_CMD_NAV_TAKEOFF:
            v = c.request(TakeoffRequest(float(p[6])))
            return (accepted if v.ok else failed), []
        if cmd == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return (accepted if c.request(SetModeRequest(Mode.RTL)).ok else failed), []
        if cmd == M.MAV_CMD_NAV_LAND:
            return (accepted if c.request(SetModeRequest(Mode.LAND)).ok else failed), []
        if cmd == M.MAV_CMD_DO_PAUSE_CONTINUE:
            if int(p[0]) not in (0, 1):
                return M.MAV_RESULT_DENIED, []
            v = c.request(PauseContinue(resume=int(p[0]) == 1))
            return (accepted if v.ok else failed), []
        if cmd == M.MAV_CMD_DO_REPOSITION:
            return self._reposition(p, loc), []
        if cmd == M.MAV_CMD_DO_SET_HOME:
            return self._set_home(p, loc)
        if cmd == M.MAV_CMD_GET_HOME_POSITION:
            return accepted, self._one_message(M.MAVLINK_MSG_ID_HOME_POSITION)
        if cmd == M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            return accepted, [self.autopilot_version()]
        if cmd == M.MAV_CMD_REQUEST_MESSAGE:
            out = self._one_message(int(p[0]))
            return (accepted, out) if out else (failed, [])
        if cmd == M.MAV_CMD_SET_MESSAGE_INTERVAL:
            mid, us = int(p[0]), float(p[1])
            if mid not in DEFAULT_RATES_HZ:
                return failed, []
            if us < 0:
                self.intervals_s[mid] = math.inf
                self._wall_gate = -math.inf
            elif us == 0:  # the default rate (ArduCopter's is 0: off)
                default_hz = 0.0 if self.cfg.ardupilot_fidelity else DEFAULT_RATES_HZ[mid]
                self.intervals_s[mid] = 1.0 / default_hz if default_hz else math.inf
                self._wall_gate = -math.inf
            else:
                self.intervals_s[mid] = us * 1e-6
                self._wall_gate = -math.inf
            return accepted, []
        if cmd == M.MAV_CMD_GET_MESSAGE_INTERVAL:
            mid = int(p[0])
            iv = self.intervals_s.get(mid)
            us = 0 if iv is None else (-1 if math.isinf(iv) else round(iv * 1e6))
            return accepted, [M.MAVLink_message_interval_message(mid, us)]
        if cmd == M.MAV_CMD_DO_SET_MISSION_CURRENT:
            out = self._mission_set_current(int(p[0]))
            return (accepted, out) if out else (failed, [])
        if cmd == M.MAV_CMD_DO_GRIPPER:
            if int(p[1]) != M.GRIPPER_ACTION_RELEASE:
                return accepted, []
            v = c.request(ReleaseParcel())
            if not v.ok:
                return failed, self.text(M.MAV_SEVERITY_WARNING, v.reason)
            return accepted, self.text(M.MAV_SEVERITY_INFO, v.reason)
        if cmd == M.MAV_CMD_BATTERY_RESET:
            # param1: bitmask of battery instances (ours is instance 0), param2: percentage.
            if not int(p[0]) & 1:
                return failed, self.text(M.MAV_SEVERITY_WARNING, "Battery reset: no battery 0 in mask")
            if not 0 <= p[1] <= 100:
                return M.MAV_RESULT_DENIED, self.text(M.MAV_SEVERITY_WARNING,
                                                      f"Battery reset: {p[1]:g}% outside 0..100")
            st = c.status
            if st.armed or not st.landed:
                return failed, self.text(M.MAV_SEVERITY_WARNING, "Battery reset refused: armed")
            if self.on_battery_reset is None:
                return M.MAV_RESULT_UNSUPPORTED, []
            self.on_battery_reset(float(p[1]))
            return accepted, self.text(M.MAV_SEVERITY_INFO, f"Battery reset to {p[1]:.0f}%")
        if cmd == M.MAV_CMD_DO_CHANGE_SPEED:
            # ArduCopter: param1 > 2.9 descent, > 1.9 climb, else horizontal; param2 m/s, positive.
            kind = (M.SPEED_TYPE_DESCENT_SPEED if p[0] > 2.9 else M.SPEED_TYPE_CLIMB_SPEED if p[0] > 1.9
                    else M.SPEED_TYPE_GROUNDSPEED)
            return (accepted if c.request(ChangeSpeed(float(p[1]), kind)).ok else M.MAV_RESULT_DENIED), []
        return M.MAV_RESULT_UNSUPPORTED, []

    def _reposition(self, p: list[float], loc: _Location) -> int:
        """MAV_CMD_DO_REPOSITION (QGC's "Go to location"), as ArduCopter: GUIDED to the point.

        Outside GUIDED only with MAV_DO_REPOSITION_FLAGS_CHANGE_MODE; lat/lon 0
        is DENIED; param1 > 0 is the ground speed (m/s)."""
        c = self.commander
        change = int(p[1]) & M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE if math.isfinite(p[1]) else 0
        if c.status.mode != Mode.GUIDED and not change:
            return M.MAV_RESULT_DENIED
        if loc.lat_e7 == 0 and loc.lon_e7 == 0:
            return M.MAV_RESULT_DENIED
        pos = self._global_enu(loc.frame, loc.lat_e7, loc.lon_e7, loc.alt_m)
        if pos is None:
            return M.MAV_RESULT_DENIED
        speed = float(p[0]) if math.isfinite(p[0]) and p[0] > 0 else None
        v = c.request(GuidedRequest(GuidedTarget(position_m=pos, speed_mps=speed), switch_mode=True))
        return M.MAV_RESULT_ACCEPTED if v.ok else M.MAV_RESULT_FAILED

    def _set_home(self, p: list[float], loc: _Location) -> tuple[int, list]:
        """MAV_CMD_DO_SET_HOME: param1 = 1 (or lat/lon 0) here, else the given point (AMSL for COMMAND_LONG).

        Home is where relative altitudes are measured from: HOME_POSITION,
        ``relative_alt`` and the stored mission's relative items follow it, as
        on ArduPilot. A home outside the fence is FAILED."""
        use_here = p[0] == 1 or (loc.lat_e7 == 0 and loc.lon_e7 == 0)
        new = self._here() if use_here else self._global_enu(loc.frame, loc.lat_e7, loc.lon_e7, loc.alt_m)
        if new is None:
            return M.MAV_RESULT_FAILED, self.text(M.MAV_SEVERITY_WARNING, "Set home: no position")
        origin = replace(self.origin, home_enu_m=(float(new[0]), float(new[1]), float(new[2])))
        v = self.commander.request(SetHome(origin))
        if not v.ok:
            return M.MAV_RESULT_FAILED, self.text(M.MAV_SEVERITY_WARNING, v.reason)
        self.origin = origin
        return M.MAV_RESULT_ACCEPTED, [self.home_position()]

    # -- output -----------------------------------------------------------------

    def text(self, severity: int, text: str) -> list:
        """STATUSTEXT for ``text`` (chunked when over 50 bytes), logged for the console."""
        self.statustext_log.append((severity, text))
        return self._texts.messages(severity, text)

    def notices(self, notices: Iterable[Notice]) -> list:
        """Commander/executor notices -> STATUSTEXT, MISSION_ITEM_REACHED, MISSION_CURRENT."""
        out: list = []
        for n in notices:
            if isinstance(n, StatusText):
                out += self.text(n.severity, n.text)
            elif isinstance(n, ItemReached):
                out.append(M.MAVLink_mission_item_reached_message(n.seq))
            elif isinstance(n, CurrentChanged):
                out.append(self.mission_current())
            # ParcelReleased and LandedAndDisarm carry no message of their own (a StatusText does).
        return out

    def tick(self, snap: Snapshot, wall_s: float) -> list:
        """Streams due now (simulated interval and wall cap), plus queued commander notices."""
        self._snap = snap
        if self._boot_t_s is None:
            self._boot_t_s = snap.t_s
        out = self.notices(self.commander.take_notices())
        st = self.commander.status
        ms = st.mission
        key = (ms.seq, ms.state, int(st.mode == Mode.AUTO))
        if key != self._last_mission_key:
            self._last_mission_key = key
            out.append(self.mission_current())
            self._last_sent[M.MAVLINK_MSG_ID_MISSION_CURRENT] = (snap.t_s, wall_s)
        cap_hz = self.cfg.telemetry_wall_cap_hz
        min_wall = 1.0 / cap_hz
        # k: the wall speed-up of the link (module docstring); a stream's wall interval is its
        # interval / k, and never below the cap's. A stream asked for above the cap is only
        # capped: it does not set k (100 Hz ATTITUDE would otherwise slow every other stream
        # to its real-time rate).
        fastest = min((iv for iv in self.intervals_s.values() if iv >= min_wall), default=math.inf)
        k = max(1.0, cap_hz * fastest) if math.isfinite(fastest) else 1.0
        # HEARTBEAT at 1 Hz of the vehicle's own clock, as ArduPilot's SITL sends it (faster in
        # wall time when the simulation runs faster; thinned like the streams)
        # A change of arming, mode, state or landed state is sent at once (HEARTBEAT, and
        # EXTENDED_SYS_STATE when streamed): thinned streams would otherwise skip a short
        # flight's take-off and touchdown, which a ground station reads from them.
        state = (st.armed, st.mode, st.system_status, st.landed_state)
        changed = state != self._last_state_key
        self._last_state_key = state
        if changed or (snap.t_s - self._heartbeat_at[0] >= HEARTBEAT_INTERVAL_S - 1e-9
                       and wall_s - self._heartbeat_at[1] >= max(min_wall, HEARTBEAT_INTERVAL_S / k)):
            self._heartbeat_at = (snap.t_s, wall_s)
            out.append(self.heartbeat().to_msg())
        ess = M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE
        if changed and math.isfinite(self.intervals_s.get(ess, math.inf)):
            self._last_sent[ess] = (snap.t_s, wall_s)
            out += self._one_message(ess)
        if not self._position_known and snap.estimate.converged:
            self._position_known = True
            self._wall_gate = -math.inf
        if wall_s < self._wall_gate:
            return out  # every stream waits for its wall cap (a fast lockstep run ticks thousands a second)
        gate = math.inf
        for mid, iv in self.intervals_s.items():
            if math.isinf(iv):
                continue
            if mid in _POSITION_STREAMS and not self._position_known and (
                    self._boot is None or mid != M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT):
                continue
            last = self._last_sent.get(mid)
            wall_iv = max(min_wall, iv / k)
            if last is not None and (snap.t_s - last[0] < iv - 1e-9 or wall_s - last[1] < wall_iv):
                gate = min(gate, last[1] + wall_iv)
                continue
            # The stream's own schedule (the instant it was due), not when the tick happened to
            # come: a 10 Hz stream ticked at 25 Hz then averages 10 Hz, not 1 / 120 ms.
            nominal = snap.t_s
            if last is not None and snap.t_s - (last[0] + iv) < iv:
                nominal = last[0] + iv
            self._last_sent[mid] = (nominal, wall_s)
            gate = min(gate, wall_s + wall_iv)
            out += self._one_message(mid)
        self._wall_gate = gate
        return out

    def _time_boot_ms(self) -> int:
        if self._snap is None:
            return 0
        return int(round((self._snap.t_s - (self._boot_t_s or 0.0)) * 1000.0)) & 0xFFFFFFFF

    def _one_message(self, mid: int) -> list:
        if mid == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return [self.autopilot_version()]
        if mid == M.MAVLINK_MSG_ID_HOME_POSITION:
            if self._boot is not None and not self.commander.status.has_position:
                return []  # GCS_MAVLINK::send_home_position: nothing before home is set
            return [self.home_position()]
        if mid == M.MAVLINK_MSG_ID_MISSION_CURRENT:
            return [self.mission_current()]
        if mid == M.MAVLINK_MSG_ID_HEARTBEAT:
            return [self.heartbeat().to_msg()]
        snap = self._snap
        build = self._builders.get(mid)
        return [build(snap)] if build is not None and snap is not None else []

    # -- message builders --------------------------------------------------------

    def autopilot_version(self) -> M.MAVLink_autopilot_version_message:
        return M.MAVLink_autopilot_version_message(
            CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0,
            self.cfg.system_id,
        )

    def home_position(self) -> M.MAVLink_home_position_message:
        home = self.origin.home
        x, y, z = (float(v) for v in enu_to_ned(self.origin.home_enu_m))
        return M.MAVLink_home_position_message(
            round(home.lat_deg * 1e7), round(home.lon_deg * 1e7), round(home.alt_m * 1000.0),
            x, y, z, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(self._time_boot_ms() * 1000),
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
        return M.MAVLink_attitude_message(self._time_boot_ms(), roll, pitch, yaw, p, q, r)

    def _heading_cdeg(self, est: Estimate) -> int:
        _, _, yaw = enu_flu_quaternion_to_ned_frd_euler_rad(est.quaternion)
        return int(round(math.degrees(yaw) * 100)) % 36000

    def ekf_status_report(self, s: Snapshot) -> M.MAVLink_ekf_status_report_message:
        """The EKF's flags as ArduCopter reports them before and after it has a position (fidelity)."""
        flags = ArduCopterBoot.ekf_flags(self.commander.status.has_position)
        return M.MAVLink_ekf_status_report_message(flags, 0.1, 0.1, 0.1, 0.1, 0.0, 0.0)

    def global_position_int(self, s: Snapshot) -> M.MAVLink_global_position_int_message:
        est = s.estimate
        if self._boot is not None and not self.commander.status.has_position:
            # GCS_MAVLINK::send_global_position_int before a position: lat/lon 0
            return M.MAVLink_global_position_int_message(self._time_boot_ms(), 0, 0, 0, 0, 0, 0, 0,
                                                         self._heading_cdeg(est))
        lat, lon, alt = self.origin.to_int(est.position_m)
        v = enu_to_ned(est.velocity_mps) * 100.0
        return M.MAVLink_global_position_int_message(
            self._time_boot_ms(), lat, lon, int(round(self.origin.amsl_m(est.position_m) * 1000)),
            int(round(alt * 1000)), int(round(v[0])), int(round(v[1])), int(round(v[2])),
            self._heading_cdeg(est),
        )

    def local_position_ned(self, s: Snapshot) -> M.MAVLink_local_position_ned_message:
        p = enu_to_ned(s.estimate.position_m)
        v = enu_to_ned(s.estimate.velocity_mps)
        return M.MAVLink_local_position_ned_message(self._time_boot_ms(), *map(float, p), *map(float, v))

    def gps_raw_int(self, s: Snapshot) -> M.MAVLink_gps_raw_int_message:
        g = s.gps
        t_us = self._time_boot_ms() * 1000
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
        epoch = self.cfg.unix_time_at_t0_s
        fixed = s.gps is not None and s.gps.fix_type >= M.GPS_FIX_TYPE_3D_FIX
        self._gps_time_known = self._gps_time_known or fixed
        unix_us = int(round((epoch + s.t_s) * 1e6)) if epoch is not None and self._gps_time_known else 0
        return M.MAVLink_system_time_message(unix_us, self._time_boot_ms())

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


__all__ = [
    "CAPABILITIES", "DEFAULT_RATES_HZ", "NodeConfig", "Snapshot", "VehicleNode",
]
