"""The SITL loop: simulated world + autopilot, stepped in lockstep, talking MAVLink over UDP.

One 2 ms step::

    autopilot.step(t, sim.samples)  # estimator; navigation at 50 Hz; PID -> rotor speeds
    sim.step(rotor_speeds)          # physics, contact, battery, sensors (sitl.simulation)
    every 20 steps:                 # telemetry streams due (25 Hz of simulated time)

Flight runs in simulated time. The MAVLink socket is drained every
``poll_every_steps`` steps without ever blocking the physics (the link's own
thread receives; we only take what is queued), the node looks for due
telemetry at 25 Hz of simulated time, each stream capped in wall time, and
link-loss failsafes and protocol timeouts use the wall clock (see
docs/ARCHITECTURE.md, "Frames and units").

:class:`Vehicle` is the simulation and its :class:`autopilot.vehicle.Autopilot`
without a socket (tests and the benchmark step it directly);
:class:`SitlProcess` adds the link and the clock. The battery monitor and the
crash detector reach the autopilot as samples, like its other sensors.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.messages import BatterySample, CrashReport
from autopilot.vehicle import NAVIGATION_EVERY_STEPS, Autopilot, AutopilotConfig, ParamError
from protocol.link import MavLink, SigningConfig
from protocol.scenario import Scenario
from sitl.clock import PacedClock
from sitl.simulation import Simulation

CONTROL_EVERY_STEPS = NAVIGATION_EVERY_STEPS
"""The autopilot navigates (and the battery monitor reports) at 50 Hz; the PID runs every 2 ms step."""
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
    autopilot: AutopilotConfig | None = None
    """None: defaults (with ``system_id`` and ``telemetry_wall_cap_hz`` above) and the scenario's limits."""


class Vehicle:
    """The simulated Hummingbird in its world, flown by the autopilot."""

    def __init__(self, scenario: Scenario, cfg: VehicleConfig | None = None):
        self.cfg = cfg = cfg or VehicleConfig()
        self.scenario = scenario
        self.sim = Simulation(scenario, seed=cfg.seed, battery_start_soc=cfg.battery_start_pct / 100.0)
        ap_cfg = replace(cfg.autopilot or AutopilotConfig(), system_id=cfg.system_id,
                         telemetry_wall_cap_hz=cfg.telemetry_wall_cap_hz, step_s=self.sim.dt_s)
        self.autopilot = Autopilot.for_scenario(scenario, ap_cfg)
        self._crash_reported = False
        self.k = 0
        self.outbox: list = []
        """Messages to send (the process drains it)."""
        self.est_err_sq_sum = 0.0
        self.est_err_n = 0

    def set_param(self, name: str, value: float) -> None:
        """Set a parameter as PARAM_SET would (raises ParamError)."""
        self.autopilot.set_param(name, value)

    # -- the step ---------------------------------------------------------------

    def step(self, wall_s: float) -> None:
        """One 2 ms physics step with everything the autopilot does in it."""
        sim = self.sim
        ap = self.autopilot
        k = self.k
        samples = sim.samples
        if k % CONTROL_EVERY_STEPS == 0:
            samples = [*samples, self._battery_sample()]
            if sim.crash is not None and not self._crash_reported:
                self._crash_reported = True
                samples.append(CrashReport(sim.t_s, sim.crash.describe()))
        cmd = ap.step(sim.t_s, samples, wall_s)
        if k % CONTROL_EVERY_STEPS == 0:
            self.outbox += ap.take_messages()
        sim.step(cmd)
        self.k = k + 1
        if k % TELEMETRY_EVERY_STEPS == 5:
            self.outbox += ap.telemetry(sim.t_s, wall_s)
        if k % ESTIMATION_ERROR_EVERY_STEPS == 7:
            est = ap.estimate
            if est.converged:
                d = est.position_m - sim.x[0:3]
                self.est_err_sq_sum += float(d @ d)
                self.est_err_n += 1

    def _battery_sample(self) -> BatterySample:
        b = self.sim.battery.state()
        return BatterySample(self.sim.t_s, b.voltage_v, b.current_a, b.remaining_pct, b.consumed_mah,
                             b.energy_used_j)

    def handle(self, msg, wall_s: float) -> None:
        self.outbox += self.autopilot.handle(msg, wall_s)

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
                                   source_component=1, heartbeat=vehicle.autopilot.heartbeat,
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
        texts = self.vehicle.autopilot.statustext_log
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
                    v.outbox += v.autopilot.poll(now)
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
