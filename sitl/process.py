"""The SITL loop: simulated world + autopilot, stepped in lockstep, talking MAVLink over UDP.

Multi-rate, like an autopilot on hardware (rates in docs/ARCHITECTURE.md)::

    500 Hz, one numba kernel (sitl.fast_loop): PID + mixer -> physics, contact -> IMU -> strapdown
    at the slow events, in Python, between kernel chunks:
        filterpy cycle (25 Hz, when the strapdown says it is due)
        baro, magnetometer (50 Hz), GPS fixes (10 Hz, delivered 150 ms after measurement)
        every 10 steps (50 Hz): battery monitor, crash report -> autopilot.navigate()
        every 20 steps (25 Hz): telemetry streams due; MAVLink drained every 10 steps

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

import numpy as np

from autopilot.messages import BatterySample, CrashReport
from autopilot.vehicle import NAVIGATION_EVERY_STEPS, Autopilot, AutopilotConfig, ParamError
from protocol.airframe import DEFAULT_PARCEL_KG
from protocol.link import MavLink, SigningConfig
from protocol.scenario import Scenario, Wind
from protocol.vehicle_texts import console_line
from sitl.clock import PacedClock
from sitl.dynamics import POS
from sitl.fast_loop import FastLoop
from sitl.simulation import Simulation

CONTROL_EVERY_STEPS = NAVIGATION_EVERY_STEPS
"""The autopilot navigates at 50 Hz; the PID runs every 2 ms step."""
BATTERY_MONITOR_EVERY_STEPS = 50
"""The power module is read at 10 Hz, as ArduCopter's scheduler reads its battery monitors."""
TELEMETRY_EVERY_STEPS = 20
"""The node looks for due streams at 25 Hz of simulated time (streams up to 25 Hz)."""
ESTIMATION_ERROR_EVERY_STEPS = 50
"""Truth vs estimate, sampled at 10 Hz for the simulation-side report."""


@dataclass(frozen=True)
class VehicleConfig:
    seed: int = 0
    system_id: int = 1
    telemetry_wall_cap_hz: float = 25.0
    position_floor_sim_hz: float = 5.0
    """GLOBAL_POSITION_INT at least this often in simulated time (autopilot.node.NodeConfig)."""
    ardupilot_fidelity: bool = False
    """Streams and mission storage as an ArduCopter's (autopilot.node.NodeConfig.ardupilot_fidelity)."""
    battery_start_pct: float = 100.0
    """State of charge of the pack at boot (below 100: a pack not fully charged)."""
    autopilot: AutopilotConfig | None = None
    """None: defaults (with ``system_id`` and ``telemetry_wall_cap_hz`` above) and the scenario's limits."""
    wind: Wind | None = None
    """The air flown in (None: the scenario's ``[wind]``)."""


PARCEL_MATCH_M = 2.0
"""A release within this of a scenario balcony drops that balcony's parcel."""


class Vehicle:
    """The simulated Hummingbird in its world, flown by the autopilot."""

    def __init__(self, scenario: Scenario, cfg: VehicleConfig | None = None):
        self.cfg = cfg = cfg or VehicleConfig()
        self.scenario = scenario
        self.sim = Simulation(scenario, seed=cfg.seed, wind=cfg.wind,
                              battery_start_pct=cfg.battery_start_pct)
        # The simulated GPS clock (SYSTEM_TIME) starts now.
        ap_cfg = replace(cfg.autopilot or AutopilotConfig(), system_id=cfg.system_id,
                         telemetry_wall_cap_hz=cfg.telemetry_wall_cap_hz, step_s=self.sim.dt_s,
                         unix_time_at_t0_s=time.time() - self.sim.t_s,
                         ardupilot_fidelity=cfg.ardupilot_fidelity,
                         position_floor_sim_hz=cfg.position_floor_sim_hz)
        self.autopilot = Autopilot.for_scenario(scenario, ap_cfg)
        # The world's side of the autopilot's actions: the crew swaps packs and loads parcels,
        # the gripper drops them.
        self.autopilot.on_battery_reset = self.sim.swap_battery
        self.autopilot.on_armed_on_ground = self._load_parcels
        self.autopilot.on_parcel_released = lambda n: self.sim.release_parcel()
        self._crash_reported = False
        # The 500 Hz part runs in one compiled kernel (sitl.fast_loop) between the slow events.
        self._fast = FastLoop(self.sim, self.autopilot.compiled_inner_loop())
        self._slow_k = -1
        self.autopilot.sense(self.sim.samples)  # the samples at t = 0, taken when the simulation started
        self.outbox: list = []
        """Messages to send (the process drains it)."""
        self.est_err_sq_sum = 0.0
        self.est_err_n = 0

    def set_param(self, name: str, value: float) -> None:
        """Set a parameter as PARAM_SET would (raises ParamError)."""
        self.autopilot.set_param(name, value)

    # -- the loop ---------------------------------------------------------------

    def step(self, wall_s: float) -> None:
        """One 2 ms step with everything the autopilot does in it."""
        self.advance(wall_s, 1)

    def advance(self, wall_s: float, max_steps: int = NAVIGATION_EVERY_STEPS) -> int:
        """Up to ``max_steps`` steps, at most to the next navigation step; returns the steps run.

        The slow events due at a step run before its control step: sensors other
        than the IMU, then (every ``NAVIGATION_EVERY_STEPS``) navigation, and
        telemetry; the fast loop runs the 500 Hz part between them.
        """
        sim = self.sim
        k0 = sim.steps
        end = min(k0 + max_steps, (k0 // NAVIGATION_EVERY_STEPS + 1) * NAVIGATION_EVERY_STEPS)
        while True:
            k = sim.steps
            self._slow_events(k, wall_s)
            if k >= end:
                break
            self._fast.run(min(end, self._next_sensor_step(k)) - k)
        return sim.steps - k0

    def _next_sensor_step(self, k: int) -> int:
        """The first step after ``k`` at which a sensor the fast loop does not sample has a sample."""
        return self._fast.next_slow_step()

    def _slow_events(self, k: int, wall_s: float) -> None:
        """What runs at step ``k`` in Python, once: slow sensors, navigation, telemetry."""
        if self._slow_k == k:
            return
        self._slow_k = k
        sim = self.sim
        ap = self.autopilot
        t = sim.t_s
        samples = self._fast.sample_slow()
        nav = k % NAVIGATION_EVERY_STEPS == 0
        if k % BATTERY_MONITOR_EVERY_STEPS == 0:
            samples.append(self._battery_sample())
            if sim.crash is not None and not self._crash_reported:
                self._crash_reported = True
                samples.append(CrashReport(t, sim.crash.describe()))
        ap.sense(samples)
        if not nav:
            return
        ap.navigate(t, wall_s)
        self.outbox += ap.take_messages()
        if k % TELEMETRY_EVERY_STEPS == 0:
            self.outbox += ap.telemetry(t, wall_s)
        if k % ESTIMATION_ERROR_EVERY_STEPS == 0:
            est = ap.estimate
            if est.converged:
                d = est.position_m - sim.x[POS]
                self.est_err_sq_sum += float(d @ d)
                self.est_err_n += 1

    def _load_parcels(self) -> None:
        """Armed on the pad: the crew has loaded the parcels of the stored mission.

        What they weigh is the world's truth (the scenario's parcel for the balcony
        each release is at); the controller assumes what the mission declares.
        """
        truth = []
        for _, pos, declared in self.autopilot.mission_releases():
            mass = declared or DEFAULT_PARCEL_KG
            if pos is not None and self.scenario.targets:
                near = min(self.scenario.targets, key=lambda t: float(np.linalg.norm(pos - t.position_m)))
                if float(np.linalg.norm(pos - near.position_m)) <= PARCEL_MATCH_M:
                    mass = near.parcel_kg
            truth.append(mass)
        self.sim.load_parcels(truth)

    @property
    def k(self) -> int:
        """Steps run so far."""
        return self.sim.steps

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
    poll_every_steps: int = NAVIGATION_EVERY_STEPS
    """Drain the socket every 20 ms of simulated time, at the navigation rate, and at least every
    ``poll_wall_s`` of wall time."""
    poll_wall_s: float = 0.002
    """When the clock paces the simulation, a chunk of steps lasts at most this much wall time
    (one step at real time): the mission protocol's re-request timer adapts to the measured round
    trip, so the vehicle's answer latency is what each lost datagram costs."""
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
        # No link heartbeat thread: HEARTBEAT is one of the node's streams, at 1 Hz of simulated time.
        self.link = MavLink.listen(cfg.host, cfg.port, source_system=vehicle.cfg.system_id,
                                   source_component=1, signing=cfg.signing)
        vehicle.autopilot.on_setup_signing(self._setup_signing)
        self._logged = 0
        self._crash_logged = False

    def _setup_signing(self, key: bytes | None, initial_timestamp: int) -> None:
        """SETUP_SIGNING from the ground station: sign with its key from now on (None: stop)."""
        if key is None:
            self.link.set_signing(None)
            return
        base = self.cfg.signing or SigningConfig(key)
        self.link.set_signing(replace(base, key=key, initial_timestamp=initial_timestamp or None))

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
            t = self.vehicle.sim.t_s
            for s, text in texts[self._logged:]:
                log(console_line(t, s, text))
        self._logged = len(texts)

    def run(self, on_step: Callable[[Vehicle], None] | None = None,
            stop_when: Callable[[Vehicle], bool] | None = None) -> None:
        """Step until stopped (signal, ``duration_s``, or ``stop_when``); ``on_step`` every 10 steps."""
        v = self.vehicle
        poll = self.cfg.poll_every_steps
        if not self.clock.lockstep_max:
            poll = max(1, min(poll, int(self.cfg.poll_wall_s * self.cfg.speedup / v.sim.dt_s + 1e-9)))
        end_k = None if self.cfg.duration_s is None else round(self.cfg.duration_s / v.sim.dt_s)
        wall = time.monotonic
        self.clock.start(v.sim.t_s)
        last_poll_wall = wall()
        try:
            while not self.stop_event.is_set():
                now = wall()
                v.advance(now, poll if end_k is None else max(1, min(poll, end_k - v.k)))
                if v.k % poll == 0 or now - last_poll_wall > self.cfg.poll_wall_s:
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
                if v.k % NAVIGATION_EVERY_STEPS == 0:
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
