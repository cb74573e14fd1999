"""Is the mission read back from the vehicle the one we sent?  Accepting what ArduCopter changes.

A vehicle that stores missions as ArduPilot does does not give back the
items it was sent byte for byte (libraries/AP_Mission/AP_Mission.cpp,
``mavlink_int_to_mission_cmd`` / ``mission_cmd_to_mavlink_int`` /
``read_cmd_from_storage``):

* item 0 is always the vehicle's own home (NAV_WAYPOINT, absolute altitude
  in ``MAV_FRAME_GLOBAL``), whatever was uploaded there;
* altitudes are stored in whole centimetres (``alt = z * 100``, truncated);
  frames come back as the float twins (``GLOBAL_RELATIVE_ALT`` for
  ``..._INT``), commands without a location in frame 0;
* per command only some parameters are kept, as integers where the
  storage is an integer: Copter's NAV_WAYPOINT keeps param1 (hold, whole
  seconds) and drops param2-4 (acceptance radius, pass radius, yaw: it uses
  WPNAV_RADIUS); NAV_TAKEOFF keeps param1; NAV_LAND keeps param1 and
  rewrites param4 to +-1 (yaw direction); DO_GRIPPER keeps param1/param2 as
  small integers; DO_CHANGE_SPEED keeps param1 (integer), param2, param3;
* ``autocontinue`` is always 1 and ``current`` marks the item being flown.

:func:`compare_readback` accepts exactly those changes, lists them (a person
should know that the balcony's 0.5 m acceptance radius is not kept), and
names every other difference.  An exact copy (this project's sitl in its
default mode) is accepted with no notes.  Pure: no I/O.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.mission_items import FLOAT_TO_INT_FRAME, MissionItem, has_location

__all__ = ["ReadbackResult", "compare_readback"]

M = mavlink

# Per command: param index (1-4) -> how ArduCopter stores it.  "keep": as float;
# "u16"/"u8": truncated to an unsigned integer; "sign": stored as +-1 (0 -> 1).
# A parameter not listed is not stored (read back as 0).
_COPTER_PARAMS: dict[int, dict[int, str]] = {
    M.MAV_CMD_NAV_WAYPOINT: {1: "u16"},
    M.MAV_CMD_NAV_TAKEOFF: {1: "u16"},
    M.MAV_CMD_NAV_LAND: {1: "u16", 4: "sign"},
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: {},
    M.MAV_CMD_DO_GRIPPER: {1: "u8", 2: "u8"},
    M.MAV_CMD_DO_CHANGE_SPEED: {1: "u8", 2: "keep", 3: "i8"},
}
_PARAM_NAMES = {
    M.MAV_CMD_NAV_WAYPOINT: {1: "hold time", 2: "acceptance radius", 3: "pass radius", 4: "yaw"},
    M.MAV_CMD_NAV_LAND: {4: "yaw"},
    M.MAV_CMD_NAV_TAKEOFF: {1: "minimum pitch"},
}


@dataclass(frozen=True)
class ReadbackResult:
    differences: list[str] = field(default_factory=list)
    """What the vehicle did not keep and ArduPilot would have: the mission is not verified."""
    notes: list[str] = field(default_factory=list)
    """Changes accepted as ArduCopter's way of storing a mission (one line per kind)."""

    @property
    def ok(self) -> bool:
        return not self.differences


def _cmd_name(command: int) -> str:
    entry = M.enums["MAV_CMD"].get(command)
    return entry.name.removeprefix("MAV_CMD_") if entry is not None else f"MAV_CMD({command})"


def _f32(v: float) -> float:
    return float(np.float32(v))


def _same(u: float, v: float) -> bool:
    fu, fv = np.float32(u), np.float32(v)
    return bool(fu == fv or (np.isnan(fu) and np.isnan(fv)))


def _stored_param(kind: str, v: float) -> float:
    if not np.isfinite(v):
        return 1.0 if kind == "sign" else 0.0
    if kind == "keep":
        return v
    if kind == "sign":
        return -1.0 if v < 0 else 1.0
    if kind == "i8":
        return float(int(np.clip(np.trunc(v), -128, 127)))
    top = 0xFF if kind == "u8" else 0xFFFF
    return float(int(np.clip(np.trunc(v), 0, top)))


def _stored_alt_m(z: float) -> float:
    """ArduPilot keeps altitudes as whole centimetres (float32 z * 100, truncated)."""
    return _f32(int(np.float32(z) * np.float32(100.0)) / np.float32(100.0))


def _int_frame(frame: int) -> int:
    return FLOAT_TO_INT_FRAME.get(frame, frame)


class _Notes:
    def __init__(self) -> None:
        self.kinds: dict[str, list[int]] = {}

    def add(self, kind: str, seq: int) -> None:
        self.kinds.setdefault(kind, []).append(seq)

    def lines(self) -> list[str]:
        out = []
        for kind, seqs in self.kinds.items():
            shown = ", ".join(str(s) for s in seqs[:6]) + (", ..." if len(seqs) > 6 else "")
            out.append(f"{kind} (item{'s' if len(seqs) > 1 else ''} {shown})")
        return out


def compare_readback(sent: Sequence[MissionItem], back: Sequence[MissionItem]) -> ReadbackResult:
    """Compare a mission as sent with the vehicle's read-back (see the module docstring)."""
    if len(sent) != len(back):
        return ReadbackResult([f"{len(sent)} items sent, {len(back)} read back"])
    diffs: list[str] = []
    notes = _Notes()
    for s, b in zip(sent, back, strict=True):
        if s.seq == 0:
            _check_home(s, b, diffs, notes)
        else:
            _check_item(s, b, diffs, notes)
        if len(diffs) >= 5:
            diffs.append("(first 5 differences shown)")
            break
    return ReadbackResult(diffs, notes.lines())


def _check_home(s: MissionItem, b: MissionItem, diffs: list[str], notes: _Notes) -> None:
    if _item_equal(s, b):
        return
    if b.command != M.MAV_CMD_NAV_WAYPOINT or b.seq != 0:
        diffs.append(f"item 0 read back as {_cmd_name(b.command)}, not a home waypoint")
        return
    notes.add(f"item 0 read back as the vehicle's home ({b.x * 1e-7:.7f}, {b.y * 1e-7:.7f}, "
              f"{b.z:.2f} m in frame {b.frame})", 0)


def _item_equal(s: MissionItem, b: MissionItem) -> bool:
    fields = ("seq", "command", "frame", "autocontinue", "x", "y")
    floats = ("param1", "param2", "param3", "param4", "z")
    return (all(getattr(s, f) == getattr(b, f) for f in fields)
            and all(_same(getattr(s, f), getattr(b, f)) for f in floats))


def _check_item(s: MissionItem, b: MissionItem, diffs: list[str], notes: _Notes) -> None:
    if _item_equal(s, b):
        return
    where = f"item {s.seq} ({_cmd_name(s.command)})"
    if b.seq != s.seq or b.command != s.command:
        diffs.append(f"{where} read back as item {b.seq} {_cmd_name(b.command)}")
        return
    located = has_location(s.command)
    if located:
        if _int_frame(b.frame) != _int_frame(s.frame):
            diffs.append(f"{where}: frame sent {s.frame}, read back {b.frame}")
        if (s.x, s.y) != (b.x, b.y):
            diffs.append(f"{where}: position sent ({s.x}, {s.y}), read back ({b.x}, {b.y}) (1e-7 deg)")
        if not _same(s.z, b.z):
            if _same(_stored_alt_m(s.z), b.z) or abs(s.z - b.z) < 0.01 + 1e-6:
                notes.add("altitudes kept to the centimetre", s.seq)
            else:
                diffs.append(f"{where}: altitude sent {s.z:g} m, read back {b.z:g} m")
    elif s.frame != b.frame and s.command in _COPTER_PARAMS:
        notes.add("frames of commands without a location read back as stored", s.seq)
    if not located and ((s.x, s.y) != (b.x, b.y) or not _same(s.z, b.z)):
        if (b.x, b.y, b.z) == (0, 0, 0) and s.command in _COPTER_PARAMS:
            notes.add("x/y/z of commands without a location not stored", s.seq)
        else:
            diffs.append(f"{where}: x/y/z sent ({s.x}, {s.y}, {s.z:g}), read back ({b.x}, {b.y}, {b.z:g})")
    if s.autocontinue != b.autocontinue:
        diffs.append(f"{where}: autocontinue sent {s.autocontinue}, read back {b.autocontinue}")
    stored = _COPTER_PARAMS.get(s.command)
    for i in (1, 2, 3, 4):
        sv, bv = getattr(s, f"param{i}"), getattr(b, f"param{i}")
        if _same(sv, bv):
            continue
        name = _PARAM_NAMES.get(s.command, {}).get(i, f"param{i}")
        if stored is None:
            diffs.append(f"{where}: {name} sent {sv:g}, read back {bv:g}")
            continue
        kind = stored.get(i)
        expect = 0.0 if kind is None else _stored_param(kind, sv)
        if not _same(expect, bv):
            diffs.append(f"{where}: {name} sent {sv:g}, read back {bv:g}"
                         + (f" (ArduCopter would keep {expect:g})" if kind else " (ArduCopter keeps 0)"))
        elif kind is None:
            notes.add(f"{_cmd_name(s.command)} {name} not kept by ArduCopter", s.seq)
        elif kind == "sign":
            notes.add(f"{_cmd_name(s.command)} {name} rewritten to +-1", s.seq)
        else:
            notes.add(f"{_cmd_name(s.command)} {name} kept as a whole number", s.seq)
