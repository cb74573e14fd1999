"""COMMAND_LONG / COMMAND_INT: one handler per MAV_CMD, as ArduCopter answers them.

:data:`COMMANDS` maps a MAV_CMD to its handler; a handler takes the node, the
seven params (COMMAND_INT's x/y/z as params 5-7) and the command's location,
turns them into commander requests, and returns the MAV_RESULT and any
messages to send after the COMMAND_ACK. A command not in the table is
UNSUPPORTED (the node answers every command, docs/MAVLINK.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Protocol

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.commander import Commander
from autopilot.messages import GuidedTarget
from autopilot.node.builders import MessageBuilder, Snapshot
from autopilot.node.guided import Location, global_enu
from autopilot.node.streams import StreamScheduler
from autopilot.requests import (
    ArmRequest,
    ChangeSpeed,
    GuidedRequest,
    MissionStart,
    Mode,
    PauseContinue,
    ReleaseParcel,
    SetHome,
    SetModeRequest,
    TakeoffRequest,
    Verdict,
)
from protocol.geodesy import GeoOrigin

M = mavlink


class NodeServices(Protocol):
    """What a command handler may use of the node (``autopilot.node.node.VehicleNode`` is one)."""

    commander: Commander
    messages: MessageBuilder
    streams: StreamScheduler
    snapshot: Snapshot | None
    origin: GeoOrigin
    on_battery_reset: Callable[[float], None] | None

    def text(self, severity: int, text: str) -> list: ...
    def notices(self, notices, snap: Snapshot | None = None) -> list: ...
    def one_message(self, mid: int) -> list: ...
    def mission_set_current(self, seq: int) -> list: ...
    def here(self) -> np.ndarray | None: ...


FORCE_DISARM_MAGIC = 21196
"""COMPONENT_ARM_DISARM param2 that disarms in flight (ArduPilot's magic number)."""

Result = tuple[int, list]
Handler = Callable[[NodeServices, list, Location], Result]


def location(msg) -> Location:
    """The command's location: COMMAND_INT's frame and integers; COMMAND_LONG's degrees in params 5-7.

    ArduPilot reads a COMMAND_LONG's altitude as in COMMAND_INT's default frame for
    the command (above home; AMSL for DO_SET_HOME, as the spec says)."""
    if msg.get_type() == "COMMAND_INT":
        return Location(msg.frame, msg.x, msg.y, msg.z)
    frame = M.MAV_FRAME_GLOBAL if msg.command == M.MAV_CMD_DO_SET_HOME else M.MAV_FRAME_GLOBAL_RELATIVE_ALT
    ok = all(math.isfinite(v) for v in (msg.param5, msg.param6))
    return Location(frame, round(msg.param5 * 1e7) if ok else 0, round(msg.param6 * 1e7) if ok else 0,
                    msg.param7)


def params(msg) -> list[float]:
    p = [msg.param1, msg.param2, msg.param3, msg.param4]
    if msg.get_type() == "COMMAND_INT":
        return p + [msg.x, msg.y, msg.z]
    return p + [msg.param5, msg.param6, msg.param7]


def _ok(v: Verdict) -> Result:
    return (M.MAV_RESULT_ACCEPTED if v.ok else M.MAV_RESULT_FAILED), []


def arm_disarm(node: NodeServices, p: list, loc: Location) -> Result:
    snap = node.snapshot
    if p[0] == 1:
        return _ok(node.commander.request(ArmRequest(
            True, estimate=snap.estimate if snap else None,
            battery_pct=snap.battery.remaining_pct if snap else 0.0)))
    if p[0] == 0:
        return _ok(node.commander.request(ArmRequest(False, force=int(p[1]) == FORCE_DISARM_MAGIC)))
    return M.MAV_RESULT_DENIED, node.text(M.MAV_SEVERITY_WARNING, f"ARM_DISARM param1={p[0]:g}")


def set_mode(node: NodeServices, p: list, loc: Location) -> Result:
    if not int(p[0]) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return M.MAV_RESULT_DENIED, node.text(M.MAV_SEVERITY_WARNING, "DO_SET_MODE needs custom mode")
    return _ok(node.commander.request(SetModeRequest(int(p[1]))))


def mission_start(node: NodeServices, p: list, loc: Location) -> Result:
    if p[0] != 0 or p[1] != 0:
        return M.MAV_RESULT_DENIED, []  # first/last item: ArduCopter does not support them
    return _ok(node.commander.request(MissionStart()))


def takeoff(node: NodeServices, p: list, loc: Location) -> Result:
    return _ok(node.commander.request(TakeoffRequest(float(p[6]))))


def return_to_launch(node: NodeServices, p: list, loc: Location) -> Result:
    return _ok(node.commander.request(SetModeRequest(Mode.RTL)))


def land(node: NodeServices, p: list, loc: Location) -> Result:
    return _ok(node.commander.request(SetModeRequest(Mode.LAND)))


def pause_continue(node: NodeServices, p: list, loc: Location) -> Result:
    if int(p[0]) not in (0, 1):
        return M.MAV_RESULT_DENIED, []
    return _ok(node.commander.request(PauseContinue(resume=int(p[0]) == 1)))


def reposition(node: NodeServices, p: list, loc: Location) -> Result:
    """MAV_CMD_DO_REPOSITION (QGC's "Go to location"), as ArduCopter: GUIDED to the point.

    Outside GUIDED only with MAV_DO_REPOSITION_FLAGS_CHANGE_MODE; lat/lon 0
    is DENIED; param1 > 0 is the ground speed (m/s)."""
    c = node.commander
    change = int(p[1]) & M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE if math.isfinite(p[1]) else 0
    if c.status.mode != Mode.GUIDED and not change:
        return M.MAV_RESULT_DENIED, []
    if loc.lat_e7 == 0 and loc.lon_e7 == 0:
        return M.MAV_RESULT_DENIED, []
    pos = global_enu(node.origin, loc.frame, loc.lat_e7, loc.lon_e7, loc.alt_m)
    if pos is None:
        return M.MAV_RESULT_DENIED, []
    speed = float(p[0]) if math.isfinite(p[0]) and p[0] > 0 else None
    return _ok(c.request(GuidedRequest(GuidedTarget(position_m=pos, speed_mps=speed), switch_mode=True)))


def set_home(node: NodeServices, p: list, loc: Location) -> Result:
    """MAV_CMD_DO_SET_HOME: param1 = 1 (or lat/lon 0) here, else the given point (AMSL for COMMAND_LONG).

    Home is where relative altitudes are measured from: HOME_POSITION,
    ``relative_alt`` and the stored mission's relative items follow it, as
    on ArduPilot. A home outside the fence is FAILED."""
    use_here = p[0] == 1 or (loc.lat_e7 == 0 and loc.lon_e7 == 0)
    new = node.here() if use_here else global_enu(node.origin, loc.frame, loc.lat_e7, loc.lon_e7, loc.alt_m)
    if new is None:
        return M.MAV_RESULT_FAILED, node.text(M.MAV_SEVERITY_WARNING, "Set home: no position")
    origin = replace(node.origin, home_enu_m=(float(new[0]), float(new[1]), float(new[2])))
    v = node.commander.request(SetHome(origin))
    if not v.ok:
        return M.MAV_RESULT_FAILED, node.text(M.MAV_SEVERITY_WARNING, v.reason)
    node.origin = origin
    return M.MAV_RESULT_ACCEPTED, [node.messages.home_position()]


def get_home_position(node: NodeServices, p: list, loc: Location) -> Result:
    return M.MAV_RESULT_ACCEPTED, node.one_message(M.MAVLINK_MSG_ID_HOME_POSITION)


def request_capabilities(node: NodeServices, p: list, loc: Location) -> Result:
    return M.MAV_RESULT_ACCEPTED, [node.messages.autopilot_version()]


def request_message(node: NodeServices, p: list, loc: Location) -> Result:
    out = node.one_message(int(p[0]))
    return (M.MAV_RESULT_ACCEPTED, out) if out else (M.MAV_RESULT_FAILED, [])


def set_message_interval(node: NodeServices, p: list, loc: Location) -> Result:
    ok = node.streams.set_message_interval(int(p[0]), float(p[1]))
    return (M.MAV_RESULT_ACCEPTED if ok else M.MAV_RESULT_FAILED), []


def get_message_interval(node: NodeServices, p: list, loc: Location) -> Result:
    mid = int(p[0])
    iv = node.streams.interval_s(mid)
    us = 0 if iv is None else (-1 if math.isinf(iv) else round(iv * 1e6))
    return M.MAV_RESULT_ACCEPTED, [M.MAVLink_message_interval_message(mid, us)]


def set_mission_current(node: NodeServices, p: list, loc: Location) -> Result:
    out = node.mission_set_current(int(p[0]))
    return (M.MAV_RESULT_ACCEPTED, out) if out else (M.MAV_RESULT_FAILED, [])


def gripper(node: NodeServices, p: list, loc: Location) -> Result:
    """DO_GRIPPER release outside the mission: the release is announced as a mission's is
    (protocol.vehicle_texts, with where it happened); a grab changes nothing."""
    if int(p[1]) != M.GRIPPER_ACTION_RELEASE:
        return M.MAV_RESULT_ACCEPTED, []
    c = node.commander
    v = c.request(ReleaseParcel())
    if not v.ok:
        return M.MAV_RESULT_FAILED, node.text(M.MAV_SEVERITY_WARNING, v.reason)
    return M.MAV_RESULT_ACCEPTED, node.notices(c.take_notices())


def battery_reset(node: NodeServices, p: list, loc: Location) -> Result:
    """MAV_CMD_BATTERY_RESET on the ground: param1 the instance mask (ours is 0), param2 the percentage."""
    if not int(p[0]) & 1:
        return M.MAV_RESULT_FAILED, node.text(M.MAV_SEVERITY_WARNING, "Battery reset: no battery 0 in mask")
    if not 0 <= p[1] <= 100:
        return M.MAV_RESULT_DENIED, node.text(M.MAV_SEVERITY_WARNING,
                                              f"Battery reset: {p[1]:g}% outside 0..100")
    st = node.commander.status
    if st.armed or not st.landed:
        return M.MAV_RESULT_FAILED, node.text(M.MAV_SEVERITY_WARNING, "Battery reset refused: armed")
    if node.on_battery_reset is None:
        return M.MAV_RESULT_UNSUPPORTED, []
    node.on_battery_reset(float(p[1]))
    return M.MAV_RESULT_ACCEPTED, node.text(M.MAV_SEVERITY_INFO, f"Battery reset to {p[1]:.0f}%")


def change_speed(node: NodeServices, p: list, loc: Location) -> Result:
    # ArduCopter: param1 > 2.9 descent, > 1.9 climb, else horizontal; param2 m/s, positive.
    kind = (M.SPEED_TYPE_DESCENT_SPEED if p[0] > 2.9 else M.SPEED_TYPE_CLIMB_SPEED if p[0] > 1.9
            else M.SPEED_TYPE_GROUNDSPEED)
    ok = node.commander.request(ChangeSpeed(float(p[1]), kind)).ok
    return (M.MAV_RESULT_ACCEPTED if ok else M.MAV_RESULT_DENIED), []


COMMANDS: dict[int, Handler] = {
    M.MAV_CMD_COMPONENT_ARM_DISARM: arm_disarm,
    M.MAV_CMD_DO_SET_MODE: set_mode,
    M.MAV_CMD_MISSION_START: mission_start,
    M.MAV_CMD_NAV_TAKEOFF: takeoff,
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: return_to_launch,
    M.MAV_CMD_NAV_LAND: land,
    M.MAV_CMD_DO_PAUSE_CONTINUE: pause_continue,
    M.MAV_CMD_DO_REPOSITION: reposition,
    M.MAV_CMD_DO_SET_HOME: set_home,
    M.MAV_CMD_GET_HOME_POSITION: get_home_position,
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: request_capabilities,
    M.MAV_CMD_REQUEST_MESSAGE: request_message,
    M.MAV_CMD_SET_MESSAGE_INTERVAL: set_message_interval,
    M.MAV_CMD_GET_MESSAGE_INTERVAL: get_message_interval,
    M.MAV_CMD_DO_SET_MISSION_CURRENT: set_mission_current,
    M.MAV_CMD_DO_GRIPPER: gripper,
    M.MAV_CMD_BATTERY_RESET: battery_reset,
    M.MAV_CMD_DO_CHANGE_SPEED: change_speed,
}
"""MAV_CMD -> handler (the PX4 receiver's shape: one function per command)."""


__all__ = ["COMMANDS", "FORCE_DISARM_MAGIC", "Handler", "location", "params"]
