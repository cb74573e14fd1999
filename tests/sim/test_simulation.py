"""The simulation as the process loop sees it: crashes reported, landing, determinism, benchmark."""

import math

import numpy as np
import pytest

from autopilot.messages import BaroSample, GpsSample, ImuSample, MagSample, MotorCommand, Setpoint
from sitl.dynamics import IX_POS, IX_ROTOR
from sitl.simulation import Simulation, Touchdown, bench, fly
from sitl.world import CrashEvent

from .conftest import WaypointScript


def test_a_crash_into_a_wall_is_reported_with_the_building_and_position(manhattan):
    pad = np.array(manhattan.truck.position_m)
    up = pad + (0.0, 0.0, 20.0)
    into_wall = up + (-130.0, 0.0, 0.0)  # building #34's east face is at x = 217.5
    script = WaypointScript([pad, up, into_wall], stops={1, 2})
    sim = Simulation(manhattan, seed=4)
    fly(sim, script, 60.0, setpoint_every=10)
    assert sim.crashed
    c = sim.crash
    assert c.kind == "building" and c.obstacle_index == 34
    assert c.obstacle == manhattan.obstacles[34]
    assert c.position_m[0] == pytest.approx(217.5 + 0.3, abs=0.05)
    assert c.speed_mps > 5.0
    events = sim.pop_events()
    assert any(isinstance(e, CrashEvent) for e in events)
    assert sim.state.crashed and "CRASH into building #34" in c.describe()


def test_lands_back_on_the_truck_pad_and_stays_put(manhattan):
    pad = np.array(manhattan.truck.position_m)
    up = pad + (0.0, 0.0, 8.0)
    climb = WaypointScript([pad, up], stops={1})
    phase = {"land_from": None}

    def spf(t, est):
        if phase["land_from"] is None:
            sp = climb(t, est)
            if climb.done:
                phase["land_from"] = t
            return sp
        # Descend at 0.5 m/s with the setpoint leading into the pad (like a land task).
        z = max(up[2] - 0.5 * (t - phase["land_from"]), pad[2] - 1.0)
        return Setpoint(np.array([pad[0], pad[1], z]), np.array([0.0, 0.0, -0.5]))

    sim = Simulation(manhattan, seed=8)
    fly(sim, spf, 60.0, setpoint_every=10)
    assert not sim.crashed and sim.landed
    assert sim.x[IX_POS + 2] == pad[2]  # on the pad top, not a millimetre below
    touchdowns = [e for e in sim.pop_events() if isinstance(e, Touchdown)]
    assert touchdowns and np.hypot(*(np.array(touchdowns[-1].position_m[:2]) - pad[:2])) < 0.5


def test_same_seed_same_flight(open_world):
    def flight(seed):
        sim = Simulation(open_world, seed=seed)
        script = WaypointScript([(0, 0, 1), (0, 0, 6), (10, 5, 8)], stops={1, 2})
        fly(sim, script, 20.0, setpoint_every=10)
        return sim.x.copy()

    a, b, c = flight(3), flight(3), flight(4)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_step_accepts_motor_commands_arrays_and_none(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(0.0, 0.0, 40.0))
    hover = sim.params.hover_rpm
    sim.step(MotorCommand(np.full(4, hover)))
    sim.step(np.full(4, hover))
    assert sim.steps == 2 and sim.t_s == pytest.approx(0.004)
    sim.step(None)
    assert sim.x[IX_ROTOR] < hover  # spinning down


def test_sensor_samples_come_every_step(open_world):
    sim = Simulation(open_world, seed=1)
    kinds = set()
    for _ in range(100):
        sim.step(None)
        assert any(isinstance(s, ImuSample) for s in sim.samples)
        kinds |= {type(s) for s in sim.samples}
    assert {ImuSample, BaroSample, MagSample, GpsSample} <= kinds


def test_bench_reports_per_step_costs():
    r = bench(steps=200, repeats=1)
    assert (r["steps"], r["repeats"]) == (200, 1)
    for k in ("physics_us_per_step", "physics_control_us_per_step", "physics_control_typed_us_per_step"):
        assert math.isfinite(r[k]) and r[k] > 0
