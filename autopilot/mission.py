"""Mission executor: runs the stored MissionItems as ArduCopter's AUTO mode does.

Pure logic: ``update(t_s, estimate)`` returns a setpoint plus notices (items
reached, parcels released, text for the ground station); nothing here reads a
clock or a socket. Positions are local ENU metres about the scenario home;
item lat/lon (1e-7 deg, ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``) are converted
with :mod:`protocol.geodesy` once, when the mission is loaded.

The executor chains flight tasks (:mod:`autopilot.tasks`) per mission item;
returns are planned by :mod:`autopilot.smart_rtl`. The commander owns the
executor: nothing else calls it.

Item semantics (ArduPilot's, where it has one):

* item 0 is home and is never flown; a mission starts at seq 1;
* ``NAV_TAKEOFF`` climbs vertically to ``z`` above home (AMSL in a GLOBAL frame), at
  least 1 m (a target below the vehicle is a height above the launch point:
  :func:`takeoff_target_z`);
* ``NAV_WAYPOINT`` follows the line from the previous waypoint (cross-track
  control in the guidance), slows before turns, is reached inside ``param2``
  (acceptance radius, 0 -> the default) and then holds ``param1`` seconds.
  A waypoint followed by ``DO_GRIPPER`` release is a *delivery*: it is reached
  only within 0.3 m at under 0.1 m/s;
* ``DO_GRIPPER`` (param2 = ``GRIPPER_ACTION_RELEASE``) releases a parcel; its
  param3, empty in MAVLink's definition (ArduPilot ignores it), is this
  project's convention for the parcel's mass in kg (0: not declared), so the
  vehicle knows what it carries (:meth:`MissionExecutor.declared_payload_kg`);
* ``DO_CHANGE_SPEED`` (param1 speed type, param2 m/s, -1 the default) changes the
  horizontal cruise speed (air/ground speed) or the climb / descent limit;
* ``NAV_RETURN_TO_LAUNCH`` flies back along the path flown (SmartRTL), shortcut
  where the vehicle's city map shows a straight segment clear with the safety
  margin (:func:`autopilot.smart_rtl.shortcut_return`), and lands;
* ``NAV_LAND`` flies level to above the point (lat/lon 0: here), descends
  vertically, detects touchdown and disarms.

MISSION_ITEM_REACHED is sent when an item completes (after its hold), with the
STATUSTEXT "Reached command #N" for NAV items, as ArduCopter does.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.messages import Estimate, Setpoint
from autopilot.mission_validation import NAV_COMMANDS
from autopilot.notices import CurrentChanged, ItemReached, LandedAndDisarm, Notice, ParcelReleased, StatusText
from autopilot.site import Site
from autopilot.smart_rtl import ReturnPlan, plan_return
from autopilot.tasks import (
    BalconyTask,
    ClimbTask,
    FlightPhase,
    FlightTask,
    HoldTask,
    LandTask,
    PathFollower,
    PathTask,
    SequenceTask,
    TimedHoldTask,
    takeoff_target_z,
    yaw_towards,
)
from protocol.geodesy import GeoOrigin
from protocol.geometry import yaw_from_quaternion
from protocol.mission_items import MissionItem
from protocol.scenario import FlightLimits

# --------------------------------------------------------------------------
# Parameters


@dataclass(frozen=True)
class ExecutorConfig:
    cruise_speed_mps: float = FlightLimits.cruise_speed_mps
    """WPNAV_SPEED; the scenario's planning speed by default (one default for both processes)."""
    climb_speed_mps: float = 2.5
    """Takeoffs and sloped segments (WPNAV_SPEED_UP)."""
    land_speed_mps: float = 1.5
    """Descent speed of sloped segments and of a landing until ``land_slow_height_m`` above the
    expected ground (WPNAV_SPEED_DN: ArduCopter lands at it above LAND_ALT_LOW by default)."""
    land_final_speed_mps: float = 0.5
    """LAND_SPEED."""
    land_slow_height_m: float = 5.0
    """LAND_ALT_LOW."""
    waypoint_radius_m: float = 2.0
    """Acceptance radius when an item's param2 is 0 (WPNAV_RADIUS)."""
    delivery_radius_m: float = 0.3
    delivery_speed_mps: float = 0.1
    takeoff_tolerance_m: float = 0.5
    touchdown_time_s: float = 1.0
    """Descent stalled this long (while commanding descent) = touchdown."""


# --------------------------------------------------------------------------
# The executor


class MissionState:
    """MISSION_STATE_* values MISSION_CURRENT carries."""

    NO_MISSION = mavlink.MISSION_STATE_NO_MISSION
    NOT_STARTED = mavlink.MISSION_STATE_NOT_STARTED
    ACTIVE = mavlink.MISSION_STATE_ACTIVE
    PAUSED = mavlink.MISSION_STATE_PAUSED
    COMPLETE = mavlink.MISSION_STATE_COMPLETE


class MissionExecutor:
    """Runs the stored mission in AUTO. ``return_path(here)`` gives the SmartRTL trail.

    With the site's ``return_map`` the trail is shortcut through the free space
    the map shows; without one it is flown as recorded. ``last_return`` is the
    latest return's plan (the commander reports it). The cruise speed is the
    configured one (WPNAV_SPEED) unless a DO_CHANGE_SPEED overrides it; so are the
    climb and descent limits (WPNAV_SPEED_UP / _DN), which the path follower gets too.
    """

    def __init__(self, site: Site, follower: PathFollower, cfg: ExecutorConfig,
                 return_path: Callable[[np.ndarray], np.ndarray]):
        self.site = site
        self.origin = site.origin
        self.last_return: ReturnPlan | None = None
        self.follower = follower
        self._cfg = cfg
        self.return_path = return_path
        self.items: list[MissionItem] = []
        self.positions: list[np.ndarray | None] = []
        self.seq = 0
        self.state = MissionState.NO_MISSION
        self.task: FlightTask | None = None
        self._speed_override_mps: float | None = None
        self._climb_override_mps: float | None = None
        self._descent_override_mps: float | None = None
        self.parcels_delivered = 0
        self._last_nav_m: np.ndarray | None = None
        self._notices: list[Notice] = []
        self._vertical_limits_to_follower()

    # -- configuration -----------------------------------------------------

    @property
    def cfg(self) -> ExecutorConfig:
        return self._cfg

    def configure(self, cfg: ExecutorConfig) -> None:
        """New limits (a PARAM_SET); a new speed replaces that DO_CHANGE_SPEED override."""
        if cfg.cruise_speed_mps != self._cfg.cruise_speed_mps:
            self._speed_override_mps = None
        if cfg.climb_speed_mps != self._cfg.climb_speed_mps:
            self._climb_override_mps = None
        if cfg.land_speed_mps != self._cfg.land_speed_mps:
            self._descent_override_mps = None
        self._cfg = cfg
        self._vertical_limits_to_follower()

    def _vertical_limits_to_follower(self) -> None:
        vertical = getattr(self.follower, "set_vertical_speeds", None)
        if vertical is not None:
            vertical(self.climb_speed_mps, self.descent_speed_mps)

    @property
    def cruise_speed_mps(self) -> float:
        override = self._speed_override_mps
        return override if override is not None else self._cfg.cruise_speed_mps

    @property
    def climb_speed_mps(self) -> float:
        """Climb limit now (takeoffs, sloped segments): the configured one unless DO_CHANGE_SPEED set it."""
        override = self._climb_override_mps
        return override if override is not None else self._cfg.climb_speed_mps

    @property
    def descent_speed_mps(self) -> float:
        """Descent limit of sloped segments now (the landing speeds are LAND_* and stay)."""
        override = self._descent_override_mps
        return override if override is not None else self._cfg.land_speed_mps

    def change_speed(self, speed_mps: float, speed_type: int = mavlink.SPEED_TYPE_GROUNDSPEED) -> bool:
        """DO_CHANGE_SPEED as ArduCopter: ``speed_type`` air- or groundspeed sets the horizontal
        cruise speed, climb / descent the vertical limits; ``speed_mps`` > 0, or -1 for the
        configured value. False for an unknown speed type."""
        value = float(speed_mps) if speed_mps > 0 else None
        if speed_type in (mavlink.SPEED_TYPE_AIRSPEED, mavlink.SPEED_TYPE_GROUNDSPEED):
            self._speed_override_mps = value
        elif speed_type == mavlink.SPEED_TYPE_CLIMB_SPEED:
            self._climb_override_mps = value
        elif speed_type == mavlink.SPEED_TYPE_DESCENT_SPEED:
            self._descent_override_mps = value
        else:
            return False
        self._vertical_limits_to_follower()
        return True

    @property
    def phase(self) -> FlightPhase:
        """What the running item is doing (between two items: cruising on)."""
        return self.task.phase if self.task is not None else FlightPhase.CRUISE

    @property
    def leg_start_m(self) -> np.ndarray | None:
        """Where the straight line to the current waypoint began (None: the item is no waypoint)."""
        if self.state not in (MissionState.ACTIVE, MissionState.PAUSED) or not self.items:
            return None
        if self.items[self.seq].command != mavlink.MAV_CMD_NAV_WAYPOINT:
            return None
        return getattr(self, "_leg_start_m", None)

    @property
    def flying_to_balcony(self) -> bool:
        """The current item is a balcony (its approach handles a lost fix itself: it backs off)."""
        return self.state == MissionState.ACTIVE and self._is_delivery(self.seq)

    def release_parcel(self) -> int:
        """A gripper release commanded outside the mission (MAV_CMD_DO_GRIPPER); the new count."""
        self.parcels_delivered += 1
        return self.parcels_delivered

    # -- mission storage -------------------------------------------------

    def load(self, items: Sequence[MissionItem]) -> None:
        """A new mission (validated by the upload); resets progress."""
        self.items = list(items)
        self.positions = [self._position(it) for it in self.items]
        self.seq = 1 if len(self.items) > 1 else 0
        self.task = None
        self.state = MissionState.NOT_STARTED if len(self.items) > 1 else MissionState.NO_MISSION

    def edit(self, items: Sequence[MissionItem], first: int, last: int) -> None:
        """Items ``first..last`` replaced in place (a partial write); progress is kept.

        The item being flown, or the one its segment starts from, is rebuilt from
        here on the next update, so an edited altitude or position takes effect
        at once (ArduCopter reloads an edited current command the same way).
        """
        self.items = list(items)
        self.positions = [self._position(it) for it in self.items]
        if self.state in (MissionState.ACTIVE, MissionState.PAUSED) and first <= self.seq <= last + 1:
            self.task = None
            self._last_nav_m = None

    def set_origin(self, origin: GeoOrigin) -> None:
        """A new home (DO_SET_HOME): relative altitudes are re-read against it, progress kept."""
        self.origin = origin
        self.positions = [self._position(it) for it in self.items]
        if self.state == MissionState.ACTIVE:
            self.task = None

    @property
    def valid(self) -> bool:
        return len(self.items) > 1

    def releases(self) -> list[tuple[int, np.ndarray | None, float]]:
        """Every parcel release in the mission: (seq, the balcony before it, declared kg)."""
        out = []
        last = None
        for it, pos in zip(self.items, self.positions, strict=True):
            if pos is not None:
                last = pos
            if it.command == mavlink.MAV_CMD_DO_GRIPPER and it.param2 == mavlink.GRIPPER_ACTION_RELEASE:
                out.append((it.seq, last, max(0.0, float(it.param3))))
        return out

    def declared_payload_kg(self) -> float:
        """What the mission says the vehicle carries at takeoff: its parcels' declared masses."""
        return sum(m for _, _, m in self.releases())

    @property
    def total(self) -> int:
        """MISSION_CURRENT.total: the item count without home."""
        return max(0, len(self.items) - 1)

    def _position(self, it: MissionItem) -> np.ndarray | None:
        if it.command not in NAV_COMMANDS or (it.x == 0 and it.y == 0):
            return None
        p = self.origin.from_int(it.x, it.y, it.z)
        if it.frame in (mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL):
            p[2] = self.origin.up_from_amsl_m(it.z)  # the item's altitude is AMSL, not above home
        return p

    # -- control ------------------------------------------------------------

    def start(self, seq: int = 1) -> list[Notice]:
        """Start (or restart) at ``seq``."""
        if not self.valid:
            return []
        self.seq = min(max(1, seq), len(self.items) - 1)
        self.task = None
        self._last_nav_m = None
        self.state = MissionState.ACTIVE
        return [CurrentChanged(self.seq)]

    def start_or_resume(self) -> list[Notice]:
        """Entering AUTO armed, arming in AUTO, MISSION_START: ArduPilot's ``start_or_resume``.

        From the current item (the first, or one a GCS set before), a paused
        mission from where it stopped, a completed one from the start.
        """
        if self.state == MissionState.COMPLETE:
            return self.start(1)
        return self.start(self.seq)

    def resume(self) -> list[Notice]:
        """Continue the current item from here (re-entering AUTO mid-mission, DO_PAUSE_CONTINUE)."""
        if self.state in (MissionState.PAUSED, MissionState.ACTIVE):
            self.task = None
            self._last_nav_m = None
            self.state = MissionState.ACTIVE
            return [CurrentChanged(self.seq)]
        return self.start_or_resume()

    def pause(self) -> None:
        if self.state == MissionState.ACTIVE:
            self.state = MissionState.PAUSED
            self.task = None

    def set_current(self, seq: int) -> bool:
        """MISSION_SET_CURRENT as ``AP_Mission::set_current_cmd``: jump to ``seq`` (False when out of range).

        0 means "restart the mission": the current item becomes 1. A completed
        mission is stopped at ``seq`` (resumed from there); one not yet started
        keeps ``seq`` for when it starts.
        """
        if not 0 <= seq < len(self.items) or len(self.items) < 2:
            return False
        self.seq = max(1, seq)
        self.task = None
        self._last_nav_m = None
        if self.state == MissionState.COMPLETE:
            self.state = MissionState.PAUSED
        return True

    @property
    def in_progress(self) -> bool:
        return self.state in (MissionState.ACTIVE, MissionState.PAUSED)

    def update(self, t_s: float, estimate: Estimate) -> tuple[Setpoint, list[Notice]]:
        """One step in AUTO. Call only while ACTIVE (after ``start``/``resume``)."""
        notices, self._notices = self._notices, []
        for _ in range(len(self.items) + 1):  # DO items complete instantly; bounded loop
            if self.state != MissionState.ACTIVE:
                break
            if self.task is None:
                self.task = self._make_task(t_s, estimate)
                if self.task is None:  # a DO item, done on the spot
                    notices += self._complete_item(t_s, estimate)
                    continue
            sp, done = self.task.update(t_s, estimate)
            if not done:
                return sp, notices
            notices += self._complete_item(t_s, estimate)
        # Complete (or nothing to do): hold where we are.
        here = np.array(estimate.position_m, dtype=float)
        return Setpoint(here, yaw_rad=yaw_from_quaternion(estimate.quaternion)), notices

    # -- items ----------------------------------------------------------------

    def _is_delivery(self, seq: int) -> bool:
        nxt = seq + 1
        return (
            nxt < len(self.items)
            and self.items[nxt].command == mavlink.MAV_CMD_DO_GRIPPER
            and self.items[nxt].param2 == mavlink.GRIPPER_ACTION_RELEASE
        )

    def _next_nav_position(self, seq: int) -> np.ndarray | None:
        """Where the path turns after ``seq`` (None: it stops there)."""
        it = self.items[seq]
        if it.param1 > 0 or self._is_delivery(seq):
            return None
        for k in range(seq + 1, len(self.items)):
            if self.items[k].command == mavlink.MAV_CMD_NAV_WAYPOINT:
                return self.positions[k]
            if self.items[k].command in NAV_COMMANDS:
                return None
        return None

    def _make_task(self, t_s: float, est: Estimate):
        it = self.items[self.seq]
        here = np.array(est.position_m, dtype=float)
        yaw = yaw_from_quaternion(est.quaternion)
        cfg = self.cfg
        cmd = it.command
        if cmd == mavlink.MAV_CMD_NAV_TAKEOFF:
            if it.frame in (mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL):
                z = self.origin.up_from_amsl_m(it.z)
            else:  # above home, as ArduPilot reads a takeoff altitude
                z = self.origin.home_enu_m[2] + it.z
            target = takeoff_target_z(z, here[2])
            self._last_nav_m = np.array([here[0], here[1], target])
            return ClimbTask(here, here[2], target, self.climb_speed_mps, yaw, cfg.takeoff_tolerance_m, t_s)
        if cmd == mavlink.MAV_CMD_NAV_WAYPOINT:
            goal = self.positions[self.seq]
            if goal is None:
                goal = np.array([here[0], here[1], it.z])
            start = self._last_nav_m if self._last_nav_m is not None else here
            delivery = self._is_delivery(self.seq)
            if delivery:
                radius, speed = cfg.delivery_radius_m, cfg.delivery_speed_mps
            else:
                radius, speed = (it.param2 if it.param2 > 0 else cfg.waypoint_radius_m), math.inf
            if it.param1 > 0:
                speed = min(speed, 0.5)  # a hold starts from (near) rest
            nxt = self._next_nav_position(self.seq)
            self._last_nav_m = goal
            self._leg_start_m = np.array(start, dtype=float)
            path = PathTask([start, goal], self.follower, self.cruise_speed_mps, radius, radius, speed,
                            next_after_m=nxt, yaw_rad=yaw)
            hold_s = it.param1
            if delivery:
                return self._balcony_task(path, start, goal, nxt, radius, speed, hold_s, yaw)
            if hold_s <= 0:
                return path
            return SequenceTask([
                lambda t, e: path,
                lambda t, e: TimedHoldTask(goal, yaw_towards(start, goal, yaw), t + hold_s),
            ])
        if cmd == mavlink.MAV_CMD_NAV_LAND:
            goal = self.positions[self.seq]
            return self.land_task(here, goal, yaw)
        if cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return self.rtl_task(t_s, est)
        if cmd == mavlink.MAV_CMD_DO_GRIPPER:
            if it.param2 == mavlink.GRIPPER_ACTION_RELEASE:
                self.parcels_delivered += 1
                p = tuple(round(float(v), 2) for v in here)
                # the node says it (protocol.vehicle_texts), with where it happened
                self._notices.append(ParcelReleased(self.seq, self.parcels_delivered, p,
                                                    max(0.0, float(it.param3))))
            return None
        if cmd == mavlink.MAV_CMD_DO_CHANGE_SPEED:
            self.change_speed(it.param2, int(it.param1))
            return None
        return None  # validated at upload; unreachable

    def _balcony_task(self, path: PathTask, start: np.ndarray, goal: np.ndarray, nxt, radius: float,
                      speed: float, hold_s: float, yaw: float) -> BalconyTask:
        """A delivery waypoint: the approach and hold, backed off from while the fix is lost."""
        def again(here_m):
            return PathTask([here_m, goal], self.follower, self.cruise_speed_mps, radius, radius, speed,
                            next_after_m=nxt, yaw_rad=yaw)

        def back_off(here_m, start_m):
            return SequenceTask([
                lambda t, e: PathTask([here_m, start_m], self.follower, self.cruise_speed_mps, 0.5, 0.5, 0.5,
                                      yaw_rad=yaw),
                lambda t, e: HoldTask(start_m, yaw)])

        hold = None
        if hold_s > 0:
            def hold(t):
                return TimedHoldTask(goal, yaw_towards(start, goal, yaw), t + hold_s)

        def say(text):
            self._notices.append(StatusText(mavlink.MAV_SEVERITY_WARNING, text))

        return BalconyTask(path, again, hold, start, back_off, say)

    def land_task(self, here: np.ndarray, goal_m: np.ndarray | None, yaw: float):
        """Level to above ``goal_m`` (None: here), vertical descent, touchdown (also LAND mode)."""
        xy = here if goal_m is None else goal_m
        over = np.array([xy[0], xy[1], here[2]])
        ground = self.site.ground_z_at(over)
        factories = []
        if float(np.linalg.norm(over[:2] - here[:2])) > self.cfg.delivery_radius_m:
            factories.append(lambda t, e: PathTask([here, over], self.follower, self.cruise_speed_mps,
                                                   1.0, 0.5, 0.3, yaw_rad=yaw))
        factories.append(lambda t, e: LandTask(over, ground, self.cfg, yaw, t, float(e.position_m[2])))
        return SequenceTask(factories)

    def return_plan(self, here_m: np.ndarray) -> ReturnPlan:
        """From here along the trail (shortcut with the map) to above the launch point."""
        site = self.site
        return plan_return(self.return_path(np.asarray(here_m, dtype=float)), here_m, site.truck_m,
                           site.ground_z_at, site.return_map)

    def rtl_task(self, t_s: float, est: Estimate):
        """SmartRTL: back along the flown path (shortcut where the map allows) to above the
        launch point, then land (also RTL mode). The search runs once, here."""
        yaw = yaw_from_quaternion(est.quaternion)
        plan = self.last_return = self.return_plan(est.position_m)
        pts = list(plan.path_m)
        end = pts[-1]
        factories = [
            lambda t, e: PathTask(pts, self.follower, self.cruise_speed_mps, self.cfg.waypoint_radius_m,
                                  0.5, 0.3, yaw_rad=yaw),
            lambda t, e: LandTask(end, self.site.ground_z_at(end), self.cfg, yaw, t, float(e.position_m[2])),
        ]
        return SequenceTask(factories)

    def _complete_item(self, t_s: float, est: Estimate) -> list[Notice]:
        it = self.items[self.seq]
        notices: list[Notice] = [ItemReached(self.seq)]
        if it.command in NAV_COMMANDS:
            notices.append(StatusText(mavlink.MAV_SEVERITY_INFO, f"Reached command #{self.seq}"))
        if it.command in (mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH):
            notices.append(LandedAndDisarm())
        self.task = None
        if self.seq + 1 >= len(self.items) or it.command in (
            mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
        ):
            self.state = MissionState.COMPLETE
            notices.append(StatusText(mavlink.MAV_SEVERITY_INFO, "Mission complete"))
            notices.append(CurrentChanged(self.seq))
        else:
            self.seq += 1
            notices.append(CurrentChanged(self.seq))
        return notices
