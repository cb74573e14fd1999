"""A flight's events from what the ground station hears: the recorder in, typed events out.

:class:`SortieWatcher` is the monitor's :data:`gcs.flight.fly.Watch`: after every batch
of messages it compares the :class:`~gcs.logs.report.FlightRecorder` with what it saw
last and publishes what changed (a new leg, a parcel released, a failsafe or warning
text, the link going quiet and coming back); at the status rate it publishes the
vehicle's :class:`~gcs.events.VehicleState`. Pure bookkeeping: no sockets, no clocks
but the wall clock it is handed.
"""

from __future__ import annotations

import time

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.events import (
    Alert,
    EventBus,
    Failsafe,
    LegProgress,
    LinkBack,
    LinkLost,
    ParcelReleased,
    VehicleState,
)
from gcs.logs.report import COPTER_MODE_NAMES, FlightRecorder, LegRelease, ReportConfig, leg_release
from gcs.mission.builder import Mission
from protocol.geometry import polyline_length_m
from protocol.vehicle_texts import RELEASE_REPEAT_S, RELEASE_REPEATS, FailsafeText, parse

STATUS_EVERY_S = 0.2
"""How often the terminal's status line is rewritten (and a replay's VehicleState, in log time)."""
STATE_EVERY_S = 0.05
"""How often the flight monitor publishes the vehicle's VehicleState, in wall time: the live map
wants >= 10 Hz; the status line keeps :data:`STATUS_EVERY_S` (its printer throttles)."""
LINK_QUIET_S = 1.5
"""Nothing heard from the vehicle for this long (wall): :class:`~gcs.events.LinkLost`."""


def distance_to_go_m(mission: Mission, seq: int | None, pos: np.ndarray | None) -> tuple[int, float | None]:
    """(leg index, metres left on that leg) from the current item and position."""
    if seq is None:
        return 0, None
    leg = next((lg for lg in mission.legs if lg.first_seq <= seq <= lg.last_seq), mission.legs[-1])
    if pos is None:
        return leg.index, None
    nav = [it for it in mission.items[leg.first_seq:leg.last_seq + 1]
           if it.command in (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_TAKEOFF,
                             mavlink.MAV_CMD_NAV_LAND)]
    ahead = [mission.origin.from_int(it.x, it.y, it.z) for it in nav if it.seq >= seq]
    if not ahead:
        return leg.index, 0.0
    pts = np.vstack([pos] + ahead)
    return leg.index, polyline_length_m(pts)


def vehicle_state(mission: Mission, rec: FlightRecorder, vehicle_id: int, sortie: int = 1) -> VehicleState:
    """The vehicle as the recorder last heard it, with its place in the mission."""
    leg_i, togo = distance_to_go_m(mission, rec.mission_seq, rec.position_m)
    pos = rec.position_m
    mode = COPTER_MODE_NAMES.get(rec.mode, str(rec.mode)) if rec.mode is not None else "-"
    return VehicleState(vehicle_id, t_s=rec.t_s,
                        position_m=tuple(float(v) for v in pos) if pos is not None else None,
                        velocity_mps=rec.velocity_mps, heading_deg=rec.heading_deg, mode=mode,
                        armed=rec.armed, battery_pct=rec.battery_pct, leg_index=leg_i,
                        leg_name=mission.legs[leg_i].name, to_go_m=togo, sortie=sortie,
                        legs=len(mission.legs), speed_mps=rec.speed_mps)


def format_state(s: VehicleState) -> str:
    """The terminal's status line of a vehicle state."""
    pos = s.position_m
    alt = f"{pos[2]:6.1f} m" if pos is not None else "     - m"
    spd = f"{s.speed_mps:4.1f} m/s" if s.speed_mps is not None else "   - m/s"
    bat = f"{s.battery_pct:3d} %" if s.battery_pct is not None else "  - %"
    tg = f"{s.to_go_m:7.0f} m" if s.to_go_m is not None else "      - m"
    return (f"leg {s.leg_index + 1}/{s.legs} {s.leg_name:<12} to go {tg}  alt {alt}  {spd}  "
            f"batt {bat}  {s.mode:<6} {'ARMED' if s.armed else 'disarmed'}  t={s.t_s:6.1f} s")


class SortieWatcher:
    """Publishes one sortie's events on ``bus`` from the recorder (a ``fly_mission`` watch).

    ``last_rx_wall`` reads when the vehicle was last heard (the ground station's clock).
    Each delivery leg's :class:`~gcs.events.ParcelReleased` is published once, when the
    vehicle first reports the release (its DO_GRIPPER reached, or its release text) and a
    position from after that moment has arrived; position and offset are those of the
    track sample nearest the release, as the report (:func:`gcs.logs.report.build_report`)
    judges it.

    The mission watched is the one the vehicle accepted last: until the recorder has seen the
    vehicle accept an upload, its progress is an earlier mission's (a later sortie's log opens
    with the vehicle still reporting the last sortie's mission complete, a higher item seq),
    so no leg progress or release is judged; each new acceptance starts them again.
    """

    def __init__(self, bus: EventBus, mission: Mission, vehicle_id: int, sortie: int = 1,
                 last_rx_wall=None, report: ReportConfig | None = None):
        self.bus = bus
        self.mission = mission
        self.vehicle_id = vehicle_id
        self.sortie = sortie
        self._last_rx = last_rx_wall or time.monotonic
        self._tolerance_m = (report or ReportConfig()).delivery_tolerance_m
        self._seen_changes = 0
        self._seen_texts = 0
        self._leg: int | None = None
        self._released: set[int] = set()
        self._quiet_since: float | None = None
        self._accepted = 0

    def __call__(self, rec: FlightRecorder, tick: bool) -> None:
        self._new_mission(rec)
        self._progress(rec)
        self._texts(rec)
        self._releases(rec)
        self._link()
        if tick:
            self.bus.publish(vehicle_state(self.mission, rec, self.vehicle_id, self.sortie))

    def _new_mission(self, rec: FlightRecorder) -> None:
        """A new upload accepted: its progress and releases start again."""
        if rec.missions_accepted != self._accepted:
            self._accepted = rec.missions_accepted
            self._seen_changes = 0
            self._leg = None
            self._released.clear()

    def _progress(self, rec: FlightRecorder) -> None:
        if not rec.missions_accepted:
            return  # an earlier mission's progress (class docstring)
        for t, seq, _state in rec.current_changes[self._seen_changes:]:
            leg = next((lg for lg in self.mission.legs if lg.first_seq <= seq <= lg.last_seq), None)
            if leg is not None and leg.index != self._leg:
                self._leg = leg.index
                self.bus.publish(LegProgress(self.vehicle_id, t_s=t, sortie=self.sortie, leg_index=leg.index,
                                             leg_name=leg.name, seq=seq))
        self._seen_changes = len(rec.current_changes)

    def _texts(self, rec: FlightRecorder) -> None:
        for t, src, sev, text in rec.statustext[self._seen_texts:]:
            if src == rec.gcs_sysid or sev > mavlink.MAV_SEVERITY_WARNING:
                continue
            if isinstance(parse(text), FailsafeText):  # the vehicle's words (protocol.vehicle_texts)
                self.bus.publish(Failsafe(self.vehicle_id, t_s=t, reason=text))
            else:
                self.bus.publish(Alert(self.vehicle_id, text=text, severity=sev))
        self._seen_texts = len(rec.statustext)

    def _releases(self, rec: FlightRecorder, final: bool = False) -> None:
        if not rec.missions_accepted:
            return  # an earlier mission's progress (class docstring)
        start: float | None = 0.0
        for leg in self.mission.legs:
            end_t = rec.item_done_t_s(leg.last_seq)
            if leg.is_delivery and leg.index not in self._released:
                rel = leg_release(rec, leg, end_t)
                # the vehicle's own report at once; a guess from the track (every copy of its text
                # lost) once the last copy would have come and a position after it is in (the
                # nearest sample is then the report's too), or when the flight is over
                if rel is not None and (rel.said or final
                                        or rec.track[-1].t_s >= rel.t_s + RELEASE_REPEATS * RELEASE_REPEAT_S):
                    self._released.add(leg.index)
                    self._publish_release(leg, rel)
            start = end_t
            if start is None:
                break

    def _publish_release(self, leg, rel: LegRelease) -> None:
        offset = float(np.linalg.norm(rel.position_m - leg.target_m))
        self.bus.publish(ParcelReleased(self.vehicle_id, t_s=rel.t_s, target=leg.name.split("->")[-1],
                                        position_m=tuple(float(v) for v in rel.position_m), offset_m=offset,
                                        delivered=offset <= self._tolerance_m))

    def _link(self) -> None:
        now = time.monotonic()
        silent = now - self._last_rx()
        if self._quiet_since is None and silent > LINK_QUIET_S:
            self._quiet_since = now - silent
            self.bus.publish(LinkLost(self.vehicle_id, silent_s=silent))
        elif self._quiet_since is not None and silent <= LINK_QUIET_S:
            self.bus.publish(LinkBack(self.vehicle_id, lost_for_s=now - silent - self._quiet_since))
            self._quiet_since = None

    def finish(self, rec: FlightRecorder) -> None:
        """After the link is closed: the events of the messages still queued, and a last state."""
        self._new_mission(rec)
        self._progress(rec)
        self._texts(rec)
        self._releases(rec, final=True)
        self.bus.publish(vehicle_state(self.mission, rec, self.vehicle_id, self.sortie))
