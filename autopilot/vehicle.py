"""The autopilot as one object: what would run on the drone, built from what it knows of its site.

:class:`Autopilot` wires the estimator (filterpy EKF), the commander (arming,
modes, failsafes; it owns the mission executor and the SmartRTL trail), the
guidance, the cascaded PID and the MAVLink node, and binds the parameters to
them. Its surface is small:

* ``step(t_s, samples, wall_s) -> rotor command (rpm)``, once per 2 ms step;
* ``handle(msg, wall_s) -> messages`` for every MAVLink message received,
  ``poll(wall_s)`` for the protocol timers;
* ``telemetry(t_s, wall_s) -> messages`` for the streams due now;
* ``take_messages()`` for what the steps had to say (STATUSTEXT, mission
  progress).

Rates: ``step`` feeds the estimator every call (IMU at 500 Hz; GPS, baro,
magnetometer, battery monitor when they arrive), runs navigation (commander
-> executor -> guidance -> setpoint) every ``navigation_every_steps`` calls
(50 Hz) and the PID every call. The parts are public on their own so a caller
may run the fast part elsewhere (a compiled kernel over the steps between
slow events): :meth:`Autopilot.sense` and :meth:`Autopilot.navigate` are the
slow part; :meth:`Autopilot.compiled_inner_loop` hands out the fast part as
flat arrays for the numba functions :func:`propagate_imu` (strapdown) and
:func:`motor_command` (PID and mixer), which navigation keeps current. A
test that flies its own setpoints uses an :class:`InnerLoop` alone.

The sitl (and anything else that flies this autopilot) imports only this
module and :mod:`autopilot.messages`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from autopilot.commander import Commander, CommanderConfig, FlightPhase, MissionStatus, Mode, Motors
from autopilot.control import I_THRUST_N, AirframeParams, Controller
from autopilot.estimator import STATE_POS as EST_POS
from autopilot.estimator import Estimator, accumulate_baro, accumulate_mag
from autopilot.guidance import Guidance
from autopilot.inner_loop import (
    MOTORS_FLY,
    MOTORS_IDLE,
    MOTORS_OFF,
    InnerLoopArrays,
    motor_command,
    propagate_imu,
)
from autopilot.messages import (
    BaroSample,
    BatterySample,
    CrashReport,
    Estimate,
    GpsSample,
    ImuSample,
    MagSample,
    Setpoint,
)
from autopilot.mission import ExecutorConfig
from autopilot.node import NodeConfig, Snapshot, VehicleNode
from autopilot.notices import ParcelReleased
from autopilot.params import VEHICLE_PARAMS, ParamError, ParamSpec, ParamStore
from autopilot.requests import LoadMission
from autopilot.site import Site
from autopilot.smart_rtl import ReturnPlan
from autopilot.wind_estimator import WindEstimator
from protocol.airframe import HUMMINGBIRD, STOCK_PACK
from protocol.geodesy import GeoOrigin
from protocol.link import HeartbeatFields
from protocol.mission_items import MissionItem
from protocol.scenario import Scenario

NAVIGATION_EVERY_STEPS = 10
"""Commander, executor and guidance at 50 Hz of the 500 Hz step."""
_MOTOR_CODES = {Motors.OFF: MOTORS_OFF, Motors.IDLE: MOTORS_IDLE, Motors.FLY: MOTORS_FLY}


@dataclass(frozen=True)
class AutopilotConfig:
    system_id: int = 1
    telemetry_wall_cap_hz: float = 25.0
    """Most messages per stream per wall second (a fast simulation must not flood the GCS)."""
    position_floor_sim_hz: float = 5.0
    """GLOBAL_POSITION_INT at least this often in simulated time, above the wall cap (NodeConfig)."""
    ardupilot_fidelity: bool = False
    """Streams and mission storage as an ArduCopter's (NodeConfig.ardupilot_fidelity)."""
    commander: CommanderConfig | None = None
    """None: defaults, with the battery reserve of the scenario's limits."""
    executor: ExecutorConfig | None = None
    """None: defaults, with the cruise speed of the scenario's limits."""
    navigation_every_steps: int = NAVIGATION_EVERY_STEPS
    step_s: float = 0.002
    """The period ``step`` is called at (the PID's time step)."""
    empty_mass_kg: float = HUMMINGBIRD.mass_kg
    """The airframe with its configured pack (the controller adds the payload the mission declares)."""
    unix_time_at_t0_s: float | None = None
    """Unix time at simulated t = 0, the GPS clock SYSTEM_TIME reports (None: unknown, sent as 0)."""
    battery_capacity_mah: float | None = None
    """BATT_CAPACITY's default, the pack's rated charge (None: the scenario's pack in
    ``for_scenario``, else the Hummingbird's stock pack)."""

    def __post_init__(self) -> None:
        if not self.step_s > 0:
            raise ValueError(f"AutopilotConfig.step_s = {self.step_s!r}: must be positive")
        if self.battery_capacity_mah is not None and not 0 < self.battery_capacity_mah <= 1e6:
            raise ValueError(f"AutopilotConfig.battery_capacity_mah = {self.battery_capacity_mah!r}: "
                             "must be in (0, 1e6]")
        if self.navigation_every_steps < 1:
            raise ValueError(f"AutopilotConfig.navigation_every_steps = {self.navigation_every_steps}: "
                             "must be at least 1")


def gain_param_specs(params: dict[str, float]) -> list[ParamSpec]:
    """ParamSpecs for controller gains (name -> value), non-negative, up to 10x their default."""
    return [ParamSpec(n, v, 0.0, max(10.0 * v, 1.0)) for n, v in params.items()]


# Parameter -> (configuration field, type) of the object the parameter sets; the value
# reaches the field in SI (ParamSpec.si_scale).
_BATTERY_PARAMS = {"BATT_CAPACITY"}
"""Read by the battery monitor itself (``Autopilot._monitored``)."""
_COMMANDER_PARAMS = {
    "FS_GCS_ENABLE": ("gcs_failsafe_enabled", bool), "FS_GCS_TIMEOUT": ("gcs_timeout_s", float),
    "FS_GCS_HOLD": ("gcs_hold_s", float), "FS_BATT_RESERVE": ("battery_reserve_pct", float),
    "FENCE_ENABLE": ("fence_enabled", bool), "FENCE_HOLD": ("fence_hold_s", float),
}
_EXECUTOR_PARAMS = {
    "WPNAV_SPEED": ("cruise_speed_mps", float), "WPNAV_RADIUS": ("waypoint_radius_m", float),
    "WPNAV_SPEED_UP": ("climb_speed_mps", float), "WPNAV_SPEED_DN": ("land_speed_mps", float),
    "LAND_SPEED": ("land_final_speed_mps", float), "LAND_ALT_LOW": ("land_slow_height_m", float),
    "DLV_RADIUS_M": ("delivery_radius_m", float), "DLV_SPEED_MPS": ("delivery_speed_mps", float),
}


class InnerLoop:
    """The estimator and the cascaded PID: what runs at the IMU rate.

    ``sense`` feeds the estimator and keeps the other samples (battery
    monitor, crash detector) in :attr:`other` for the caller; ``control``
    turns the estimate and a setpoint into rotor speeds.
    """

    def __init__(self, origin: GeoOrigin, controller: Controller | None = None,
                 estimator: Estimator | None = None):
        self.estimator = estimator or Estimator(origin=origin)
        self.controller = controller or Controller()
        self.last_gps: GpsSample | None = None
        self.other: list = []
        """Samples that are not the estimator's, in arrival order (the caller empties it)."""

    @property
    def estimate(self) -> Estimate:
        """The estimator's belief now (built when asked: the compiled loop moves it between calls)."""
        return self.estimator.estimate()

    def sense(self, samples: Sequence[object]) -> Estimate:
        """:meth:`feed`, then the estimate."""
        self.feed(samples)
        return self.estimator.estimate()

    def feed(self, samples: Sequence[object]) -> None:
        """Each sample to the estimator; the others to :attr:`other`."""
        est = self.estimator
        for s in samples:
            t = type(s)
            if t is ImuSample:
                est.update_imu(s)
            elif t is GpsSample:
                est.update_gps(s)
                self.last_gps = s
            elif t is BaroSample:
                est.update_baro(s)
            elif t is MagSample:
                est.update_mag(s)
            else:
                self.other.append(s)

    def control(self, setpoint: Setpoint, dt_s: float, out_rpm: np.ndarray,
                setpoint_age_s: float) -> np.ndarray:
        """Rotor speeds (written into ``out_rpm``) for the estimate and a setpoint ``setpoint_age_s`` old."""
        est = self.estimate
        return self.controller.update_arrays(
            est.position_m, est.velocity_mps, est.quaternion, est.angular_velocity_radps,
            setpoint.position_m, setpoint.velocity_mps, setpoint.acceleration_mps2, setpoint.yaw_rad, dt_s,
            out_rpm, setpoint_age_s)


class Autopilot:
    """Estimator, commander (executor, trail), guidance, controller and node, with their parameters."""

    def __init__(self, site: Site, cfg: AutopilotConfig | None = None):
        self.cfg = cfg = cfg or AutopilotConfig()
        self.site = site
        self._inner = InnerLoop(site.origin, Controller(airframe=AirframeParams(mass_kg=cfg.empty_mass_kg)))
        self._controller = self._inner.controller
        self._guidance = Guidance()
        self._commander = Commander(cfg.commander or CommanderConfig(), site, self._guidance,
                                    cfg.executor or ExecutorConfig())
        self.params = self._bind_params()
        self._node = VehicleNode(self._commander, self.params, site.origin,
                                 NodeConfig(system_id=cfg.system_id,
                                            telemetry_wall_cap_hz=cfg.telemetry_wall_cap_hz,
                                            ardupilot_fidelity=cfg.ardupilot_fidelity,
                                            unix_time_at_t0_s=cfg.unix_time_at_t0_s,
                                            position_floor_sim_hz=cfg.position_floor_sim_hz))
        self._nav_every = cfg.navigation_every_steps
        self._dt_s = cfg.step_s
        self._idle_rpm = np.full(4, self._controller.airframe.rotor_min_rpm)
        self._off = np.zeros(4)
        self._rpm = np.zeros(4)
        self._cmd = self._off
        self._k = 0
        self._sp_k = 0
        self._t_s = 0.0
        self._setpoint: Setpoint | None = None
        self._motors = Motors.OFF
        self._battery = BatterySample(0.0, 0.0, 0.0, 100.0, 0.0, 0.0)
        self._crash: CrashReport | None = None
        self._outbox: list = []
        self._was_armed = False
        self.wind_estimator = WindEstimator()
        self.on_parcel_released: Callable[[ParcelReleased], None] | None = None
        """The gripper's output: called with each release (the simulator drops the parcel)."""
        self.on_armed_on_ground: Callable[[], None] | None = None
        """Called when the vehicle arms on the pad (the simulator's crew has loaded the parcels)."""
        self._arrays: InnerLoopArrays | None = None

    @classmethod
    def for_scenario(cls, scenario: Scenario, cfg: AutopilotConfig | None = None) -> Autopilot:
        """The autopilot a scenario's vehicle carries: its site, its cruise speed and battery reserve."""
        cfg = cfg or AutopilotConfig()
        lim = scenario.limits
        cfg = replace(cfg,
                      commander=cfg.commander or CommanderConfig(battery_reserve_pct=lim.battery_reserve_pct),
                      executor=cfg.executor or ExecutorConfig(cruise_speed_mps=lim.cruise_speed_mps),
                      empty_mass_kg=scenario.empty_mass_kg,
                      battery_capacity_mah=cfg.battery_capacity_mah or scenario.battery.capacity_mah)
        return cls(Site.from_scenario(scenario), cfg)

    @property
    def on_battery_reset(self):
        """MAV_CMD_BATTERY_RESET accepted on the ground: called with the percentage (a pack swap)."""
        return self._node.on_battery_reset

    @on_battery_reset.setter
    def on_battery_reset(self, fn) -> None:
        self._node.on_battery_reset = fn

    def mission_releases(self) -> list[tuple[int, np.ndarray | None, float]]:
        return self._commander.mission_releases()

    # -- parameters -----------------------------------------------------------

    def _bind_params(self) -> ParamStore:
        # Parameters start from the configuration in use (scenario limits included).
        c, ex = self._commander.cfg, self._commander.executor_cfg
        defaults = {n: float(getattr(c, f)) for n, (f, _) in _COMMANDER_PARAMS.items()}
        defaults |= {n: float(getattr(ex, f)) for n, (f, _) in _EXECUTOR_PARAMS.items()}
        defaults["BATT_CAPACITY"] = self.cfg.battery_capacity_mah or STOCK_PACK.capacity_mah
        specs = [replace(s, default=round(defaults[s.name] / s.si_scale, 6)) if s.name in defaults else s
                 for s in VEHICLE_PARAMS]
        specs += gain_param_specs(self._controller.gains.params())
        store = ParamStore(specs)
        store.on_change.append(self._param_changed)
        return store

    def _param_changed(self, name: str, value: float) -> None:
        cm = self._commander
        value *= self.params.spec(name).si_scale
        if name in _BATTERY_PARAMS:
            self._battery = self._monitored(self._battery)
            return
        if name in _COMMANDER_PARAMS:
            field, typ = _COMMANDER_PARAMS[name]
            cm.configure(replace(cm.cfg, **{field: typ(value)}))
        elif name in _EXECUTOR_PARAMS:
            field, typ = _EXECUTOR_PARAMS[name]
            cm.configure_executor(replace(cm.executor_cfg, **{field: typ(value)}))
        else:
            self._controller.gains = self._controller.gains.with_param(name, value)

    def set_param(self, name: str, value: float) -> None:
        """Set a parameter as PARAM_SET would (raises ParamError)."""
        self.params.set(name, value)

    # -- the step ---------------------------------------------------------------

    def step(self, t_s: float, samples: Sequence[object], wall_s: float) -> np.ndarray:
        """One 2 ms step: sensors in, navigation when due, the PID; returns rotor speeds (rpm)."""
        self._t_s = t_s
        self.sense(samples)
        if self._k % self._nav_every == 0:
            self.navigate(t_s, wall_s)
        cmd = self.control(self._dt_s)
        self._k += 1
        return cmd

    def sense(self, samples: Sequence[object]) -> None:
        """Hand each sample to its consumer (estimator, battery monitor, crash detector)."""
        inner = self._inner
        inner.feed(samples)
        if inner.other:
            for s in inner.other:
                if type(s) is BatterySample:
                    self._battery = self._monitored(s)
                elif type(s) is CrashReport and self._crash is None:
                    self._crash = s
            inner.other.clear()

    def _monitored(self, s: BatterySample) -> BatterySample:
        """The battery as the autopilot's monitor sees it: remaining = charge left of BATT_CAPACITY.

        A flight controller's power module measures voltage and current and counts
        the charge drawn; the remaining percentage is that count against the
        configured capacity (ArduPilot's AP_BattMonitor), not the pack's true state
        of charge. With BATT_CAPACITY equal to the pack's rated charge the two agree.
        """
        capacity_mah = self.params.get("BATT_CAPACITY")
        left_pct = 100.0 * (1.0 - s.consumed_mah / capacity_mah)
        return replace(s, remaining_pct=min(100.0, max(0.0, left_pct)))

    def navigate(self, t_s: float, wall_s: float) -> None:
        """The slow loop (50 Hz): commander, executor and guidance -> setpoint and motor state."""
        self._t_s = t_s
        crash = self._crash
        cm = self._commander
        # Armed while in AUTO, the mission starts (and the commander leaves the ground) in the
        # same update that first sees it armed: what counts is that it was on the ground before.
        was_landed = cm.landed
        out = cm.update(t_s, wall_s, self._inner.estimate, self._battery.remaining_pct,
                        crash is not None, crash.reason if crash is not None else "")
        if cm.armed and not self._was_armed and was_landed:
            # Armed on the pad: the parcels the mission declares are on board.
            self._controller.mass_kg = self.cfg.empty_mass_kg + cm.declared_payload_kg()
            if self.on_armed_on_ground is not None:
                self.on_armed_on_ground()
        self._was_armed = cm.armed
        for n in out.notices:
            if type(n) is ParcelReleased:
                self._controller.mass_kg = max(self.cfg.empty_mass_kg, self._controller.mass_kg - n.mass_kg)
                if self.on_parcel_released is not None:
                    self.on_parcel_released(n)
        if self._motors == Motors.FLY and not cm.landed:
            est = self._inner.estimate
            self.wind_estimator.update(self._nav_every * self._dt_s, est.velocity_mps, est.quaternion,
                                       float(self._controller.info[I_THRUST_N]), self._controller.mass_kg)
        else:
            self.wind_estimator.landed()
        if out.motors == Motors.FLY and self._motors != Motors.FLY:
            self._controller.reset()
            self._guidance.reset()
        self._motors = out.motors
        self._setpoint = out.setpoint
        self._sp_k = self._k
        if self._arrays is not None:
            self._arrays.set_command(_MOTOR_CODES[out.motors], out.setpoint)
        if out.notices:
            # the vehicle as the notices were raised: a release goes out with its position
            self._outbox += self._node.notices(out.notices, self.snapshot(t_s))

    def compiled_inner_loop(self) -> InnerLoopArrays:
        """The fast part as arrays, for a caller that runs it in its own compiled loop.

        From then on :meth:`navigate` writes its setpoint and motor state into the
        arrays' command (the caller runs :func:`motor_command` instead of
        :meth:`control`) and the telemetry's throttle is the arrays' rotor command.
        """
        if self._arrays is None:
            self._arrays = InnerLoopArrays(self._inner.estimator, self._controller)
            self._arrays.set_command(_MOTOR_CODES[self._motors], self._setpoint)
            self._cmd = self._arrays.rotor_cmd_rpm
        return self._arrays

    def control(self, dt_s: float) -> np.ndarray:
        """The fast loop (every step): the PID on the latest estimate, or idle / off."""
        sp = self._setpoint
        if self._motors == Motors.FLY and sp is not None:
            # The setpoint's age: the PID moves it along its velocity between navigation steps.
            self._cmd = self._inner.control(sp, dt_s, self._rpm, (self._k - self._sp_k) * dt_s)
        elif self._motors == Motors.IDLE:
            self._cmd = self._idle_rpm
        else:
            self._cmd = self._off
        return self._cmd

    # -- MAVLink ------------------------------------------------------------------

    def handle(self, msg, wall_s: float) -> list:
        """One received MAVLink message -> the messages to send."""
        return self._node.handle(msg, self._t_s, wall_s)

    def poll(self, wall_s: float) -> list:
        """Wall-clock protocol timers (mission upload re-requests)."""
        return self._node.poll(wall_s)

    def telemetry(self, t_s: float, wall_s: float) -> list:
        """The telemetry streams due at ``t_s`` (simulated) and queued commander notices."""
        return self._node.tick(self.snapshot(t_s), wall_s)

    def take_messages(self) -> list:
        """Messages the steps produced (STATUSTEXT, MISSION_ITEM_REACHED, MISSION_CURRENT)."""
        out, self._outbox = self._outbox, []
        return out

    def heartbeat(self) -> HeartbeatFields:
        return self._node.heartbeat()

    def on_setup_signing(self, install: Callable[[bytes | None, int], None]) -> None:
        """Who installs a key a GCS sends with SETUP_SIGNING (the link's owner): (key, timestamp) or None."""
        self._node.on_setup_signing = install

    def snapshot(self, t_s: float) -> Snapshot:
        """What the vehicle knows at ``t_s``; the throttle is the rotor command's share of full speed."""
        throttle_pct = 25.0 * float(self._cmd.sum()) / self._controller.airframe.rotor_max_rpm
        return Snapshot(t_s, self._inner.estimate, self._inner.last_gps, self._battery, throttle_pct,
                        self.wind_estimator.speed_and_from_deg())

    # -- what a caller may read ------------------------------------------------------

    @property
    def estimate(self) -> Estimate:
        return self._inner.estimate

    @property
    def inner(self) -> InnerLoop:
        """The fast part (estimator, PID gains and memory), for a caller that runs it itself."""
        return self._inner

    @property
    def setpoint(self) -> Setpoint | None:
        return self._setpoint

    @property
    def motors(self) -> Motors:
        return self._motors

    @property
    def armed(self) -> bool:
        return self._commander.armed

    @property
    def mode(self) -> Mode:
        return Mode(self._commander.mode)

    @property
    def phase(self) -> FlightPhase:
        return self._commander.phase

    @property
    def mission(self) -> MissionStatus:
        return self._commander.mission_status

    @property
    def last_return(self) -> ReturnPlan | None:
        return self._commander.last_return

    @property
    def statustext_log(self) -> list[tuple[int, str]]:
        """Every STATUSTEXT sent (severity, text)."""
        return self._node.statustext_log

    def load_mission(self, items: Sequence[MissionItem]) -> None:
        """Store a mission as a completed upload would (items already valid)."""
        self._commander.request(LoadMission(tuple(items)))


__all__ = [
    "Autopilot", "AutopilotConfig", "BatterySample", "CommanderConfig", "CrashReport", "FlightPhase",
    "InnerLoop", "InnerLoopArrays", "MissionStatus", "Mode", "Motors", "NAVIGATION_EVERY_STEPS", "ParamError",
    "EST_POS", "accumulate_baro", "accumulate_mag", "gain_param_specs", "motor_command", "propagate_imu",
]
