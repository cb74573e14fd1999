"""What the vehicle says that other code relies on: one place that writes and reads it.

The autopilot announces a parcel release, a crash and its failsafes in
STATUSTEXT (ArduPilot's way: there is no MAVLink message for them). The ground
station's report, its event bus and the campaigns act on those texts, so the
words are a contract: the autopilot formats them only with the ``*_text``
functions here and the ground station reads them only with :func:`parse`
(tests on both sides: tests/protocol/test_vehicle_texts.py and the vehicle
and report tests). Rewording a message here changes both ends at once;
rewording it anywhere else breaks a test.

A release says where it happened, in WGS-84 with the altitude above home
(the fields of GLOBAL_POSITION_INT), so the ground station judges a
delivery by the vehicle's own position, whatever telemetry got through:

    Parcel 2 released (cmd #10) at 40.7582123,-73.9851234,12.3

Such a text is longer than one STATUSTEXT (50 bytes): it travels in MAVLink 2
chunks (:mod:`protocol.statustext`) and is read once reassembled.

The sitl prints every STATUSTEXT on its console as ``[t=  12.34s] INFO: text``
(:func:`console_line`); :func:`parse_console_line` reads such a line back, so
a campaign that times a fault on the vehicle's console reads the same words.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

FAILSAFE_KINDS = ("battery", "gcs", "fence")
"""The failsafes the vehicle announces, in the order reports list them."""

RELEASE_REPEATS = 2
RELEASE_REPEAT_S = 1.0
"""A release text is said again this many times, this many simulated seconds apart: STATUSTEXT is
never acknowledged, and a ground station that lost it (a lossy radio loses a two-chunk text about
twice as often as a datagram) would otherwise judge the delivery from its track. Receivers keep the
first copy (the text names the release: its count and item); one that has heard none by
``RELEASE_REPEATS * RELEASE_REPEAT_S`` after the release will hear none."""


@dataclass(frozen=True)
class ParcelReleasedText:
    """A parcel left the gripper: the ``count``-th of the flight, at mission item ``seq`` (None:
    a MAV_CMD_DO_GRIPPER command outside the mission), at WGS-84 ``lat_deg``/``lon_deg`` and
    ``alt_m`` above home."""

    count: int
    seq: int | None
    lat_deg: float
    lon_deg: float
    alt_m: float


@dataclass(frozen=True)
class CrashText:
    """The crash detector fired: motors off. ``reason`` as the vehicle gave it."""

    reason: str


@dataclass(frozen=True)
class FailsafeText:
    """A failsafe acted: ``kind`` one of :data:`FAILSAFE_KINDS`; ``returning`` when its action is
    the return to the truck (else it holds or, for the battery, returns at once: ``returning``)."""

    kind: str
    returning: bool


@dataclass(frozen=True)
class ArmingText:
    """The vehicle armed (it says so at once; its HEARTBEAT may come up to a second later)."""


VehicleText = ParcelReleasedText | CrashText | FailsafeText | ArmingText


# --------------------------------------------------------------------------
# The vehicle writes


def parcel_released_text(count: int, seq: int | None, lat_deg: float, lon_deg: float, alt_m: float) -> str:
    where = f"cmd #{seq}" if seq is not None else "command"
    return f"Parcel {count} released ({where}) at {lat_deg:.7f},{lon_deg:.7f},{alt_m:.1f}"


def arming_text() -> str:
    return "Arming motors"


def crash_text(reason: str) -> str:
    return f"CRASH: {reason or 'collision'}; motors off"


def battery_failsafe_text(battery_pct: float, reserve_pct: float) -> str:
    return f"Battery failsafe: {battery_pct:.1f}% < {reserve_pct:.1f}%: RTL"


def gcs_failsafe_hold_text() -> str:
    return "GCS failsafe: link lost, holding"


def gcs_failsafe_return_text() -> str:
    return "GCS failsafe: returning to the truck"


def fence_breach_text(position_m) -> str:
    p = [float(v) for v in position_m]
    return f"Fence breach at ({p[0]:.0f}, {p[1]:.0f}, {p[2]:.0f}) m: holding"


def fence_failsafe_return_text() -> str:
    return "Fence failsafe: returning to the truck"


# --------------------------------------------------------------------------
# The ground station reads

_NUM = r"[-+]?\d+(?:\.\d*)?"
_RELEASE_RE = re.compile(
    rf"^Parcel (\d+) released \((?:cmd #(\d+)|command)\) at ({_NUM}),({_NUM}),({_NUM})$")
_CRASH_RE = re.compile(r"^CRASH: (.*); motors off$")
_FAILSAFE_RE = re.compile(r"^(Battery|GCS|Fence) failsafe: (.*)$")
_FENCE_BREACH_RE = re.compile(rf"^Fence breach at \(({_NUM}), ({_NUM}), ({_NUM})\) m: holding$")


def parse(text: str) -> VehicleText | None:
    """The meaning of one vehicle STATUSTEXT, or None for a text nothing relies on."""
    text = text.rstrip("\x00").strip()
    m = _RELEASE_RE.match(text)
    if m:
        return ParcelReleasedText(int(m.group(1)), int(m.group(2)) if m.group(2) else None,
                                  float(m.group(3)), float(m.group(4)), float(m.group(5)))
    if text == arming_text():
        return ArmingText()
    m = _CRASH_RE.match(text)
    if m:
        return CrashText(m.group(1))
    m = _FAILSAFE_RE.match(text)
    if m:
        return FailsafeText(m.group(1).lower(), m.group(1) == "Battery" or "returning" in m.group(2))
    if _FENCE_BREACH_RE.match(text):
        return FailsafeText("fence", False)
    return None


def failsafes_in(texts) -> list[str]:
    """Which failsafe kinds the texts announce, in :data:`FAILSAFE_KINDS` order."""
    seen = {p.kind for p in map(parse, texts) if isinstance(p, FailsafeText)}
    return [k for k in FAILSAFE_KINDS if k in seen]


# --------------------------------------------------------------------------
# The sitl's console

_CONSOLE_RE = re.compile(r"^\[t=\s*(" + _NUM + r")s\] ([A-Z]+): (.*)$")
_SEVERITY = {e.name.removeprefix("MAV_SEVERITY_"): k for k, e in mavlink.enums["MAV_SEVERITY"].items()}


def console_line(t_s: float, severity: int, text: str) -> str:
    """How the sitl prints a STATUSTEXT it sent (``[t=   12.34s] INFO: ...``)."""
    name = mavlink.enums["MAV_SEVERITY"][severity].name.removeprefix("MAV_SEVERITY_")
    return f"[t={t_s:9.2f}s] {name}: {text}"


def parse_console_line(line: str) -> tuple[float, int, str] | None:
    """(t_s, MAV_SEVERITY, text) of a console line printed by :func:`console_line`; None for any
    other line (the sitl's own ``SIM:`` lines, the listening line)."""
    m = _CONSOLE_RE.match(line.rstrip("\r\n"))
    if m is None or m.group(2) not in _SEVERITY:
        return None
    return float(m.group(1)), _SEVERITY[m.group(2)], m.group(3)


__all__ = [
    "FAILSAFE_KINDS", "RELEASE_REPEATS", "RELEASE_REPEAT_S", "ArmingText", "CrashText", "FailsafeText",
    "ParcelReleasedText", "VehicleText",
    "arming_text", "battery_failsafe_text", "console_line", "crash_text", "failsafes_in", "fence_breach_text",
    "fence_failsafe_return_text", "gcs_failsafe_hold_text", "gcs_failsafe_return_text",
    "parcel_released_text", "parse", "parse_console_line",
]
