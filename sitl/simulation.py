"""The simulated vehicle in its world, one 2 ms physics step at a time (pure: no sockets, no clocks).

``Simulation`` owns the dynamics (``sitl.dynamics``), the world's contact
rules (``sitl.world``), the battery (``sitl.battery``) and the sensors
(``sitl.sensors``). The process loop (``sitl.process``) is::

    motor_command = autopilot.step(sim.t_s, sim.samples, wall_s)
    sim.step(motor_command)                  # physics, contact, battery, sensors

Events (crash, touchdown, liftoff) are queued for :meth:`pop_events`; a
crash also stays readable in :attr:`crash`. A crashed vehicle is frozen with
its motors off and ignores commands.

:func:`fly` is the closed loop in one call (sensors -> estimator ->
controller -> dynamics) for tests and benchmarks; ``python -m
sitl.simulation --bench`` prints the per-step cost.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from autopilot.messages import Estimate, MotorCommand, Setpoint
from autopilot.vehicle import InnerLoop
from missions import MANHATTAN
from protocol.airframe import vehicle_mass_kg
from protocol.scenario import Scenario, Wind
from sitl.battery import Battery, BatteryParams, BatteryState
from sitl.dynamics import (
    IX_MECH_ENERGY,
    IX_POS,
    IX_ROTOR,
    IX_VEL,
    P_G,
    P_MASS,
    P_WIND,
    POS,
    QUAT,
    RATE,
    RK4_WORK_ROWS,
    ROTOR,
    STATE_SIZE,
    VEL,
    HummingbirdParams,
    gravity_reaction_body,
    initial_state,
    rk4_step,
    specific_force_body,
)
from sitl.sensors import SensorSuite
from sitl.state import VehicleState
from sitl.wind import WindField
from sitl.world import (
    CONTACT_BUILDING_CANDIDATE,
    CONTACT_HARD_LANDING,
    CONTACT_PAD_SIDE,
    CONTACT_TOUCHDOWN,
    CrashEvent,
    World,
    WorldParams,
    flight_contact,
    steps_clear,
    surface_height,
)

DT_S = 0.002
BATTERY_EVERY_STEPS = 50
"""The battery integrates every 100 ms (the rate the autopilot's monitor reads it); the rotors'
energy is integrated exactly at every step, so only the split into losses sees the 100 ms mean."""
WIND_EVERY_STEPS = 10
"""The gusts move every 20 ms (their correlation time is tens of seconds)."""

MODE_FLYING, MODE_LANDED, MODE_CRASHED = 0, 1, 2
EV_NONE, EV_TOUCHDOWN, EV_LIFTOFF, EV_CRASH, EV_CANDIDATE = 0, 1, 2, 3, 4
# The physics' scratch array: rk4_step's rows, then one of its own.
WORK_SAVED = RK4_WORK_ROWS
"""Row: the rigid body (position to body rates) before a step on the ground."""
WORK_SKIP = STATE_SIZE - 1
"""Slot of that row the rigid body leaves free: steps left in which no building can be reached
(broad-phase skip)."""
WORK_ROWS = RK4_WORK_ROWS + 1


@dataclass(frozen=True)
class Touchdown:
    t_s: float
    position_m: tuple[float, float, float]


@dataclass(frozen=True)
class Liftoff:
    t_s: float
    position_m: tuple[float, float, float]


SimEvent = CrashEvent | Touchdown | Liftoff


@njit(cache=True)
def physics_step(x, cmd, P, dt, work, mode, pad, aabbs, radius, hard_speed, sf):
    """One physics step with contact; returns (event, obstacle index, speed before contact)."""
    if mode == MODE_CRASHED:
        return EV_NONE, -1, 0.0
    if mode == MODE_LANDED:
        saved = work[WORK_SAVED]
        for i in range(IX_ROTOR):
            saved[i] = x[i]
        rk4_step(x, cmd, P, dt, work)
        if x[IX_POS + 2] > saved[IX_POS + 2] and x[IX_VEL + 2] > 0.0:
            specific_force_body(x, P, sf)
            return EV_LIFTOFF, -1, 0.0
        for i in range(IX_ROTOR):
            x[i] = saved[i]
        gravity_reaction_body(x, P[P_G], sf)
        return EV_NONE, -1, 0.0
    rk4_step(x, cmd, P, dt, work)
    vx = x[IX_VEL]
    vy = x[IX_VEL + 1]
    vz = x[IX_VEL + 2]
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    if work[WORK_SAVED, WORK_SKIP] > 0.0:
        work[WORK_SAVED, WORK_SKIP] -= 1.0
        code, idx, d = flight_contact(x, pad, aabbs[:0], radius, hard_speed)
    else:
        code, idx, d = flight_contact(x, pad, aabbs, radius, hard_speed)
        work[WORK_SAVED, WORK_SKIP] = steps_clear(d, radius, speed, dt)
    if code == CONTACT_TOUCHDOWN:
        gravity_reaction_body(x, P[P_G], sf)
        return EV_TOUCHDOWN, -1, speed
    if code == CONTACT_HARD_LANDING:
        return EV_CRASH, -2, speed
    if code == CONTACT_PAD_SIDE:
        return EV_CRASH, -3, speed
    specific_force_body(x, P, sf)
    if code == CONTACT_BUILDING_CANDIDATE:
        return EV_CANDIDATE, idx, speed
    return EV_NONE, -1, speed


class Simulation:
    """Hummingbird + world + battery + sensors, stepped in lockstep by its caller."""

    def __init__(self, scenario: Scenario, seed: int = 0, *,
                 params: HummingbirdParams | None = None,
                 battery: BatteryParams | None = None,
                 world: WorldParams | None = None,
                 sensors: object | None | bool = True,
                 start_position_m=None, start_yaw_rad: float = 0.0, dt_s: float = DT_S,
                 wind: Wind | None = None, battery_start_pct: float = 100.0):
        """Start landed on the truck pad (or at ``start_position_m``, flying if above the surface).

        The vehicle weighs the airframe plus the scenario's pack (``params`` given:
        its ``mass_kg`` as is) and carries no parcel until :meth:`load_parcels`.
        The air is ``wind`` (default the scenario's ``[wind]``); the pack boots at
        ``battery_start_pct`` state of charge.
        ``sensors``: True builds ``sitl.sensors.SensorSuite(seed=seed)``; False
        disables sensing (truth-only tests); an object with ``sample(state, t_s)``
        is used as given.
        """
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"Simulation dt_s = {dt_s!r}: must be positive")
        self.scenario = scenario
        self.seed = seed
        self.params = params or HummingbirdParams(mass_kg=vehicle_mass_kg(scenario.battery))
        self._p = self.params.as_array()
        self.dt_s = float(dt_s)
        self.world = World(scenario, world)
        self._battery_params = battery or BatteryParams.from_pack(scenario.battery)
        self.battery = Battery(self._battery_params, battery_start_pct)
        self._parcels_kg: list[float] = []
        self._wind_k = 0
        self.wind = WindField(scenario.wind if wind is None else wind)
        self._p[P_WIND:P_WIND + 3] = self.wind.velocity_mps
        start = scenario.truck.position_m if start_position_m is None else tuple(map(float, start_position_m))
        if len(start) != 3 or not all(math.isfinite(v) for v in start):
            raise ValueError(f"Simulation start_position_m = {start_position_m!r}: need 3 finite numbers")
        h = self.world.surface_height_m(start[0], start[1])
        if start[2] < h - 1e-9:
            raise ValueError(f"Simulation start_position_m = {start}: below the surface at z = {h}")
        self.x = initial_state(start, start_yaw_rad)
        self._mode = MODE_LANDED if start[2] <= h + 1e-9 else MODE_FLYING
        if self._mode == MODE_FLYING:
            self.x[ROTOR] = self.params.hover_rpm  # a mid-air start hovers
        collided = self.world.colliding_obstacle(start)
        if collided is not None:
            raise ValueError(f"Simulation start_position_m = {start}: inside obstacle #{collided}")
        self._work = np.zeros((WORK_ROWS, STATE_SIZE))
        self._sf = np.zeros(3)
        gravity_reaction_body(self.x, self.params.gravity_mps2, self._sf)
        if self._mode == MODE_FLYING:
            specific_force_body(self.x, self._p, self._sf)
        self._zero_cmd = np.zeros(4)
        self._k = 0
        self._energy_mark_j = 0.0
        self._battery_k = 0
        self.crash: CrashEvent | None = None
        self._events: list[SimEvent] = []
        self._state_cache: VehicleState | None = None
        # A live view of the truth for the sensors: arrays are views into self.x.
        self._live = _LiveState(self)
        if sensors is True:
            sky = None
            if scenario.gps.city_shading and scenario.obstacles:
                from sitl.gnss import CitySky

                sky = CitySky(scenario.obstacle_set(include_truck_pad=False),
                              scenario.home.lat_deg, scenario.home.lon_deg)
            self.sensors = SensorSuite(seed=seed, home_alt_amsl_m=scenario.home.alt_amsl_m, sky=sky)
        else:
            self.sensors = sensors or None
        self.samples: list = []
        """Sensor samples due at the current time (refreshed by every step)."""
        self._radius = self.world.params.vehicle_radius_m
        self._hard = self.world.params.hard_landing_speed_mps
        if self.sensors is not None:
            self.samples = self.sensors.sample(self._live, 0.0)

    # ----- stepping --------------------------------------------------------------------
    def step(self, motor_command: MotorCommand | np.ndarray | None) -> None:
        """Advance one physics step under a rotor speed command (rpm; None or <= 0 = motors off)."""
        if motor_command is None:
            cmd = self._zero_cmd
        elif type(motor_command) is np.ndarray:
            cmd = motor_command
        else:
            cmd = motor_command.rotor_speed_rpm
        ev, idx, speed = physics_step(self.x, cmd, self._p, self.dt_s, self._work, self._mode,
                                      self.world.pad, self.world.aabbs, self._radius, self._hard,
                                      self._sf)
        self.stepped(1, ev, idx, speed)
        if self.sensors is not None:
            self.samples = self.sensors.sample(self._live, self._k * self.dt_s)

    def kernel_state(self) -> tuple:
        """What :func:`physics_step` takes besides the command, for a compiled loop that steps
        the physics itself: (state, params, work, mode, pad, boxes, radius, hard-landing speed,
        specific force). The arrays are live; after the loop, report with :meth:`stepped`."""
        return (self.x, self._p, self._work, self._mode, self.world.pad, self.world.aabbs,
                self._radius, self._hard, self._sf)

    def stepped(self, n_steps: int, ev: int = EV_NONE, idx: int = -1, speed: float = 0.0) -> None:
        """``n_steps`` physics steps were taken, the last one with event ``ev`` (``physics_step``'s
        result): count them, handle the event, drain the battery when due. Sensors are the
        caller's (this does not refresh :attr:`samples`)."""
        self._k += n_steps
        self._state_cache = None
        if ev:
            self._event(ev, idx, speed)
        if self._k - self._battery_k >= BATTERY_EVERY_STEPS:
            self._drain_battery()
        if self.wind.turbulent and self._k - self._wind_k >= WIND_EVERY_STEPS:
            # The gusts move at their own (slower) rate; the kernel reads P_WIND live.
            self._p[P_WIND:P_WIND + 3] = self.wind.update((self._k - self._wind_k) * self.dt_s,
                                                          self.x[VEL])
            self._wind_k = self._k

    def run(self, motor_command: MotorCommand | np.ndarray | None, n_steps: int) -> None:
        """``n_steps`` steps under one command (samples of the last step only)."""
        for _ in range(int(n_steps)):
            self.step(motor_command)

    def _event(self, ev: int, idx: int, speed: float) -> None:
        t = self.t_s
        pos = tuple(float(v) for v in self.x[POS])
        if ev == EV_TOUCHDOWN:
            self._mode = MODE_LANDED
            self._work[WORK_SAVED, WORK_SKIP] = 0.0
            self._events.append(Touchdown(t, pos))
        elif ev == EV_LIFTOFF:
            self._mode = MODE_FLYING
            self._events.append(Liftoff(t, pos))
        elif ev == EV_CANDIDATE:
            hit = self.world.colliding_obstacle(self.x[POS])
            if hit is not None:
                self._crash(CrashEvent(t, pos, speed, "building", hit, self.world.obstacles[hit]))
        elif ev == EV_CRASH:
            self._crash(CrashEvent(t, pos, speed, "ground" if idx == -2 else "truck"))

    def _crash(self, event: CrashEvent) -> None:
        self._mode = MODE_CRASHED
        self._work[WORK_SAVED, WORK_SKIP] = 0.0
        self.crash = event
        self.x[VEL] = 0.0
        self.x[RATE] = 0.0
        self.x[ROTOR] = 0.0
        self._sf[:] = 0.0
        gravity_reaction_body(self.x, self.params.gravity_mps2, self._sf)
        self._events.append(event)

    # ----- what the crew and the gripper change -----------------------------------------
    def load_parcels(self, masses_kg) -> None:
        """The crew loads parcels (delivery order) for the next flight; the mass adds up."""
        self._parcels_kg = [float(m) for m in masses_kg]
        self._set_mass()

    def release_parcel(self) -> float:
        """The gripper opens: the next parcel leaves the vehicle; its mass (0 when empty)."""
        m = self._parcels_kg.pop(0) if self._parcels_kg else 0.0
        self._set_mass()
        return m

    def swap_battery(self, remaining_pct: float = 100.0) -> None:
        """A pack of the same kind charged to ``remaining_pct`` replaces the one in the vehicle."""
        self._drain_battery()  # the old pack's account is closed up to now
        self.battery = Battery(self._battery_params, remaining_pct)

    @property
    def payload_kg(self) -> float:
        return sum(self._parcels_kg)

    def _set_mass(self) -> None:
        self._p[P_MASS] = self.params.mass_kg + self.payload_kg

    def _drain_battery(self) -> None:
        e = float(self.x[IX_MECH_ENERGY])
        self.battery.update(e - self._energy_mark_j, (self._k - self._battery_k) * self.dt_s)
        self._energy_mark_j = e
        self._battery_k = self._k

    # ----- outputs ---------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        return self._k * self.dt_s

    @property
    def steps(self) -> int:
        return self._k

    @property
    def landed(self) -> bool:
        return self._mode == MODE_LANDED

    @property
    def crashed(self) -> bool:
        return self._mode == MODE_CRASHED

    @property
    def state(self) -> VehicleState:
        """The true state now (a fresh copy, built on demand)."""
        if self._state_cache is None:
            x = self.x
            self._state_cache = VehicleState(
                t_s=self.t_s, position_m=x[POS].copy(), velocity_mps=x[VEL].copy(),
                quaternion=x[QUAT].copy(), angular_velocity_radps=x[RATE].copy(),
                rotor_speed_rpm=x[ROTOR].copy(), specific_force_body_mps2=self._sf.copy(),
                landed=self.landed, crashed=self.crashed)
        return self._state_cache

    def battery_state(self) -> BatteryState:
        if self._k != self._battery_k:
            self._drain_battery()
        return self.battery.state()

    @property
    def mode(self) -> int:
        """MODE_FLYING, MODE_LANDED or MODE_CRASHED (what :func:`physics_step` takes)."""
        return self._mode

    @property
    def live_state(self):
        """The truth as the sensors read it (VehicleState-shaped, arrays live: no copies)."""
        return self._live

    @property
    def mass_kg(self) -> float:
        """Flying mass now."""
        return float(self._p[P_MASS])

    @property
    def wind_mps(self) -> np.ndarray:
        """The air's velocity at the vehicle now (ENU)."""
        return self._p[P_WIND:P_WIND + 3].copy()

    @property
    def rotor_energy_j(self) -> float:
        """Rotor shaft energy since start (J)."""
        return float(self.x[IX_MECH_ENERGY])

    def pop_events(self) -> list[SimEvent]:
        out, self._events = self._events, []
        return out

    def surface_height_m(self) -> float:
        return float(surface_height(self.world.pad, float(self.x[IX_POS]), float(self.x[IX_POS + 1])))

    def truth_estimate(self, converged: bool = True) -> Estimate:
        """The truth packaged as an Estimate (only for tests that isolate control from estimation)."""
        x = self.x
        return Estimate(self.t_s, x[POS].copy(), x[VEL].copy(), x[QUAT].copy(), x[RATE].copy(),
                        0.0, converged, True)


class _LiveState:
    """VehicleState-shaped view on the simulation's arrays (no copies; sensors read it)."""

    __slots__ = ("_sim", "position_m", "velocity_mps", "quaternion", "angular_velocity_radps",
                 "rotor_speed_rpm", "specific_force_body_mps2")

    def __init__(self, sim: Simulation):
        self._sim = sim
        x = sim.x
        self.position_m = x[POS]
        self.velocity_mps = x[VEL]
        self.quaternion = x[QUAT]
        self.angular_velocity_radps = x[RATE]
        self.rotor_speed_rpm = x[ROTOR]
        self.specific_force_body_mps2 = sim._sf

    @property
    def t_s(self) -> float:
        return self._sim.t_s

    @property
    def landed(self) -> bool:
        return self._sim.landed

    @property
    def crashed(self) -> bool:
        return self._sim.crashed


# --------------------------------------------------------------------------
# Closed loop


@dataclass
class FlightLog:
    """What :func:`fly` recorded every ``record_every`` steps (truth and estimate)."""

    t_s: list[float] = field(default_factory=list)
    position_m: list[np.ndarray] = field(default_factory=list)
    velocity_mps: list[np.ndarray] = field(default_factory=list)
    est_position_m: list[np.ndarray] = field(default_factory=list)
    setpoint_m: list[np.ndarray] = field(default_factory=list)
    rotor_rpm: list[np.ndarray] = field(default_factory=list)
    rotor_cmd_rpm: list[np.ndarray] = field(default_factory=list)
    tilt_rad: list[float] = field(default_factory=list)
    tilt_cmd_rad: list[float] = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.__dict__.items()}


def tilt_of(q) -> float:
    """Angle between body z and world z (rad)."""
    return math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (float(q[1]) ** 2 + float(q[2]) ** 2))))


SetpointFn = Callable[[float, Estimate], Setpoint]


def fly(sim: Simulation, setpoint_fn: SetpointFn, duration_s: float, controller=None,
        estimator=None, use_truth: bool = False, record_every: int = 10,
        setpoint_every: int = 1, stop: Callable[[Simulation], bool] | None = None,
        wait_converged: bool = True) -> FlightLog:
    """Closed loop: sensors -> estimator -> setpoint_fn -> controller -> dynamics, for ``duration_s``.

    The autopilot's :class:`autopilot.vehicle.InnerLoop` flies: its estimator
    (``estimator``, built if None) and controller (``controller``, built if
    None); ``use_truth=True`` bypasses estimation (control-only tests).
    ``setpoint_fn`` is called every ``setpoint_every`` steps (guidance rate).
    Stops early on a crash or when ``stop(sim)`` is true. With
    ``wait_converged`` the motors stay off (like a disarmed vehicle) until the
    estimate reports converged; ``setpoint_fn`` may return None for motors off.
    """
    loop = InnerLoop(sim.scenario.home, controller, estimator)
    controller = loop.controller
    log = FlightLog()
    n = int(round(duration_s / sim.dt_s))
    dt = sim.dt_s
    cmd = np.zeros(4)
    sp = None
    for k in range(n):
        if use_truth:
            est = sim.truth_estimate()
        else:
            est = loop.sense(sim.samples)
        armed = est.converged or not wait_converged
        if armed and (sp is None or k % setpoint_every == 0):
            sp = setpoint_fn(sim.t_s, est)
        if not armed or sp is None:
            cmd = np.zeros(4)
            controller.reset()
        else:
            cmd = controller.update(est, sp, dt).rotor_speed_rpm
        if k % record_every == 0:
            x = sim.x
            log.t_s.append(sim.t_s)
            log.position_m.append(x[POS].copy())
            log.velocity_mps.append(x[VEL].copy())
            log.est_position_m.append(np.array(est.position_m, dtype=float))
            log.setpoint_m.append(np.array(sp.position_m, dtype=float) if sp is not None
                                  else np.full(3, np.nan))
            log.rotor_rpm.append(x[ROTOR].copy())
            log.rotor_cmd_rpm.append(np.array(cmd, dtype=float))
            log.tilt_rad.append(tilt_of(x[QUAT]))
            log.tilt_cmd_rad.append(float(controller.info[1]))
        sim.step(cmd)
        if sim.crashed or (stop is not None and stop(sim)):
            break
    return log


# --------------------------------------------------------------------------
# Benchmark


def bench(steps: int = 20000, repeats: int = 5, scenario_path: str | None = None) -> dict:
    """Median µs per 2 ms step of physics (+ contact + battery) and of physics + controller."""
    from protocol.scenario import load_scenario

    if scenario_path is None:
        scenario_path = str(MANHATTAN)
    scenario = load_scenario(scenario_path)
    truck = np.array(scenario.truck.position_m)
    start = truck + np.array([0.0, 0.0, 20.0])

    def run(with_control: bool) -> float:
        sim = Simulation(scenario, sensors=False, start_position_m=start)
        ctl = InnerLoop(scenario.home).controller
        sp_pos = start.copy()
        zero = np.zeros(3)
        out = np.full(4, sim.params.hover_rpm)
        x = sim.x
        pos, vel, quat, rate = x[POS], x[VEL], x[QUAT], x[RATE]
        # warm-up (numba dispatch, caches)
        for _ in range(200):
            if with_control:
                ctl.update_arrays(pos, vel, quat, rate, sp_pos, zero, zero, 0.0, sim.dt_s, out)
            sim.step(out)
        t0 = time.perf_counter()
        for _ in range(steps):
            if with_control:
                ctl.update_arrays(pos, vel, quat, rate, sp_pos, zero, zero, 0.0, sim.dt_s, out)
            sim.step(out)
        return (time.perf_counter() - t0) / steps * 1e6

    def run_typed() -> float:
        sim = Simulation(scenario, sensors=False, start_position_m=start)
        ctl = InnerLoop(scenario.home).controller
        sp = Setpoint(start.copy())
        x = sim.x
        # An Estimate whose arrays are live views of the truth: the estimator's own
        # cost of building one is not counted here.
        est = Estimate(0.0, x[POS], x[VEL], x[QUAT], x[RATE], 0.0, True, True)
        for _ in range(200):
            sim.step(ctl.update(est, sp, sim.dt_s))
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step(ctl.update(est, sp, sim.dt_s))
        return (time.perf_counter() - t0) / steps * 1e6

    phys = sorted(run(False) for _ in range(repeats))
    both = sorted(run(True) for _ in range(repeats))
    typed = sorted(run_typed() for _ in range(repeats))
    return {
        "steps": steps,
        "repeats": repeats,
        "physics_us_per_step": phys[len(phys) // 2],
        "physics_control_us_per_step": both[len(both) // 2],
        "physics_control_typed_us_per_step": typed[len(typed) // 2],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sitl.simulation",
                                 description="Hummingbird simulation micro-benchmark.")
    ap.add_argument("--bench", action="store_true", help="print µs per physics step")
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scenario", default=None, help="scenario file (default: missions/manhattan.toml)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if not args.bench:
        ap.print_help()
        return 0
    r = bench(args.steps, args.repeats, args.scenario)
    if args.json:
        print(json.dumps(r))
    else:
        print(f"{'stage':40s} {'us/step':>8s}")
        print(f"{'physics + contact + battery':40s} {r['physics_us_per_step']:8.2f}")
        print(f"{'+ controller (array API)':40s} {r['physics_control_us_per_step']:8.2f}")
        print(f"{'+ controller (Estimate/Setpoint API)':40s} {r['physics_control_typed_us_per_step']:8.2f}")
        print(f"(median of {r['repeats']} x {r['steps']} steps)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
