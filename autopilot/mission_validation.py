"""Which mission items this vehicle flies: the check every uploaded item passes (MAV_MISSION_RESULT).

The mission protocol's server calls :func:`validate_item` on each item of an
upload (the node hands it over); the executor flies only what passed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.mission_items import MissionItem

NAV_COMMANDS = frozenset({
    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_LAND,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
})
"""Mission items that fly somewhere (the rest act where the vehicle is)."""
_DO = {mavlink.MAV_CMD_DO_GRIPPER, mavlink.MAV_CMD_DO_CHANGE_SPEED}
SUPPORTED_COMMANDS = frozenset(NAV_COMMANDS | _DO)
_POSITION_FRAMES = {
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL,
}
_ANY_FRAME = {*_POSITION_FRAMES, mavlink.MAV_FRAME_MISSION}


def validate_item(item: MissionItem) -> int:
    """MAV_MISSION_ACCEPTED or the MAV_MISSION_RESULT that names what is wrong with one item."""
    if item.mission_type != mavlink.MAV_MISSION_TYPE_MISSION:
        return mavlink.MAV_MISSION_UNSUPPORTED
    if item.seq == 0:
        return mavlink.MAV_MISSION_ACCEPTED  # home: stored, never flown
    if item.command not in SUPPORTED_COMMANDS:
        return mavlink.MAV_MISSION_UNSUPPORTED
    params = (item.param1, item.param2, item.param3, item.param4, item.z)
    if not all(math.isfinite(v) for v in params):
        bad = next(i for i, v in enumerate(params) if not math.isfinite(v))
        return (mavlink.MAV_MISSION_INVALID_PARAM1, mavlink.MAV_MISSION_INVALID_PARAM2,
                mavlink.MAV_MISSION_INVALID_PARAM3, mavlink.MAV_MISSION_INVALID_PARAM4,
                mavlink.MAV_MISSION_INVALID_PARAM7)[bad]
    if item.command in NAV_COMMANDS:
        if item.frame not in _POSITION_FRAMES:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
        if not -900_000_000 <= item.x <= 900_000_000:
            return mavlink.MAV_MISSION_INVALID_PARAM5_X
        if not -1_800_000_000 <= item.y <= 1_800_000_000:
            return mavlink.MAV_MISSION_INVALID_PARAM6_Y
    elif item.frame not in _ANY_FRAME:
        return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
    if item.command == mavlink.MAV_CMD_NAV_WAYPOINT:
        if item.param1 < 0:
            return mavlink.MAV_MISSION_INVALID_PARAM1
        if item.param2 < 0:
            return mavlink.MAV_MISSION_INVALID_PARAM2
    if item.command == mavlink.MAV_CMD_DO_GRIPPER and item.param2 not in (
        mavlink.GRIPPER_ACTION_RELEASE, mavlink.GRIPPER_ACTION_GRAB
    ):
        return mavlink.MAV_MISSION_INVALID_PARAM2
    if item.command == mavlink.MAV_CMD_DO_CHANGE_SPEED and not (item.param2 == -1 or 0 < item.param2 <= 30):
        return mavlink.MAV_MISSION_INVALID_PARAM2
    return mavlink.MAV_MISSION_ACCEPTED


def validate_mission(items: Sequence[MissionItem]) -> int:
    """Every item valid and seqs 0..n-1 in order."""
    for i, it in enumerate(items):
        if it.seq != i:
            return mavlink.MAV_MISSION_INVALID_SEQUENCE
        r = validate_item(it)
        if r != mavlink.MAV_MISSION_ACCEPTED:
            return r
    return mavlink.MAV_MISSION_ACCEPTED


__all__ = ["NAV_COMMANDS", "SUPPORTED_COMMANDS", "validate_item", "validate_mission"]
