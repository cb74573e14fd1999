"""Ground contact, the truck pad, and crashes into buildings."""

import numpy as np
import pytest

from protocol.airframe import GRAVITY_MPS2
from protocol.scenario import Box, OrientedBox
from sitl.dynamics import IX_POS, IX_VEL, QUAT, RATE, ROTOR, VEL
from sitl.simulation import Liftoff, Simulation, Touchdown
from sitl.world import CrashEvent, World

from .conftest import open_scenario


def test_rests_on_the_truck_pad_without_sinking(manhattan):
    sim = Simulation(manhattan, sensors=False)
    top = manhattan.truck.position_m[2]
    idle = np.full(4, 1200.0)
    for cmd in (None, idle, np.full(4, sim.params.hover_rpm * 0.95)):
        sim.run(cmd, 1000)
        assert sim.landed and not sim.crashed
        assert sim.x[IX_POS + 2] == top
        assert np.all(sim.x[VEL] == 0.0)
    s = sim.state
    assert s.landed and s.specific_force_body_mps2 == pytest.approx([0, 0, GRAVITY_MPS2])


def test_rests_on_the_ground_at_z0(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(50.0, 20.0, 0.0), start_yaw_rad=1.0)
    sim.run(np.full(4, 1200.0), 2000)
    assert sim.landed and sim.x[IX_POS + 2] == 0.0
    assert sim.x[IX_POS:IX_POS + 2] == pytest.approx([50.0, 20.0])


def test_a_gentle_drop_lands_and_levels_keeping_heading(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(50.0, 0.0, 0.25), start_yaw_rad=0.7)
    sim.x[RATE] = (0.5, -0.3, 0.2)  # tumbling a little
    sim.run(None, 500)
    assert sim.landed and not sim.crashed and sim.x[IX_POS + 2] == 0.0
    w, x, y, z = sim.x[QUAT]
    assert x == 0.0 and y == 0.0
    events = sim.pop_events()
    assert len(events) == 1 and isinstance(events[0], Touchdown)


def test_a_fall_faster_than_3mps_is_a_crash(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(50.0, 0.0, 2.0))
    sim.run(None, 1000)
    assert sim.crashed
    assert sim.crash.kind == "ground" and sim.crash.speed_mps > 3.0
    assert sim.crash.position_m[2] == 0.0
    assert "hard landing" in sim.crash.describe()


def test_lifts_off_only_when_thrust_exceeds_weight(open_world):
    sim = Simulation(open_world, sensors=False, start_position_m=(0.0, 0.0, 1.0))  # on the pad
    hover = sim.params.hover_rpm
    sim.run(np.full(4, hover * 0.999), 500)
    assert sim.landed
    sim.run(np.full(4, hover * 1.05), 500)
    assert not sim.landed and sim.x[IX_POS + 2] > 1.0
    assert any(isinstance(e, Liftoff) for e in sim.pop_events())


def test_flying_into_a_building_is_a_crash_reported_with_position():
    wall = Box((20.0, -50.0, 0.0), (10.0, 100.0, 80.0))
    sim = Simulation(open_scenario(obstacles=(wall,)), sensors=False,
                     start_position_m=(0.0, 0.0, 30.0))
    # Tilt towards the wall by hand: rotor 3 (back) faster pitches the nose down (+x thrust).
    hover = sim.params.hover_rpm
    sim.x[QUAT] = (np.cos(0.15), 0.0, np.sin(0.15), 0.0)  # 17 degrees nose down
    sim.x[IX_VEL] = 8.0
    for _ in range(5000):
        sim.step(np.full(4, hover * 1.03))
        if sim.crashed:
            break
    c = sim.crash
    assert isinstance(c, CrashEvent) and c.kind == "building" and c.obstacle_index == 0
    assert c.obstacle == wall
    assert c.position_m[0] == pytest.approx(20.0 - 0.3, abs=0.05)  # the sphere touched the face
    assert "building #0" in c.describe()
    # Frozen, motors off, whatever is commanded next.
    frozen = sim.x.copy()
    sim.run(np.full(4, 7800.0), 100)
    assert np.array_equal(sim.x, frozen) and np.all(sim.x[ROTOR] == 0.0)
    assert sim.state.crashed
    assert [type(e) for e in sim.pop_events()] == [CrashEvent]


def test_hitting_the_side_of_the_truck_is_a_crash():
    sc = open_scenario(truck_z_m=3.0)
    sim = Simulation(sc, sensors=False, start_position_m=(-6.0, 0.0, 1.5))
    sim.x[IX_VEL] = 4.0
    hover = sim.params.hover_rpm
    for _ in range(3000):
        sim.step(np.full(4, hover))
        if sim.crashed:
            break
    assert sim.crashed and sim.crash.kind == "truck"
    assert sim.crash.position_m[0] == pytest.approx(-1.5 - 0.3, abs=0.05)


def test_broad_phase_box_is_confirmed_exactly_for_rotated_boxes():
    # A 45-degree rotated box: its AABB corner region is empty space.
    ob = OrientedBox((0.0, 0.0, 10.0), (10.0, 10.0, 20.0), (0.0, 0.0, 45.0))
    w = World(open_scenario(truck_z_m=1.0, obstacles=(ob,)))
    corner = (6.5, 6.5, 10.0)  # inside the AABB (+-7.07), 2.1 m from the rotated faces
    assert w.colliding_obstacle(corner) is None
    assert w.colliding_obstacle((7.2, 0.0, 10.0)) == 0  # 0.13 m outside the 7.07 m tip: sphere touches


def test_start_inside_an_obstacle_is_refused():
    sc = open_scenario(obstacles=(Box((10.0, 10.0, 0.0), (5.0, 5.0, 5.0)),))
    with pytest.raises(ValueError, match="inside obstacle #0"):
        Simulation(sc, sensors=False, start_position_m=(12.0, 12.0, 2.0))


def test_broad_phase_skip_never_lets_a_fast_vehicle_through_a_wall():
    wall = Box((60.0, -50.0, 0.0), (2.0, 100.0, 80.0))  # a thin wall
    sim = Simulation(open_scenario(obstacles=(wall,)), sensors=False,
                     start_position_m=(0.0, 0.0, 40.0))
    sim.x[IX_VEL] = 25.0
    sim.x[QUAT] = (np.cos(np.pi / 8), 0.0, np.sin(np.pi / 8), 0.0)  # 45 degrees towards the wall
    for _ in range(2000):
        sim.step(np.full(4, 7800.0))  # flat out
        if sim.crashed:
            break
    assert sim.crashed and sim.crash.kind == "building"
    # Found in the first step whose sphere (0.3 m) overlaps the face, not later or beyond.
    assert 59.7 <= sim.crash.position_m[0] <= 59.7 + sim.crash.speed_mps * sim.dt_s
    assert sim.crash.speed_mps > 25.0
