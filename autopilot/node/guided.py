"""Where a ground station says to go: MAVLink locations and position targets -> ENU, as ArduCopter reads them.

Pure functions of the message, the vehicle's estimate and the geographic
origin; the node turns what they return into commander requests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.messages import Estimate, GuidedTarget
from protocol.geodesy import GeoOrigin, ned_heading_to_enu_yaw_rad, ned_to_enu
from protocol.geometry import yaw_from_quaternion

M = mavlink

_GLOBAL_FRAMES = (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                  M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT,
                  M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT)


@dataclass(frozen=True)
class Location:
    """The location fields of a command: frame, lat/lon in 1e-7 degrees, altitude in metres."""

    frame: int
    lat_e7: int
    lon_e7: int
    alt_m: float


def body_to_enu(frd, yaw_enu_rad: float) -> np.ndarray:
    """A (forward, right, down) vector turned by the heading only (ArduCopter's rotate_body_frame_to_NE)."""
    f, r, d = (float(v) for v in frd)
    c, s = math.cos(yaw_enu_rad), math.sin(yaw_enu_rad)
    return np.array([f * c + r * s, f * s - r * c, -d])


def global_enu(origin: GeoOrigin, frame: int, lat_e7: int, lon_e7: int, alt_m: float) -> np.ndarray | None:
    """A WGS-84 point of a MAVLink global frame -> ENU (None: a frame we cannot place, e.g. terrain)."""
    if not (math.isfinite(alt_m) and -900_000_000 <= lat_e7 <= 900_000_000
            and -1_800_000_000 <= lon_e7 <= 1_800_000_000):
        return None
    if frame in (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
        return origin.from_int(lat_e7, lon_e7, alt_m)
    if frame in (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT):
        p = origin.from_int(lat_e7, lon_e7, 0.0)
        p[2] = origin.up_from_amsl_m(alt_m)
        return p
    return None


def position_target(msg, est: Estimate | None, origin: GeoOrigin) -> GuidedTarget | None:
    """SET_POSITION_TARGET_GLOBAL_INT / _LOCAL_NED -> a GUIDED target, as ArduCopter reads them.

    A position needs all three position bits clear of the type mask, a
    velocity all three velocity bits (MAVProxy and ArduCopter 4.6 never
    ignore single axes). Local frames: LOCAL_NED is about the origin that
    LOCAL_POSITION_NED uses; LOCAL_OFFSET_NED is an offset from here;
    BODY_NED and BODY_OFFSET_NED are offsets from here rotated by the
    heading (velocities rotate, never offset). Yaw is a NED heading, relative
    in the body frames. Other frames, or a mask that ignores both, are ignored;
    so is every target before the estimate has converged (``est`` None or not).
    """
    mask = msg.type_mask
    use_pos = mask & 0b111 != 0b111
    use_vel = mask & 0b111000 != 0b111000
    use_yaw = not mask & M.POSITION_TARGET_TYPEMASK_YAW_IGNORE
    if not (use_pos or use_vel) or est is None or not est.converged:
        return None
    here = np.array(est.position_m, dtype=float)
    yaw_now = yaw_from_quaternion(est.quaternion)
    frame = msg.coordinate_frame
    body = False
    pos = vel = None
    if msg.get_type() == "SET_POSITION_TARGET_GLOBAL_INT":
        if use_pos:
            pos = global_enu(origin, frame, msg.lat_int, msg.lon_int, msg.alt)
            if pos is None:
                return None
        elif frame not in _GLOBAL_FRAMES:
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
            d = body_to_enu(xyz, yaw_now) if body else ned_to_enu(xyz)
            pos = here + d if offset else d
        if use_vel:
            vel = (body_to_enu([msg.vx, msg.vy, msg.vz], yaw_now) if body
                   else ned_to_enu([msg.vx, msg.vy, msg.vz]))
    yaw = None
    if use_yaw and math.isfinite(msg.yaw):
        yaw = yaw_now - msg.yaw if body else ned_heading_to_enu_yaw_rad(msg.yaw)
    return GuidedTarget(position_m=pos, velocity_mps=vel, yaw_rad=yaw)


__all__ = ["Location", "body_to_enu", "global_enu", "position_target"]
