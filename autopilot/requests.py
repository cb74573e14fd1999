"""What the node may ask the commander, and what it may read back.

The MAVLink node turns commands, mission-protocol events and GCS heartbeats
into these frozen requests and hands each to :meth:`Commander.request`, which
answers every one with a :class:`Verdict`; what the node reports (HEARTBEAT,
SYS_STATUS, EXTENDED_SYS_STATE, MISSION_CURRENT) it reads from one
:class:`CommanderStatus` snapshot. Nothing else passes between them, so the
commander stays the only owner of the mode, the arming state and the mission
executor (PX4's commander and navigator talk to the MAVLink module the same way,
through uORB topics).

The modes are ArduCopter's numbers, taken from pymavlink's ``mode_mapping_acm``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.messages import Estimate, GuidedTarget
from protocol.geodesy import GeoOrigin
from protocol.mission_items import MissionItem

_ACM_NUMBER = {name: number for number, name in mavutil.mode_mapping_acm.items()}

Mode = IntEnum("Mode", {name: _ACM_NUMBER[name] for name in
                        ("STABILIZE", "AUTO", "GUIDED", "LOITER", "RTL", "LAND", "BRAKE")})
"""The ArduCopter modes this vehicle flies, numbered as pymavlink's ``mode_mapping_acm``
(the identity both MAVProxy and MAVSDK can drive)."""


@dataclass(frozen=True)
class Verdict:
    """Answer to a request: ``ok`` and why it was refused, or what was done (sent as STATUSTEXT)."""

    ok: bool
    reason: str = ""


# -- requests -------------------------------------------------------------------


@dataclass(frozen=True)
class ArmRequest:
    """MAV_CMD_COMPONENT_ARM_DISARM: arm (pre-arm checks first) or disarm (``force``: even flying).

    The pre-arm checks judge ``estimate`` and ``battery_pct``, the snapshot the
    node last reported, so an arming refusal agrees with SYS_STATUS's PREARM_CHECK."""

    arm: bool
    force: bool = False
    estimate: Estimate | None = None
    battery_pct: float = 0.0


@dataclass(frozen=True)
class SetModeRequest:
    """SET_MODE / MAV_CMD_DO_SET_MODE's custom mode (an ArduCopter number; unknown ones are refused)."""

    custom_mode: int


@dataclass(frozen=True)
class GuidedRequest:
    """A GUIDED target (SET_POSITION_TARGET_*, a "fly to here" item, DO_REPOSITION).

    Outside GUIDED it is refused unless ``switch_mode`` (DO_REPOSITION with
    CHANGE_MODE): then the mode changes to GUIDED only if the target is acceptable."""

    target: GuidedTarget
    switch_mode: bool = False


@dataclass(frozen=True)
class TakeoffRequest:
    """MAV_CMD_NAV_TAKEOFF outside a mission: climb to ``altitude_m`` above home (GUIDED, armed)."""

    altitude_m: float


@dataclass(frozen=True)
class MissionStart:
    """MAV_CMD_MISSION_START: AUTO from the current item (first/last other than 0 are refused)."""

    first_seq: int = 0
    last_seq: int = 0


@dataclass(frozen=True)
class PauseContinue:
    """MAV_CMD_DO_PAUSE_CONTINUE: hold where the vehicle is (``resume`` False) or go on (True)."""

    resume: bool


@dataclass(frozen=True)
class LoadMission:
    """A completed upload (items already validated): the new stored mission; AUTO in flight holds."""

    items: Sequence[MissionItem]


@dataclass(frozen=True)
class EditMission:
    """A partial write landed: ``items`` is the whole mission with ``first..last`` replaced."""

    items: Sequence[MissionItem]
    first: int
    last: int


@dataclass(frozen=True)
class SetCurrent:
    """MISSION_SET_CURRENT / MAV_CMD_DO_SET_MISSION_CURRENT (0 restarts at item 1)."""

    seq: int


@dataclass(frozen=True)
class SetHome:
    """MAV_CMD_DO_SET_HOME: ``origin`` with the new home; refused outside the fence's footprint."""

    origin: GeoOrigin


@dataclass(frozen=True)
class GcsHeartbeat:
    """A ground station's HEARTBEAT at ``wall_s`` (the link-loss failsafe keeps wall time)."""

    wall_s: float


@dataclass(frozen=True)
class ReleaseParcel:
    """MAV_CMD_DO_GRIPPER release outside the mission (armed and flying only)."""


@dataclass(frozen=True)
class ChangeSpeed:
    """MAV_CMD_DO_CHANGE_SPEED: a new cruise, climb or descent speed (m/s, 0 < speed <= 30)."""

    speed_mps: float
    speed_type: int = mavlink.SPEED_TYPE_GROUNDSPEED


Request = (ArmRequest | SetModeRequest | GuidedRequest | TakeoffRequest | MissionStart | PauseContinue
           | LoadMission | EditMission | SetCurrent | SetHome | GcsHeartbeat | ReleaseParcel | ChangeSpeed)


# -- what the node reads back --------------------------------------------------------


@dataclass(frozen=True)
class MissionStatus:
    """The stored mission's progress, as MISSION_CURRENT and the mission protocol report it."""

    seq: int
    total: int
    """Items without home (MISSION_CURRENT.total)."""
    state: int
    """MISSION_STATE_*."""
    valid: bool
    """A flyable mission is stored (home and at least one item)."""
    in_progress: bool
    parcels_delivered: int
    cruise_speed_mps: float
    climb_speed_mps: float
    """Vertical limits now (DO_CHANGE_SPEED climb / descent, else the configured ones)."""
    descent_speed_mps: float


@dataclass(frozen=True)
class CommanderStatus:
    """The commander's state at one instant, as the ground station is told it."""

    armed: bool
    mode: Mode
    landed: bool
    crashed: bool
    failsafe: str | None
    """The failsafe in force ("battery", "gcs", "fence"), None when none is."""
    fence_enabled: bool
    system_status: int
    """MAV_STATE for HEARTBEAT."""
    landed_state: int
    """MAV_LANDED_STATE for EXTENDED_SYS_STATE."""
    mission: MissionStatus
    has_position: bool = True
    """An absolute position to fly with (``Commander.position_ok``; in ArduPilot fidelity not in
    the first seconds after boot, autopilot/ardupilot_boot.py)."""


__all__ = [
    "ArmRequest", "ChangeSpeed", "CommanderStatus", "EditMission", "GcsHeartbeat", "GuidedRequest",
    "LoadMission", "MissionStart", "MissionStatus", "Mode", "PauseContinue", "ReleaseParcel", "Request",
    "SetCurrent", "SetHome", "SetModeRequest", "TakeoffRequest", "Verdict",
]
