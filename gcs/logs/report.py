"""Delivery report: what was planned against what was flown, from MAVLink messages alone.

:class:`FlightRecorder` takes every message of a flight (live from the link,
or read back from a tlog) and keeps what the report needs: the mission items
the vehicle holds (the last complete MISSION_COUNT + MISSION_ITEM_INT set seen
in either direction), the flown track (GLOBAL_POSITION_INT; time is the
vehicle's ``time_boot_ms``, i.e. simulated time, never the wall clock), battery
(BATTERY_STATUS), mission progress (MISSION_CURRENT, MISSION_ITEM_REACHED),
STATUSTEXT, mode/armed (HEARTBEAT) and landed state (EXTENDED_SYS_STATE).
:func:`build_report` is pure: recorder + mission + obstacles -> report.

Figures and how they are measured:

* a leg starts when the previous one ends (leg 1 when the vehicle lifts off:
  the last track sample at rest before it first moves 0.3 m from where it was
  when it armed, so the wait on the pad before arming is not flight time)
  and ends when the vehicle reports its last item reached (MISSION_ITEM_REACHED
  of the DO_GRIPPER / NAV_LAND, or MISSION_CURRENT moving past it); the return
  leg ends at touchdown: EXTENDED_SYS_STATE on ground after flight, or, from a
  vehicle that never sends EXTENDED_SYS_STATE (an ArduCopter not asked for
  it), the first GLOBAL_POSITION_INT after flight within
  ``LANDED_ALT_M`` of home and slower than ``LANDED_SPEED_MPS``, or else the
  disarm after flight;
* flown length sums the track between the leg's ends; energy used is what
  BATTERY_STATUS ``energy_consumed`` (or ``current_consumed`` x voltage when the
  vehicle does not report energy) of the first battery rose by between them. A
  counter that falls to half or less, by 0.5 Wh or more, was reset (a pack swap,
  MAV_CMD_BATTERY_RESET) and counts on from zero: a report whose last sample
  before take-off still showed the old pack says what the new one used, never
  a negative energy; a smaller fall is a late (reordered) report and is skipped;
* cross-track error is the distance of every track sample from the leg's
  planned polyline; clearance is python-fcl's distance from every track sample
  to the nearest building (not the truck pad it lands on). Only the samples
  are known: straight chords between them would cut the corners the vehicle
  flew round, so nothing is interpolated (the report gives the median sample
  spacing). A collision is a run of samples closer than the vehicle radius,
  or a vehicle STATUSTEXT that reports a crash (the simulator detects contact
  at its physics rate);
* the wind flown is the mean of the vehicle's own estimate (WIND, the
  ardupilotmega message ArduPilot sends) while airborne;
* a parcel is delivered when the vehicle released it within
  ``delivery_tolerance_m`` of the balcony. Where it released is what the
  vehicle says: its release STATUSTEXT carries the position
  (:mod:`protocol.vehicle_texts`, read by :attr:`FlightRecorder.releases`).
  Only when that text was lost on the way is the position the track sample
  nearest the leg's DO_GRIPPER reached (ITEM_REACHED, MISSION_CURRENT past
  it); the vehicle sends a GLOBAL_POSITION_INT at the instant of the release,
  so that sample is the release itself unless it was lost too.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.mission.builder import (
    Mission,
    MissionBuildError,
    mission_from_items,
)
from protocol.flight_model import FlightModel
from protocol.geodesy import GeoOrigin
from protocol.geometry import polyline_length_m
from protocol.mission_items import MissionItem
from protocol.mission_server import item_from_msg
from protocol.scenario import FlightLimits
from protocol.statustext import StatusTextReceiver
from protocol.vehicle_texts import ArmingText, CrashText, ParcelReleasedText, parse

SCENARIO_TEXT_PREFIX = "gcs scenario "
"""The GCS announces its scenario file in a STATUSTEXT so a tlog names its city."""

COPTER_MODE_NAMES: dict[int, str] = mavutil.mode_mapping_acm
"""ArduCopter custom_mode number -> name, pymavlink's table (what MAVProxy prints)."""

LANDED_ALT_M = 0.3
"""Height above home (GLOBAL_POSITION_INT.relative_alt) below which a slow vehicle is on the ground."""
LANDED_SPEED_MPS = 0.3
AIRBORNE_ALT_M = 1.0
"""Armed and this high above home: in the air (when the vehicle does not say so itself)."""

@dataclass
class TrackSample:
    t_s: float
    position_m: np.ndarray
    speed_mps: float


@dataclass(frozen=True)
class Release:
    """A parcel release as the vehicle reported it (its STATUSTEXT, :mod:`protocol.vehicle_texts`)."""

    t_s: float
    """The vehicle's clock when the report arrived (the release's own instant, as the vehicle
    sends it at once, stamped with the time of the position it sends with it)."""
    seq: int | None
    """The DO_GRIPPER mission item (None: a MAV_CMD_DO_GRIPPER command outside the mission)."""
    count: int
    """The flight's n-th release."""
    position_m: np.ndarray | None
    """Where the vehicle says it released, local ENU metres (None while the recorder has no origin)."""


@dataclass
class FlightRecorder:
    """Accumulates the report's inputs from a stream of pymavlink messages."""

    origin: GeoOrigin | None = None
    gcs_sysid: int | None = None
    track: list[TrackSample] = field(default_factory=list)
    battery: list[tuple[float, float | None, float | None, int]] = field(default_factory=list)
    """(t_s, energy_consumed_wh or None, current_consumed_mah or None, remaining_pct)."""
    voltage_v: float | None = None
    reached: dict[int, float] = field(default_factory=dict)
    """Item seq -> first time the vehicle reported it reached."""
    current_changes: list[tuple[float, int, int]] = field(default_factory=list)
    """(t_s, seq, mission_state) on every change."""
    statustext: list[tuple[float, int, int, str]] = field(default_factory=list)
    """(t_s, source sysid, severity, text)."""
    armed_changes: list[tuple[float, bool]] = field(default_factory=list)
    mode: int | None = None
    modes_seen: list[int] = field(default_factory=list)
    armed: bool = False
    landed_state: int | None = None
    prearm_ok: bool | None = None
    """SYS_STATUS pre-arm check bit (None until a SYS_STATUS arrives)."""
    touchdown_t_s: float | None = None
    airborne_seen: bool = False
    landed_state_seen: bool = False
    """The vehicle sends EXTENDED_SYS_STATE (else landing is judged from position and arming)."""
    vehicle_sysid: int | None = None
    scenario_path: str | None = None
    mission_acks: list[tuple[float, int]] = field(default_factory=list)
    missions_accepted: int = 0
    """Mission uploads the vehicle accepted so far. Progress (``reached``, ``current_changes``,
    releases) is of the last one; before the first, it is of a mission uploaded before this
    recorder started (the last sortie's, on a later sortie's log) and means nothing for ours."""
    wind: list[tuple[float, float, float]] = field(default_factory=list)
    """(t_s, east m/s, north m/s): the vehicle's wind estimate (WIND) while airborne."""
    messages: int = 0
    velocity_mps: tuple[float, float, float] | None = None
    """ENU m/s of the last GLOBAL_POSITION_INT."""
    heading_deg: float | None = None
    """Compass heading of the last GLOBAL_POSITION_INT (None: the vehicle did not know)."""
    _released: list[tuple[float, ParcelReleasedText]] = field(default_factory=list)
    _texts: StatusTextReceiver = field(default_factory=StatusTextReceiver)
    _items: tuple[MissionItem, ...] | None = None
    _transfers: dict[int, tuple[int, dict[int, MissionItem]]] = field(default_factory=dict)
    _t_s: float = 0.0

    @property
    def t_s(self) -> float:
        """The vehicle's clock (s since its boot) as of the last timestamped message."""
        return self._t_s

    @property
    def items(self) -> tuple[MissionItem, ...] | None:
        return self._items

    @property
    def position_m(self) -> np.ndarray | None:
        return self.track[-1].position_m if self.track else None

    @property
    def speed_mps(self) -> float | None:
        return self.track[-1].speed_mps if self.track else None

    @property
    def battery_pct(self) -> int | None:
        return self.battery[-1][3] if self.battery else None

    @property
    def mission_seq(self) -> int | None:
        return self.current_changes[-1][1] if self.current_changes else None

    @property
    def mission_state(self) -> int | None:
        return self.current_changes[-1][2] if self.current_changes else None

    def add(self, m) -> None:
        """One message, in either direction; unknown types are ignored."""
        t = m.get_type()
        self.messages += 1
        src = m.get_srcSystem()
        if t == "MISSION_COUNT":
            if getattr(m, "mission_type", 0) == mavlink.MAV_MISSION_TYPE_MISSION:
                self._transfers[src] = (m.count, {})
            return
        if t in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            if getattr(m, "mission_type", 0) != mavlink.MAV_MISSION_TYPE_MISSION:
                return
            tr = self._transfers.get(src)
            if tr is None:
                return
            count, got = tr
            item = item_from_msg(m)
            if 0 <= item.seq < count:
                got[item.seq] = item
                if len(got) == count:
                    self._items = tuple(got[i] for i in range(count))
                    del self._transfers[src]
            return
        if t == "STATUSTEXT":
            whole = self._texts.add(m)  # a long text comes in MAVLink 2 chunks
            if whole is None:
                return
            severity, text = whole
            if text.startswith(SCENARIO_TEXT_PREFIX):
                self.scenario_path = text[len(SCENARIO_TEXT_PREFIX):].strip()
                self.gcs_sysid = src
                return
            self.statustext.append((self._t_s, src, severity, text))
            said = parse(text) if src != self.gcs_sysid else None
            if isinstance(said, ParcelReleasedText) and not any(
                    (r.count, r.seq) == (said.count, said.seq) for _, r in self._released):
                self._released.append((self._t_s, said))  # the vehicle says it again: keep the first
            return
        if self.gcs_sysid is not None and src == self.gcs_sysid:
            return  # everything below is the vehicle's telemetry
        boot_ms = getattr(m, "time_boot_ms", None)
        if (boot_ms is not None and t != "SYSTEM_TIME"
                and (self.vehicle_sysid is None or src == self.vehicle_sysid)
                and m.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1):
            # The vehicle's clock, from every message that carries it (never back: a reordered
            # packet is older news). Messages without one (STATUSTEXT, MISSION_ITEM_REACHED)
            # are stamped with it, so over a link that lost a few positions a release is
            # still dated by the ATTITUDE or LOCAL_POSITION_NED just before it.
            self._t_s = max(self._t_s, boot_ms / 1000.0)
        if t == "GLOBAL_POSITION_INT":
            self.vehicle_sysid = src
            if self.origin is None:
                return
            p = self.origin.to_enu(m.lat * 1e-7, m.lon * 1e-7, m.relative_alt / 1000.0)
            v = math.sqrt(m.vx**2 + m.vy**2 + m.vz**2) / 100.0
            t_fix = m.time_boot_ms / 1000.0
            if self.track and t_fix <= self.track[-1].t_s:
                return  # out-of-order or duplicated sample
            self.track.append(TrackSample(t_fix, p, v))
            self.velocity_mps = (m.vy / 100.0, m.vx / 100.0, -m.vz / 100.0)  # NED cm/s -> ENU m/s
            self.heading_deg = m.hdg / 100.0 if m.hdg != 65535 else None
            if not self.landed_state_seen:
                self._landing_from_position(m.relative_alt / 1000.0, v)
        elif t == "HEARTBEAT":
            if m.type in (mavlink.MAV_TYPE_GCS,) or m.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
                return
            self.vehicle_sysid = src
            armed = bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            if armed != self.armed or not self.armed_changes:
                self.armed_changes.append((self._t_s, armed))
            if (self.armed and not armed and not self.landed_state_seen and self.airborne_seen
                    and self.touchdown_t_s is None):
                self.touchdown_t_s = self._t_s  # ArduCopter disarms once landed
            self.armed = armed
            if m.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                self.mode = m.custom_mode
                if not self.modes_seen or self.modes_seen[-1] != m.custom_mode:
                    self.modes_seen.append(m.custom_mode)
        elif t == "BATTERY_STATUS":
            if m.id != 0:
                return  # the first battery is the one the energy model predicts
            e = m.energy_consumed / 36.0 if m.energy_consumed >= 0 else None  # hJ -> Wh
            q = float(m.current_consumed) if m.current_consumed >= 0 else None
            if m.voltages and m.voltages[0] not in (0, 65535):
                self.voltage_v = m.voltages[0] / 1000.0
            self.battery.append((self._t_s, e, q, m.battery_remaining))
        elif t == "MISSION_CURRENT":
            if not self.current_changes or self.current_changes[-1][1:] != (m.seq, m.mission_state):
                self.current_changes.append((self._t_s, m.seq, m.mission_state))
        elif t == "MISSION_ITEM_REACHED":
            self.reached.setdefault(m.seq, self._t_s)
        elif t == "EXTENDED_SYS_STATE":
            self.landed_state_seen = True
            self.landed_state = m.landed_state
            if m.landed_state in (mavlink.MAV_LANDED_STATE_IN_AIR, mavlink.MAV_LANDED_STATE_TAKEOFF):
                self.airborne_seen = True
                self.touchdown_t_s = None
            elif (m.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND and self.airborne_seen
                  and self.touchdown_t_s is None):
                self.touchdown_t_s = self._t_s
        elif t == "WIND":
            if self.airborne_seen and self.touchdown_t_s is None and math.isfinite(m.speed):
                # WIND.direction: where the wind comes from, degrees (ArduPilot's convention).
                a = math.radians(m.direction)
                self.wind.append((self._t_s, -m.speed * math.sin(a), -m.speed * math.cos(a)))
        elif t == "SYS_STATUS":
            self.prearm_ok = bool(m.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK)
        elif t == "MISSION_ACK":
            self.mission_acks.append((self._t_s, m.type))
            if (m.type == mavlink.MAV_MISSION_ACCEPTED and src == self.vehicle_sysid
                    and getattr(m, "mission_type", 0) == mavlink.MAV_MISSION_TYPE_MISSION):
                # The vehicle took a new mission: progress reported before it (the last
                # sortie's items, the same seq numbers) is not this mission's.
                self.reached.clear()
                self.current_changes.clear()
                self._released.clear()
                self.missions_accepted += 1

    def _landing_from_position(self, height_m: float, speed_mps: float) -> None:
        if self.armed and height_m >= AIRBORNE_ALT_M:
            self.airborne_seen = True
            self.touchdown_t_s = None
        elif (self.airborne_seen and self.touchdown_t_s is None and height_m <= LANDED_ALT_M
              and speed_mps <= LANDED_SPEED_MPS):
            self.touchdown_t_s = self._t_s

    @property
    def landed_after_flight(self) -> bool:
        return self.touchdown_t_s is not None

    def mission(self, target_names: dict | None = None) -> Mission | None:
        if self._items is None or self.origin is None:
            return None
        try:
            return mission_from_items(self._items, self.origin, target_names=target_names)
        except MissionBuildError:
            return None

    def item_done_t_s(self, seq: int) -> float | None:
        """When the vehicle finished item ``seq``: ITEM_REACHED, or MISSION_CURRENT moving past it."""
        ts = [r.t_s for r in self.releases if r.seq == seq][:1]
        if seq in self.reached:
            ts.append(self.reached[seq])
        for t, cur, state in self.current_changes:
            if cur > seq or (cur == seq and state == mavlink.MISSION_STATE_COMPLETE):
                ts.append(t)
                break
        return min(ts) if ts else None

    @property
    def releases(self) -> list[Release]:
        """Every parcel release the vehicle reported for the mission it holds, in order: when,
        which item, where (its own position, ENU)."""
        out = []
        for t, r in self._released:
            pos = self.origin.to_enu(r.lat_deg, r.lon_deg, r.alt_m) if self.origin is not None else None
            out.append(Release(t, r.seq, r.count, pos))
        return out

    def release_for(self, seq: int) -> Release | None:
        """The vehicle's report of the release at mission item ``seq`` (None: none arrived)."""
        return next((r for r in self.releases if r.seq == seq), None)

    def crash_texts(self) -> list[tuple[float, str]]:
        """The vehicle's crash reports (time, text). "Disarmed: crash" that follows one is not another."""
        return [(t, s) for t, src, _sev, s in self.statustext
                if src != self.gcs_sysid and isinstance(parse(s), CrashText)]


# --------------------------------------------------------------------------
# The report


@dataclass(frozen=True)
class ReportConfig:
    delivery_tolerance_m: float = 2.0


@dataclass(frozen=True)
class LegReport:
    name: str
    planned_length_m: float
    flown_length_m: float | None
    predicted_time_s: float
    flown_time_s: float | None
    predicted_energy_wh: float
    energy_used_wh: float | None
    max_cross_track_m: float | None
    min_clearance_m: float | None
    delivery: bool
    delivered: bool | None
    release_error_m: float | None
    """Distance from the balcony when the parcel was released."""
    completed: bool
    payload_kg: float = 0.0
    """Parcels on board during the leg."""


@dataclass(frozen=True)
class DeliveryReport:
    scenario: str | None
    legs: tuple[LegReport, ...]
    parcels_planned: int
    parcels_delivered: int
    collisions: int
    collision_notes: tuple[str, ...]
    min_clearance_m: float | None
    min_clearance_enroute_m: float | None
    """The same away from the balconies (beyond their straight final approach + 1 m),
    where the planner keeps the full safety margin."""
    max_cross_track_m: float | None
    flown_length_m: float
    flight_time_s: float | None
    energy_used_wh: float | None
    battery_remaining_pct: int | None
    landed: bool
    track_samples: int
    track_spacing_median_m: float | None = None
    """Median distance between consecutive GLOBAL_POSITION_INT samples."""
    mission_completed: bool = False
    """The vehicle finished the last item itself (not landed by RTL, LAND or a failsafe)."""
    modes: tuple[str, ...] = ()
    """Flight modes in the order the vehicle reported them."""
    vehicle_warnings: tuple[str, ...] = ()
    """The vehicle's STATUSTEXTs of severity WARNING or worse (failsafes, refusals, crashes)."""
    log: str | None = None
    """Where the log came from and whether it was whole (replay)."""
    sortie: int | None = None
    """Which sortie from the truck this flight was (1-based)."""
    predicted_time_s: float | None = None
    predicted_energy_wh: float | None = None
    payload_kg: float = 0.0
    """Parcels on board at takeoff (the mission's declared masses)."""
    wind_forecast: str | None = None
    wind_flown: str | None = None
    """Mean of the vehicle's wind estimate while airborne."""

    @property
    def success(self) -> bool:
        return (self.parcels_delivered == self.parcels_planned and self.collisions == 0
                and self.landed and all(leg.completed for leg in self.legs))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["success"] = self.success
        return d

    def to_json(self) -> str:
        return json.dumps(_clean(self.to_dict()), indent=2)


def _clean(x):
    if isinstance(x, float):
        return None if not math.isfinite(x) else round(x, 4)
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return x


def point_polyline_distance_m(p: np.ndarray, poly: np.ndarray) -> float:
    """Shortest distance from a point to a polyline (k x 3)."""
    a = poly[:-1]
    b = poly[1:]
    if len(a) == 0:
        return float(np.linalg.norm(p - poly[0]))
    ab = b - a
    den = np.einsum("ij,ij->i", ab, ab)
    s = np.where(den > 0, np.einsum("ij,ij->i", p - a, ab) / np.where(den > 0, den, 1.0), 0.0)
    s = np.clip(s, 0.0, 1.0)
    closest = a + ab * s[:, None]
    return float(np.min(np.linalg.norm(closest - p, axis=1)))


def _away_from(points: np.ndarray, centres: np.ndarray, radius_m: float) -> np.ndarray:
    """Mask of the points farther than ``radius_m`` from every centre."""
    if not len(centres):
        return np.ones(len(points), bool)
    d = np.linalg.norm(points[:, None, :] - centres[None, :, :], axis=2)
    return np.all(d > radius_m, axis=1)


RESET_FRACTION = 0.5
RESET_MIN_DROP_WH = 0.5
"""A consumed-energy counter that falls to at most RESET_FRACTION of its last value, and by at
least this much, was reset; a smaller fall is an older report that arrived late."""


def _energy_wh(rec: FlightRecorder, e: float | None, q: float | None) -> float | None:
    if e is not None:
        return e
    if q is not None and rec.voltage_v is not None:
        return q / 1000.0 * rec.voltage_v
    return None


def _energy_used_wh(rec: FlightRecorder, t0_s: float | None, t1_s: float) -> float | None:
    """Energy used (Wh) from t0 to t1: the rise of the consumed-energy counter, from the last
    BATTERY_STATUS at or before t0 to the last at or before t1; a fall is a reset (module
    docstring) after which the counter counts from zero. None without a sample at or before t0."""
    if t0_s is None:
        return None
    last = None
    used = 0.0
    for bt, e, q, _pct in rec.battery:
        if bt > t1_s + 1e-9:
            break
        wh = _energy_wh(rec, e, q)
        if wh is None:
            continue
        if bt > t0_s + 1e-9:
            if last is None:
                return None
            if wh >= last:
                used += wh - last
            elif wh <= RESET_FRACTION * last and last - wh >= RESET_MIN_DROP_WH:
                used += wh  # a reset: the new pack's counter
            else:
                continue  # a late (reordered) older report: the counter is not back there
        last = wh
    return None if last is None else used


def _arming_t_s(rec: FlightRecorder) -> float | None:
    """When the vehicle armed: its arming STATUSTEXT (sent at once), else the HEARTBEAT."""
    said = next((t for t, src, _sev, s in rec.statustext
                 if src != rec.gcs_sysid and isinstance(parse(s), ArmingText)), None)
    armed_t = next((t for t, a in rec.armed_changes if a), None)
    known = [t for t in (said, armed_t) if t is not None]
    return min(known) if known else None


def _liftoff_t_s(rec: FlightRecorder, times: np.ndarray, pos: np.ndarray, moved_m: float = 0.3
                 ) -> float | None:
    """When the flight began: the last sample at rest before the vehicle first moved ``moved_m``
    from where it was when it armed.

    Measured from the arming position, not the first sample: before its
    estimate converges the vehicle's reported position wanders on the pad. Not
    the armed time itself: the climb starts a little after it.
    """
    armed_t = _arming_t_s(rec)
    if len(times):
        i0 = 0
        if armed_t is not None:
            at = np.nonzero(times <= armed_t + 1e-9)[0]
            i0 = int(at[-1]) if len(at) else 0
        moved = np.nonzero(np.linalg.norm(pos[i0:] - pos[i0], axis=1) > moved_m)[0]
        if len(moved):
            return float(times[i0 + max(0, moved[0] - 1)])
    return armed_t


@dataclass(frozen=True)
class LegRelease:
    """When and where a leg's parcel was released, as the report and the live monitor both judge it."""

    t_s: float
    position_m: np.ndarray
    said: bool
    """True: the vehicle's own report (its release text); False: that text was lost, and this is
    the track sample nearest the leg's DO_GRIPPER reached."""


def leg_release(rec: FlightRecorder, leg, end_t_s: float | None) -> LegRelease | None:
    """The release of ``leg``'s parcel (module docstring): the vehicle's own report of it, or, when
    that never arrived, the track sample nearest ``end_t_s`` (when the leg's last item was reported
    done; the vehicle sends a position at the instant of the release). None: not released yet."""
    said = rec.release_for(leg.gripper_seq)
    if said is not None and said.position_m is not None:
        return LegRelease(said.t_s, said.position_m, True)
    if end_t_s is None or not rec.track:
        return None
    times = np.array([s.t_s for s in rec.track])
    return LegRelease(end_t_s, rec.track[int(np.argmin(np.abs(times - end_t_s)))].position_m, False)


def wind_text(east_mps: float, north_mps: float) -> str:
    """A wind vector as a forecast says it: speed and the direction it blows from."""
    speed = math.hypot(east_mps, north_mps)
    from_deg = math.degrees(math.atan2(-east_mps, -north_mps)) % 360.0
    return f"{speed:.1f} m/s from {from_deg:03.0f} deg"


def build_report(rec: FlightRecorder, mission: Mission, obstacles, limits: FlightLimits | None = None,
                 config: ReportConfig | None = None, energy: FlightModel | None = None,
                 scenario: str | None = None, log: str | None = None, sortie: int | None = None,
                 wind_forecast: str | None = None) -> DeliveryReport:
    """The delivery report of a flight (see the module docstring for every figure).

    ``obstacles`` is a :class:`protocol.obstacles.ObstacleSet` of the buildings
    (or None when the city is unknown: clearance and collisions are then None/0).
    """
    limits = limits or FlightLimits()
    config = config or ReportConfig()
    predictions = mission.predict(limits, energy)
    times = np.array([s.t_s for s in rec.track]) if rec.track else np.zeros(0)
    pos = np.array([s.position_m for s in rec.track]) if rec.track else np.zeros((0, 3))

    start_t = _liftoff_t_s(rec, times, pos)
    end_of_log = times[-1] if len(times) else None

    legs: list[LegReport] = []
    leg_start = start_t
    clear_samples = (np.array([obstacles.clearance_m(p) for p in pos])
                     if obstacles is not None else None)
    clear_all: list[float] = []
    enroute_all: list[float] = []
    balconies = np.array([leg.target_m for leg in mission.delivery_legs]).reshape(-1, 3)
    xtrack_all: list[float] = []
    for leg, pred in zip(mission.legs, predictions, strict=True):
        if leg.is_delivery:
            end_t = rec.item_done_t_s(leg.last_seq)
        else:
            end_t = rec.touchdown_t_s or rec.item_done_t_s(leg.last_seq)
        completed = end_t is not None and leg_start is not None
        window_end = end_t if end_t is not None else end_of_log
        flown_len = flown_t = used = xt = clr = None
        if leg_start is not None and window_end is not None and len(times):
            sel = (times >= leg_start - 1e-9) & (times <= window_end + 1e-9)
            seg = pos[sel]
            if len(seg):
                flown_len = polyline_length_m(seg)
                xt = max(point_polyline_distance_m(p, leg.polyline_m) for p in seg)
                xtrack_all.append(xt)
                if clear_samples is not None:
                    c = clear_samples[sel]
                    clr = float(c.min())
                    clear_all.append(clr)
                    away = _away_from(seg, balconies, limits.approach_distance_m + 1.0)
                    if away.any():
                        enroute_all.append(float(c[away].min()))
            flown_t = float(window_end - leg_start) if completed else None
            used = _energy_used_wh(rec, leg_start, window_end)
        delivered = release_err = None
        if leg.is_delivery:
            delivered = False
            rel = leg_release(rec, leg, end_t)
            if rel is not None:
                release_err = float(np.linalg.norm(rel.position_m - leg.target_m))
                delivered = release_err <= config.delivery_tolerance_m
        legs.append(LegReport(
            name=leg.name, planned_length_m=pred.length_m, flown_length_m=flown_len,
            predicted_time_s=pred.time_s, flown_time_s=flown_t, predicted_energy_wh=pred.energy_wh,
            energy_used_wh=used, max_cross_track_m=xt, min_clearance_m=clr,
            delivery=leg.is_delivery, delivered=delivered, release_error_m=release_err,
            completed=completed, payload_kg=pred.payload_kg))
        leg_start = end_t if end_t is not None else None

    collisions, notes = _collisions(rec, pos, times, clear_samples, limits)
    e_total = None
    if rec.battery and start_t is not None:
        e_total = _energy_used_wh(rec, start_t, rec.battery[-1][0])
    flown_total = polyline_length_m(pos)
    flight_time = None
    if start_t is not None and rec.touchdown_t_s is not None:
        flight_time = rec.touchdown_t_s - start_t
    return DeliveryReport(
        scenario=scenario, legs=tuple(legs),
        parcels_planned=len(mission.delivery_legs),
        parcels_delivered=sum(1 for leg in legs if leg.delivered),
        collisions=collisions, collision_notes=tuple(notes),
        min_clearance_m=min(clear_all) if clear_all else None,
        min_clearance_enroute_m=min(enroute_all) if enroute_all else None,
        max_cross_track_m=max(xtrack_all) if xtrack_all else None,
        flown_length_m=flown_total, flight_time_s=flight_time, energy_used_wh=e_total,
        battery_remaining_pct=rec.battery_pct, landed=rec.landed_after_flight,
        track_samples=len(rec.track),
        track_spacing_median_m=(float(np.median(np.linalg.norm(np.diff(pos, axis=0), axis=1)))
                                if len(pos) > 1 else None),
        mission_completed=rec.item_done_t_s(mission.legs[-1].last_seq) is not None,
        modes=tuple(COPTER_MODE_NAMES.get(m, str(m)) for m in rec.modes_seen),
        vehicle_warnings=tuple(f"t={t:.1f} s {s}" for t, src, sev, s in rec.statustext
                               if src != rec.gcs_sysid and sev <= mavlink.MAV_SEVERITY_WARNING),
        log=log, sortie=sortie, predicted_time_s=sum(p.time_s for p in predictions),
        predicted_energy_wh=sum(p.energy_wh for p in predictions), payload_kg=mission.payload_kg,
        wind_forecast=wind_forecast,
        wind_flown=(wind_text(float(np.mean([w[1] for w in rec.wind])),
                              float(np.mean([w[2] for w in rec.wind]))) if rec.wind else None))


def _collisions(rec, pos, times, clear_samples, limits) -> tuple[int, list[str]]:
    notes = [f"t={t:.1f} s vehicle: {s}" for t, s in rec.crash_texts()]
    episodes = len(notes)
    if clear_samples is not None and len(pos):
        inside = False
        for i, p in enumerate(pos):
            c = clear_samples[i]
            hit = c < limits.vehicle_radius_m
            if hit and not inside:
                episodes += 1
                notes.append(f"t={times[i]:.1f} s track within {c:.2f} m of a building at "
                             f"{np.round(p, 1).tolist()}")
            inside = hit
    return episodes, notes


# --------------------------------------------------------------------------
# Text


def _f(v, fmt: str, none: str = "-") -> str:
    return none if v is None else format(v, fmt)


def format_report(r: DeliveryReport) -> str:
    head = (f"{'leg':<14} {'plan m':>8} {'flown m':>8} {'pred s':>7} {'flown s':>8} "
            f"{'pred Wh':>7} {'used Wh':>7} {'xtrack m':>8} {'clear m':>7}  parcel")
    title = f"Delivery report{(' - ' + r.scenario) if r.scenario else ''}"
    if r.sortie is not None:
        title += f", sortie {r.sortie}"
    lines = [title, head, "-" * len(head)]
    for leg in r.legs:
        if leg.delivery:
            parcel = (f"delivered ({leg.release_error_m:.2f} m)" if leg.delivered
                      else ("NOT delivered" + (f" ({leg.release_error_m:.1f} m off)"
                                               if leg.release_error_m is not None else "")))
        else:
            parcel = "landed" if r.landed else "NOT landed"
        if not leg.completed:
            parcel += " [leg not completed]"
        lines.append(
            f"{leg.name:<14} {leg.planned_length_m:8.1f} {_f(leg.flown_length_m, '8.1f', '       -')} "
            f"{leg.predicted_time_s:7.1f} {_f(leg.flown_time_s, '8.1f', '       -')} "
            f"{leg.predicted_energy_wh:7.2f} {_f(leg.energy_used_wh, '7.2f', '      -')} "
            f"{_f(leg.max_cross_track_m, '8.2f', '       -')} {_f(leg.min_clearance_m, '7.1f', '      -')}"
            f"  {parcel}")
    lines.append("-" * len(head))
    lines.append(f"parcels delivered: {r.parcels_delivered} of {r.parcels_planned}")
    lines.append(f"collisions: {r.collisions}" + "".join(f"\n  {n}" for n in r.collision_notes))
    lines.append(f"minimum clearance to buildings: {_f(r.min_clearance_m, '.1f')} m "
                 f"({_f(r.min_clearance_enroute_m, '.1f')} m away from the balcony approaches); "
                 f"max cross-track error: {_f(r.max_cross_track_m, '.2f')} m")
    lines.append(f"flown {r.flown_length_m:.0f} m in {_f(r.flight_time_s, '.0f')} s (simulated), "
                 f"energy used {_f(r.energy_used_wh, '.2f')} Wh, battery left "
                 f"{_f(r.battery_remaining_pct, 'd')} %; {r.track_samples} track samples "
                 f"{_f(r.track_spacing_median_m, '.1f')} m apart (median)")
    if r.predicted_energy_wh is not None:
        err = (f" ({100 * (r.energy_used_wh / r.predicted_energy_wh - 1):+.1f} %)"
               if r.energy_used_wh is not None and r.predicted_energy_wh > 0 else "")
        lines.append(f"predicted {r.predicted_time_s:.0f} s, {r.predicted_energy_wh:.2f} Wh; used "
                     f"{_f(r.energy_used_wh, '.2f')} Wh{err}; parcels on board at takeoff "
                     f"{r.payload_kg:.2f} kg")
    if r.wind_forecast is not None or r.wind_flown is not None:
        lines.append(f"wind: forecast {r.wind_forecast or '-'}; flown {r.wind_flown or '-'} "
                     "(the vehicle's estimate, mean while airborne)")
    lines.append("modes: " + (" -> ".join(r.modes) if r.modes else "-")
                 + ("" if r.mission_completed else "; the mission was NOT completed in AUTO"))
    for w in r.vehicle_warnings:
        lines.append(f"vehicle: {w}")
    if r.log:
        lines.append(f"log: {r.log}")
    lines.append("RESULT: " + ("all deliveries done" if r.success else "DELIVERY FAILED"))
    return "\n".join(lines)


# --------------------------------------------------------------------------
# Several sorties


def _pct(used: float | None, predicted: float | None) -> float | None:
    if used is None or not predicted:
        return None
    return 100.0 * (used / predicted - 1.0)


def sortie_row(r: DeliveryReport) -> dict:
    """One sortie's figures: predicted against flown time and energy, parcels, battery left."""
    flown_t = r.flight_time_s
    return {"sortie": r.sortie, "targets": [leg.name.split("->")[-1] for leg in r.legs if leg.delivery],
            "payload_kg": r.payload_kg, "predicted_time_s": r.predicted_time_s, "flown_time_s": flown_t,
            "time_error_pct": _pct(flown_t, r.predicted_time_s),
            "predicted_energy_wh": r.predicted_energy_wh, "energy_used_wh": r.energy_used_wh,
            "energy_error_pct": _pct(r.energy_used_wh, r.predicted_energy_wh),
            "battery_remaining_pct": r.battery_remaining_pct, "parcels_planned": r.parcels_planned,
            "parcels_delivered": r.parcels_delivered, "landed": r.landed, "success": r.success,
            "wind_flown": r.wind_flown}


def sorties_summary(reports: list[DeliveryReport], planned: int) -> dict:
    """The whole delivery over its sorties (a row each, and every sortie's report)."""
    return _clean({
        "scenario": reports[0].scenario if reports else None,
        "sorties_planned": planned, "sorties_flown": len(reports),
        "parcels_planned": sum(r.parcels_planned for r in reports),
        "parcels_delivered": sum(r.parcels_delivered for r in reports),
        "collisions": sum(r.collisions for r in reports),
        "landed": all(r.landed for r in reports) and bool(reports),
        "mission_completed": all(r.mission_completed for r in reports) and len(reports) == planned,
        "success": len(reports) == planned and all(r.success for r in reports),
        "wind_forecast": reports[0].wind_forecast if reports else None,
        "rows": [sortie_row(r) for r in reports],
        "reports": [r.to_dict() for r in reports],
    })


def format_sorties(reports: list[DeliveryReport], planned: int) -> str:
    """A row per sortie, then each sortie's report (a row per leg)."""
    head = (f"{'sortie':<7} {'parcels':<16} {'kg':>5} {'pred s':>7} {'flown s':>8} {'err %':>6} "
            f"{'pred Wh':>7} {'used Wh':>7} {'err %':>6} {'batt %':>6}  result")
    lines = [f"Delivery in {planned} sorties from the truck" + (f" - {reports[0].scenario}"
                                                                 if reports and reports[0].scenario else ""),
             head, "-" * len(head)]
    for r in reports:
        row = sortie_row(r)
        lines.append(
            f"{r.sortie!s:<7} {' '.join(row['targets']):<16} {r.payload_kg:5.2f} "
            f"{_f(r.predicted_time_s, '7.0f')} {_f(r.flight_time_s, '8.0f', '       -')} "
            f"{_f(row['time_error_pct'], '+6.1f', '     -')} {_f(r.predicted_energy_wh, '7.2f')} "
            f"{_f(r.energy_used_wh, '7.2f', '      -')} {_f(row['energy_error_pct'], '+6.1f', '     -')} "
            f"{_f(r.battery_remaining_pct, '6d', '     -')}  "
            f"{r.parcels_delivered}/{r.parcels_planned} {'landed' if r.landed else 'NOT landed'}")
    lines.append("-" * len(head))
    ok = len(reports) == planned and all(r.success for r in reports)
    lines.append(f"parcels delivered: {sum(r.parcels_delivered for r in reports)} of "
                 f"{sum(r.parcels_planned for r in reports)} in {len(reports)} of {planned} sorties")
    for r in reports:
        lines.append("")
        lines.append(format_report(r))
    lines.append("")
    lines.append("RESULT: " + ("all deliveries done" if ok else "DELIVERY FAILED"))
    return "\n".join(lines)
