"""Commander: arming, flight modes (ArduCopter numbers) and failsafes. Pure logic.

It owns the mission executor and the SmartRTL breadcrumb trail (nothing else
reaches them). The MAVLink node talks to it only through typed requests
(:mod:`autopilot.requests`, one entry point, :meth:`Commander.request`, which
answers each with a :class:`Verdict`) and reads back one frozen
:class:`CommanderStatus`. It decides what flies (a flight task
per mode, or the executor in AUTO) and returns a setpoint, the motor state
and notices for the ground station. The caller
passes both clocks: ``t_s`` (simulated flight time) and ``wall_s`` (wall time,
for the link-loss failsafe: ground stations keep wall time, docs/MAVLINK.md).

Failsafes (latched until the mode is changed by the operator):

* GCS heartbeat lost for ``gcs_timeout_s`` (wall) -> BRAKE; still lost after
  ``gcs_hold_s`` more (wall) -> RTL (back along the flown path, land).
  Armed only, and only once a GCS has been heard (as ArduPilot).
* Battery below ``battery_reserve_pct`` -> RTL.

Every return (RTL mode, a failsafe, NAV_RETURN_TO_LAUNCH) flies the trail
shortcut with the vehicle's map (``MissionExecutor.return_plan``) and, when it
starts, says how far and how long the way home is and what it should cost:
:func:`return_estimate` (flight time from :class:`protocol.flight_model.FlightModel`,
the ground station's model, times the battery drain rate measured since
takeoff; a multirotor cruising at 10 m/s draws close to its hover power, so
the flight's own average is a fair and simple predictor).
* Geofence (scenario bounds, ceiling included) -> BRAKE; after ``fence_hold_s``
  (flight time) -> RTL, which flies back inside along the trail.
* Estimator (EKF) failsafe, as ArduCopter's ``ekf_check.cpp``: checked every
  step, a position 1-sigma at or over ``ekf_pos_std_m`` for ``ekf_check_s``
  (ArduCopter: variances over ``FS_EKF_THRESH`` for 10 checks at 10 Hz) is
  "EKF variance". A path is planned ``safety_margin_m`` (5 m) from the
  buildings and dead reckoning drifts about a metre in ten seconds, so an
  AUTO mission in cruise **stops and holds** (paused, as
  ``DO_PAUSE_CONTINUE`` 0: no more metres flown on a drifting estimate, no
  corner hugged) at the most open point within ``ekf_away_m`` (the city map's
  clearance, python-fcl, reached on a free straight line while the estimate is
  still good to a metre or two: dead reckoning in a hover drifts 5-6 m in 20 s,
  the planned path may pass 5.3 m from a wall); it flies back to where it left
  the mission's line before the mission goes on and **continues** once the 1-sigma is back under
  ``ekf_clear_std_m`` for ``ekf_check_s`` (ArduCopter clears the failsafe as
  its counter runs down; it leaves the mode to the pilot, here the mission
  goes on as the ground station would resume it). Still bad after
  ``ekf_land_after_s`` of holding: LAND (ArduCopter's ``FS_EKF_ACTION`` 1,
  ``set_mode_land_with_pause``). A balcony approach backs off on its own
  (``BalconyTask``); takeoffs, landings, RTL and LAND carry on.
* Crash (reported by the world, as a crash detector would) -> motors off,
  disarmed, STATUSTEXT EMERGENCY, MAV_STATE_EMERGENCY; arming refused after.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.messages import Estimate, GuidedTarget, Setpoint
from autopilot.mission import ExecutorConfig, MissionExecutor, MissionState
from autopilot.notices import LandedAndDisarm, Notice, ParcelReleased, StatusText
from autopilot.requests import (
    ArmRequest,
    ChangeSpeed,
    CommanderStatus,
    EditMission,
    GcsHeartbeat,
    GuidedRequest,
    LoadMission,
    MissionStart,
    MissionStatus,
    Mode,
    PauseContinue,
    ReleaseParcel,
    Request,
    SetCurrent,
    SetHome,
    SetModeRequest,
    TakeoffRequest,
    Verdict,
)
from autopilot.site import Site
from autopilot.smart_rtl import BreadcrumbTrail, ReturnPlan
from autopilot.tasks import (
    ClimbTask,
    FlightPhase,
    FlightTask,
    HoldTask,
    PathFollower,
    PathTask,
    SequenceTask,
    VelocityTask,
    takeoff_target_z,
)
from protocol.flight_model import FlightModel
from protocol.geometry import yaw_from_quaternion
from protocol.vehicle_texts import (
    arming_text,
    battery_failsafe_text,
    crash_text,
    fence_breach_text,
    fence_failsafe_return_text,
    gcs_failsafe_hold_text,
    gcs_failsafe_return_text,
)


class Motors(IntEnum):
    OFF = 0
    IDLE = 1
    """Armed on the ground: rotors at idle, no control."""
    FLY = 2


_HOLD_MODES = {Mode.STABILIZE, Mode.GUIDED, Mode.LOITER, Mode.BRAKE}
_ARMABLE_MODES = {Mode.STABILIZE, Mode.GUIDED, Mode.LOITER, Mode.BRAKE, Mode.AUTO}


@dataclass(frozen=True)
class CommanderConfig:
    boot_mode: Mode = Mode.LOITER
    """STABILIZE, GUIDED or LOITER: MAVSDK cannot arm a vehicle that boots in AUTO/RTL/LAND."""
    gcs_failsafe_enabled: bool = True
    gcs_timeout_s: float = 5.0
    """Wall seconds without a GCS HEARTBEAT before the link-loss failsafe (FS_GCS_TIMEOUT)."""
    gcs_hold_s: float = 10.0
    """Wall seconds of BRAKE waiting for the link before returning."""
    battery_reserve_pct: float = 20.0
    fence_enabled: bool = True
    fence_hold_s: float = 3.0
    """Flight seconds of BRAKE after a fence breach before returning."""
    ekf_failsafe_enabled: bool = True
    ekf_pos_std_m: float = 1.0
    """Position 1-sigma (m) that is "EKF variance": a fifth of the 5 m safety margin (~8 s dead reckoning)."""
    ekf_clear_std_m: float = 0.5
    """Position 1-sigma (m) under which the failsafe clears (a fix is fused again)."""
    ekf_check_s: float = 1.0
    """Seconds over (or back under) the threshold before it counts (ArduCopter: 10 checks at 10 Hz)."""
    ekf_away_m: float = 15.0
    """The hold point is the most open point within this distance (and a free line to it)."""
    ekf_move_speed_mps: float = 3.0
    """Speed to the hold point (slow: the estimate is drifting)."""
    ekf_land_after_s: float = 30.0
    """Seconds of holding on a bad estimate before landing where it is (ArduCopter lands at once)."""


@dataclass(frozen=True)
class CommanderOutput:
    setpoint: Setpoint | None
    motors: Motors
    notices: list[Notice] = field(default_factory=list)


@dataclass(frozen=True)
class ReturnEstimate:
    time_s: float
    """Along the return path (cruise, climb and descent limits) plus the vertical landing."""
    battery_pct: float
    """Battery the return should use (NaN while the drain rate is unknown)."""


def flight_model(cfg: ExecutorConfig) -> FlightModel:
    """The flight-time model with the executor's own climb, descent and landing limits."""
    return FlightModel(climb_speed_mps=cfg.climb_speed_mps, descent_speed_mps=cfg.land_speed_mps,
                       land_speed_mps=cfg.land_speed_mps, land_final_speed_mps=cfg.land_final_speed_mps,
                       land_slow_height_m=cfg.land_slow_height_m)


def return_estimate(plan: ReturnPlan, cruise_speed_mps: float, model: FlightModel, ground_z_m: float,
                    drain_pct_per_s: float) -> ReturnEstimate:
    """Time along the return path, then the vertical landing; battery = time x the measured drain."""
    pts = np.asarray(plan.path_m, dtype=float)
    height_m = max(0.0, float(pts[-1][2]) - ground_z_m)
    t = model.path_time_s(pts, cruise_speed_mps) + model.landing_time_s(height_m)
    return ReturnEstimate(t, t * drain_pct_per_s)


_LANDED_STATE = {
    FlightPhase.ON_GROUND: mavlink.MAV_LANDED_STATE_ON_GROUND,
    FlightPhase.TAKEOFF: mavlink.MAV_LANDED_STATE_TAKEOFF,
    FlightPhase.LANDING: mavlink.MAV_LANDED_STATE_LANDING,
}


class Commander:
    """Arming, modes and failsafes; ``update`` once per control step returns what to fly."""

    def __init__(self, cfg: CommanderConfig, site: Site, follower: PathFollower,
                 executor_cfg: ExecutorConfig | None = None):
        self.cfg = cfg
        self.site = site
        self.bounds = site.bounds
        self._trail = BreadcrumbTrail()
        self._executor = MissionExecutor(site, follower, executor_cfg or ExecutorConfig(),
                                         self._trail.return_path)
        self._mode = cfg.boot_mode
        self._armed = False
        self._landed = True
        self._crashed = False
        self._failsafe: str | None = None
        self._battery_fs_done = False
        self._gcs_last_wall: float | None = None
        self._gcs_lost = False
        self._fs_rtl_at_wall: float | None = None
        self._fs_rtl_at_t: float | None = None
        self._task: FlightTask | None = None
        self._guided_target: GuidedTarget | None = None
        self._guided_paused = False
        self._notices: list[Notice] = []
        self._estimate: Estimate | None = None
        self._reported_return: ReturnPlan | None = None
        self._drain_from: tuple[float, float] | None = None
        """(t_s, battery %) when this flight took off: the drain rate's start."""
        self._battery_pct = 100.0
        self._ekf_bad = False
        self._ekf_since: float | None = None
        """When the 1-sigma last crossed the way that counts (over while good, under while bad)."""
        self._ekf_bad_at: float | None = None
        self._ekf_paused = False
        """The EKF failsafe paused the mission (so it, and only it, continues it)."""
        self._ekf_left_m: np.ndarray | None = None
        """Where the EKF hold left the mission's line (it rejoins there)."""
        self._ekf_rejoin = False
        """Flying back to the line: the mission resumes on arrival."""
        self._handlers = {
            ArmRequest: self._arm_disarm, SetModeRequest: self._set_mode, GuidedRequest: self._guided,
            TakeoffRequest: self._takeoff, MissionStart: self._start_mission,
            PauseContinue: self._pause_continue, LoadMission: self._load_mission,
            EditMission: self._edit_mission, SetCurrent: self._set_current, SetHome: self._set_home,
            GcsHeartbeat: self._gcs_heartbeat, ReleaseParcel: self._release_parcel,
            ChangeSpeed: self._change_speed,
        }

    # -- what others may read (only the commander writes it) ------------------------

    @property
    def armed(self) -> bool:
        return self._armed

    @property
    def mode(self) -> Mode:
        return self._mode

    @property
    def landed(self) -> bool:
        """On the ground: before takeoff and after touchdown."""
        return self._landed

    @property
    def crashed(self) -> bool:
        return self._crashed

    @property
    def failsafe(self) -> str | None:
        """The failsafe in force ("battery", "gcs", "fence", "ekf"), None when none is."""
        return self._failsafe

    # -- configuration ---------------------------------------------------------

    def configure(self, cfg: CommanderConfig) -> None:
        self.cfg = cfg

    @property
    def executor_cfg(self) -> ExecutorConfig:
        return self._executor.cfg

    def configure_executor(self, cfg: ExecutorConfig) -> None:
        self._executor.configure(cfg)

    # -- requests ----------------------------------------------------------------

    def request(self, req: Request) -> Verdict:
        """The one way in for the node: a typed request (:mod:`autopilot.requests`) -> its verdict.

        A refusal changes nothing but the notices (a STATUSTEXT saying why, where
        ArduCopter sends one). Raises TypeError for anything that is not a request."""
        handler = self._handlers.get(type(req))
        if handler is None:
            known = ", ".join(sorted(t.__name__ for t in self._handlers))
            raise TypeError(f"Commander.request: {type(req).__name__} is not a commander request "
                            f"(one of {known})")
        return handler(req)

    @property
    def status(self) -> CommanderStatus:
        """What the ground station is told now: arming, mode, failsafe, landed state, mission progress."""
        return CommanderStatus(self._armed, self._mode, self._landed, self._crashed, self._failsafe,
                               self.cfg.fence_enabled, self.system_status, self.landed_state,
                               self.mission_status)

    # -- the stored mission ------------------------------------------------------

    def _load_mission(self, req: LoadMission) -> Verdict:
        """A new mission (validated by the upload): stored; if AUTO was flying the old one, hold."""
        self._executor.load(req.items)
        if self._mode == Mode.AUTO and self._armed and not self._landed:
            self._enter(Mode.BRAKE)
            self._say(mavlink.MAV_SEVERITY_WARNING, "Mission replaced in flight: holding")
        return Verdict(True)

    def _edit_mission(self, req: EditMission) -> Verdict:
        """A partial write (items ``first..last`` replaced): a flying mission goes on, edited."""
        self._executor.edit(req.items, req.first, req.last)
        return Verdict(True)

    def _set_current(self, req: SetCurrent) -> Verdict:
        """MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT (refused when out of range; 0 restarts at 1)."""
        if not self._executor.set_current(req.seq):
            return Verdict(False, f"Set current: no mission item {req.seq}")
        return Verdict(True)

    def _set_home(self, req: SetHome) -> Verdict:
        """DO_SET_HOME: relative altitudes (the stored mission's too) are measured from the new home.

        A home outside the fence's footprint (east/north bounds) is refused."""
        home = req.origin.home_enu_m
        b = self.bounds
        if not (b.min_m[0] <= home[0] <= b.max_m[0] and b.min_m[1] <= home[1] <= b.max_m[1]):
            return Verdict(False, "Set home: outside the fence")
        self._executor.set_origin(req.origin)
        return Verdict(True)

    @property
    def mission_status(self) -> MissionStatus:
        ex = self._executor
        return MissionStatus(ex.seq, ex.total, ex.state, ex.valid, ex.in_progress, ex.parcels_delivered,
                             ex.cruise_speed_mps, ex.climb_speed_mps, ex.descent_speed_mps)

    @property
    def last_return(self) -> ReturnPlan | None:
        """The latest return's plan (trail, shortcut path, queries), None before the first return."""
        return self._executor.last_return

    def mission_releases(self) -> list[tuple[int, np.ndarray | None, float]]:
        """The stored mission's parcel releases: (seq, balcony before it, declared kg)."""
        return self._executor.releases()

    def declared_payload_kg(self) -> float:
        """What the stored mission says the vehicle carries at takeoff (DO_GRIPPER param3)."""
        return self._executor.declared_payload_kg()

    def _release_parcel(self, req: ReleaseParcel) -> Verdict:
        """MAV_CMD_DO_GRIPPER release outside the mission: only armed and flying."""
        if not self._armed or self._landed or self._estimate is None:
            return Verdict(False, "Gripper: release refused on the ground")
        count = self._executor.release_parcel()
        here = tuple(round(float(v), 2) for v in self._estimate.position_m)
        self._notices.append(ParcelReleased(None, count, here))  # the node says it, with where
        return Verdict(True, f"Parcel {count} released (command)")

    def _change_speed(self, req: ChangeSpeed) -> Verdict:
        """MAV_CMD_DO_CHANGE_SPEED: a new cruise (air/ground), climb or descent speed, 0 < speed <= 30 m/s."""
        if not 0 < req.speed_mps <= 30:
            return Verdict(False, f"Speed {req.speed_mps:g} m/s out of range")
        if not self._executor.change_speed(req.speed_mps, req.speed_type):
            return Verdict(False, f"Speed type {req.speed_type} not supported")
        return Verdict(True)

    # -- arming, modes, GUIDED -------------------------------------------------------

    def _gcs_heartbeat(self, req: GcsHeartbeat) -> Verdict:
        self._gcs_last_wall = req.wall_s
        if self._gcs_lost:
            self._gcs_lost = False
            self._say(mavlink.MAV_SEVERITY_WARNING, "GCS link regained")
            if self._failsafe == "gcs":
                self._failsafe = None
                self._fs_rtl_at_wall = None
        return Verdict(True)

    def arm_checks(self, estimate: Estimate | None, battery_pct: float) -> Verdict:
        """Pre-arm checks (also what SYS_STATUS reports as PREARM_CHECK); changes nothing."""
        if self._crashed:
            return Verdict(False, "PreArm: vehicle crashed")
        if estimate is None or not estimate.converged:
            return Verdict(False, "PreArm: estimator not converged")
        if not estimate.healthy:
            return Verdict(False, "PreArm: estimator degraded (no GPS fix)")
        if battery_pct <= self.cfg.battery_reserve_pct:
            return Verdict(False, f"PreArm: battery {battery_pct:.0f}% at or below reserve")
        if self._mode == Mode.AUTO and not self._executor.valid:
            return Verdict(False, "PreArm: AUTO needs a mission")
        if self._mode not in _ARMABLE_MODES:
            return Verdict(False, f"PreArm: cannot arm in {self._mode.name}")
        return Verdict(True)

    def _arm_disarm(self, req: ArmRequest) -> Verdict:
        return self._arm(req.estimate, req.battery_pct) if req.arm else self._disarm_request(req.force)

    def _arm(self, estimate: Estimate | None, battery_pct: float) -> Verdict:
        if self._armed:
            return Verdict(True)
        v = self.arm_checks(estimate, battery_pct)
        if not v.ok:
            self._say(mavlink.MAV_SEVERITY_CRITICAL, v.reason)
            return v
        self._armed = True
        self._failsafe = None
        self._battery_fs_done = False
        self._trail.clear()
        self._task = None
        self._say(mavlink.MAV_SEVERITY_INFO, arming_text())
        if self._mode == Mode.AUTO:
            self._notices += self._executor.start_or_resume()
        return Verdict(True)

    def _disarm_request(self, force: bool) -> Verdict:
        if not self._armed:
            return Verdict(True)
        if not self._landed and not force:
            v = Verdict(False, "Disarm refused: flying (force with 21196)")
            self._say(mavlink.MAV_SEVERITY_WARNING, v.reason)
            return v
        self._disarm("Disarming motors")
        return Verdict(True)

    def _set_mode(self, req: SetModeRequest) -> Verdict:
        try:
            m = Mode(req.custom_mode)
        except ValueError:
            return Verdict(False, f"Mode {req.custom_mode} not supported")
        if m == Mode.AUTO and self._armed and not self._executor.valid:
            v = Verdict(False, "Mode change to AUTO failed: no mission")
            self._say(mavlink.MAV_SEVERITY_WARNING, v.reason)
            return v
        self._failsafe = None  # the operator took over
        self._enter(m)
        return Verdict(True)

    def _start_mission(self, req: MissionStart) -> Verdict:
        """MAV_CMD_MISSION_START as ArduCopter: first/last items are not supported (refused);
        AUTO, and start or resume unless already running, from the current item."""
        if req.first_seq != 0 or req.last_seq != 0:
            return Verdict(False, "Mission start: first/last item not supported")
        if not self._executor.valid:
            return Verdict(False, "Mission start failed: no mission")
        if self._mode != Mode.AUTO:
            self._enter(Mode.AUTO)
        if self._armed and self._executor.state != MissionState.ACTIVE:
            self._notices += self._executor.start_or_resume()
        return Verdict(True)

    def _pause_continue(self, req: PauseContinue) -> Verdict:
        return self._resume() if req.resume else self._pause()

    def _pause(self) -> Verdict:
        """MAV_CMD_DO_PAUSE_CONTINUE 0: stop where we are and stay in the mode (AUTO or GUIDED)."""
        if not self._armed or self._landed:
            return self._refuse("Failed to pause: not flying")
        if self._mode == Mode.AUTO and self._executor.state == MissionState.ACTIVE:
            if self._executor.phase == FlightPhase.LANDING:
                return self._refuse("Failed to pause: landing")
            self._executor.pause()
        elif self._mode == Mode.GUIDED and not self._guided_paused:
            self._guided_paused = True
        else:
            return self._refuse(f"Failed to pause in {self._mode.name}")
        self._task = None  # hold here (the AUTO and GUIDED branches of the step)
        self._say(mavlink.MAV_SEVERITY_INFO, "Paused")
        return Verdict(True)

    def _resume(self) -> Verdict:
        """MAV_CMD_DO_PAUSE_CONTINUE 1: continue a paused AUTO mission or GUIDED target.

        Only in the mode that was paused, and only armed (ArduCopter resumes a
        mode; it never switches to one)."""
        if not self._armed:
            return self._refuse("Failed to resume: disarmed")
        if self._mode == Mode.AUTO and self._executor.state == MissionState.PAUSED:
            self._notices += self._executor.resume()
        elif self._mode == Mode.GUIDED and self._guided_paused:
            self._guided_paused = False
            self._task = None
            if self._guided_target is not None and self._estimate is not None:
                self._task = self._guided_task(self._guided_target, self._estimate)
        else:
            return self._refuse(f"Failed to resume in {self._mode.name}: not paused")
        self._say(mavlink.MAV_SEVERITY_INFO, "Resumed")
        return Verdict(True)

    @property
    def paused(self) -> bool:
        return (self._mode == Mode.AUTO and self._executor.state == MissionState.PAUSED) or (
            self._mode == Mode.GUIDED and self._guided_paused)

    def _guided(self, req: GuidedRequest) -> Verdict:
        """A GUIDED position and/or velocity target (ArduCopter ``ModeGuided::set_destination``).

        Outside GUIDED it is ignored, unless ``switch_mode`` (DO_REPOSITION with
        CHANGE_MODE): then the target is checked first and the mode changes only
        if it is acceptable."""
        target = req.target
        if self._mode != Mode.GUIDED and not req.switch_mode:
            return Verdict(False, "Guided target ignored: not in GUIDED")
        if not self._armed or self._landed or self._estimate is None:
            return self._refuse("Guided target refused: take off first")
        if target.position_m is not None:
            p = np.asarray(target.position_m, dtype=float)
            if not np.all(np.isfinite(p)):
                return self._refuse("Guided target refused: not a position")
            if self.cfg.fence_enabled and not self.bounds.contains(p):
                return self._refuse("Guided: destination outside fence")
        elif target.velocity_mps is None or not np.all(np.isfinite(target.velocity_mps)):
            return self._refuse("Guided target refused: neither position nor velocity")
        if self._mode != Mode.GUIDED:
            self._failsafe = None  # the operator took over
            self._enter(Mode.GUIDED)
        self._guided_target = target
        self._guided_paused = False
        self._task = self._guided_task(target, self._estimate)
        return Verdict(True)

    def _guided_task(self, target: GuidedTarget, est: Estimate) -> FlightTask:
        here = np.array(est.position_m, dtype=float)
        yaw = yaw_from_quaternion(est.quaternion) if target.yaw_rad is None else float(target.yaw_rad)
        if target.position_m is None:
            prev = self._task
            start = prev.position_at(est.t_s) if isinstance(prev, VelocityTask) else here
            return VelocityTask(start, np.asarray(target.velocity_mps, dtype=float), est.t_s,
                                target.timeout_s, yaw)
        goal = np.array(target.position_m, dtype=float)
        ex = self._executor
        speed = ex.cruise_speed_mps if target.speed_mps is None else target.speed_mps
        go = PathTask([here, goal], ex.follower, speed, ex.cfg.waypoint_radius_m, 0.5, 0.5, yaw_rad=yaw)
        return SequenceTask([lambda t, e: go, lambda t, e: HoldTask(goal, yaw)])

    def _refuse(self, reason: str) -> Verdict:
        self._say(mavlink.MAV_SEVERITY_WARNING, reason)
        return Verdict(False, reason)

    def _takeoff(self, req: TakeoffRequest) -> Verdict:
        """MAV_CMD_NAV_TAKEOFF outside a mission: GUIDED, armed, on the ground."""
        if not self._armed:
            return Verdict(False, "Takeoff refused: disarmed")
        if self._mode != Mode.GUIDED:
            return Verdict(False, "Takeoff refused: not in GUIDED")
        if not self._landed or self._estimate is None:
            return Verdict(False, "Takeoff refused: already flying")
        est = self._estimate
        here = np.array(est.position_m, dtype=float)
        # The altitude is above home, as ArduCopter's NAV_TAKEOFF param7.
        target = takeoff_target_z(self._executor.origin.home_enu_m[2] + req.altitude_m, float(here[2]))
        cfg = self._executor.cfg
        climb_mps = self._executor.climb_speed_mps
        yaw = yaw_from_quaternion(est.quaternion)
        t0 = est.t_s
        self._task = SequenceTask([
            lambda t, e: ClimbTask(here, here[2], target, climb_mps, yaw,
                                   cfg.takeoff_tolerance_m, t0),
            lambda t, e: HoldTask(np.array([here[0], here[1], target]), yaw),
        ])
        self._landed = False
        return Verdict(True)

    # -- status ----------------------------------------------------------------

    @property
    def phase(self) -> FlightPhase:
        """What the vehicle is doing: on the ground, taking off, cruising, holding or landing."""
        if self._landed:
            return FlightPhase.ON_GROUND
        if self._mode == Mode.AUTO and self._executor.state == MissionState.ACTIVE:
            return self._executor.phase
        return self._task.phase if self._task is not None else FlightPhase.HOLD

    @property
    def landed_state(self) -> int:
        """MAV_LANDED_STATE for EXTENDED_SYS_STATE."""
        return _LANDED_STATE.get(self.phase, mavlink.MAV_LANDED_STATE_IN_AIR)

    @property
    def system_status(self) -> int:
        """MAV_STATE for HEARTBEAT."""
        if self._crashed:
            return mavlink.MAV_STATE_EMERGENCY
        if self._failsafe is not None:
            return mavlink.MAV_STATE_CRITICAL
        return mavlink.MAV_STATE_ACTIVE if self._armed else mavlink.MAV_STATE_STANDBY

    # -- the step -------------------------------------------------------------

    def update(self, t_s: float, wall_s: float, estimate: Estimate, battery_pct: float,
               crashed: bool = False, crash_reason: str = "") -> CommanderOutput:
        self._battery_pct = battery_pct
        if self._landed or not self._armed:
            self._drain_from = None
        elif self._drain_from is None:
            self._drain_from = (t_s, battery_pct)
        out = self._update(t_s, wall_s, estimate, battery_pct, crashed, crash_reason)
        plan = self._executor.last_return
        if plan is not None and plan is not self._reported_return:
            self._reported_return = plan
            self._report_return(plan, t_s)
            out = CommanderOutput(out.setpoint, out.motors, out.notices + self.take_notices())
        return out

    def drain_pct_per_s(self, t_s: float) -> float:
        """Average battery drain since takeoff (NaN until 10 s of flight)."""
        if self._drain_from is None or t_s - self._drain_from[0] < 10.0:
            return float("nan")
        t0, pct0 = self._drain_from
        return max(0.0, pct0 - self._battery_pct) / (t_s - t0)

    def _report_return(self, plan: ReturnPlan, t_s: float) -> None:
        ex = self._executor
        est = return_estimate(plan, ex.cruise_speed_mps, flight_model(ex.cfg),
                              self.site.ground_z_at(plan.path_m[-1]), self.drain_pct_per_s(t_s))
        self._say(mavlink.MAV_SEVERITY_INFO,
                  f"SmartRTL: {plan.length_m:.0f} m home, trail {plan.trail_length_m:.0f} m")
        if est.battery_pct != est.battery_pct:  # NaN: no drain rate yet
            self._say(mavlink.MAV_SEVERITY_INFO, f"Return ~{est.time_s / 60:.1f} min")
            return
        short = est.battery_pct > self._battery_pct
        self._say(mavlink.MAV_SEVERITY_CRITICAL if short else mavlink.MAV_SEVERITY_INFO,
                  f"Return ~{est.time_s / 60:.1f} min, ~{est.battery_pct:.1f}% of {self._battery_pct:.1f}%")

    def _update(self, t_s: float, wall_s: float, estimate: Estimate, battery_pct: float,
                crashed: bool, crash_reason: str) -> CommanderOutput:
        self._estimate = estimate
        if crashed and not self._crashed:
            self._crashed = True
            self._say(mavlink.MAV_SEVERITY_EMERGENCY, crash_text(crash_reason))
            if self._armed:
                self._disarm("Disarmed: crash")
            self._executor.pause()
        if not self._armed or self._crashed:
            return self._out(None, Motors.OFF)

        if not self._landed and not self._returning():
            self._trail.record(estimate.position_m)
        self._failsafes(t_s, wall_s, estimate, battery_pct)

        if self._mode == Mode.AUTO:
            if self._executor.state == MissionState.ACTIVE:
                self._landed = False
                sp, notices = self._executor.update(t_s, estimate)
                self._notices += notices
                if any(isinstance(n, LandedAndDisarm) for n in notices):
                    self._landed = True
                    self._disarm("Landed: disarming")
                if not self._armed:
                    return self._out(None, Motors.OFF)
                return self._out(sp, Motors.FLY)
            if self._landed:
                return self._out(None, Motors.IDLE)
            if self._task is None:
                self._task = HoldTask(np.array(estimate.position_m, dtype=float),
                                      yaw_from_quaternion(estimate.quaternion))
        elif self._task is None:
            self._task = self._mode_task(t_s, estimate)
            if self._task is None:
                return self._out(None, Motors.IDLE if self._armed else Motors.OFF)
        sp, done = self._task.update(t_s, estimate)
        if done and self._ekf_rejoin and self._mode == Mode.AUTO:
            self._ekf_rejoin = False
            self._task = None
            if self._executor.state == MissionState.PAUSED:
                self._notices += self._executor.resume()
        if done and self._mode in (Mode.RTL, Mode.LAND):
            self._landed = True
            self._task = None
            self._disarm("Landed: disarming")
            return self._out(None, Motors.OFF)
        return self._out(sp, Motors.FLY)

    # -- internals ---------------------------------------------------------------

    def _returning(self) -> bool:
        if self._mode in (Mode.RTL, Mode.LAND):
            return True
        if self._mode == Mode.AUTO and self._executor.state == MissionState.ACTIVE:
            it = self._executor.items[self._executor.seq]
            return it.command in (mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, mavlink.MAV_CMD_NAV_LAND)
        return False

    def _mode_task(self, t_s: float, est: Estimate):
        if self._landed:
            if self._mode in (Mode.RTL, Mode.LAND):
                self._disarm("Landed: disarming")
            return None
        here = np.array(est.position_m, dtype=float)
        yaw = yaw_from_quaternion(est.quaternion)
        if self._mode in _HOLD_MODES:
            return HoldTask(here, yaw)
        if self._mode == Mode.RTL:
            return self._executor.rtl_task(t_s, est)
        if self._mode == Mode.LAND:
            return self._executor.land_task(here, None, yaw)
        return HoldTask(here, yaw)

    def _enter(self, m: Mode) -> None:
        if m == self._mode and not (m == Mode.AUTO and self._executor.state != MissionState.ACTIVE):
            return
        if self._mode == Mode.AUTO and m != Mode.AUTO:
            self._executor.pause()
        self._mode = m
        self._task = None
        self._guided_target = None
        self._guided_paused = False
        self._fs_rtl_at_wall = self._fs_rtl_at_t = None
        self._ekf_paused = self._ekf_rejoin = False  # a new mode: the operator's (or a failsafe's) call
        if m == Mode.AUTO and self._armed:
            self._notices += self._executor.resume()

    def _failsafes(self, t_s: float, wall_s: float, est: Estimate, battery_pct: float) -> None:
        if self._landed:
            return
        cfg = self.cfg
        settled = self._mode in (Mode.RTL, Mode.LAND)
        # Battery: return while there is energy to do it.
        if battery_pct < cfg.battery_reserve_pct and not self._battery_fs_done:
            self._battery_fs_done = True
            self._failsafe = "battery"
            self._say(mavlink.MAV_SEVERITY_CRITICAL,
                      battery_failsafe_text(battery_pct, cfg.battery_reserve_pct))
            if not settled:
                self._enter(Mode.RTL)
            return
        if cfg.ekf_failsafe_enabled:
            self._ekf_check(t_s, est)
        # GCS link loss, in wall time.
        if cfg.gcs_failsafe_enabled and self._gcs_last_wall is not None:
            if not self._gcs_lost and wall_s - self._gcs_last_wall > cfg.gcs_timeout_s:
                self._gcs_lost = True
                if not settled:
                    self._failsafe = "gcs"
                    self._say(mavlink.MAV_SEVERITY_CRITICAL, gcs_failsafe_hold_text())
                    self._enter(Mode.BRAKE)
                    self._fs_rtl_at_wall = wall_s + cfg.gcs_hold_s
        if self._fs_rtl_at_wall is not None and wall_s >= self._fs_rtl_at_wall:
            self._fs_rtl_at_wall = None
            self._say(mavlink.MAV_SEVERITY_CRITICAL, gcs_failsafe_return_text())
            self._enter(Mode.RTL)
            self._failsafe = "gcs"
            return
        # Geofence, on the estimate.
        if cfg.fence_enabled and not settled and self._failsafe != "fence":
            if not self.bounds.contains(est.position_m):
                self._failsafe = "fence"
                self._say(mavlink.MAV_SEVERITY_CRITICAL, fence_breach_text(est.position_m))
                self._enter(Mode.BRAKE)
                self._fs_rtl_at_t = t_s + cfg.fence_hold_s
        if self._fs_rtl_at_t is not None and t_s >= self._fs_rtl_at_t:
            self._fs_rtl_at_t = None
            self._say(mavlink.MAV_SEVERITY_CRITICAL, fence_failsafe_return_text())
            self._enter(Mode.RTL)
            self._failsafe = "fence"

    def _ekf_check(self, t_s: float, est: Estimate) -> None:
        """The estimator failsafe (module docstring): hold on a too uncertain position, go on when good."""
        cfg = self.cfg
        sigma = float(est.position_std_m)
        crossing = sigma >= cfg.ekf_pos_std_m if not self._ekf_bad else sigma < cfg.ekf_clear_std_m
        if not crossing:
            self._ekf_since = None
        elif self._ekf_since is None:
            self._ekf_since = t_s
        counted = self._ekf_since is not None and t_s - self._ekf_since >= cfg.ekf_check_s
        if not self._ekf_bad and counted:
            self._ekf_bad, self._ekf_since, self._ekf_bad_at = True, None, t_s
            ex = self._executor
            cruising = (self._mode == Mode.AUTO and ex.state == MissionState.ACTIVE
                        and ex.phase in (FlightPhase.CRUISE, FlightPhase.HOLD) and not ex.flying_to_balcony)
            if cruising:
                ex.pause()
                self._task = self._ekf_hold_task(est)
                self._ekf_paused = True
                self._failsafe = "ekf"
            self._say(mavlink.MAV_SEVERITY_CRITICAL, f"EKF variance: position 1-sigma {sigma:.1f} m"
                      + (": holding" if cruising else ""))
        elif self._ekf_bad and counted:
            self._ekf_bad, self._ekf_since = False, None
            self._say(mavlink.MAV_SEVERITY_WARNING, f"EKF variance cleared: position 1-sigma {sigma:.1f} m"
                      + (": continuing the mission" if self._ekf_paused else ""))
            if self._ekf_paused and self._mode == Mode.AUTO and self._executor.state == MissionState.PAUSED:
                ex = self._executor
                left = self._ekf_left_m if self._ekf_left_m is not None else np.array(est.position_m)
                self._task = PathTask([np.array(est.position_m, dtype=float), left], ex.follower,
                                      self.cfg.ekf_move_speed_mps, ex.cfg.waypoint_radius_m, 0.5, 0.5,
                                      yaw_rad=yaw_from_quaternion(est.quaternion))
                self._ekf_rejoin = True
            if self._failsafe == "ekf":
                self._failsafe = None
            self._ekf_paused = False
        elif (self._ekf_bad and self._ekf_paused and self._ekf_bad_at is not None
              and t_s - self._ekf_bad_at >= cfg.ekf_land_after_s):
            self._ekf_paused = False
            self._say(mavlink.MAV_SEVERITY_CRITICAL,
                      f"EKF failsafe: still uncertain after {cfg.ekf_land_after_s:g} s: LAND")
            self._enter(Mode.LAND)
            self._failsafe = "ekf"

    def _ekf_hold_task(self, est: Estimate) -> FlightTask:
        """Slowly to the most open point within ``ekf_away_m`` (the city map's clearance, python-fcl;
        a free straight line there) and hold: the drift has the most room. The mission rejoins the
        line where it left it (:meth:`_ekf_check`)."""
        here = np.array(est.position_m, dtype=float)
        yaw = yaw_from_quaternion(est.quaternion)
        self._ekf_left_m = here
        rmap = self.site.return_map
        if rmap is None:
            return HoldTask(here, yaw)
        r = self.cfg.ekf_away_m
        best, best_c = here, rmap.obstacles.clearance_m(here)
        for k in range(16):
            a = 2.0 * np.pi * k / 16
            for d in (r / 3, 2 * r / 3, r):
                p = here + d * np.array([np.cos(a), np.sin(a), 0.0])
                c = rmap.obstacles.clearance_m(p)
                # the move starts inside the planner's margin: a 1 m sphere (the vehicle 0.3 m) swept
                if c > best_c + 0.5 and self.bounds.contains(p) and rmap.obstacles.segment_free(here, p, 1.0):
                    best, best_c = p, c
        if best is here:
            return HoldTask(here, yaw)
        ex = self._executor
        go = PathTask([here, best], ex.follower, self.cfg.ekf_move_speed_mps, ex.cfg.waypoint_radius_m, 0.5,
                      0.5, yaw_rad=yaw)
        return SequenceTask([lambda t, e: go, lambda t, e: HoldTask(best, yaw)])

    def _disarm(self, text: str) -> None:
        self._armed = False
        self._ekf_bad, self._ekf_since, self._ekf_paused, self._ekf_rejoin = False, None, False, False
        self._task = None
        self._failsafe = None  # handled: it ended on the ground
        self._fs_rtl_at_wall = self._fs_rtl_at_t = None
        self._say(mavlink.MAV_SEVERITY_INFO, text)

    def _say(self, severity: int, text: str) -> None:
        self._notices.append(StatusText(severity, text))

    def _out(self, sp: Setpoint | None, motors: Motors) -> CommanderOutput:
        notices, self._notices = self._notices, []
        return CommanderOutput(sp, motors, notices)

    def take_notices(self) -> list[Notice]:
        """Notices raised by requests between updates (arming refusals, mode changes)."""
        notices, self._notices = self._notices, []
        return notices


__all__ = ["Commander", "CommanderConfig", "CommanderOutput", "CommanderStatus", "FlightPhase",
           "MissionStatus", "Mode", "Motors", "ReturnEstimate", "Verdict", "flight_model", "return_estimate"]
