"""How an ArduCopter stores a mission item, for the sitl's ArduPilot fidelity mode.

ArduPilot does not keep the MAVLink item it was sent: ``AP_Mission``
converts it to a 15-byte ``Mission_Command`` (libraries/AP_Mission/AP_Mission.cpp,
``mavlink_int_to_mission_cmd``) and builds a new item from that when asked
(``mission_cmd_to_mavlink_int``, ``read_cmd_from_storage``).  In fidelity
mode the vehicle stores, flies and returns what an ArduCopter would:

* location commands keep lat/lon as sent and the altitude in whole
  centimetres (``alt = z * 100`` as int32, truncated); they come back in the
  float frame (``MAV_FRAME_GLOBAL_RELATIVE_ALT`` / ``MAV_FRAME_GLOBAL``) even
  in a MISSION_ITEM_INT;
* commands without a location come back in frame 0 with x/y/z 0;
* per command only what Copter stores survives: NAV_WAYPOINT and
  NAV_TAKEOFF param1 as uint16 (NAV_WAYPOINT's acceptance radius, pass radius
  and yaw are dropped); NAV_LAND param1 as uint16 and param4 as the sign of a
  yaw direction (+-1); DO_GRIPPER param1/param2 as uint8; DO_CHANGE_SPEED
  param1 uint8, param2 float, param3 int8; NAV_RETURN_TO_LAUNCH nothing;
* ``autocontinue`` is 1; item 0 is always home (:func:`home_item`).

Commands this vehicle does not fly are refused before storage, so only
those are modelled.  Pure functions; the GCS side's checker
(gcs/mission/readback.py) is written separately on purpose.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.geodesy import GeoOrigin
from protocol.mission_items import MissionItem, has_location

M = mavlink

_FLOAT_FRAME = {
    M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    M.MAV_FRAME_GLOBAL_INT: M.MAV_FRAME_GLOBAL,
}


def _uint(v: float, bits: int) -> float:
    if not math.isfinite(v):
        return 0.0
    return float(int(min(max(math.trunc(v), 0), 2**bits - 1)))


def _int8(v: float) -> float:
    return float(int(min(max(math.trunc(v), -128), 127))) if math.isfinite(v) else 0.0


def _cm(z: float) -> float:
    """The altitude ArduPilot keeps: float32 metres * 100 truncated to int32 cm, back as float32 m."""
    cm = int(np.float32(z) * np.float32(100.0))
    return float(np.float32(cm) * np.float32(0.01))


def stored_as_arducopter(item: MissionItem) -> MissionItem:
    """The item an ArduCopter keeps (and reads back) for ``item``; seq 0 is replaced by home elsewhere."""
    c = item.command
    p = [0.0, 0.0, 0.0, 0.0]
    if c in (M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_TAKEOFF):
        p[0] = _uint(item.param1, 16)
    elif c == M.MAV_CMD_NAV_LAND:
        p[0] = _uint(item.param1, 16)
        p[3] = -1.0 if math.isfinite(item.param4) and item.param4 < 0 else 1.0
    elif c == M.MAV_CMD_DO_GRIPPER:
        p[0], p[1] = _uint(item.param1, 8), _uint(item.param2, 8)
    elif c == M.MAV_CMD_DO_CHANGE_SPEED:
        p[0], p[1], p[2] = _uint(item.param1, 8), item.param2, _int8(item.param3)
    elif c != M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        p = [item.param1, item.param2, item.param3, item.param4]
    out = replace(item, param1=p[0], param2=p[1], param3=p[2], param4=p[3], autocontinue=1, current=0)
    if has_location(c):
        return replace(out, frame=_FLOAT_FRAME.get(item.frame, item.frame), z=_cm(item.z))
    return replace(out, frame=0, x=0, y=0, z=0.0)


def home_item(origin: GeoOrigin) -> MissionItem:
    """Item 0 as ArduPilot reads it back: NAV_WAYPOINT at home, absolute altitude (AMSL, cm)."""
    home = origin.home
    return MissionItem(seq=0, command=M.MAV_CMD_NAV_WAYPOINT, frame=M.MAV_FRAME_GLOBAL,
                       x=round(home.lat_deg * 1e7), y=round(home.lon_deg * 1e7), z=_cm(home.alt_m))
