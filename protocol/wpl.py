"""QGC WPL 110 mission files (what MAVProxy, QGroundControl and Mission Planner load).

API::

    items = read_wpl("route.waypoints")     # -> list[MissionItem]
    write_wpl("route.waypoints", items)     # atomic: temp file, check, rename

Both raise ``MissionFileError`` naming the file and line (or item) and what
is wrong: missing header, wrong column count, a non-number, a bad frame,
coordinates out of range.

A line is ``seq current frame command p1 p2 p3 p4 lat lon alt autocontinue``
(tab separated), lat/lon in degrees.  ``MissionItem`` carries 1e-7 degree
integers and MISSION_ITEM_INT frames, so:

* reading: the values are parsed by pymavlink's ``mavwp.MAVWPLoader`` (after
  our own line-by-line check, which it does not do with line numbers), then
  converted with ``protocol.mission_server.item_from_msg``: degrees -> 1e-7
  integers, float global frames -> their _INT twins (3 -> 6, 0 -> 5,
  10 -> 11).  Columns 9/10 of a command without a location (MAV_CMD
  ``has_location`` false, e.g. DO_GRIPPER) are plain param5/param6 and are
  not scaled, as MAVProxy and ArduPilot treat them.  Items are numbered by
  position, and a Mission Planner home line with command 0 becomes
  NAV_WAYPOINT (both mavwp's rules).
* writing: _INT frames are written as their float twins (what every ground
  station expects in this format).  mavwp's own ``save`` prints lat/lon and
  params with ``%f`` (1e-6 degree, ~0.1 m), which would not read back
  identical, so the lines are formatted here in the same layout with exact
  decimals: lat/lon as the 1e-7 integer with the decimal point moved, other
  numbers with 6 decimals when that is exact, else Python's shortest
  round-trip repr.  The written file is read back through ``read_wpl``
  (i.e. mavwp) and compared before it replaces the target, so
  ``read_wpl(write_wpl(items))`` is identical or the write fails.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

os.environ["MAVLINK20"] = "1"  # mavwp builds messages from mavutil's current dialect

from pymavlink import mavutil, mavwp  # noqa: E402
from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

from protocol.mission_items import (  # noqa: E402
    FLOAT_TO_INT_FRAME,
    INT_TO_FLOAT_FRAME,
    MissionItem,  # noqa: E402
    has_location,
)
from protocol.mission_server import item_from_msg  # noqa: E402

__all__ = ["HEADER", "MissionFileError", "read_wpl", "write_wpl"]

HEADER = "QGC WPL 110"

_COLUMNS = ("seq", "current", "frame", "command", "param1", "param2", "param3", "param4",
            "latitude", "longitude", "altitude", "autocontinue")
_INT_COLUMNS = {0, 1, 2, 3, 11}

# Frames a mission file may hold: global ones (degrees) and MAV_FRAME_MISSION.
# Local frames would need a different scaling of x/y and are refused.
_FILE_FRAMES = {
    mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_MISSION, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
}
_GLOBAL_FRAMES = _FILE_FRAMES - {mavlink.MAV_FRAME_MISSION}
_TO_FLOAT_FRAME = INT_TO_FLOAT_FRAME
_TO_INT_FRAME = FLOAT_TO_INT_FRAME
_INT32_LIMIT_DEG = (2**31 - 1) / 1e7


class MissionFileError(ValueError):
    """A mission file cannot be read or written; the message names file and line."""


def _frame_name(frame: int) -> str:
    entry = mavlink.enums["MAV_FRAME"].get(frame)
    return entry.name if entry is not None else "not a MAV_FRAME"


def _check_line(where: str, fields: list[str]) -> None:
    if len(fields) != len(_COLUMNS):
        raise MissionFileError(f"{where}: {len(fields)} columns, a {HEADER} line has {len(_COLUMNS)}")
    values: list[float] = []
    for k, text in enumerate(fields):
        try:
            values.append(int(text) if k in _INT_COLUMNS else float(text))
        except ValueError:
            kind = "an integer" if k in _INT_COLUMNS else "a number"
            raise MissionFileError(f"{where}: {_COLUMNS[k]} = {text!r} is not {kind}") from None
    seq, current, frame, command = values[:4]
    if seq < 0:
        raise MissionFileError(f"{where}: seq = {seq} is negative")
    if current not in (0, 1) or values[11] not in (0, 1):
        raise MissionFileError(f"{where}: current and autocontinue must be 0 or 1")
    if not 0 <= command <= 65535:
        raise MissionFileError(f"{where}: command = {command} is not a MAV_CMD number")
    if frame not in _FILE_FRAMES:
        raise MissionFileError(
            f"{where}: frame = {frame} ({_frame_name(frame)}) is not supported in a mission file; "
            f"use one of {sorted(_FILE_FRAMES)}")
    lat, lon, alt = values[8:11]
    for name, v in (("latitude", lat), ("longitude", lon), ("altitude", alt)):
        if not math.isfinite(v):
            raise MissionFileError(f"{where}: {name} = {v} is not finite")
    if has_location(command):
        if frame in _GLOBAL_FRAMES and not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise MissionFileError(f"{where}: latitude/longitude {lat}, {lon} out of range")
        if max(abs(lat), abs(lon)) > _INT32_LIMIT_DEG:
            raise MissionFileError(f"{where}: x/y {lat}, {lon} too large for MISSION_ITEM_INT")
    elif max(abs(lat), abs(lon)) >= 2**31:
        raise MissionFileError(f"{where}: param5/param6 {lat}, {lon} too large for MISSION_ITEM_INT")
    if any(math.isinf(p) for p in values[4:8]):
        raise MissionFileError(f"{where}: param1..4 must be finite (or nan for 'default')")


def read_wpl(path: str | os.PathLike[str]) -> list[MissionItem]:
    """Mission items from a QGC WPL 110 file."""
    name = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except UnicodeDecodeError:
        raise MissionFileError(f"{name}: not a text file") from None
    except OSError as e:
        raise MissionFileError(f"{name}: cannot read: {e.strerror}") from None
    if not lines:
        raise MissionFileError(f"{name}: empty file, expected the header {HEADER!r}")
    if lines[0].strip() != HEADER:
        raise MissionFileError(f"{name}:1: expected the header {HEADER!r}, found {lines[0][:40]!r}")
    for lineno, line in enumerate(lines[1:], start=2):
        # The same skipping rules as mavwp's reader.
        if line.startswith("#") or not line.strip():
            continue
        _check_line(f"{name}:{lineno}", line.split())
    if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":
        # mavutil was imported before MAVLINK20 was set: give mavwp MAVLink 2
        # (as every mavutil connection made with dialect= does).
        os.environ["MAVLINK20"] = "1"
        mavutil.set_dialect("ardupilotmega")
    loader = mavwp.MAVWPLoader()
    try:
        loader.load(name)
    except (mavwp.MAVWPError, ValueError, OSError) as e:
        raise MissionFileError(f"{name}: {e}") from e
    return [item_from_msg(loader.wp(i)) for i in range(loader.count())]


def _fmt_float(v: float) -> str:
    if math.isnan(v):
        return "nan"
    text = f"{v:.6f}"
    return text if float(text) == v else repr(float(v))


def _fmt_e7(v: int) -> str:
    """A 1e-7 degree integer as exact decimal degrees."""
    sign = "-" if v < 0 else ""
    whole, frac = divmod(abs(int(v)), 10**7)
    return f"{sign}{whole}.{frac:07d}"


def _fmt_xy(item: MissionItem) -> tuple[str, str]:
    if has_location(item.command):
        return _fmt_e7(item.x), _fmt_e7(item.y)
    return str(int(item.x)), str(int(item.y))  # plain param5/param6, never scaled


def _file_line(seq: int, item: MissionItem) -> str:
    frame = _TO_FLOAT_FRAME.get(item.frame, item.frame)
    cols = [str(seq), str(item.current), str(frame), str(item.command),
            _fmt_float(item.param1), _fmt_float(item.param2), _fmt_float(item.param3),
            _fmt_float(item.param4), *_fmt_xy(item), _fmt_float(item.z),
            str(item.autocontinue)]
    return "\t".join(cols)


def _normalised(seq: int, item: MissionItem) -> MissionItem:
    """What ``read_wpl`` gives back for ``item`` at position ``seq``."""
    command = item.command
    if seq == 0 and command == 0:
        command = mavlink.MAV_CMD_NAV_WAYPOINT  # mavwp's Mission Planner home rule
    return MissionItem(
        seq=seq, command=command, frame=_TO_INT_FRAME.get(item.frame, item.frame),
        current=item.current, autocontinue=item.autocontinue, param1=item.param1,
        param2=item.param2, param3=item.param3, param4=item.param4, x=item.x, y=item.y, z=item.z,
        mission_type=mavlink.MAV_MISSION_TYPE_MISSION,
    )


def _same(a: MissionItem, b: MissionItem) -> bool:
    def key(it: MissionItem) -> tuple:
        return tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in vars(it).values())
    return key(a) == key(b)


def write_wpl(path: str | os.PathLike[str], items: Sequence[MissionItem]) -> None:
    """Write ``items`` (numbered by position) as QGC WPL 110, atomically."""
    name = os.fspath(path)
    lines = [HEADER]
    for seq, item in enumerate(items):
        where = f"{name}: item {seq}"
        if item.mission_type != mavlink.MAV_MISSION_TYPE_MISSION:
            raise MissionFileError(
                f"{where}: mission_type {item.mission_type}; a {HEADER} file holds missions only")
        line = _file_line(seq, item)
        _check_line(where, line.split())
        lines.append(line)
    target = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as e:
        raise MissionFileError(f"{name}: cannot write: {e.strerror}") from None
    try:
        # mkstemp makes the file 0600; a mission file is an ordinary document (0666 less umask).
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write("\n".join(lines) + "\n")
            f.flush()
            os.fsync(f.fileno())
        back = read_wpl(tmp)
        expected = [_normalised(i, it) for i, it in enumerate(items)]
        if len(back) != len(expected) or not all(map(_same, back, expected)):
            raise MissionFileError(f"{name}: written file does not read back identical; not saved")
        os.replace(tmp, target)
    except OSError as e:
        raise MissionFileError(f"{name}: cannot write: {e.strerror}") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
