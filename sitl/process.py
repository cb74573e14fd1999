"""The SITL loop: simulated world + autopilot, stepped in lockstep, talking MAVLink over UDP.

One 2 ms step::

    sim.step(motors)               # physics, contact, battery, sensors (sitl.simulation)
    estimator <- sim.samples       # filterpy EKF (autopilot.estimator)
    every 10 steps (50 Hz):        # commander -> executor -> guidance -> setpoint
    controller(estimate, setpoint) # cascaded PID -> rotor speeds (autopilot.control)

Flight runs in simulated time. The MAVLink socket is drained every
``poll_every_steps`` steps without ever blocking the physics (the link's own
thread receives; we only take what is queued), the node looks for due
telemetry at 25 Hz of simulated time, each stream capped in wall time, and
link-loss failsafes and protocol timeouts use the wall clock
(``mavlink-conformance.md``, last section).

:class:`Vehicle` is the whole vehicle without a socket (tests and the
benchmark step it directly); :class:`SitlProcess` adds the link and the clock.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.commander import Commander, CommanderConfig, Motors
from autopilot.control import Controller
from autopilot.estimator import Estimator
from autopilot.guidance import Guidance
from autopilot.messages import GpsSample
from autopilot.mission import BreadcrumbTrail, ExecutorConfig, MissionExecutor, ReturnMap
from autopilot.node import BatteryReading, NodeConfig, Snapshot, VehicleNode, gain_param_specs
from autopilot.params import VEHICLE_PARAMS, ParamError, ParamStore
from protocol.link import MavLink, SigningConfig
from protocol.scenario import Scenario
from sitl.clock import PacedClock
from sitl.simulation import Simulation, feed_estimator

CONTROL_EVERY_STEPS = 10
"""Commander, executor and guidance at 50 Hz; the PID runs every 2 ms step."""
TELEMETRY_EVERY_STEPS = 20
"""The node looks for due streams at 25 Hz of simulated time (streams up to 25 Hz)."""
ESTIMATION_ERROR_EVERY_STEPS = 50
"""Truth vs estimate, sampled at 10 Hz for the simulation-side report."""


@dataclass(frozen=True)
class VehicleConfig:
    seed: int = 0
    system_id: int = 1
    telemetry_wall_cap_hz: float = 25.0
    battery_start_pct: float = 100.0
    """State of charge of the pack at boot (below 100: a pack not fully charged)."""
    commander: CommanderConfig | None = None
    """None: from the scenario's limits (battery reserve) and defaults."""


class Vehicle:
    """Simulation + autopilot (estimator, commander, executor, guidance, controller, node)."""

    def __init__(self, scenario: Scenario, cfg: VehicleConfig | None = None):
        self.cfg = cfg = cfg or VehicleConfig()
        self.scenario = scenario
        lim = scenario.limits
        self.sim = Simulation(scenario, seed=cfg.seed, battery_start_soc=cfg.battery_start_pct / 100.0)
        self.estimator = Estimator(origin=scenario.home)
        self.controller = Controller()
        self.guidance = Guidance()
        truck = np.array(scenario.truck.position_m, dtype=float)
        half = (scenario.truck.pad_size_m[0] / 2, scenario.truck.pad_size_m[1] / 2)
        ex_cfg = ExecutorConfig(cruise_speed_mps=lim.cruise_speed_mps)
        # The autopilot knows the city (its own copy of the scenario's obstacles): returns are
        # shortcut through it with the scenario's safety margin.
        self.executor = MissionExecutor(scenario.home, self.guidance, ex_cfg, truck, half, lambda h: [h],
                                        return_map=ReturnMap.from_scenario(scenario))
        cmd_cfg = cfg.commander or CommanderConfig(battery_reserve_pct=lim.battery_reserve_pct)
        self.commander = Commander(cmd_cfg, self.executor, scenario.bounds, BreadcrumbTrail())
        self.params = self._make_params()
        self.node = VehicleNode(self.commander, self.params, scenario.home,
                                NodeConfig(system_id=cfg.system_id,
                                           telemetry_wall_cap_hz=cfg.telemetry_wall_cap_hz))
        self._idle_rpm = np.full(4, self.controller.airframe.rotor_min_rpm)
        self._off = np.zeros(4)
        self._rpm = np.zeros(4)
        self._sp_k = 0
        self._cmd = self._off
        self._setpoint = None
        self._motors = Motors.OFF
        self._last_gps: GpsSample | None = None
        self.k = 0
        self.outbox: list = []
        """Messages to send (the process drains it)."""
        self.est_err_sq_sum = 0.0
        self.est_err_n = 0

    # -- parameters -----------------------------------------------------------

    def _make_params(self) -> ParamStore:
        # Parameters start from the configuration in use (scenario limits included).
        c, ex = self.commander.cfg, self.executor.cfg
        defaults = {n: float(getattr(c, f)) for n, (f, _) in self._COMMANDER.items()}
        defaults |= {n: float(getattr(ex, f)) for n, f in self._EXECUTOR.items()}
        specs = [replace(s, default=defaults.get(s.name, s.default)) for s in VEHICLE_PARAMS]
        specs += gain_param_specs(self.controller.gains.params())
        store = ParamStore(specs)
        store.on_change.append(self._param_changed)
        return store

    _COMMANDER = {"FS_GCS_ENABLE": ("gcs_failsafe_enabled", bool), "FS_GCS_TIMEOUT": ("gcs_timeout_s", float),
                  "FS_GCS_HOLD": ("gcs_hold_s", float), "FS_BATT_RESERVE": ("battery_reserve_pct", float),
                  "FENCE_ENABLE": ("fence_enabled", bool), "FENCE_HOLD": ("fence_hold_s", float)}
    _EXECUTOR = {"WP_SPEED_MPS": "cruise_speed_mps", "WP_RADIUS_M": "waypoint_radius_m",
                 "WP_CLIMB_MPS": "climb_speed_mps", "LAND_SPEED_MPS": "land_speed_mps",
                 "LAND_FINAL_MPS": "land_final_speed_mps", "LAND_SLOW_ALT_M": "land_slow_height_m",
                 "DLV_RADIUS_M": "delivery_radius_m", "DLV_SPEED_MPS": "delivery_speed_mps"}

    def _param_changed(self, name: str, value: float) -> None:
        if name in self._COMMANDER:
            field, typ = self._COMMANDER[name]
            self.commander.configure(replace(self.commander.cfg, **{field: typ(value)}))
        elif name in self._EXECUTOR:
            field = self._EXECUTOR[name]
            self.executor.cfg = replace(self.executor.cfg, **{field: float(value)})
            if name == "WP_SPEED_MPS":
                self.executor.cruise_speed_mps = float(value)
        else:
            self.controller.gains = self.controller.gains.with_param(name, value)

    def set_param(self, name: str, value: float) -> None:
        """Set a parameter as PARAM_SET would (raises ParamError)."""
        self.params.set(name, value)

    # -- the step ---------------------------------------------------------------

    def step(self, wall_s: float) -> None:
        """One 2 ms physics step with everything the autopilot does in it."""
        sim = self.sim
        samples = sim.samples
        feed_estimator(self.estimator, samples)
        for s in samples:
            if type(s) is GpsSample:
                self._last_gps = s
        est = self.estimator.estimate()
        k = self.k
        if k % CONTROL_EVERY_STEPS == 0:
            crash = sim.crash
            out = self.commander.update(sim.t_s, wall_s, est, self.sim.battery.state().remaining_pct,
                                        crash is not None, crash.describe() if crash is not None else "")
            if out.motors == Motors.FLY and self._motors != Motors.FLY:
                self.controller.reset()
                self.guidance.reset()
            self._motors = out.motors
            self._setpoint = out.setpoint
            self._sp_k = k
            if out.notices:
                self.outbox += self.node.notices(out.notices)
        sp = self._setpoint
        if self._motors == Motors.FLY and sp is not None:
            # The controller's array-level update (no per-step conversions or message objects).
            self._cmd = self.controller.update_arrays(
                est.position_m, est.velocity_mps, est.quaternion, est.angular_velocity_radps,
                sp.position_m, sp.velocity_mps, sp.acceleration_mps2, sp.yaw_rad, sim.dt_s, self._rpm,
                (k - self._sp_k) * sim.dt_s)  # setpoint age: the PID moves it along its velocity
        elif self._motors == Motors.IDLE:
            self._cmd = self._idle_rpm
        else:
            self._cmd = self._off
        sim.step(self._cmd)
        self.k = k + 1
        if k % TELEMETRY_EVERY_STEPS == 5:
            self.outbox += self.node.tick(self.snapshot(est), wall_s)
        if k % ESTIMATION_ERROR_EVERY_STEPS == 7 and est.converged:
            d = est.position_m - sim.x[0:3]
            self.est_err_sq_sum += float(d @ d)
            self.est_err_n += 1

    def snapshot(self, est=None) -> Snapshot:
        b = self.sim.battery.state()
        est = est if est is not None else self.estimator.estimate()
        x = self.sim.x
        throttle_pct = 25.0 * float(x[13] + x[14] + x[15] + x[16]) / self.controller.airframe.rotor_max_rpm
        return Snapshot(self.sim.t_s, est, self._last_gps,
                        BatteryReading(b.voltage_v, b.current_a, b.remaining_pct, b.consumed_mah,
                                       b.energy_used_j),
                        throttle_pct)

    def handle(self, msg, wall_s: float) -> None:
        self.outbox += self.node.handle(msg, self.sim.t_s, wall_s)

    def take_outbox(self) -> list:
        out, self.outbox = self.outbox, []
        return out

    @property
    def estimation_rms_m(self) -> float:
        return math.sqrt(self.est_err_sq_sum / self.est_err_n) if self.est_err_n else math.nan


# --------------------------------------------------------------------------
# The process: vehicle + link + clock


@dataclass(frozen=True)
class ProcessConfig:
    host: str = "127.0.0.1"
    port: int = 14550
    speedup: float = 1.0
    """1 = real time; math.inf = as fast as possible (lockstep)."""
    signing: SigningConfig | None = None
    poll_every_steps: int = 5
    """Drain the socket every 10 ms of simulated time (and at least every 10 ms of wall time)."""
    duration_s: float | None = None
    """Stop after this much simulated time (None: until stopped)."""
    log: Callable[[str], None] | None = None
    """Where STATUSTEXT and events are printed (None: silent)."""


class SitlProcess:
    def __init__(self, vehicle: Vehicle, cfg: ProcessConfig):
        self.vehicle = vehicle
        self.cfg = cfg
        self.clock = PacedClock(cfg.speedup)
        self.stop_event = threading.Event()
        self.link = MavLink.listen(cfg.host, cfg.port, source_system=vehicle.cfg.system_id,
                                   source_component=1, heartbeat=vehicle.node.heartbeat,
                                   signing=cfg.signing)
        self._logged = 0
        self._crash_logged = False

    @property
    def port(self) -> int:
        return self.link.local_port

    def stop(self) -> None:
        self.stop_event.set()

    def _send(self, msgs: list) -> None:
        for m in msgs:
            self.link.send(m)

    def _log_texts(self) -> None:
        log = self.cfg.log
        texts = self.vehicle.node.statustext_log
        if log is not None:
            sev = mavlink.enums["MAV_SEVERITY"]
            t = self.vehicle.sim.t_s
            for s, text in texts[self._logged:]:
                log(f"[t={t:9.2f}s] {sev[s].name.removeprefix('MAV_SEVERITY_')}: {text}")
        self._logged = len(texts)

    def run(self, on_step: Callable[[Vehicle], None] | None = None,
            stop_when: Callable[[Vehicle], bool] | None = None) -> None:
        """Step until stopped (signal, ``duration_s``, or ``stop_when``); ``on_step`` every 10 steps."""
        v = self.vehicle
        poll = self.cfg.poll_every_steps
        end_k = None if self.cfg.duration_s is None else round(self.cfg.duration_s / v.sim.dt_s)
        wall = time.monotonic
        self.clock.start(v.sim.t_s)
        last_poll_wall = wall()
        try:
            while not self.stop_event.is_set():
                now = wall()
                v.step(now)
                if v.k % poll == 0 or now - last_poll_wall > 0.01:
                    last_poll_wall = now
                    while (msg := self.link.recv(0.0)) is not None:
                        v.handle(msg, now)
                    v.outbox += v.node.poll(now)
                if v.outbox:
                    self._send(v.take_outbox())
                    self._log_texts()
                    self._log_sim_events()
                if end_k is not None and v.k >= end_k:
                    break
                if v.k % CONTROL_EVERY_STEPS == 0:
                    if on_step is not None:
                        on_step(v)
                    if stop_when is not None and stop_when(v):
                        break
                self.clock.pace(v.sim.t_s)
        finally:
            self.link.close()
            self._log_summary()

    def _log_sim_events(self) -> None:
        """Simulation-side truth (the vehicle's own telemetry carries only its estimate)."""
        crash = self.vehicle.sim.crash
        if crash is not None and not self._crash_logged and self.cfg.log is not None:
            self._crash_logged = True
            self.cfg.log(f"[t={crash.t_s:9.2f}s] SIM: {crash.describe()}")

    def _log_summary(self) -> None:
        if self.cfg.log is None:
            return
        v = self.vehicle
        self.cfg.log(f"[t={v.sim.t_s:9.2f}s] SIM: stopped; estimator position error RMS "
                     f"{v.estimation_rms_m:.3f} m (truth vs estimate); max lag behind the clock "
                     f"{self.clock.stats.max_lag_s:.3f} s")


def print_log(line: str) -> None:
    print(line, flush=True)


__all__ = ["ParamError", "ProcessConfig", "SitlProcess", "Vehicle", "VehicleConfig", "print_log"]
